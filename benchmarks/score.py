"""Scoring speed: ``score_corpus`` with the physics scorer, in frames/s per core against the bare replay loop and
``Replayer.replay`` measured in the same run, its scaling from 1 to 2 workers, and the time an AMASS-sized corpus
(4 million frames at 30 fps) would take.

    python benchmarks/score.py                  # the LaFAN1 G1 clips in ../shared/data cut into 10 s clips,
                                                # else a synthetic corpus of about as many frames
    python benchmarks/score.py --frames 10000

The corpus is a temporary store. The one-core figures run pinned to the first core: the bare ``mj_kinematics`` +
``mj_collision`` loop of benchmarks/replay.py on the robot's scene model (the goal: scoring at 0.7 of it or better),
``Replayer.replay`` per clip, and
``score_corpus`` through the inline executor. Worker pools run on all cores; each is started, and scores the
corpus once, before it is timed. Every figure is the best of ``--repeats`` (the one-core ones timed in rounds of the
three); the per-part profile is one pass.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from replay import DATA, bare_loop, best_of  # benchmarks/replay.py, beside this script

from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.formats.synthetic import write_corpus
from limmt.formats.unitree_csv import UnitreeCsv
from limmt.pipeline.executor import Executor, InlineExecutor, LocalExecutor
from limmt.robot.model import load_mujoco
from limmt.robot.replay import Replayer
from limmt.robot.spec import load_robot
from limmt.stages.score.physics import PhysicsScorer
from limmt.stages.score.run import ScoreRun, score_corpus

perf = time.perf_counter
CLIP_FRAMES = 300  # 10 s at 30 fps
CUT_OFFSETS = (0, 100, 200)
AMASS_FRAMES = 4_000_000
AMASS_FPS = 30.0
SYNTHETIC_MEAN_FRAMES = 180  # synthetic clips last 2-10 s at 30 fps


def build_corpus(path: Path, frames: int, seed: int) -> tuple[Corpus, str]:
    """A corpus of about ``frames`` frames at ``path``: real G1 motion cut into 10 s clips when ../shared/data is
    there, else synthetic clips."""
    robot = load_robot()
    if DATA.is_dir():
        corpus = Corpus.create(path, robot)
        total = 0
        with corpus.writer(provenance={"benchmark": "score"}) as writer:
            tracks = [UnitreeCsv().read(csv, robot)[0] for csv in sorted(DATA.glob("*.csv"))]
            # Cut at three offsets, so the ~19,000 real frames make three times as many distinct clips.
            for offset in CUT_OFFSETS:
                for track in tracks:
                    for lo in range(offset, track.length - CLIP_FRAMES + 1, CLIP_FRAMES):
                        if total + CLIP_FRAMES > frames:
                            break
                        piece = dataclasses.replace(track, name=f"{track.name}_{lo:05d}",
                                                    qpos=track.qpos[lo : lo + CLIP_FRAMES])
                        total += CLIP_FRAMES * writer.append(piece)
        what = (f"Unitree's LaFAN1 G1 retargets ({len(tracks)} files) cut into {CLIP_FRAMES}-frame clips at offsets "
                f"{', '.join(map(str, CUT_OFFSETS))}")
    else:
        write_corpus(path, max(1, round(frames / SYNTHETIC_MEAN_FRAMES)), seed)
        what = "synthetic clips (limmt.formats.synthetic.write_corpus, 2-10 s, 30% with an artifact)"
    return Corpus.open(path, writable=True), what


def one_core() -> set[int]:
    """Pin this process to its first core; returns the cores it had."""
    cores = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {sorted(cores)[0]})
    return cores


@dataclasses.dataclass(frozen=True)
class Timed:
    """One score run, and the seconds from its first task handed out to its last result in (the scoring proper,
    without the fixed cost of a run: opening, splitting into tasks, writing the columns)."""

    run: ScoreRun
    scoring_s: float

    @property
    def fixed_s(self) -> float:
        return self.run.seconds - self.scoring_s


def timed(corpus: Corpus, scorer: PhysicsScorer, executor: Executor) -> Timed:
    marks: list[float] = []
    run = score_corpus(corpus, scorer, executor, force=True, on_progress=lambda *_: marks.append(perf()))
    return Timed(run, marks[-1] - marks[0])


def best_run(repeats: int, run: Callable[[], Timed]) -> Timed:
    """The fastest of ``repeats`` score runs (by the run's own wall time)."""
    return min((run() for _ in range(repeats)), key=lambda t: t.run.seconds)


def check(result: Timed, clips: int, frames: int) -> None:
    run = result.run
    if run.scored != clips or run.frames != frames or run.failed:
        raise SystemExit(f"the score run did {run.scored}/{clips} clips, {run.frames}/{frames} frames, "
                         f"{run.failed} failed")


def profile(scorer: PhysicsScorer, clips: list[Clip]) -> tuple[dict[str, float], float]:
    """Seconds of each part of ``PhysicsScorer.score`` over ``clips`` (one pass), and of ``score`` itself over them
    (another pass)."""
    replayer, robot = scorer.replayer, scorer.robot
    parts = dict.fromkeys(["replay", *(f"term {term.name}" for term in scorer.terms), "windows, every term"], 0.0)
    for clip in clips:
        t0 = perf()
        replay = replayer.replay(clip.qpos, clip.fps)
        parts["replay"] += perf() - t0
        for term in scorer.terms:
            t0 = perf()
            term(replay, robot)
            parts[f"term {term.name}"] += perf() - t0
        t0 = perf()
        scorer.replay_windows(replay)
        parts["windows, every term"] += perf() - t0
    t0 = perf()
    for clip in clips:
        scorer.score(clip)
    return parts, perf() - t0


def row(name: str, value: str, note: str = "") -> None:
    print(f"  {name:<46} {value:>16}   {note}", flush=True)


def verdict(ratio: float, goal: float) -> str:
    return f"goal >= {goal:g}  " + ("met" if ratio >= goal else "NOT met")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60_000, help="about how many frames the corpus holds")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0, help="of the synthetic corpus")
    args = parser.parse_args()

    workdir = Path(tempfile.mkdtemp(prefix="limmt-bench-score-"))
    try:
        corpus, what = build_corpus(workdir / "corpus.zarr", args.frames, args.seed)
        clips = list(corpus.iter_clips())
        n_clips, frames = len(clips), sum(c.length for c in clips)
        all_cores = one_core()
        print(f"{n_clips} clips, {frames:,} frames of {what}; {len(all_cores)} cores "
              f"(load average {os.getloadavg()[0]:.2f}: other work skews the 2-worker figures); best of {args.repeats}")

        # One core: the floor, the replay, and scoring through the inline executor.
        print("one core")
        replayer = Replayer()
        qpos = np.concatenate([c.qpos for c in clips])
        scorer = PhysicsScorer()
        # In rounds of the three, so that a slow spell of a shared machine slows each of them alike.
        bare, replays, inlines = [], [], []
        for _ in range(args.repeats):
            bare.append(best_of(1, lambda: bare_loop(load_mujoco(scene=True), qpos)))
            replays.append(best_of(1, lambda: [replayer.replay(c.qpos, c.fps) for c in clips]))
            inlines.append(timed(corpus, scorer, InlineExecutor()))
        bare_s, replay_s = min(bare), min(replays)
        inline = min(inlines, key=lambda t: t.run.seconds)
        check(inline, n_clips, frames)
        bare_fps, replay_fps = frames / bare_s, frames / replay_s
        inline_fps, inline_steady = frames / inline.run.seconds, frames / inline.scoring_s
        row("bare mj_kinematics + mj_collision loop", f"{bare_fps:,.0f} frames/s")
        row("Replayer.replay per clip", f"{replay_fps:,.0f} frames/s", f"{replay_fps / bare_fps:.2f} of the bare loop")
        row("score_corpus, physics, inline executor", f"{inline_fps:,.0f} frames/s",
            f"({inline.run.seconds:.3f} s a run)")
        row("  of which the fixed cost of a run", f"{inline.fixed_s * 1e3:.0f} ms",
            "(open, split, write the columns; not per frame)")
        row("  scoring proper, without it", f"{inline_steady:,.0f} frames/s")
        row("ratio scoring / bare loop", f"{inline_fps / bare_fps:.2f}", verdict(inline_fps / bare_fps, 0.7))
        row("  without the fixed cost of a run", f"{inline_steady / bare_fps:.2f}",
            verdict(inline_steady / bare_fps, 0.7))
        row("ratio scoring / Replayer.replay", f"{inline_fps / replay_fps:.2f}", "(for information)")

        # Where one pass of PhysicsScorer.score spends its time (still one core, everything warm).
        parts, score_s = profile(scorer, clips)
        print(f"per part of PhysicsScorer.score, one pass over the {n_clips} clips, one core")
        for name, seconds in parts.items():
            row(name, f"{seconds / frames * 1e6:.2f} µs/frame", f"{seconds / score_s:6.1%} of score()")
        rest = score_s - sum(parts.values())
        row("rest of score() (losses, constraints, row)", f"{rest / frames * 1e6:.2f} µs/frame",
            f"{rest / score_s:6.1%} of score()  (the two passes differ by noise)")
        row("PhysicsScorer.score, total", f"{score_s / frames * 1e6:.2f} µs/frame", f"{frames / score_s:,.0f} frames/s")
        row("score_corpus's scoring proper over score()",
            f"{(inline.scoring_s - score_s) / frames * 1e6:.2f} µs/frame", "(reading the clips, building rows)")
        row("score_corpus's fixed cost of a run", f"{inline.fixed_s / frames * 1e6:.2f} µs/frame",
            f"at {frames:,} frames")
        t0 = perf()
        Replayer()
        row("Replayer() construction", f"{(perf() - t0) * 1e3:.1f} ms", "(once per task in a pool worker)")

        # Worker pools on every core: started and warmed up before the timed runs.
        os.sched_setaffinity(0, all_cores)
        print(f"worker pools, {len(all_cores)} cores")
        pool: dict[int, Timed] = {}
        for workers in (1, 2):
            with LocalExecutor(workers=workers) as executor:
                check(timed(corpus, scorer, executor), n_clips, frames)  # start-up and warm-up, not counted
                pool[workers] = best_run(args.repeats, lambda: timed(corpus, scorer, executor))
                check(pool[workers], n_clips, frames)
            fps, steady = frames / pool[workers].run.seconds, frames / pool[workers].scoring_s
            row(f"score_corpus, LocalExecutor(workers={workers})", f"{fps:,.0f} frames/s",
                f"{fps / workers:,.0f} frames/s per core")
            row("  scoring proper, without the fixed cost", f"{steady:,.0f} frames/s",
                f"{steady / workers:,.0f} frames/s per core; fixed {pool[workers].fixed_s * 1e3:.0f} ms")
        row("speed-up 2 workers / 1 worker", f"{pool[1].run.seconds / pool[2].run.seconds:.2f}x", "(2.00x is linear)")
        row("  scoring proper, without the fixed cost", f"{pool[1].scoring_s / pool[2].scoring_s:.2f}x")

        # An AMASS-sized corpus at the two-worker rate of the scoring proper (the fixed cost of a run is per run,
        # a fraction of a second, whatever the corpus's size).
        steady2 = frames / pool[2].scoring_s
        minutes = AMASS_FRAMES / steady2 / 60
        print(f"extrapolated: {AMASS_FRAMES:,} frames ({AMASS_FRAMES / AMASS_FPS / 3600:.0f} h of motion at "
              f"{AMASS_FPS:g} fps), at the rates of the scoring proper")
        row("on this machine, 2 workers", f"{minutes:.1f} min", f"at {steady2:,.0f} frames/s")
        row("per core, at the 2-worker rate", f"{minutes * 2:.1f} core-min",
            f"at {steady2 / 2:,.0f} frames/s per core; divide by the cores you have")
        row("one core, inline", f"{AMASS_FRAMES / inline_steady / 60:.1f} min", f"at {inline_steady:,.0f} frames/s")
    finally:
        shutil.rmtree(workdir)


if __name__ == "__main__":
    main()
