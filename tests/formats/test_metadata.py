from __future__ import annotations

import json
import subprocess
import sys

import pytest

from limmt.errors import CorpusError, CorpusVersionError
from limmt.formats.metadata import add_to_stats, empty_stats, fps_key, read_root_attrs, summarize


def test_stats_accumulate_counts_and_duration():
    stats = add_to_stats(empty_stats(), [{"fps": 30.0, "length": 60, "source": "a"},
                                         {"fps": 29.97, "length": 30, "source": "b"}])
    stats = add_to_stats(stats, [{"fps": 30.0, "length": 30, "source": "a"}])
    assert stats["fps"] == {"29.97": 1, "30": 2} and stats["sources"] == {"a": 2, "b": 1}
    assert stats["duration_s"] == pytest.approx(3 + 30 / 29.97)
    assert fps_key(50.0) == "50" and empty_stats()["fps"] == {}


def test_summary_from_json_alone_equals_the_corpus_summary(limmt_tiny_corpus):
    path = limmt_tiny_corpus.path
    assert summarize(path, read_root_attrs(path)) == limmt_tiny_corpus.summary()


def test_reading_metadata_does_not_load_zarr(limmt_tiny_corpus):
    code = ("import sys; from limmt.formats.metadata import read_root_attrs, summarize; "
            f"summarize('s', read_root_attrs({str(limmt_tiny_corpus.path)!r})); print('zarr' in sys.modules)")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout.strip() == "False"


def test_format_checks(tmp_path):
    with pytest.raises(CorpusError, match="does not exist"):
        read_root_attrs(tmp_path / "none.zarr")
    store = tmp_path / "s.zarr"
    store.mkdir()
    (store / "zarr.json").write_text(json.dumps({"attributes": {"format": "limmt-corpus", "format_version": "3.1"}}))
    with pytest.raises(CorpusVersionError, match="format 3.1, newer than this limmt"):
        read_root_attrs(store)
    (store / "zarr.json").write_text("{not json")
    with pytest.raises(CorpusError, match="unreadable store metadata"):
        read_root_attrs(store)
