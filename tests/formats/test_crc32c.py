"""limmt.formats._crc32c, the chunk checksums' fast path: the same CRC32C as google_crc32c.value, on every path this
CPU can run, for every kind of buffer the reader hands it. Skipped where the extension was not built (it is
optional)."""

from __future__ import annotations

import mmap
import threading

import google_crc32c
import numpy as np
import pytest

_crc32c = pytest.importorskip("limmt.formats._crc32c")

PATHS = ["portable", "sse42", "pclmul", "vpclmul"]


def _functions():
    """value and each path's own function, where this CPU runs it."""
    fns = [pytest.param(_crc32c.value, id=f"value-{_crc32c.path}")]
    for path in PATHS:
        marks = [] if path in _crc32c.paths else [pytest.mark.skip(reason=f"this CPU cannot run the {path} path")]
        fns.append(pytest.param(getattr(_crc32c, f"value_{path}"), id=path, marks=marks))
    return fns


FUNCTIONS = _functions()
RNG = np.random.default_rng(20261222)
DATA = RNG.integers(0, 256, 3 * 2**20 + 4096, dtype=np.uint8).tobytes()

# Lengths about each path's thresholds: 256 (PCLMULQDQ), 512 (VPCLMULQDQ), 8192 (the fused path) and its rounds
# of 472 bytes, plus a chunk's size and a few MB.
LONG = sorted({*range(300, 1100, 7), 4095, 4096, 4097, *range(8192 - 8, 8192 + 480), 472 * 40 - 1, 472 * 40,
               472 * 40 + 1, 65535, 65536, 100_003, 2**20, 2**20 + 4, 3 * 2**20 + 11})


def test_the_check_value():
    assert _crc32c.value(b"123456789") == 0xE3069283 == google_crc32c.value(b"123456789")
    assert _crc32c.value(b"") == 0


def test_value_uses_the_best_path_of_this_cpu():
    assert _crc32c.path == _crc32c.paths[-1] and set(_crc32c.paths) <= set(PATHS) and "portable" in _crc32c.paths


@pytest.mark.parametrize("fn", FUNCTIONS)
def test_every_length_up_to_300_at_every_offset_mod_16(fn):
    view = memoryview(DATA)
    for n in range(301):
        for offset in (0, 1, 5, 8, 13):
            piece = view[offset : offset + n]
            assert fn(piece) == google_crc32c.value(bytes(piece)), (n, offset)


@pytest.mark.parametrize("fn", FUNCTIONS)
def test_long_buffers_at_unaligned_offsets(fn):
    view = memoryview(DATA)
    for n in LONG:
        for offset in (0, 3) if n < 2**20 else (0, 1, 7, 64):
            piece = view[offset : offset + n]
            assert fn(piece) == google_crc32c.value(bytes(piece)), (n, offset)


@pytest.mark.parametrize("fn", FUNCTIONS)
def test_special_contents(fn):
    for n in (16, 300, 4096, 20_000, 2**20):
        for byte in (0x00, 0xFF):
            data = bytes([byte]) * n
            assert fn(data) == google_crc32c.value(data), (n, byte)


@pytest.mark.parametrize("fn", FUNCTIONS)
def test_bytes_bytearray_memoryview_numpy_and_mmap(fn, tmp_path):
    data = DATA[: 2**20 + 333]
    want = google_crc32c.value(data)
    assert fn(data) == fn(bytearray(data)) == fn(memoryview(data)) == want
    assert fn(np.frombuffer(data, dtype=np.uint8)) == want
    assert fn(memoryview(data).cast("B", (len(data),))) == want
    path = tmp_path / "shard"
    path.write_bytes(DATA)
    with path.open("rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mapped:
        view = memoryview(mapped)
        try:
            for offset, n in ((0, len(DATA)), (1, 2**20), (12345, 1_000_003), (len(DATA) - 100, 96), (77, 0)):
                assert fn(view[offset : offset + n]) == google_crc32c.value(DATA[offset : offset + n])
        finally:
            view.release()


def test_refuses_what_is_not_contiguous_bytes():
    with pytest.raises(TypeError):
        _crc32c.value("text")
    with pytest.raises(TypeError):
        _crc32c.value(None)
    with pytest.raises(BufferError):
        _crc32c.value(memoryview(DATA)[::2])


@pytest.mark.parametrize("path", [p for p in PATHS if p not in _crc32c.paths] or ["(none)"])
def test_a_path_this_cpu_lacks_raises(path):
    if path == "(none)":
        pytest.skip("this CPU runs every path")
    with pytest.raises(RuntimeError, match=path):
        getattr(_crc32c, f"value_{path}")(b"abc")


def test_threads_at_once():
    """Large buffers are checksummed with the GIL released: several threads at once still get the right values."""
    pieces = [memoryview(DATA)[i : i + 2**20 - i] for i in range(8)]
    want = [google_crc32c.value(bytes(p)) for p in pieces]
    results: dict[int, list[int]] = {}

    def work(k: int) -> None:
        results[k] = [_crc32c.value(p) for p in pieces for _ in range(3)]

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(results[k] == [w for w in want for _ in range(3)] for k in range(4))


def test_the_reader_uses_the_extension():
    from limmt.formats import shards

    assert shards._crc32c_value is _crc32c.value
