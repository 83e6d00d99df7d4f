from __future__ import annotations

import numpy as np
import pytest

from limmt.errors import CorpusDamageError
from limmt.formats import upgrade as upgrade_module
from limmt.formats.corpus import Corpus
from limmt.formats.integrity import is_checksummed
from limmt.formats.producer import Producer
from limmt.formats.segments import segment_corpus
from limmt.formats.upgrade import upgrade_store
from limmt.formats.validate import unchecksummed_arrays, validate_corpus
from limmt.testing import invoke, legacy_layout, make_clip, make_corpus

PRODUCER = Producer(name="test", version="1", config={})


def old_store(path):
    """A store as format 1.1 wrote it, with a derived column and a selection."""
    with legacy_layout():
        corpus = make_corpus(path, [make_clip(frames=50 + 10 * i, seed=i) for i in range(4)])
        corpus = Corpus.open(path, writable=True)
        corpus.write_column("labels/score", np.arange(4.0), PRODUCER)
        corpus.write_selection("some", [1, 3], PRODUCER)
    return Corpus.open(path)


def contents(corpus):
    return ({name: corpus.clip_column(name).tolist() for name in ("clip_id", "name", "start", "length", "split")},
            [clip.qpos.tolist() for clip in corpus.iter_clips()], corpus.read_column("labels/score").tolist(),
            corpus.read_selection("some").tolist(), len(corpus.provenance))


def test_upgrade_adds_checksums_and_keeps_every_value(tmp_path):
    corpus = old_store(tmp_path / "old.zarr")
    before = contents(corpus)
    assert corpus.format_version == "1.1" and "frames/qpos" in unchecksummed_arrays(corpus)
    done = upgrade_store(corpus.path)
    after = Corpus.open(corpus.path)
    assert done.format_version == after.format_version == "1.2" and done.shared == []
    assert set(done.upgraded) == {"frames/qpos", "labels/score", "selections/some"} | {
        f"clips/{name}" for name in ("clip_id", "name", "source", "split", "file", "fps", "start", "length",
                                     "missing_joints")}
    assert unchecksummed_arrays(after) == [] and validate_corpus(after) == []
    assert contents(after)[:4] == before[:4] and after.provenance[-1]["action"] == "upgrade"
    assert not (tmp_path / "old.zarr.upgrade").exists()
    # Now a missing chunk is damage, where before it read as the fill value.
    (corpus.path / "clips" / "missing_joints" / "c" / "0").unlink()
    with pytest.raises(CorpusDamageError, match="clips/missing_joints/c/0 is missing"):
        Corpus.open(corpus.path).clip_column("missing_joints")
    assert upgrade_store(corpus.path).upgraded == []


def test_an_interrupted_upgrade_loses_nothing_and_a_second_run_finishes(tmp_path, monkeypatch):
    corpus = old_store(tmp_path / "old.zarr")
    before, lacking = contents(corpus), len(unchecksummed_arrays(corpus))
    real, calls = upgrade_module._upgrade_array, []

    def stop_at_the_third(*args):
        calls.append(args[1])
        if len(calls) == 3:
            raise KeyboardInterrupt
        real(*args)

    monkeypatch.setattr(upgrade_module, "_upgrade_array", stop_at_the_third)
    with pytest.raises(KeyboardInterrupt):
        upgrade_store(corpus.path)
    half = Corpus.open(corpus.path)
    assert contents(half)[:4] == before[:4] and half.format_version == "1.1"
    assert len(unchecksummed_arrays(half)) == lacking - 2
    monkeypatch.setattr(upgrade_module, "_upgrade_array", real)
    assert upgrade_store(corpus.path).format_version == "1.2"
    assert contents(Corpus.open(corpus.path))[:4] == before[:4]


def test_shared_frames_are_left_to_their_store(tmp_path):
    parent = old_store(tmp_path / "old.zarr")
    segments = segment_corpus(parent, tmp_path / "seg.zarr", frames=20)
    done = upgrade_store(segments.path)
    assert done.shared == ["frames/qpos"] and done.format_version == "1.1"
    assert not is_checksummed(Corpus.open(parent.path).frames)


def test_cli_upgrade_and_validate_say_what_lacks_checksums(tmp_path):
    corpus = old_store(tmp_path / "old.zarr")
    result = invoke(["corpus", "validate", corpus.path])
    assert result.exit_code == 0 and "no checksums on" in result.stderr and "arrays (written before" in result.stderr
    assert f"limmt corpus upgrade {corpus.path}" in result.stderr
    result = invoke(["corpus", "upgrade", corpus.path, "--json"])
    assert result.exit_code == 0, result.output
    assert '"format_version": "1.2"' in result.stdout
    result = invoke(["corpus", "validate", corpus.path, "--json"])
    assert result.exit_code == 0 and '"unchecksummed": []' in result.stdout
