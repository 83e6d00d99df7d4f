"""``limmt corpus ls`` as a query: --columns, --where, --sort, --limit and --format over a store's per-clip columns,
each column by its path or its short name, and a column per selection."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.formats.listing import list_clips
from limmt.formats.producer import Producer
from limmt.testing import invoke, make_clip, make_corpus

S_PHY = [96.5, 80.0, np.nan, 94.0, 80.0, 99.123456789]
KEEP = [True, False, False, False, False, True]


@pytest.fixture
def store(tmp_path):
    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(frames=30 + i, seed=i) for i in range(6)])
    corpus.write_columns({"scores/physics/s_phy": np.array(S_PHY), "scores/physics/keep": np.array(KEEP),
                          "labels/keep": np.zeros(6, dtype=bool)}, Producer(name="physics", version="1"))
    corpus.write_column("embeddings/pae", np.zeros((6, 4)), Producer(name="pae", version="1"))
    corpus.write_selection("wfps", [1, 3, 5], Producer(name="wfps", version="1"))
    return corpus


def ls(store, *args):
    result = invoke(["corpus", "ls", store.path, *args])
    assert result.exit_code == 0, result.output
    return result


def test_a_query_filters_sorts_limits_and_picks_columns_by_short_name(store):
    rows = json.loads(ls(store, "--where", "physics/keep == false and s_phy < 95", "--columns", "name,s_phy,wfps",
                         "--sort", "s_phy:desc", "--format", "json").stdout)
    # NaN compares false; the two 80s keep the store's order.
    assert rows == [{"name": "clip_3", "scores/physics/s_phy": 94.0, "selections/wfps": True},
                    {"name": "clip_1", "scores/physics/s_phy": 80.0, "selections/wfps": True},
                    {"name": "clip_4", "scores/physics/s_phy": 80.0, "selections/wfps": False}]
    table = ls(store, "--where", "physics/keep == false and s_phy < 95", "--columns", "name,s_phy,wfps", "--sort",
               "s_phy:desc", "--limit", 2)
    assert [line.split("│")[1].strip() for line in table.stdout.splitlines() if line.startswith("│")] == [
        "clip_3", "clip_1"]
    assert "s_phy" in table.stdout and "scores/physics" not in table.stdout
    assert "3 of 6 clips match --where; 2 shown" in table.stderr


def test_ascending_sorts_put_nan_last_and_csv_gives_paths_and_full_precision(store):
    text = ls(store, "--sort", "s_phy", "--columns", "name, scores/physics/s_phy,physics/keep", "--format", "csv")
    assert list(csv.reader(io.StringIO(text.stdout))) == [
        ["name", "scores/physics/s_phy", "scores/physics/keep"], ["clip_1", "80.0", "False"],
        ["clip_4", "80.0", "False"], ["clip_3", "94.0", "False"], ["clip_0", "96.5", "True"],
        ["clip_5", "99.123456789", "True"], ["clip_2", "nan", "False"]]
    assert "99.12" in ls(store).stdout and "99.123" not in ls(store).stdout  # a table's 4 significant digits


def test_the_default_lists_every_scalar_column_and_a_column_per_selection(store):
    rows = json.loads(ls(store, "--json").stdout)
    assert json.loads(ls(store, "--format", "json").stdout) == rows  # --json is --format json
    assert list(rows[0]) == ["clip_id", "name", "source", "fps", "length", "labels/keep", "scores/physics/keep",
                             "scores/physics/s_phy", "selections/wfps"]
    assert [row["selections/wfps"] for row in rows] == [False, True, False, True, False, True]
    header = next(line for line in ls(store).stdout.splitlines() if line.startswith("┃"))
    # keep is the last part of two columns: they keep their group; s_phy and wfps are theirs alone.
    assert [cell.strip() for cell in header.split("┃")[1:-1]] == [
        "clip_id", "name", "source", "fps", "length", "labels/keep", "physics/keep", "s_phy", "wfps"]


@pytest.mark.parametrize(("args", "message"), [
    (["--columns", "name,keep"], "--columns: column 'keep' is ambiguous: labels/keep or scores/physics/keep"),
    (["--sort", "nope"], "--sort: unknown column 'nope'; columns: clip_id, name, source, split, file, fps, start, "
                         "length, missing_joints, labels/keep, scores/physics/keep, scores/physics/s_phy, "
                         "selections/wfps"),
    (["--sort", "s_phy:up"], "--sort 's_phy:up': the direction after ':' must be asc or desc"),
    (["--where", "keep"], "column 'keep' is ambiguous: labels/keep or scores/physics/keep"),
    (["--columns", "pae"], "--columns: unknown column 'pae'"),  # (N, D): not a per-clip scalar
    (["--json", "--format", "csv"], "--json prints JSON; it cannot be given with --format csv"),
])
def test_an_unknown_or_ambiguous_column_is_an_error_listing_the_choices(store, args, message):
    result = invoke(["corpus", "ls", store.path, *args])
    assert result.exit_code == 2 and message in result.stderr, result.output


def test_the_listing_api_is_what_the_command_prints(store):
    listing = list_clips(store, columns=["length", "wfps"], where="wfps and not selections/wfps == false",
                         sort="length:desc", limit=2)
    assert {path: values.tolist() for path, values in listing.columns.items()} == {
        "length": [35, 33], "selections/wfps": [True, True]}
    assert (listing.matched, listing.total, listing.count) == (3, 6, 2)
    assert listing.headers == {"length": "length", "selections/wfps": "wfps"}
    with pytest.raises(LimmtError, match="unknown column 'nope'"):
        list_clips(store, where="nope > 1")
    store.write_selection("95", [2], Producer(name="test", version="1"))  # a name no shorter than its path
    numbered = list_clips(store, columns=["name", "selections/95"], where="s_phy > 95")
    assert numbered.columns["name"].tolist() == ["clip_0", "clip_5"] and numbered.headers["selections/95"] == (
        "selections/95")
