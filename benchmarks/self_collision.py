"""Self-collision of retargeted motion, judged on Unitree's mesh model: limmt's retargeter before issue 15 (shoulders
chained from the human's, no collision constraint), with each fix alone (shoulders at the robot's width, 2 cm more
clearance, the self-collision constraint) and now (all three), on the same inputs in the same run, beside Unitree's own
LaFAN1 retargets.

Inputs: scripted LaFAN1-skeleton clips (`limmt.human.scripted`: standing, walking, turning, squats, countermovement
jumps, arms swinging at the sides), written to BVH and read back as a file would be; and, when ../shared is present,
the AMASS sample and Unitree's three LaFAN1 G1 retargets. Every robot clip is replayed on
../shared/robots/g1_reference/g1_29dof.xml (mesh collision, MuJoCo's convex hulls, parent-child pairs filtered).

    python benchmarks/self_collision.py            # 4 scripted clips of 24 s
    python benchmarks/self_collision.py --clips 8

Figures per row: frames with any self contact, frames whose deepest contact exceeds 1 cm, the deepest contact, the
pairs most often in contact, the median lowest sole point (limmt's replay), key-body error (mean / max, against
the targets of each run's own table), planted-foot slip (Stage I's measure) and the mean S_phy limmt's own Stage I
gives the clips (its primitive collision model). Speed is benchmarks/retarget.py's.
"""

from __future__ import annotations

import argparse
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np

from limmt.formats.bvh import read_bvh
from limmt.formats.clip import Clip
from limmt.formats.unitree_csv import UnitreeCsv
from limmt.human.scripted import scripted_motion
from limmt.plugins import get_registry
from limmt.retarget.mapping import MappingTable, load_mapping
from limmt.retarget.retargeter import RetargetConfig, WholeBodyIK, retarget
from limmt.robot.reference import reference_model, self_contacts
from limmt.robot.replay import Replayer
from limmt.robot.spec import load_robot
from limmt.stages.score.scorer import make_scorer
from limmt.testing import write_bvh

SHARED = Path(__file__).resolve().parents[2] / "shared"
REFERENCE = SHARED / "robots" / "g1_reference" / "g1_29dof.xml"


def without_clearance(table: MappingTable) -> MappingTable:
    """The shoulders at the robot's own width, no further out."""
    positions = [t.model_copy(update={"clearance": (0.0, 0.0, 0.0)}) for t in table.positions]
    return table.model_copy(update={"positions": tuple(positions)})


def before(table: MappingTable) -> MappingTable:
    """The table as it was before issue 15: every arm target chained bone by bone from the human's shoulder."""
    positions = [t.model_copy(update={"scale": "bone", "frame": None}) if t.scale == "robot" else t
                 for t in without_clearance(table).positions]
    return table.model_copy(update={"positions": tuple(positions)})


def judge(label: str, clips: list[Clip], mesh, replayer: Replayer, extra: dict[str, str]) -> None:
    scorer = make_scorer(get_registry(), None, replayer.robot)
    s_phy = np.mean([scorer.score(c)["scores/physics/s_phy"] for c in clips])
    clips = [c.qpos.astype(np.float64) for c in clips]
    contacts = [self_contacts(mesh, q) for q in clips]
    deepest = np.concatenate([c.deepest for c in contacts])
    pairs: Counter[tuple[str, str]] = Counter()
    for c in contacts:
        for pair, depth in c.pairs.items():
            pairs[pair] += int((depth > 0).sum())
    frames = deepest.size
    top = ", ".join(f"{a.removesuffix('_link')}-{b.removesuffix('_link')} {n / frames:.0%}"
                    for (a, b), n in pairs.most_common(3))
    sole = np.median(np.concatenate([replayer.replay(q, 30.0).lowest_sole for q in clips]))
    print(f"| {label} | {np.mean(deepest > 0):.1%} | {np.mean(deepest > 0.01):.1%} | {deepest.max() * 100:.1f} cm | "
          f"{top or '-'} | {sole * 100:+.1f} cm | {extra.get('key', '-')} | {extra.get('slip', '-')} | {s_phy:.1f} |")


def retarget_rows(label: str, motions: list, table: MappingTable, mesh, replayer: Replayer) -> None:
    robot = load_robot()
    variants = {
        "before": (before(table), RetargetConfig(self_collision=False)),
        "shoulders at the robot's width": (without_clearance(table), RetargetConfig(self_collision=False)),
        "shoulders at the robot's width + 2 cm": (table, RetargetConfig(self_collision=False)),
        "collision constraint alone": (before(table), RetargetConfig()),
        "robot's width + constraint": (without_clearance(table), RetargetConfig()),
        "now: robot's width + 2 cm + constraint": (table, RetargetConfig()),
    }
    for name, (mapping, config) in variants.items():
        ik = WholeBodyIK(robot, mapping)
        done = [retarget(m, mapping, robot, config, ik) for m in motions]
        key_mean = np.average([d.quality["key_error_mean"] for d in done], weights=[d.clip.length for d in done])
        key_max = max(d.quality["key_error_max"] for d in done)
        slip = np.average([d.quality["foot_sliding"] for d in done], weights=[d.clip.length for d in done])
        judge(f"limmt {name}, {label}", [d.clip for d in done], mesh, replayer,
              {"key": f"{key_mean * 100:.1f} / {key_max * 100:.1f} cm", "slip": f"{slip * 10:.1f} cm/s"})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--clips", type=int, default=4, help="scripted LaFAN1 clips (24 s each)")
    args = parser.parse_args()
    if not REFERENCE.is_file():
        raise SystemExit(f"{REFERENCE} is not present: the mesh model is the judge here")
    mesh = reference_model(REFERENCE)
    robot = load_robot()
    replayer = Replayer(robot)
    print("| clips | any self contact | deeper than 1 cm | deepest | pairs most in contact | median lowest sole | "
          "key-body error mean / max | planted slip | S_phy (limmt's Stage I) |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as scratch:
        motions = []
        for seed in range(args.clips):
            path = Path(scratch) / f"scripted{seed}.bvh"
            write_bvh(path, scripted_motion(seconds_each=4.0, fps=30.0, seed=seed))
            motions.extend(read_bvh(path))
    retarget_rows(f"{len(motions)} scripted LaFAN1 BVH", motions, load_mapping("g1", "lafan1"), mesh, replayer)
    amass = SHARED / "data" / "amass" / "amass_sample.npz"
    if amass.is_file():
        from limmt.formats.amass import read_amass

        sample = read_amass(amass)
        retarget_rows("AMASS sample", sample, load_mapping("g1", sample[0].skeleton.name), mesh, replayer)
    for csv in sorted((SHARED / "data" / "lafan1_g1_csv").glob("*.csv")):
        [clip] = UnitreeCsv().read(csv, robot)
        judge(f"Unitree's {csv.stem}", [clip], mesh, replayer, {})


if __name__ == "__main__":
    main()
