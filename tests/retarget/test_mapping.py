"""limmt.retarget.mapping: the tables' validation and the targets they make."""

from __future__ import annotations

import numpy as np
import pytest

from limmt.retarget.mapping import MappingTable, load_mapping
from limmt.retarget.retargeter import WholeBodyIK, compute_targets
from limmt.robot.spec import load_robot
from limmt.testing import make_human_motion

ROBOT = load_robot()


def _table(**shoulder: object) -> dict:
    table = load_mapping("g1", "lafan1").model_dump()
    table["positions"][6].update(shoulder)
    return table


@pytest.mark.parametrize(("change", "message"), [
    ({"scale": "robot", "frame": None}, "give `frame` exactly when scale is 'robot'"),
    ({"scale": "bone", "frame": "torso_link"}, "give `frame` exactly when scale is 'robot'"),
    ({"scale": "robot", "frame": "left_elbow_link"}, r"turns with 'left_elbow_link', which has no orientation target; "
                                                     r"choose one of \['pelvis', 'torso_link'"),
    ({"scale": "bone", "frame": None, "clearance": (0, 0.01, 0)}, "`clearance` needs scale 'robot'"),
])
def test_a_robot_scaled_target_needs_an_oriented_frame(change: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        MappingTable.model_validate(_table(**change))


def test_the_shipped_tables_place_the_shoulders_by_the_robots_torso() -> None:
    for skeleton in ("lafan1", "smpl"):
        shoulders = [t for t in load_mapping("g1", skeleton).positions if "shoulder" in t.body]
        assert [(t.scale, t.frame, t.clearance) for t in shoulders] == [("robot", "torso_link", (0, 0.02, 0)),
                                                                       ("robot", "torso_link", (0, -0.02, 0))]


def test_shoulder_targets_sit_at_the_robots_own_offset_turned_with_the_torso() -> None:
    """Whatever the human's shoulder width, the shoulder target is the pelvis target plus the robot's pelvis-to-shoulder
    offset (and the table's clearance) turned by the torso's orientation target; the elbow hangs from there along the
    human's upper arm."""
    table = load_mapping("g1", "lafan1")
    ik = WholeBodyIK(ROBOT, table)
    motion = make_human_motion(frames=40, seed=3)
    targets = compute_targets(motion.positions, motion, table, ik.rest)
    rest = ik.rest
    for side, joint in (("left", "LeftArm"), ("right", "RightArm")):
        body = f"{side}_shoulder_roll_link"
        clearance = np.array([0.0, 0.02 if side == "left" else -0.02, 0.0])
        offset = rest.rotations["torso_link"].T @ (rest.positions[body] - rest.positions["pelvis"]) + clearance
        expected = targets.positions["pelvis"] + np.einsum("tij,j->ti", targets.rotations["torso_link"], offset)
        np.testing.assert_allclose(targets.positions[body], expected, atol=1e-12)
        # The shoulders are as far apart as the robot's plus the clearances, not as the scaled human's.
        width = np.linalg.norm(targets.positions["left_shoulder_roll_link"]
                               - targets.positions["right_shoulder_roll_link"], axis=1)
        robot_width = rest.length("left_shoulder_roll_link", "right_shoulder_roll_link")
        np.testing.assert_allclose(width, robot_width + 0.04, atol=1e-9)
        upper_arm = targets.positions[f"{side}_elbow_link"] - targets.positions[body]
        human = motion.positions[:, motion.skeleton.joints.index(joint.replace("Arm", "ForeArm"))] \
            - motion.positions[:, motion.skeleton.joints.index(joint)]
        cosine = np.sum(upper_arm * human, axis=1) / np.linalg.norm(upper_arm, axis=1) / np.linalg.norm(human, axis=1)
        assert cosine.min() > 1 - 1e-9
