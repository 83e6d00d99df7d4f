"""Issue 18, item 9: "Damaged stores: `clips/length` deleted (`KeyError` from validate, ls, score); flipped shard
bytes (blosc `RuntimeError` from validate, score, reads); truncated shard (validate); a score column deleted (`ls`)."
Each is now a finding of `validate` (exit 1) and a one-line error (exit 2) of every command that reads it."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from limmt.errors import CorpusDamageError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.testing import invoke, legacy_layout, make_clip, make_corpus

PRODUCER = Producer(name="physics", version="1", config={})


def _flip_blosc_header(store: Path) -> None:
    # Byte 2 of a Blosc chunk is its flags: no reader decodes it as the same data, with or without a checksum.
    shard = store / "frames" / "qpos" / "c" / "0" / "0"
    data = bytearray(shard.read_bytes())
    data[2] ^= 0xFF
    data[3] ^= 0xFF
    shard.write_bytes(bytes(data))


def _truncate_shard(store: Path) -> None:
    shard = store / "frames" / "qpos" / "c" / "0" / "0"
    with shard.open("r+b") as f:
        f.truncate(shard.stat().st_size // 2)


DAMAGE: dict[str, tuple[Callable[[Path], None], str]] = {
    "clips/length deleted": (lambda store: shutil.rmtree(store / "clips" / "length"), "clips/length"),
    "flipped shard bytes": (_flip_blosc_header, "frames/qpos/c/0/0"),
    "truncated shard": (_truncate_shard, "frames/qpos/c/0/0"),
    "score column deleted": (lambda store: shutil.rmtree(store / "scores" / "physics" / "s_phy"),
                             "scores/physics/s_phy"),
}


@pytest.fixture(params=["1.2", "1.1"])
def store(request, tmp_path) -> Path:
    """A scored store of the current format, or of 1.1 (no checksums)."""
    def make() -> Corpus:
        corpus = make_corpus(tmp_path / "c.zarr", [make_clip(frames=40 + 5 * i, seed=i) for i in range(3)])
        corpus = Corpus.open(corpus.path, writable=True)
        corpus.write_columns({"scores/physics/s_phy": np.array([95.0, 80.0, 99.0])}, PRODUCER)
        return corpus

    if request.param == "1.1":
        with legacy_layout():
            return make().path
    return make().path


@pytest.mark.parametrize("case", DAMAGE)
def test_item_9_damage_is_a_validate_finding_and_a_one_line_error(store, case):
    damage, named = DAMAGE[case]
    damage(store)
    result = invoke(["corpus", "validate", store])
    assert result.exit_code == 1 and named in result.stdout, result.output
    assert "Traceback" not in result.output
    reads_frames = case in ("flipped shard bytes", "truncated shard")
    for command in (["corpus", "ls", store], ["corpus", "ls", store, "--json"], ["corpus", "info", store]):
        result = invoke(command)
        if reads_frames or command[1] == "info":  # none of these reads the frames; info reads the root only
            assert result.exit_code == 0, result.output
            continue
        assert result.exit_code == 2, (command, result.output)
        assert result.stderr.strip().splitlines() == [
            f"Error: {store}: {named} is missing; the store is damaged (`limmt corpus validate {store}` lists what "
            f"is wrong)"]
    if reads_frames:
        with pytest.raises(CorpusDamageError, match="frames/qpos/c/0/0"):
            Corpus.open(store).read_clip(0)


def test_item_9_score_stops_on_a_damaged_store_with_one_line(store):
    _flip_blosc_header(store)
    result = invoke(["score", store, "--force"])
    assert result.exit_code == 2, result.output
    assert result.stderr.strip().splitlines()[-1].startswith(f"Error: {store}: frames/qpos/c/0/0")
    np.testing.assert_array_equal(Corpus.open(store).read_column("scores/physics/s_phy"), [95.0, 80.0, 99.0])
