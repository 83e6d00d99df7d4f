"""Benchmark of the corpus store: write, ``corpus info``, random clip reads, sequential reads against a raw .npy.

    python benchmarks/corpus.py                 # 100,000 clips x 300 frames (4.3 GB of qpos)
    python benchmarks/corpus.py --clips 2000    # a quick run

The corpus is synthetic but plausible G1 motion, generated with numpy in batches (deterministic for ``--seed``):
every joint is a sum of sinusoids inside its position range, the root walks at about 0.75 m height and turns about
the vertical. Only the public API is timed. Sequential reads are compared with ``np.load`` of one raw ``.npy`` of
the same bytes in the same run; both are read once through the page cache first, and the best of ``--repeats``
passes of each counts. The checksums' cost is the same reads of the same clips written without them (as corpus format
1.1 wrote them).
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.robot.spec import ROOT_DIM, RobotSpec, load_robot
from limmt.testing import legacy_layout

perf = time.perf_counter
MB = 1e6
SOURCES = ("synthetic_walk", "synthetic_run", "synthetic_dance", "synthetic_misc")


class Synthetic:
    """A deterministic synthetic G1 corpus, produced batch by batch: batch ``b`` depends only on (seed, b)."""

    def __init__(self, robot: RobotSpec, n_clips: int, n_frames: int, seed: int, batch: int) -> None:
        self.robot = robot
        self.n_clips, self.n_frames, self.seed, self.batch_size = n_clips, n_frames, seed, batch
        limits = robot.position_limits.astype(np.float32)
        self.lo, self.hi = limits[:, 0], limits[:, 1]
        self.ndof, self.nq = robot.ndof, robot.nq

    @property
    def n_batches(self) -> int:
        return math.ceil(self.n_clips / self.batch_size)

    def batch(self, b: int) -> dict[str, np.ndarray]:
        """Clips ``b * batch_size ...``: qpos (B, T, nq) float32, fps (B,), source (B,), split (B,)."""
        rng = np.random.default_rng([self.seed, b])
        first = b * self.batch_size
        n = min(self.batch_size, self.n_clips - first)
        T, J, K = self.n_frames, self.ndof, 3
        f32 = np.float32

        fps = rng.choice(np.array([30.0, 50.0]), size=n, p=[0.7, 0.3])
        t = (np.arange(T, dtype=f32)[None, :] / fps[:, None].astype(f32))  # (B, T) seconds

        qpos = np.empty((n, T, self.nq), dtype=f32)

        # Joints: a centre inside the range plus K sinusoids whose amplitudes sum to at most the room left on either
        # side, so every value stays within [lower, upper] without clipping.
        span = self.hi - self.lo
        centre = self.lo + span * rng.uniform(0.3, 0.7, size=(n, J)).astype(f32)  # (B, J)
        room = np.minimum(centre - self.lo, self.hi - centre) * rng.uniform(0.3, 0.9, size=(n, J)).astype(f32)
        weights = rng.uniform(0.1, 1.0, size=(n, J, K)).astype(f32)
        amplitude = room[..., None] * weights / weights.sum(axis=-1, keepdims=True)  # (B, J, K)
        omega = (2 * np.pi * rng.uniform(0.1, 1.5, size=(n, J, K))).astype(f32)  # rad/s
        phase = rng.uniform(0, 2 * np.pi, size=(n, J, K)).astype(f32)
        joints = qpos[:, :, ROOT_DIM:]
        joints[...] = centre[:, None, :]
        for k in range(K):  # K vectorised (B, T, J) terms, no per-frame loop
            joints += amplitude[:, None, :, k] * np.sin(omega[:, None, :, k] * t[:, :, None] + phase[:, None, :, k])

        # Root: heading = yaw0 + yaw rate * t + a small sway; walks forward along the heading at a steady speed with
        # a small bob; height about 0.75 m.
        yaw0 = rng.uniform(-np.pi, np.pi, size=(n, 1)).astype(f32)
        yaw_rate = rng.uniform(-0.4, 0.4, size=(n, 1)).astype(f32)
        sway_w = (2 * np.pi * rng.uniform(0.5, 1.2, size=(n, 1))).astype(f32)
        yaw = yaw0 + yaw_rate * t + 0.05 * np.sin(sway_w * t + rng.uniform(0, 2 * np.pi, size=(n, 1)).astype(f32))
        speed = rng.uniform(0.0, 1.2, size=(n, 1)).astype(f32)  # m/s
        dt = (1.0 / fps[:, None]).astype(f32)
        start_xy = rng.uniform(-2.0, 2.0, size=(n, 1, 2)).astype(f32)
        qpos[:, :, 0] = start_xy[:, :, 0] + np.cumsum(speed * np.cos(yaw) * dt, axis=1)
        qpos[:, :, 1] = start_xy[:, :, 1] + np.cumsum(speed * np.sin(yaw) * dt, axis=1)
        bob_w = (2 * np.pi * rng.uniform(1.5, 2.2, size=(n, 1))).astype(f32)
        qpos[:, :, 2] = 0.75 + 0.03 * np.sin(bob_w * t + rng.uniform(0, 2 * np.pi, size=(n, 1)).astype(f32))
        qpos[:, :, 3] = np.cos(yaw / 2)  # w
        qpos[:, :, 4] = 0.0  # x
        qpos[:, :, 5] = 0.0  # y
        qpos[:, :, 6] = np.sin(yaw / 2)  # z

        source = np.asarray(SOURCES)[rng.integers(0, len(SOURCES), size=n)]
        split = np.where(rng.random(n) < 0.95, "train", "val")
        return {"first": np.int64(first), "qpos": qpos, "fps": fps, "source": source, "split": split}

    def clips(self, batch: dict[str, np.ndarray]) -> Iterator[Clip]:
        first = int(batch["first"])
        for j in range(batch["qpos"].shape[0]):
            yield Clip(name=f"synth_{first + j:07d}", fps=float(batch["fps"][j]), qpos=batch["qpos"][j],
                       source=str(batch["source"][j]), split=str(batch["split"][j]))

    def clip_qpos(self, index: int) -> np.ndarray:
        """The qpos of one clip (regenerates its batch; for checking what was read back)."""
        b, j = divmod(index, self.batch_size)
        return self.batch(b)["qpos"][j]


def store_files(path: Path) -> list[Path]:
    return [Path(d) / f for d, _, names in os.walk(path) for f in names]


def read_through(paths: list[Path]) -> None:
    """Read files once so the timed passes start from the same (warm) page cache."""
    for path in paths:
        with path.open("rb") as f:
            while f.read(16 << 20):
                pass


def best_of(repeats: int, run) -> float:
    times = []
    for _ in range(repeats):
        t0 = perf()
        run()
        times.append(perf() - t0)
    return min(times)


def row(name: str, value: str, goal: str = "", met: bool | None = None) -> None:
    verdict = "" if met is None else ("  met" if met else "  NOT met")
    print(f"  {name:<44} {value:>22}   {goal}{verdict}", flush=True)


def write(store: Path, robot: RobotSpec, synth: Synthetic) -> float:
    """Write ``synth`` to a new store through the public writer; the seconds it took, generating the motion not
    counted."""
    generating = 0.0
    t0 = perf()
    corpus = Corpus.create(store, robot)
    with corpus.writer() as writer:
        for b in range(synth.n_batches):
            g0 = perf()
            batch = synth.batch(b)
            generating += perf() - g0
            for clip in synth.clips(batch):
                writer.append(clip)
    return perf() - t0 - generating


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=100_000)
    parser.add_argument("--frames", type=int, default=300, help="frames per clip")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--reads", type=int, default=300, help="random single-clip reads")
    parser.add_argument("--repeats", type=int, default=2, help="timed passes of each sequential read")
    parser.add_argument("--out", type=Path, help="folder for the store and the .npy (default: a temporary one)")
    args = parser.parse_args()

    robot = load_robot()
    synth = Synthetic(robot, args.clips, args.frames, args.seed, batch=2048)
    frames = args.clips * args.frames
    raw_mb = frames * robot.nq * 4 / MB
    workdir = args.out or Path(tempfile.mkdtemp(prefix="limmt-bench-"))
    workdir.mkdir(parents=True, exist_ok=True)
    store, npy = workdir / "corpus.zarr", workdir / "qpos.npy"
    print(f"{args.clips} clips x {args.frames} frames = {frames:,} frames, {raw_mb:.0f} MB of qpos; "
          f"{os.cpu_count()} CPUs; store {store}")
    try:
        write_s = write(store, robot, synth)
        files = store_files(store)
        row("write (create + append + close)", f"{write_s:.1f} s", f"{raw_mb / write_s:.0f} MB/s of qpos")
        row("files in the store", f"{len(files)}",
            f"size {sum(p.stat().st_size for p in files) / MB / raw_mb:.2f} of raw")

        # corpus info: the API call on a fresh open, and the command end to end.
        def info_api() -> None:
            Corpus.open(store).summary()

        info_s = statistics.median([best_of(1, info_api) for _ in range(5)])
        row("corpus info, Corpus.open().summary()", f"{info_s * 1e3:.1f} ms", "goal < 500 ms", info_s < 0.5)
        command = [sys.executable, "-m", "limmt", "corpus", "info", str(store), "--json"]
        cli_s = statistics.median([best_of(1, lambda: subprocess.run(command, check=True, capture_output=True))
                                   for _ in range(3)])
        row("corpus info, `limmt corpus info --json`", f"{cli_s * 1e3:.0f} ms", "goal < 500 ms", cli_s < 0.5)

        # Random single-clip reads on a fresh open, after the first read has loaded the clip table.
        corpus = Corpus.open(store)
        picks = np.random.default_rng(args.seed).integers(0, args.clips, args.reads + 1)
        corpus.read_clip(int(picks[0]))
        times = []
        for index in picks[1:]:
            t0 = perf()
            clip = corpus.read_clip(int(index))
            times.append(perf() - t0)
        if not np.array_equal(clip.qpos, synth.clip_qpos(int(picks[-1]))):
            raise SystemExit("a clip read back differs from the one written")
        median_ms = statistics.median(times) * 1e3
        row("random read_clip, median", f"{median_ms:.2f} ms", "goal < 5 ms", median_ms < 5)
        row("random read_clip, 95th percentile", f"{np.percentile(times, 95) * 1e3:.2f} ms")

        # Sequential: every clip through iter_clips, against np.load of the same bytes.
        baseline = np.lib.format.open_memmap(npy, mode="w+", dtype=np.float32, shape=(frames, robot.nq))
        for b in range(synth.n_batches):
            qpos = synth.batch(b)["qpos"]
            first = b * synth.batch_size
            baseline[first * args.frames : (first + qpos.shape[0]) * args.frames] = qpos.reshape(-1, robot.nq)
        baseline.flush()
        del baseline
        read_through([*files, npy])

        def sequential(path: Path = store) -> None:
            assert sum(c.length for c in Corpus.open(path).iter_clips()) == frames

        zarr_s = best_of(args.repeats, sequential)
        npy_s = best_of(args.repeats, lambda: np.load(npy))
        bulk_s = best_of(args.repeats, lambda: Corpus.open(store).frames[:])
        row("sequential iter_clips", f"{raw_mb / zarr_s:.0f} MB/s", f"({zarr_s:.1f} s)")
        row("sequential frames[:] (Zarr's own bulk read)", f"{raw_mb / bulk_s:.0f} MB/s", f"({bulk_s:.1f} s)")
        row("sequential np.load of one .npy", f"{raw_mb / npy_s:.0f} MB/s", f"({npy_s:.1f} s)")
        row("sequential ratio store / .npy", f"{npy_s / zarr_s:.2f}", "goal >= 0.5", npy_s / zarr_s >= 0.5)

        # Checksums: the same clips written as corpus format 1.1 wrote them (no checksums), read the same way. The
        # stores are read in turn, alternately, so that neither gains from the machine warming up.
        unchecked = workdir / "unchecked.zarr"
        with legacy_layout():
            write(unchecked, robot, synth)
        read_through([*store_files(store), *store_files(unchecked)])  # both warm, whatever the writes evicted
        checked_s, unchecked_s = [], []
        for _ in range(args.repeats + 1):
            checked_s.append(best_of(1, sequential))
            unchecked_s.append(best_of(1, lambda: sequential(unchecked)))
        cost = min(checked_s) / min(unchecked_s) - 1
        row("sequential iter_clips without checksums", f"{raw_mb / min(unchecked_s):.0f} MB/s",
            f"({min(unchecked_s):.1f} s)")
        row("checksums' cost on sequential reads", f"{cost:+.1%}", "goal <= 10 %", cost <= 0.10)
        both = [Corpus.open(store), Corpus.open(unchecked)]
        for opened in both:
            opened.read_clip(int(picks[0]))
        pairs = [[best_of(1, lambda c=c, i=int(i): c.read_clip(i)) for c in both] for i in picks[1:]]
        checked_ms, unchecked_ms = (statistics.median(times) * 1e3 for times in zip(*pairs))
        row("random read_clip without checksums, median", f"{unchecked_ms:.2f} ms",
            f"checksums' cost {checked_ms / unchecked_ms - 1:+.1%} (each clip read from both in turn)")
    finally:
        if args.out is None:
            shutil.rmtree(workdir)


if __name__ == "__main__":
    main()
