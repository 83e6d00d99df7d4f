from __future__ import annotations

import re

import numpy as np
import pytest

from limmt.errors import LimmtError, UnknownChoiceError
from limmt.robot.spec import available_robots, load_robot
from tests.conftest import SHARED


def test_g1_has_29_joints_in_mujoco_order_and_a_36_wide_qpos():
    robot = load_robot("g1")
    assert robot.ndof == 29 and robot.nq == 36
    assert robot.joint_names[0] == "left_hip_pitch_joint"
    assert robot.joint_names[12:15] == ("waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint")
    assert robot.joint_names[-1] == "right_wrist_yaw_joint"
    assert np.all(robot.position_limits[:, 0] < robot.position_limits[:, 1])
    knee = robot.joint_names.index("left_knee_joint")
    assert robot.velocity_limits[knee] == 20 and robot.joints[knee].effort_limit == 139


def test_joint_names_and_ranges_match_the_reference_model():
    xml = SHARED / "robots" / "g1_reference" / "g1_29dof.xml"
    if not xml.is_file():
        pytest.skip("../shared/robots/g1_reference is not present")
    found = re.findall(r'<joint name="(\w+)"[^>]*\srange="([-\d. ]+)"', xml.read_text())
    robot = load_robot("g1")
    assert tuple(name for name, _ in found) == robot.joint_names
    reference = np.array([[float(v) for v in r.split()] for _, r in found])
    np.testing.assert_allclose(robot.position_limits, reference, atol=1e-6)


def test_23dof_variant_drops_the_six_wrist_joints():
    robot = load_robot()
    reduced = robot.variant_joint_names("23dof")
    assert len(reduced) == 23 and not any("wrist" in n for n in reduced)
    assert robot.variant_for_dof(23) == "23dof" and robot.variant_for_dof(29) is None
    with pytest.raises(LimmtError, match="expected one of \\[23, 29\\]"):
        robot.variant_for_dof(27)


def test_expand_joints_reorders_by_name_and_zero_fills():
    robot = load_robot()
    names = ["right_elbow_joint", "left_hip_pitch"]  # the suffix-less spelling is accepted too
    full = robot.expand_joints(np.array([[1.0, 2.0]]), names)
    assert full[0, robot.joint_names.index("right_elbow_joint")] == 1.0
    assert full[0, 0] == 2.0 and np.count_nonzero(full) == 2


def test_unknown_and_repeated_joint_names_are_named():
    robot = load_robot()
    with pytest.raises(LimmtError, match="unknown joints \\['left_toe_joint'\\]"):
        robot.joint_permutation(["left_toe_joint"])
    with pytest.raises(LimmtError, match="repeated joints"):
        robot.joint_permutation(["left_knee_joint", "left_knee_joint"])


def test_unknown_robot_lists_the_available_ones():
    assert "g1" in available_robots()
    with pytest.raises(UnknownChoiceError, match="choose one of: g1"):
        load_robot("h1")
