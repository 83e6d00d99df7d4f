"""Replay speed: ``Replayer.replay`` frames/s on one core, against a bare loop of ``mj_kinematics`` + ``mj_collision``
over the same frames in the same run (the floor under what any replay can do).

    python benchmarks/replay.py                 # the LaFAN1 G1 clips in ../shared/data, else a synthetic walk
    python benchmarks/replay.py --frames 20000
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import mujoco
import numpy as np

from limmt.formats.synthetic import Synthesizer
from limmt.formats.unitree_csv import UnitreeCsv
from limmt.robot.model import load_mujoco
from limmt.robot.replay import Replayer
from limmt.robot.spec import load_robot

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "lafan1_g1_csv"


def motion(frames: int) -> tuple[np.ndarray, str]:
    """(frames, 36) qpos of real G1 motion when ../shared/data is there, else of a synthetic walk."""
    robot = load_robot()
    if DATA.is_dir():
        tracks = [UnitreeCsv().read(p, robot)[0].qpos for p in sorted(DATA.glob("*.csv"))]
        qpos = np.concatenate(tracks)
        return np.resize(qpos, (frames, qpos.shape[1])), "Unitree's LaFAN1 G1 retargets"
    qpos = Synthesizer().clip(0, 0, behaviour="walk", artifact_share=0.0).clip.qpos
    return np.resize(qpos, (frames, qpos.shape[1])), "a synthetic walk"


def bare_loop(model: mujoco.MjModel, qpos: np.ndarray) -> None:
    data = mujoco.MjData(model)
    for q in qpos:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)


def best_of(repeats: int, run) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=20_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})  # one core, as the goal is stated
    qpos, what = motion(args.frames)
    replayer = Replayer()
    bare_s = best_of(args.repeats, lambda: bare_loop(load_mujoco(scene=True), qpos))
    trimmed_s = best_of(args.repeats, lambda: bare_loop(replayer.model, qpos))
    replay_s = best_of(args.repeats, lambda: replayer.replay(qpos, 30.0))
    print(f"{args.frames} frames of {what}, one core, best of {args.repeats}")
    print(f"  bare mj_kinematics + mj_collision loop  {args.frames / bare_s:9.0f} frames/s   (the robot's scene model)")
    print(f"    the same on the replay's model        {args.frames / trimmed_s:9.0f} frames/s   (the floor out of "
          f"collision: the replay computes floor contact from the geom poses)")
    print(f"  Replayer.replay                         {args.frames / replay_s:9.0f} frames/s")
    ratio = bare_s / replay_s
    verdict = "met" if ratio >= 0.7 else "NOT met"
    print(f"  ratio replay / bare loop                {ratio:9.2f}   goal >= 0.7  {verdict}")
    print(f"    against the loop on the replay's model{trimmed_s / replay_s:9.2f}   (the replay's own overhead)")


if __name__ == "__main__":
    main()
