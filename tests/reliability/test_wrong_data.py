"""Issue 18, "Wrong data read as good": damage to a store's files is an error naming the file, never data."""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from limmt.errors import LimmtError
from limmt.formats import layout
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.formats.validate import validate_corpus
from limmt.testing import invoke, make_clip, make_corpus

PRODUCER = Producer(name="test", version="1", config={})


def small_store(path: Path, monkeypatch: pytest.MonkeyPatch, clips: int = 6) -> Corpus:
    """A store of ``clips`` clips over several shards (16-frame chunks, 64-frame shards), with a numeric and a string
    column and a selection."""
    with monkeypatch.context() as patch:
        patch.setattr(layout, "FRAME_CHUNK", 16)
        patch.setattr(layout, "FRAMES_PER_SHARD", 64)
        corpus = make_corpus(path, [make_clip(frames=30 + 9 * i, seed=i) for i in range(clips)])
    corpus = Corpus.open(path, writable=True)
    corpus.write_columns({"scores/test/value": np.linspace(0, 1, clips),
                          "scores/test/reason": np.array([f"reason {i}" for i in range(clips)])}, PRODUCER)
    corpus.write_selection("chosen", [0, 2, 3], PRODUCER)
    return Corpus.open(path)


def flip(path: Path, at: int, bit: int = 0) -> None:
    data = bytearray(path.read_bytes())
    data[at % len(data)] ^= 1 << bit
    path.write_bytes(bytes(data))


def test_item_1_a_deleted_shard_file_is_an_error_not_zeros(tmp_path, monkeypatch):
    """Measured: a deleted shard file read as zeros, `limmt score --force` exited 0 and overwrote good scores, and
    `validate` never named the file."""
    corpus = small_store(tmp_path / "c.zarr", monkeypatch)
    scores = corpus.read_column("scores/test/value")
    (corpus.path / "frames" / "qpos" / "c" / "1" / "0").unlink()
    result = invoke(["score", corpus.path, "--force"])
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines()[-1] == (
        f"Error: {corpus.path}: frames/qpos/c/1/0 is missing, though the store's counts say it was written; the "
        f"store is damaged (`limmt corpus validate {corpus.path}` lists what is wrong)")
    reopened = Corpus.open(corpus.path)
    assert "scores/physics/s_phy" not in {c.path for c in reopened.columns()}
    np.testing.assert_array_equal(reopened.read_column("scores/test/value"), scores)
    result = invoke(["corpus", "validate", corpus.path])
    assert result.exit_code == 1 and "frames/qpos/c/1/0 is missing" in result.stdout


def test_item_2_a_flipped_bit_in_frame_data_fails_its_checksum(tmp_path, monkeypatch):
    """Measured: one flipped bit passed `validate` as sound, and three clips read different qpos."""
    corpus = small_store(tmp_path / "c.zarr", monkeypatch)
    flip(corpus.path / "frames" / "qpos" / "c" / "0" / "0", at=200, bit=3)  # inside the first chunk's bytes
    with pytest.raises(LimmtError, match=r"frames/qpos/c/0/0: a chunk of frames fails its checksum"):
        Corpus.open(corpus.path).read_clip(0)
    assert validate_corpus(Corpus.open(corpus.path)) == ["frames/qpos/c/0/0: a chunk of frames fails its checksum"]


def committed(corpus: Corpus) -> dict[str, object]:
    """Every value a reader can get from the store: clip table, frames of every clip, derived columns, selection."""
    return {
        **{f"clips/{name}": corpus.clip_column(name).tolist() for name in layout.CLIP_COLUMNS},
        "qpos": [clip.qpos.tolist() for clip in corpus.iter_clips()],
        "read_clip": corpus.read_clip(corpus.n_clips - 1).qpos.tolist(),
        **{column.path: corpus.read_column(column.path).tolist() for column in corpus.columns()},
        "chosen": corpus.read_selection("chosen").tolist(),
    }


@dataclass(frozen=True, repr=False)
class Pristine:
    """The undamaged store, its files (relative to it) and what it holds (see :func:`committed`)."""

    path: Path
    files: list[Path]
    values: dict[str, object]


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> Pristine:
    with pytest.MonkeyPatch.context() as patch:
        corpus = small_store(tmp_path_factory.mktemp("pristine") / "c.zarr", patch)
    files = sorted(p.relative_to(corpus.path) for p in corpus.path.rglob("*") if p.is_file())
    return Pristine(corpus.path, files, committed(corpus))


damages = st.tuples(st.sampled_from(["flip", "truncate", "delete"]), st.integers(0, 10**6), st.integers(0, 10**6),
                    st.integers(0, 7))


@settings(max_examples=50, deadline=None, database=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(damage=st.lists(damages, min_size=1, max_size=3))
def test_damage_reads_as_the_committed_values_or_as_an_error(pristine, damage):
    """Flipped, truncated or deleted bytes and files of a small store: every read returns the committed values or
    raises a LimmtError, never a wrong array or another exception; and validate finds whatever a read refused.

    Bits are flipped in the chunk and shard files, which the checksums cover; the JSON metadata has none (as in Zarr),
    so it is truncated or deleted, which no reader can take for good JSON."""
    source, files, expected = pristine.path, pristine.files, pristine.values
    chunks = [f for f in files if f.name != "zarr.json"]
    with tempfile.TemporaryDirectory() as folder:
        store = Path(folder) / "c.zarr"
        shutil.copytree(source, store)
        for kind, which, at, bit in damage:
            candidates = chunks if kind == "flip" else files
            path = store / candidates[which % len(candidates)]
            if not path.exists():
                continue
            if kind == "flip":
                flip(path, at, bit)
            elif kind == "truncate":
                size = path.stat().st_size
                with path.open("r+b") as f:
                    f.truncate(at % size if size else 0)
            else:
                path.unlink()
        try:
            corpus = Corpus.open(store)
        except LimmtError:
            return
        refused = False
        for name, read in _reads(corpus).items():
            try:
                value = read()
            except LimmtError:
                refused = True
                continue
            assert value == expected[name], f"{name} read wrong values after {damage}"
        if refused:
            try:
                assert validate_corpus(Corpus.open(store)), f"validate found nothing after {damage}"
            except LimmtError:
                pass


def _reads(corpus: Corpus) -> dict[str, object]:
    """One callable per entry of :func:`committed`, each run on its own."""
    reads = {f"clips/{name}": (lambda name=name: corpus.clip_column(name).tolist()) for name in layout.CLIP_COLUMNS}
    reads["qpos"] = lambda: [clip.qpos.tolist() for clip in corpus.iter_clips()]
    reads["read_clip"] = lambda: corpus.read_clip(corpus.n_clips - 1).qpos.tolist()
    for path in ("scores/test/value", "scores/test/reason"):
        reads[path] = lambda path=path: corpus.read_column(path).tolist()
    reads["chosen"] = lambda: corpus.read_selection("chosen").tolist()
    return reads
