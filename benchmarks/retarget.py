"""Retargeting speed: robot frames/s per core of `limmt.retarget.retargeter.retarget`, against the bare placo solve
loop it wraps (same tasks, targets already computed), its parts, the 1 → 2 worker speed-up of `limmt retarget`, and
the extrapolated time for AMASS (about 40 hours of motion, i.e. 4.32 M robot frames at 30 fps).

Input: 16 synthetic LaFAN1-skeleton clips of 10 s at 120 fps (`limmt.testing.make_human_motion`: every joint swings
about the T-pose, so the legs often cross), retargeted to 30 fps (96 such clips for the worker comparison); 4 scripted
LaFAN1 clips of 24 s (`limmt.human.scripted`: standing, walking, turning, squats, jumps, arms swinging at the sides,
where the hands pass the hips); and, when ../shared/data is present, the AMASS sample. Each is timed with and without
self-collision avoidance (`RetargetConfig.self_collision`). GMR, the usual retargeter, publishes 35-70 frames/s.

    python benchmarks/retarget.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from limmt.formats.corpus import Corpus
from limmt.human.motion import HumanMotion
from limmt.human.scripted import scripted_motion
from limmt.human.skeletons import LAFAN1
from limmt.pipeline.executor import InlineExecutor, LocalExecutor
from limmt.retarget.mapping import MappingTable, load_mapping
from limmt.retarget.retargeter import (
    RetargetConfig,
    Targets,
    WholeBodyIK,
    compute_targets,
    resample_positions,
    retarget,
)
from limmt.retarget.run import retarget_corpus
from limmt.robot.spec import load_robot
from limmt.testing import make_human_motion

AMASS_FRAMES = 40 * 3600 * 30
DATA = Path(__file__).resolve().parents[2] / "shared" / "data"


def bare_loop(ik: WholeBodyIK, targets: list[Targets], iterations: int) -> float:
    """Seconds of one placo solve per iteration and frame with the targets as given, nothing else."""
    started = time.perf_counter()
    for t in targets:
        count = next(iter(t.positions.values())).shape[0]
        for i in range(count):
            for body, task in ik.positions.items():
                task.target_world = t.positions[body][i]
            for body, task in ik.orientations.items():
                task.R_world_frame = t.rotations[body][i]
            for _ in range(iterations):
                ik.robot.update_kinematics()
                ik.solver.solve(True)
    return time.perf_counter() - started


def measure(label: str, motions: list[HumanMotion], table: MappingTable, ik: WholeBodyIK) -> float:
    """Print the bare loop, the IK stage and the whole retarget with and without self-collision avoidance on
    ``motions``; return the whole retarget's frames/s with avoidance on."""
    robot = ik.robot_spec
    config = RetargetConfig()
    retarget(motions[0], table, robot, config, ik)  # warm up (imports, first model load)
    targets = [compute_targets(resample_positions(m.positions, m.fps, config.fps), m, table, ik.rest) for m in motions]
    frames = sum(next(iter(t.positions.values())).shape[0] for t in targets)
    bare = bare_loop(ik, targets, config.iterations)
    print(f"{label}: {len(motions)} clips, {frames:,} robot frames at 30 fps")
    print(f"  bare placo loop ({config.iterations} solves/frame):     {frames / bare:8,.0f} frames/s")
    rates = {}
    for avoid in (False, True):
        settings = config.model_copy(update={"self_collision": avoid})
        started = time.perf_counter()
        for t in targets:
            ik.solve(t, settings.fps, settings)
        solve = time.perf_counter() - started
        started = time.perf_counter()
        for m in motions:
            retarget(m, table, robot, settings, ik)
        whole = time.perf_counter() - started
        rates[avoid] = frames / whole
        name = "with self-collision avoidance" if avoid else "without it"
        print(f"  {name:30s} IK stage {frames / solve:7,.0f} frames/s ({bare / solve:.2f} of bare); whole retarget "
              f"(targets, IK, replay, ground, quality) {frames / whole:7,.0f} frames/s ({bare / whole:.2f} of bare)")
    print(f"  avoidance keeps {rates[True] / rates[False]:.2f} of the speed without it; goal >= 2,000 frames/s per "
          "core (3,000); GMR publishes 35-70")
    return rates[True]


def main() -> None:
    robot = load_robot()
    table = load_mapping("g1", "lafan1")
    ik = WholeBodyIK(robot, table)
    random_swings = [make_human_motion(frames=1200, fps=120.0, seed=seed, name=f"clip{seed}") for seed in range(16)]
    measure("random joint swings about the T-pose at 120 fps (legs cross often)", random_swings, table, ik)
    scripted = [scripted_motion(seconds_each=4.0, fps=30.0, seed=seed) for seed in range(4)]
    frames_per_s = measure("scripted LaFAN1 motion at 30 fps (arms at the sides, hands by the hips)", scripted, table,
                           ik)

    if (DATA / "amass" / "amass_sample.npz").exists():
        from limmt.formats.amass import read_amass

        [sample] = read_amass(DATA / "amass" / "amass_sample.npz")
        smpl = load_mapping("g1", sample.skeleton.name)
        smpl_ik = WholeBodyIK(robot, smpl)
        retarget(sample, smpl, robot, RetargetConfig(), smpl_ik)
        started = time.perf_counter()
        done = [retarget(sample, smpl, robot, RetargetConfig(), smpl_ik) for _ in range(5)]
        seconds = time.perf_counter() - started
        print(f"AMASS sample (SMPL): {5 * done[0].clip.length / seconds:8,.0f} frames/s per core")

    with tempfile.TemporaryDirectory() as scratch:
        store = Path(scratch) / "human.zarr"
        corpus = Corpus.create_human(store, LAFAN1)
        with corpus.writer() as writer:  # enough work that the pool's start-up (imports, IK set-up) is amortised
            for seed in range(96):
                writer.append(make_human_motion(frames=1200, fps=120.0, seed=100 + seed, name=f"take{seed}"))
        human = Corpus.open(store)
        timings = {}
        for workers in (1, 2):
            executor = InlineExecutor() if workers == 1 else LocalExecutor(workers)
            with executor:
                started = time.perf_counter()
                run = retarget_corpus(human, Path(scratch) / f"g1-{workers}.zarr", robot, executor)
                timings[workers] = time.perf_counter() - started
            print(f"limmt retarget, {workers} worker(s): {run.frames / timings[workers]:8,.0f} frames/s "
                  f"({timings[workers]:.1f} s, pool start-up included)")
        rate = run.frames / timings[2]
        print(f"1 -> 2 workers: {timings[1] / timings[2]:.2f}x; AMASS (4.32 M frames) on this 2-core machine: "
              f"{AMASS_FRAMES / rate / 60:.1f} min ({AMASS_FRAMES / frames_per_s / 60:.1f} core-minutes at the "
              f"scripted motion's rate)")


if __name__ == "__main__":
    main()
