"""limmt.retarget.collision: placo sees the robot's MuJoCo collision primitives where MuJoCo has them."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from limmt.retarget.mapping import load_mapping
from limmt.retarget.retargeter import WholeBodyIK
from limmt.robot.model import load_mujoco
from limmt.robot.spec import load_robot

ROBOT = load_robot()
PAIRS = [("left_elbow_link", "torso_link"), ("right_wrist_yaw_link", "right_hip_roll_link"),
         ("left_shoulder_yaw_link", "torso_link"), ("left_knee_link", "right_knee_link")]


@pytest.fixture(scope="module")
def ik() -> WholeBodyIK:
    return WholeBodyIK(ROBOT, load_mapping("g1", "lafan1"))


def test_placos_distances_are_mujocos(ik: WholeBodyIK) -> None:
    """For random in-range poses, the distance placo's constraint sees between two bodies is the smallest that
    MuJoCo measures between their geoms (both signed: negative when they overlap)."""
    model = load_mujoco("g1", scene=False)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    ik.avoidance.avoid(PAIRS)
    geoms = {b: [g for g in range(model.ngeom) if model.body(model.geom_bodyid[g]).name == b and
                 model.geom_contype[g] & ~1] for pair in PAIRS for b in pair}
    names = [model.geom(g).name for g in range(model.ngeom)]
    compared = 0
    for _ in range(40):
        qpos = np.zeros(model.nq)
        qpos[3] = 1.0
        qpos[7:] = rng.uniform(model.jnt_range[1:, 0], model.jnt_range[1:, 1]) * 0.6
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        q = qpos.copy()
        q[3:7] = qpos[[4, 5, 6, 3]]
        ik.robot.state.q = q
        ik.robot.update_kinematics()
        placo_distance = {}
        for d in ik.robot.distances():
            a = ik.robot.collision_model.geometryObjects[d.objA].name
            b = ik.robot.collision_model.geometryObjects[d.objB].name
            placo_distance[tuple(sorted((a, b)))] = d.min_distance
        for body_a, body_b in PAIRS:
            for ga in geoms[body_a]:
                for gb in geoms[body_b]:
                    expected = mujoco.mj_geomDistance(model, data, ga, gb, 10.0, None)
                    got = placo_distance[tuple(sorted((names[ga], names[gb])))]
                    if expected > 0 or got > 0:  # penetration depths differ between solvers; distances must not
                        assert got == pytest.approx(expected, abs=1e-4), (names[ga], names[gb])
                        compared += 1
    assert compared > 100
    ik.avoidance.avoid(())


def test_only_the_chosen_pairs_are_constrained(ik: WholeBodyIK) -> None:
    model = load_mujoco("g1", scene=False)

    def geoms(body: str) -> list[str]:
        return [model.geom(g).name for g in range(model.ngeom) if model.body(model.geom_bodyid[g]).name == body]

    ik.avoidance.avoid([("torso_link", "left_elbow_link")])
    collision = ik.robot.collision_model
    chosen = {tuple(sorted(collision.geometryObjects[i].name for i in (p.first, p.second)))
              for p in collision.collisionPairs}
    assert chosen == {tuple(sorted((a, b))) for a in geoms("torso_link") for b in geoms("left_elbow_link")}
    ik.avoidance.avoid(())
    assert len(collision.collisionPairs) == 0
