from __future__ import annotations

import re

import numpy as np
import pytest

from limmt.errors import MotionFileError
from limmt.formats.bvh import parse_bvh, read_bvh
from limmt.human.fk import forward_kinematics, to_local
from limmt.human.skeletons import LAFAN1, Y_UP_TO_Z_UP
from limmt.quaternion import between, conjugate
from limmt.testing import make_human_motion, write_bvh

MOTION = make_human_motion(frames=45, fps=30.0, seed=3)

# LaFAN1's files lay each bone along its parent joint's local +x (BVH axes; +y in limmt's z-up axes); the hips and
# the upper spine hold their branches in a frame with +x up the spine, +z to the left.
LAFAN1_FILE_OFFSETS_CM = {"LeftUpLeg": (0.103458, 1.857834, 10.548502), "LeftLeg": (43.500008, 0, 0),
                          "LeftToe": (17.300005, 0, 0), "Spine": (6.901966, -2.603724, 0.000006),
                          "RightShoulder": (19.746098, -1.480396, -6.000068), "RightHand": (25.199785, 0, 0)}


def _lafan1_file_frames() -> np.ndarray:
    """(22, 4) rest frames that turn LaFAN1's T-pose into its files' zero pose (bones along local +x)."""
    frames = np.zeros((len(LAFAN1.joints), 4))
    for j in range(len(LAFAN1.joints)):
        children = np.flatnonzero(LAFAN1.parents == j)
        if len(children) > 1:
            frames[j] = Y_UP_TO_Z_UP  # hips, Spine2: BVH x up, z left
        elif len(children) == 1:
            frames[j] = between(np.array([0.0, 1.0, 0.0]), LAFAN1.offsets[children[0]])
        else:
            frames[j] = frames[LAFAN1.parents[j]]
    return frames


def test_a_t_pose_file_reads_back_to_the_same_motion(tmp_path):
    write_bvh(tmp_path / "walk1_subject1.bvh", MOTION)
    (motion,) = read_bvh(tmp_path / "walk1_subject1.bvh")
    assert (motion.length, motion.fps, motion.name, motion.source) == (45, 30.0, "walk1_subject1", "lafan1")
    assert motion.skeleton.joints == LAFAN1.joints and motion.skeleton.name == "lafan1"
    np.testing.assert_allclose(motion.positions, MOTION.positions, atol=1e-6)  # the file's 6 decimals of cm
    np.testing.assert_allclose(motion.skeleton.offsets, LAFAN1.offsets, atol=1e-8)
    np.testing.assert_allclose(np.abs(np.sum(motion.rotations * MOTION.rotations, axis=-1)), 1.0, atol=1e-9)
    assert motion.height == pytest.approx(1.72, abs=0.01)


def test_a_file_laid_out_as_lafan1s_stands_up_as_the_t_pose(tmp_path):
    path = tmp_path / "dance1_subject2.bvh"
    write_bvh(path, MOTION, rest_rotations=_lafan1_file_frames())
    offsets = {j.name: j.offset for j in parse_bvh(path).joints}
    for name, expected in LAFAN1_FILE_OFFSETS_CM.items():
        np.testing.assert_allclose(offsets[name], expected, atol=1e-6, err_msg=name)  # as the research lists them
    (motion,) = read_bvh(path)
    np.testing.assert_allclose(motion.positions, MOTION.positions, atol=1e-6)
    np.testing.assert_allclose(motion.skeleton.offsets, LAFAN1.offsets, atol=1e-8)  # the T-pose, not the zero pose
    # the rotations are the T-pose skeleton's: with its offsets they give the positions again
    again, _ = forward_kinematics(motion.skeleton, to_local(motion.skeleton, motion.rotations), motion.positions[:, 0])
    np.testing.assert_allclose(again, motion.positions, atol=1e-9)


def test_joint_names_are_matched_through_prefixes_and_aliases(tmp_path):
    names = [f"mixamorig:{n.replace('Toe', 'ToeBase')}" for n in LAFAN1.joints]
    write_bvh(tmp_path / "mixamo.bvh", MOTION, joint_names=names)
    (motion,) = read_bvh(tmp_path / "mixamo.bvh")
    np.testing.assert_allclose(motion.positions, MOTION.positions, atol=1e-6)
    assert motion.skeleton.joints == LAFAN1.joints


def test_rotation_order_comes_from_each_joints_channels(tmp_path):
    write_bvh(tmp_path / "zyx.bvh", MOTION)
    text = (tmp_path / "zyx.bvh").read_text()
    header, frames = text.split("MOTION")
    # Relabel every non-root joint X, Y, Z and write (-x, -y, -z) in that order: Rx(-x)·Ry(-y)·Rz(-z) is the inverse
    # of the file's Rz(z)·Ry(y)·Rx(x), so the file now holds each local rotation inverted.
    header = header.replace("CHANNELS 3 Zrotation Yrotation Xrotation", "CHANNELS 3 Xrotation Yrotation Zrotation")
    lines = frames.strip().split("\n")
    rows = np.array([line.split() for line in lines[2:]], dtype=np.float64)
    joints = rows[:, 6:].reshape(len(rows), -1, 3)
    rows[:, 6:] = (-joints[..., ::-1]).reshape(len(rows), -1)
    body = "\n".join(" ".join(f"{v:.6f}" for v in row) for row in rows)
    (tmp_path / "xyz.bvh").write_text(f"{header}MOTION\n{lines[0]}\n{lines[1]}\n{body}\n")
    (motion,) = read_bvh(tmp_path / "xyz.bvh")
    local = to_local(LAFAN1, MOTION.rotations)
    local[:, 1:] = conjugate(local[:, 1:])
    expected, _ = forward_kinematics(LAFAN1, local, MOTION.positions[:, 0])
    np.testing.assert_allclose(motion.positions, expected, atol=1e-6)


def _edited(tmp_path, name, edit):
    write_bvh(tmp_path / "good.bvh", make_human_motion(frames=4))
    (tmp_path / name).write_text(edit((tmp_path / "good.bvh").read_text()))
    return tmp_path / name


def test_bad_files_name_the_file_and_the_problem(tmp_path):
    names = list(LAFAN1.joints)
    names[names.index("LeftToe")] = "LeftToeEnd"
    write_bvh(tmp_path / "missing.bvh", MOTION, joint_names=names)
    with pytest.raises(MotionFileError, match=r"missing.bvh: no joint 'LeftToe' of the LaFAN1 skeleton") as error:
        read_bvh(tmp_path / "missing.bvh")
    assert "LeftToeEnd" in str(error.value)  # the file's joints are listed
    swapped = list(LAFAN1.joints)
    swapped[15], swapped[16] = swapped[16], swapped[15]  # LeftArm <-> LeftForeArm
    write_bvh(tmp_path / "swapped.bvh", MOTION, joint_names=swapped)
    with pytest.raises(MotionFileError, match="'LeftArm' .* hangs from 'LeftForeArm', not from 'LeftShoulder'"):
        read_bvh(tmp_path / "swapped.bvh")
    cases = {
        "zero.bvh": (lambda t: re.sub(r"Frames: \d+(.|\n)*", "Frames: 0\nFrame Time: 0.0333333\n", t),
                     "the clip has no frames"),
        "nan.bvh": (lambda t: t[:t.rindex(" ")] + " nan\n", r"NaN or infinite values in the motion \(first at frame 3"),
        "short.bvh": (lambda t: t[:t.rstrip().rindex("\n")], "'Frames: 4' with 69 channels needs 276 values"),
        "count.bvh": (lambda t: t.replace("Frames: 4", "Count: 4"), "the MOTION section has no 'Frames:'"),
        "braces.bvh": (lambda t: t.replace("}\nMOTION", "MOTION"), "malformed HIERARCHY"),
        "channels.bvh": (lambda t: t.replace("CHANNELS 3 Zrotation Yrotation Xrotation", "CHANNELS 2 Zrotation "
                                             "Yrotation", 1), "joint 'LeftUpLeg': channels"),
        "time.bvh": (lambda t: t.replace("Frame Time: 0.03333333", "Frame Time: 0"),
                     "Frame Time must be a positive number"),
        "nothing.bvh": (lambda t: "", "not a BVH file"),
    }
    for name, (edit, reason) in cases.items():
        path = _edited(tmp_path, name, edit)
        with pytest.raises(MotionFileError, match=reason) as error:
            read_bvh(path)
        assert error.value.path == path, name
