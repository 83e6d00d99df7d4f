"""Benchmark of the limmt corpus store: write, ``corpus info``, random clip reads, full sequential read vs raw .npy.

Run::

    PYTHONPATH=. python benchmarks/corpus.py                 # 100 000 clips x 300 frames (4.3 GB of qpos)
    PYTHONPATH=. python benchmarks/corpus.py --clips 2000    # a quick run

The corpus is synthetic but plausible G1 motion, generated with numpy in batches (deterministic for ``--seed``):
every joint is a sum of a few sinusoids kept inside its position range, the root drifts smoothly at about 0.75 m
height and turns about the vertical axis (unit quaternions w, x, y, z). Only the public API is timed
(``Corpus.create``, ``writer().append``, ``Corpus.open``, ``summary``, ``read_clip``, ``iter_clips``); a few
diagnostics at the end time private pieces to explain the figures.

Figures are for the page cache (both the store and the .npy baseline are read once before the timed passes) unless
``--cold``, which evicts the benchmark's own files from the page cache (``posix_fadvise DONTNEED``) before each pass.
"""

from __future__ import annotations

import argparse
import gc
import json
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

import limmt
from limmt.formats.clip import Clip
from limmt.formats.corpus import FRAMES_PER_SHARD, Corpus
from limmt.robot import ROOT_DIM, RobotSpec, load_robot

perf = time.perf_counter
MB = 1e6

GOAL_INFO_S = 0.5
GOAL_READ_MEDIAN_MS = 5.0
GOAL_SEQ_RATIO = 0.5

SOURCES = ("synthetic_walk", "synthetic_run", "synthetic_dance", "synthetic_misc")


# ------------------------------------------------------------------------------------------------------ helpers


def say(message: str = "") -> None:
    print(message, flush=True)


def get_robot() -> tuple[RobotSpec, str | None]:
    """The G1 spec; falls back to the robot.yaml in the source tree when ``limmt.robots`` is not importable."""
    try:
        return load_robot("g1"), None
    except Exception as error:  # any failure: try the source tree
        import yaml

        package = Path(limmt.__file__).resolve().parent
        for candidate in (package / "robots" / "g1" / "robot.yaml", package.parent / "robots" / "g1" / "robot.yaml"):
            if candidate.is_file():
                spec = RobotSpec.model_validate(yaml.safe_load(candidate.read_text()))
                return spec, f"load_robot('g1') failed ({type(error).__name__}: {error}); read {candidate} instead"
        raise


def frames_array(corpus: Corpus) -> tuple[str, object]:
    """The corpus's zarr frames array and the attribute that gave it (``frames``, formerly ``_frames``)."""
    for name in ("frames", "_frames"):
        if hasattr(type(corpus), name):
            return name, getattr(corpus, name)
    raise AttributeError("Corpus has neither .frames nor ._frames")


def percentile(values: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q))


def store_files(path: Path) -> list[Path]:
    return [Path(d) / f for d, _, files in os.walk(path) for f in files]


def read_through(paths: list[Path], block: int = 16 << 20) -> tuple[int, float]:
    """Read every byte of ``paths`` once (to fill the page cache); returns bytes and seconds."""
    buffer = bytearray(block)
    view = memoryview(buffer)
    total, t0 = 0, perf()
    for p in paths:
        with open(p, "rb", buffering=0) as f:
            while n := f.readinto(view):
                total += n
    return total, perf() - t0


def fsync_files(paths: list[Path]) -> float:
    t0 = perf()
    for p in paths:
        fd = os.open(p, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    return perf() - t0


def evict(paths: list[Path]) -> None:
    """Drop this benchmark's own files from the page cache (nothing else is touched)."""
    for p in paths:
        fd = os.open(p, os.O_RDONLY)
        try:
            os.fsync(fd)
            os.posix_fadvise(fd, 0, 0, os.POSIX_FADV_DONTNEED)
        finally:
            os.close(fd)


def meminfo() -> str:
    try:
        fields = dict(line.split(":", 1) for line in Path("/proc/meminfo").read_text().splitlines())
        gib = {k: int(fields[k].split()[0]) / 2**20 for k in ("MemAvailable", "Cached") if k in fields}
        return ", ".join(f"{k} {v:.1f} GiB" for k, v in gib.items())
    except OSError:
        return "n/a"


# ------------------------------------------------------------------------------------------------------ synthetic data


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
        """The qpos of one clip (regenerates its batch; for checks only)."""
        b, j = divmod(index, self.batch_size)
        return self.batch(b)["qpos"][j]


def check_synthetic(synth: Synthetic) -> str:
    """Sanity of the generated motion: ranges, unit quaternions, height, smoothness."""
    q = synth.batch(0)["qpos"]
    joints = q[:, :, ROOT_DIM:]
    inside = bool(np.all(joints >= synth.lo - 1e-6) and np.all(joints <= synth.hi + 1e-6))
    norm_err = float(np.max(np.abs(np.linalg.norm(q[:, :, 3:7], axis=-1) - 1)))
    z = q[:, :, 2]
    step = float(np.max(np.abs(np.diff(joints, axis=1))))
    if not inside or norm_err > 1e-5:
        raise SystemExit(f"synthetic data is broken: joints inside limits {inside}, max |quat norm - 1| {norm_err}")
    return (f"joints inside limits: {inside}; max |quat norm - 1| {norm_err:.1e}; root z {z.min():.3f}..{z.max():.3f} m;"
            f" max joint step {step:.3f} rad/frame")


# ------------------------------------------------------------------------------------------------------ benchmark


class Table:
    def __init__(self) -> None:
        self.rows: list[tuple[str, str, str, str]] = []

    def add(self, name: str, value: str, goal: str = "", met: bool | None = None) -> None:
        self.rows.append((name, value, goal or "-", "-" if met is None else ("yes" if met else "NO")))

    def print(self) -> None:
        header = ("figure", "value", "goal", "met")
        widths = [max(len(r[i]) for r in [header, *self.rows]) for i in range(4)]
        line = "  ".join(f"{{:<{w}}}" for w in widths)
        say(line.format(*header))
        say("  ".join("-" * w for w in widths))
        for row in self.rows:
            say(line.format(*row))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--clips", type=int, default=100_000, help="number of clips (default 100000)")
    parser.add_argument("--frames", type=int, default=300, help="frames per clip (default 300)")
    parser.add_argument("--out", type=Path, default=None, help="folder for the store and the .npy (default: a temp dir)")
    parser.add_argument("--keep", action="store_true", help="keep the store (and the .npy) afterwards")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--batch", type=int, default=2048, help="clips generated at once (default 2048)")
    parser.add_argument("--reads", type=int, default=300, help="random single-clip reads (default 300)")
    parser.add_argument("--info-runs", type=int, default=7, help="runs of the summary() timing (default 7)")
    parser.add_argument("--cli-runs", type=int, default=3, help="runs of the CLI timing (default 3)")
    parser.add_argument("--repeats", type=int, default=2, help="timed passes of the sequential reads (default 2)")
    parser.add_argument("--cold", action="store_true",
                        help="evict the benchmark's files from the page cache before each sequential pass")
    args = parser.parse_args(argv)

    robot, robot_note = get_robot()
    synth = Synthetic(robot, args.clips, args.frames, args.seed, args.batch)
    n_frames_total = args.clips * args.frames
    raw_bytes = n_frames_total * robot.nq * 4

    if args.out is None:
        workdir = Path(tempfile.mkdtemp(prefix="limmt-bench-corpus-"))
        own_workdir = True
    else:
        workdir = args.out
        workdir.mkdir(parents=True, exist_ok=True)
        own_workdir = False
    store = workdir / "corpus.zarr"
    npy = workdir / "qpos.npy"
    if store.exists() or npy.exists():
        raise SystemExit(f"{store} or {npy} already exists; choose an empty --out")

    import zarr

    say(f"limmt corpus benchmark: {args.clips} clips x {args.frames} frames = {n_frames_total} frames, "
        f"nq {robot.nq}, raw qpos {raw_bytes / MB:.1f} MB, seed {args.seed}")
    say(f"python {sys.version.split()[0]}, numpy {np.__version__}, zarr {zarr.__version__}, "
        f"{os.cpu_count()} CPUs, {meminfo()}")
    say(f"store: {store}")
    if robot_note:
        say(f"note: {robot_note}")
    say(f"synthetic data check (batch 0): {check_synthetic(synth)}")
    table = Table()
    notes: list[str] = []
    if robot_note:
        notes.append(robot_note)

    try:
        # ------------------------------------------------------------------------------------------ 1-2. write
        say("\n[write] generating and appending through Corpus.create + writer().append ...")
        gen_s = 0.0
        t_start = perf()
        corpus = Corpus.create(store, robot)
        with corpus.writer() as writer:
            for b in range(synth.n_batches):
                g0 = perf()
                batch = synth.batch(b)
                gen_s += perf() - g0
                for clip in synth.clips(batch):
                    writer.append(clip)
                del batch
                if (b + 1) % max(1, synth.n_batches // 10) == 0:
                    say(f"  batch {b + 1}/{synth.n_batches}: {writer.added} clips, "
                        f"{perf() - t_start - gen_s:.1f} s writing so far")
            t_exit = perf()
        exit_s = perf() - t_exit
        total_s = perf() - t_start
        write_s = total_s - gen_s
        added, skipped = writer.added, writer.skipped
        del corpus, writer
        files = store_files(store)
        sync_s = fsync_files(files)
        say(f"  added {added}, skipped {skipped}; generation {gen_s:.1f} s (not counted), writer close {exit_s:.2f} s, "
            f"fsync of the store afterwards {sync_s:.1f} s")
        if added != args.clips or skipped:
            say(f"  WARNING: expected {args.clips} clips added and 0 skipped")
        table.add("write: seconds (create + append + close, excl. generation)", f"{write_s:.1f} s")
        table.add("write: raw qpos throughput", f"{raw_bytes / MB / write_s:.0f} MB/s")
        table.add("write: + fsync of the store", f"{write_s + sync_s:.1f} s "
                  f"({raw_bytes / MB / (write_s + sync_s):.0f} MB/s)")

        # ------------------------------------------------------------------------------------------ 6. files / size
        n_files = len(files)
        apparent = sum(p.stat().st_size for p in files)
        on_disk = sum(p.stat().st_blocks * 512 for p in files)
        shards = math.ceil(n_frames_total / FRAMES_PER_SHARD)
        table.add("store: files (os.walk)", f"{n_files}", f"few ({shards} frame shards + metadata/columns)")
        table.add("store: size on disk / raw qpos", f"{on_disk / MB:.1f} MB / {raw_bytes / MB:.1f} MB "
                  f"= {on_disk / raw_bytes:.3f} (apparent {apparent / MB:.1f} MB)")

        # ------------------------------------------------------------------------------------------ 3. corpus info
        say("\n[info] Corpus.open(path).summary(), fresh open each run ...")
        info_times = []
        for _ in range(args.info_runs):
            t0 = perf()
            summary = Corpus.open(store).summary()
            info_times.append(perf() - t0)
        info_median = statistics.median(info_times)
        say(f"  runs (s): {', '.join(f'{t:.3f}' for t in info_times)}")
        say(f"  summary: clips {summary['clips']}, frames {summary['frames']}, fps {summary['fps']}, "
            f"sources {summary['sources']}, duration {summary['duration_s']:.0f} s")
        if summary["clips"] != args.clips or summary["frames"] != n_frames_total:
            say("  WARNING: summary counts differ from what was written")
        try:  # diagnostic: the part of summary() that dominates with many clips
            import collections

            opened = Corpus.open(store)
            t0 = perf()
            sources = opened.clip_column("source")
            load_s = perf() - t0
            t0 = perf()
            np.unique(sources, return_counts=True)
            unique_s = perf() - t0
            t0 = perf()
            collections.Counter(sources.tolist())
            counter_s = perf() - t0
            line = (f"summary(): loading clips/source {load_s * 1e3:.0f} ms, np.unique on it ({sources.dtype}) "
                    f"{unique_s * 1e3:.0f} ms (collections.Counter on the same: {counter_s * 1e3:.0f} ms)")
            del opened, sources
        except Exception as error:  # noqa: BLE001 - diagnostics are optional
            line = f"diagnostics failed: {type(error).__name__}: {error}"
        say(f"  diag: {line}")
        notes.append(f"info diagnostic: {line}")
        table.add("info: Corpus.open + summary() (median)", f"{info_median:.3f} s", f"< {GOAL_INFO_S} s",
                  info_median < GOAL_INFO_S)

        say("[info] CLI: python -m limmt corpus info PATH --json ...")
        env = dict(os.environ)
        cli_times, cli_note = [], None
        for _ in range(args.cli_runs):
            t0 = perf()
            try:
                result = subprocess.run([sys.executable, "-m", "limmt", "corpus", "info", str(store), "--json"],
                                        check=False, capture_output=True, text=True, timeout=300, env=env)
            except subprocess.TimeoutExpired:
                cli_note = "timed out after 300 s"
                break
            elapsed = perf() - t0
            if result.returncode != 0:
                tail = (result.stderr.strip().splitlines() or ["(no stderr)"])[-1]
                cli_note = f"exit {result.returncode}: {tail}"
                break
            try:
                parsed = json.loads(result.stdout)
            except json.JSONDecodeError:
                cli_note = f"output is not JSON: {result.stdout[:120]!r}"
                break
            if isinstance(parsed, dict) and parsed.get("clips") not in (None, args.clips):
                say(f"  WARNING: CLI reports {parsed.get('clips')} clips")
            cli_times.append(elapsed)
        t0 = perf()
        subprocess.run([sys.executable, "-c", "from limmt.formats.corpus import Corpus"], env=env, check=False)
        import_s = perf() - t0
        if cli_times:
            cli_median = statistics.median(cli_times)
            say(f"  runs (s): {', '.join(f'{t:.3f}' for t in cli_times)}")
            table.add("info: CLI end to end (median)", f"{cli_median:.3f} s", f"< {GOAL_INFO_S} s",
                      cli_median < GOAL_INFO_S)
        else:
            say(f"  CLI skipped: {cli_note}")
            notes.append(f"CLI `python -m limmt corpus info` skipped: {cli_note}")
            table.add("info: CLI end to end", "skipped (see notes)", f"< {GOAL_INFO_S} s", None)
        table.add("info: python start + import limmt.formats.corpus", f"{import_s:.3f} s", "(part of the CLI time)")

        # ------------------------------------------------------------------------------------------ 4. random reads
        say(f"\n[random] {args.reads} random read_clip() on a fresh open ...")
        rng = np.random.default_rng([args.seed, 1_000_003])
        indices = rng.integers(0, args.clips, size=args.reads)
        t0 = perf()
        corpus = Corpus.open(store)
        open_s = perf() - t0
        latencies, touched = [], 0.0
        for i in indices:
            t0 = perf()
            clip = corpus.read_clip(int(i))
            touched += float(clip.qpos[:, 2].sum())
            latencies.append(perf() - t0)
        lat_ms = [x * 1e3 for x in latencies]
        rest = lat_ms[1:] or lat_ms
        say(f"  open {open_s * 1e3:.1f} ms; first read {lat_ms[0]:.1f} ms (loads the per-clip columns); "
            f"rest: median {statistics.median(rest):.2f} ms, p95 {percentile(rest, 95):.2f} ms, "
            f"max {max(rest):.2f} ms")
        # Correctness: a few of the clips read back equal what was generated.
        for i in indices[:3]:
            if not np.array_equal(corpus.read_clip(int(i)).qpos, synth.clip_qpos(int(i))):
                say(f"  WARNING: clip {int(i)} read back differs from the generated one")
        read_median = statistics.median(lat_ms)
        table.add("random read_clip: open (fresh)", f"{open_s * 1e3:.1f} ms")
        table.add("random read_clip: first read (column load)", f"{lat_ms[0]:.1f} ms")
        table.add(f"random read_clip: median of {args.reads}", f"{read_median:.2f} ms", f"< {GOAL_READ_MEDIAN_MS} ms",
                  read_median < GOAL_READ_MEDIAN_MS)
        table.add(f"random read_clip: p95 of {args.reads}", f"{percentile(lat_ms, 95):.2f} ms")

        # Diagnostics, private internals: what one read_clip spends its time on.
        diag: list[str] = []
        try:
            reps = 50
            attr, frames = frames_array(corpus)
            t0 = perf()
            for _ in range(reps):
                frames_array(corpus)
            frames_s = (perf() - t0) / reps
            cached = frames_array(corpus)[1] is frames
            starts, lengths = corpus.clip_column("start"), corpus.clip_column("length")
            slice_ms = []
            for i in indices[:100]:
                s, n = int(starts[i]), int(lengths[i])
                t0 = perf()
                frames[s : s + n]
                slice_ms.append((perf() - t0) * 1e3)
            chunk = frames.chunks[0]
            t0 = perf()
            for c in range(min(10, max(1, n_frames_total // chunk))):
                frames[c * chunk : (c + 1) * chunk]
            chunk_ms = (perf() - t0) * 1e3 / min(10, max(1, n_frames_total // chunk))
            t0 = perf()
            for i in indices[:100]:
                corpus._clip_at(int(i), np.zeros((1, robot.nq), np.float32))
            clip_at_ms = (perf() - t0) * 1e3 / 100
            diag = [
                (f"Corpus.{attr} ({'cached handle' if cached else 're-opens frames/qpos metadata on every access'}, "
                 f"used once per read_clip and per iter_clips block): {frames_s * 1e3:.2f} ms per access"),
                f"slice of one clip from a held frames array: median {statistics.median(slice_ms):.2f} ms",
                f"decode of one whole {chunk}-frame chunk: {chunk_ms:.2f} ms",
                f"Corpus._clip_at (labels from cached columns + Clip): {clip_at_ms:.3f} ms",
            ]
        except Exception as error:  # noqa: BLE001 - diagnostics are optional
            diag = [f"diagnostics failed: {type(error).__name__}: {error}"]
        for line in diag:
            say(f"  diag: {line}")
        notes.extend(f"random-read diagnostic: {line}" for line in diag)
        del corpus

        # ------------------------------------------------------------------------------------------ 5. sequential
        say("\n[sequential] writing the raw .npy baseline from the generator ...")
        t0 = perf()
        baseline = np.lib.format.open_memmap(npy, mode="w+", dtype=np.float32, shape=(n_frames_total, robot.nq))
        for b in range(synth.n_batches):
            q = synth.batch(b)["qpos"]
            first = b * args.batch * args.frames
            baseline[first : first + q.shape[0] * args.frames] = q.reshape(-1, robot.nq)
        baseline.flush()
        del baseline, q
        npy_write_s = perf() - t0
        npy_sync_s = fsync_files([npy])  # so that no write-back overlaps the timed passes
        say(f"  {npy.stat().st_size / MB:.1f} MB in {npy_write_s:.1f} s (incl. generation), fsync {npy_sync_s:.1f} s")
        files = store_files(store)
        if args.cold:
            mode = "cold: the benchmark's own files evicted (posix_fadvise DONTNEED) before each pass"
        else:
            zb, zs = read_through(files)
            nb, ns = read_through([npy])
            mode = "warm: both read once through the page cache before timing"
            say(f"  warm-up reads: store {zb / MB:.0f} MB in {zs:.1f} s, npy {nb / MB:.0f} MB in {ns:.1f} s; "
                f"{meminfo()}")
        say(f"  mode: {mode}")

        def zarr_pass() -> float:
            c = Corpus.open(store)
            t0 = perf()
            n, acc = 0, 0.0
            for clip in c.iter_clips():
                n += clip.length
                acc += float(clip.qpos[0, 2])
            elapsed = perf() - t0
            if n != n_frames_total:
                say(f"  WARNING: iter_clips yielded {n} frames, expected {n_frames_total}")
            return elapsed

        def npy_pass() -> float:
            t0 = perf()
            a = np.load(npy)
            acc = float(a[::args.frames, 2].sum())  # touch it
            elapsed = perf() - t0
            if a.shape != (n_frames_total, robot.nq):
                say(f"  WARNING: npy shape {a.shape}")
            del a, acc
            gc.collect()
            return elapsed

        zarr_times, npy_times = [], []
        for r in range(args.repeats):
            if args.cold:
                evict(files)
            zarr_times.append(zarr_pass())
            if args.cold:
                evict([npy])
            npy_times.append(npy_pass())
            say(f"  pass {r + 1}: iter_clips {zarr_times[-1]:.2f} s ({raw_bytes / MB / zarr_times[-1]:.0f} MB/s), "
                f"np.load {npy_times[-1]:.2f} s ({raw_bytes / MB / npy_times[-1]:.0f} MB/s)")
        try:  # diagnostics: the decode ceiling of the store's codec, and a whole-shard read without iter_clips
            import numcodecs

            frames = frames_array(Corpus.open(store))[1]
            blosc = frames.compressors[0]
            n = min(FRAMES_PER_SHARD, n_frames_total)
            t0 = perf()
            block = frames[0:n]
            shard_s = perf() - t0
            chunk = np.ascontiguousarray(block[: frames.chunks[0]])
            codec = numcodecs.Blosc(cname=str(blosc.cname.value), clevel=int(blosc.clevel),
                                    shuffle=numcodecs.Blosc.SHUFFLE if "shuffle" in str(blosc.shuffle) else 0,
                                    typesize=4)
            encoded = codec.encode(chunk)
            ts = []
            for _ in range(10):
                t0 = perf()
                codec.decode(encoded)
                ts.append(perf() - t0)
            lz4 = numcodecs.Blosc(cname="lz4", clevel=5, shuffle=numcodecs.Blosc.SHUFFLE, typesize=4)
            lz4_encoded = lz4.encode(chunk)
            lz4_ts = []
            for _ in range(10):
                t0 = perf()
                lz4.decode(lz4_encoded)
                lz4_ts.append(perf() - t0)
            diag = [
                f"one frames[] read of {n} frames (a shard) from a held array: {block.nbytes / MB / shard_s:.0f} MB/s",
                (f"numcodecs Blosc-{blosc.cname.value} level {blosc.clevel} decode of one chunk, main thread: "
                 f"{chunk.nbytes / MB / min(ts):.0f} MB/s, compressed to {len(encoded) / chunk.nbytes:.3f}"),
                (f"(for comparison) Blosc-lz4 level 5 + shuffle on the same chunk: decode "
                 f"{chunk.nbytes / MB / min(lz4_ts):.0f} MB/s, compressed to {len(lz4_encoded) / chunk.nbytes:.3f}"),
            ]
            del block, frames
        except Exception as error:  # noqa: BLE001 - diagnostics are optional
            diag = [f"diagnostics failed: {type(error).__name__}: {error}"]
        for line in diag:
            say(f"  diag: {line}")
        notes.extend(f"sequential diagnostic: {line}" for line in diag)
        zarr_best, npy_best = min(zarr_times), min(npy_times)
        ratio = npy_best / zarr_best
        table.add(f"sequential iter_clips, best of {args.repeats} ({'cold' if args.cold else 'warm'})",
                  f"{zarr_best:.2f} s = {raw_bytes / MB / zarr_best:.0f} MB/s")
        table.add(f"sequential np.load .npy, best of {args.repeats} ({'cold' if args.cold else 'warm'})",
                  f"{npy_best:.2f} s = {raw_bytes / MB / npy_best:.0f} MB/s")
        table.add("sequential ratio zarr / npy (throughput)", f"{ratio:.2f}", f">= {GOAL_SEQ_RATIO}",
                  ratio >= GOAL_SEQ_RATIO)

        # ------------------------------------------------------------------------------------------ report
        say(f"\nresults ({args.clips} clips x {args.frames} frames, raw qpos {raw_bytes / MB:.1f} MB; "
            f"sequential reads {mode})")
        table.print()
        if notes:
            say("\nnotes:")
            for note in notes:
                say(f"  - {note}")
    finally:
        if args.keep:
            say(f"\nkept: {store} and {npy}")
        else:
            shutil.rmtree(store, ignore_errors=True)
            for extra in (npy, store.with_name(store.name + ".lock")):
                extra.unlink(missing_ok=True)
            if own_workdir:
                shutil.rmtree(workdir, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
