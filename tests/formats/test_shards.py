from __future__ import annotations

import contextlib

import numpy as np
import pytest
import zarr

from limmt.errors import CorpusError
from limmt.formats import layout
from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.formats.shards import frame_reader
from limmt.testing import legacy_layout, make_clip, make_corpus


@pytest.fixture
def small_shards(monkeypatch):
    # Small chunks and shards, so a few clips span several shards, partial ones included.
    monkeypatch.setattr(layout, "FRAME_CHUNK", 16)
    monkeypatch.setattr(layout, "FRAMES_PER_SHARD", 64)


def test_reads_exactly_what_zarr_reads(tmp_path, small_shards):
    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(frames=37 + 11 * i, seed=i) for i in range(9)])
    reader = frame_reader(corpus.frames, corpus.path)
    assert reader is not None and reader.shard_rows == 64 and reader.chunk_rows == 16 and reader.checksummed
    rng = np.random.default_rng(0)
    ranges = [(0, corpus.n_frames), (0, 0), (5, 6), (63, 65), (64, 128), *rng.integers(0, corpus.n_frames, (50, 2))]
    for lo, hi in ranges:
        lo, hi = sorted((int(lo), int(hi)))
        np.testing.assert_array_equal(reader.read(lo, hi), corpus.frames[lo:hi])


@pytest.mark.parametrize("checksummed", [True, False])
def test_chunks_of_zeros_read_as_zeros(tmp_path, small_shards, checksummed):
    # Format 1.2 stores them; 1.1 left them out of the shard (Zarr's default), and they read as the fill value.
    still = Clip(name="zeros", fps=30, qpos=np.zeros((80, 36)))
    with contextlib.nullcontext() if checksummed else legacy_layout():
        corpus = make_corpus(tmp_path / "c.zarr", [make_clip(frames=20, seed=0), still, make_clip(frames=20, seed=1)])
    assert frame_reader(corpus.frames, corpus.path).checksummed is checksummed
    np.testing.assert_array_equal(corpus.read_frames(0, corpus.n_frames), corpus.frames[: corpus.n_frames])
    np.testing.assert_array_equal(corpus.read_clip("zeros").qpos, 0.0)


def test_other_layouts_fall_back_to_zarr(tmp_path):
    memory = zarr.create_array(zarr.storage.MemoryStore(), shape=(10, 36), dtype="f4", chunks=(5, 36),
                               shards=(10, 36))
    assert frame_reader(memory, tmp_path) is None
    plain = zarr.create_array(str(tmp_path / "plain.zarr"), shape=(10, 36), dtype="f4", chunks=(5, 36))
    assert frame_reader(plain, tmp_path) is None


def test_a_damaged_shard_index_is_reported(tmp_path, small_shards):
    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(frames=100, seed=0)])
    shard = tmp_path / "c.zarr" / "frames" / "qpos" / "c" / "0" / "0"
    data = bytearray(shard.read_bytes())
    data[-10] ^= 0xFF
    shard.write_bytes(bytes(data))
    with pytest.raises(CorpusError, match="shard index fails its checksum"):
        Corpus.open(tmp_path / "c.zarr").read_clip(0)
    assert corpus.n_clips == 1
