"""The data answers of ``limmt view`` (limmt.view.api), called directly: paging, sorting and filtering through the
``corpus ls`` query, a clip's row and reason, its qpos, and what a store or run directory opens."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.listing import list_clips
from limmt.human.skeletons import LAFAN1
from limmt.testing import make_clip, make_corpus, make_human_motion
from limmt.view.api import PAGE_LIMIT, NotFound, ViewData
from tests.view.conftest import KEEP, REASONS


@pytest.fixture(scope="module")
def data(store):
    return ViewData.open(store)


def test_the_corpus_answer_names_the_table_columns_selections_and_roles(data):
    info = data.corpus_info()
    assert (info["name"], info["kind"], info["subject"], info["clips"], info["frames"]) == ("six.zarr", "robot", "g1",
                                                                                           6, 240)
    headers = [column["header"] for column in info["table"]]
    assert headers == ["clip_id", "name", "source", "fps", "length", "keep", "reason", "s_phy", "hand"]
    assert info["selections"] == [{"name": "hand", "size": 2}]
    assert info["roles"] == {"keep": "scores/physics/keep", "reason": "scores/physics/reason",
                             "score": "scores/physics/s_phy"}
    assert info["selection"] is None and info["run_dir"] is None
    json.dumps(info, allow_nan=False)


def test_an_unscored_store_has_no_roles(tmp_path):
    make_corpus(tmp_path / "raw.zarr", [make_clip(frames=10, seed=i) for i in range(2)])
    raw = ViewData.open(tmp_path / "raw.zarr")
    assert raw.corpus_info()["roles"] is None
    assert (raw.clip(1)["keep"], raw.clip(1)["reason"]) == (None, None)


def test_pages_follow_one_another_in_the_store_order(data):
    first = data.clips({"limit": "4"})
    second = data.clips({"offset": "4", "limit": "4"})
    assert (first["matched"], first["total"]) == (6, 6)
    assert first["indices"] == [0, 1, 2, 3] and second["indices"] == [4, 5]
    names = [column["path"] for column in first["columns"]].index("name")
    assert [row[names] for row in first["rows"] + second["rows"]] == [f"clip_{i}" for i in range(6)]


def test_a_sort_orders_the_clips_with_unknown_scores_last_and_nan_as_null(data):
    page = data.clips({"sort": "s_phy:desc", "columns": "name,s_phy"})
    assert page["indices"] == [0, 5, 2, 4, 1, 3]
    assert page["rows"][-1] == ["clip_3", None]  # NaN: strict JSON has no NaN
    assert data.clips({"sort": "s_phy"})["indices"] == [1, 4, 2, 5, 0, 3]


def test_a_where_filters_as_corpus_ls_does(data, store):
    page = data.clips({"where": "keep == false", "columns": "name,reason"})
    assert page["indices"] == [1, 3] and page["matched"] == 2 and page["total"] == 6
    assert page["rows"] == [["clip_1", REASONS[1]], ["clip_3", REASONS[3]]]
    assert data.clips({"where": "selections/hand and s_phy > 98"})["indices"] == [0]
    listed = list_clips(Corpus.open(store), where="s_phy > 96", sort="s_phy:asc", offset=1, limit=2)
    assert data.clips({"where": "s_phy > 96", "sort": "s_phy:asc", "offset": "1", "limit": "2"})["indices"] \
        == listed.indices.tolist() == [5, 0]


@pytest.mark.parametrize(("query", "message"), [
    ({"where": "s_phy >"}, "invalid syntax"),
    ({"where": "nope > 1"}, "unknown column 'nope'"),
    ({"sort": "s_phy:sideways"}, "must be asc or desc"),
    ({"offset": "-1"}, "offset='-1': must be a whole number from 0"),
    ({"limit": "0"}, f"limit='0': must be a whole number from 1 to {PAGE_LIMIT}"),
    ({"limit": str(PAGE_LIMIT + 1)}, "limit="),
    ({"page": "2"}, "unknown query parameter 'page'"),
])
def test_a_bad_query_is_an_error_saying_what_is_wrong(data, query, message):
    with pytest.raises(LimmtError, match=re.escape(message)):
        data.clips(query)


def test_a_clip_answer_holds_its_row_reason_and_selections(data):
    clip = data.clip(1)
    assert (clip["name"], clip["frames"], clip["fps"], clip["keep"], clip["reason"]) == ("clip_1", 40, 30.0, False,
                                                                                       REASONS[1])
    assert clip["columns"]["selections/hand"] is False and data.clip(2)["columns"]["selections/hand"] is True
    assert clip["headers"]["scores/physics/s_phy"] == "s_phy"
    assert [data.clip(i)["keep"] for i in range(6)] == KEEP
    assert data.clip(3)["columns"]["scores/physics/s_phy"] is None
    with pytest.raises(NotFound, match="no clip 6: six.zarr has clips 0 to 5"):
        data.clip(6)


def test_qpos_is_the_clip_frames_as_little_endian_float32(data, store):
    frames = data.qpos(4)
    expected = Corpus.open(store).read_clip(4).qpos
    assert frames.shape == expected.shape == (40, 36) and frames.fps == 30.0
    np.testing.assert_array_equal(np.frombuffer(frames.data, dtype="<f4").reshape(frames.shape), expected)
    with pytest.raises(NotFound):
        data.qpos(99)


def test_a_human_store_lists_its_clips_but_has_no_qpos(tmp_path):
    human = Corpus.create_human(tmp_path / "human.zarr", LAFAN1)
    with human.writer() as writer:
        writer.append(make_human_motion(frames=12, name="walk"))
    data = ViewData.open(human.path)
    assert data.corpus_info()["subject"] == LAFAN1.name and data.clip(0)["name"] == "walk"
    with pytest.raises(LimmtError, match="holds human motion \\(joint poses\\), not robot qpos"):
        data.qpos(0)


def test_a_run_directory_opens_its_store_and_a_selection_must_exist(store, tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "limmt.lock").write_text(json.dumps({"store": str(store)}))
    opened = ViewData.open(run, selection="hand")
    info = opened.corpus_info()
    assert (info["path"], info["run_dir"], info["selection"]) == (str(store), str(run), "hand")
    with pytest.raises(LimmtError, match="no selection 'best'; selections: hand"):
        ViewData.open(store, selection="best")
    with pytest.raises(LimmtError, match="neither a run directory"):
        ViewData.open(tmp_path)
