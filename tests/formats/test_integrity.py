from __future__ import annotations

import numpy as np
import pytest
import zarr

from limmt.errors import CorpusDamageError
from limmt.formats.corpus import Corpus
from limmt.formats.integrity import is_checksummed, open_array, read_rows, storage_keys
from limmt.formats.producer import Producer
from limmt.testing import legacy_layout, make_clip, make_corpus

PRODUCER = Producer(name="test", version="1", config={})


@pytest.fixture
def store(tmp_path):
    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(frames=40, seed=i) for i in range(3)])
    corpus = Corpus.open(corpus.path, writable=True)
    corpus.write_columns({"labels/zero": np.zeros(3), "labels/text": np.array(["", "", ""])}, PRODUCER)
    return corpus


def test_new_arrays_carry_checksums_and_store_chunks_of_fill_values(store):
    for path in ("frames/qpos", "clips/name", "clips/start", "labels/zero", "labels/text"):
        assert is_checksummed(store._root[path]), path
    # All zeros, all empty strings: Zarr would leave these chunks out; a missing one must mean damage.
    assert (store.path / "labels" / "zero" / "c" / "0").is_file()
    assert (store.path / "labels" / "text" / "c" / "0").is_file()


def test_unchecksummed_arrays_read_as_before(tmp_path):
    with legacy_layout():
        corpus = make_corpus(tmp_path / "old.zarr", [make_clip(frames=40, seed=0)])
    assert not is_checksummed(corpus.frames) and corpus.format_version == "1.1"
    assert not (corpus.path / "clips" / "missing_joints" / "c" / "0").exists()  # "" only: never stored
    assert Corpus.open(corpus.path).clip_column("missing_joints").tolist() == [""]


def test_storage_keys_cover_the_rows(store):
    array = store._root["clips/start"]
    assert list(storage_keys(array, 0, 3)) == [(0, 3, "clips/start/c/0")]
    assert list(storage_keys(array, 0, 0)) == []
    frames = store.frames
    assert [key for *_, key in storage_keys(frames, 0, store.n_frames)] == ["frames/qpos/c/0/0"]


def test_a_missing_chunk_file_is_damage_naming_it(store):
    (store.path / "labels" / "zero" / "c" / "0").unlink()
    with pytest.raises(CorpusDamageError, match=r"labels/zero/c/0 is missing, though the store's counts say"):
        Corpus.open(store.path).read_column("labels/zero")


def test_changed_bytes_fail_the_checksum_naming_the_file(store):
    chunk = store.path / "clips" / "start" / "c" / "0"
    data = bytearray(chunk.read_bytes())
    data[len(data) // 2] ^= 0x01
    chunk.write_bytes(bytes(data))
    with pytest.raises(CorpusDamageError, match=r"clips/start/c/0 cannot be read \(its checksum does not match"):
        Corpus.open(store.path).clip_column("start")


def test_missing_or_unreadable_metadata_is_damage(store):
    (store.path / "clips" / "fps" / "zarr.json").unlink()
    with pytest.raises(CorpusDamageError, match=r"clips/fps is missing"):
        open_array(store._root, "clips/fps", store.path)
    (store.path / "clips" / "source" / "zarr.json").write_text('{"zarr_format": 3, "node_type": "arr')
    with pytest.raises(CorpusDamageError, match=r"clips/source/zarr.json cannot be read"):
        open_array(zarr.open_group(store.path, mode="r"), "clips/source", store.path)


def test_the_error_crosses_processes_whole(store):
    import pickle

    error = CorpusDamageError(store.path, "frames/qpos/c/0/0 is missing")
    back = pickle.loads(pickle.dumps(error))
    assert (back.store, back.problem, str(back)) == (error.store, error.problem, str(error))


def test_read_rows_reads_what_zarr_reads(store):
    array = store._root["clips/length"]
    np.testing.assert_array_equal(read_rows(array, 1, 3, store.path), array[1:3])
