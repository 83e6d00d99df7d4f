from __future__ import annotations

import numpy as np
import pytest

from limmt.errors import MotionFileError
from limmt.formats.discover import discover
from limmt.plugins.manager import build_plugin_manager
from limmt.robot.spec import load_robot
from limmt.testing import make_clip, make_human_motion, write_bvh

REGISTRY = build_plugin_manager(load_entrypoints=False).registry
FORMATS = REGISTRY.objects("formats")
HUMAN = ("amass_npz", "lafan1_bvh", "phuma_smplx_npy")


def _amass(path):
    np.savez(path, poses=np.zeros((3, 156)), trans=np.zeros((3, 3)), betas=np.zeros(16), gender=np.array("female"),
             mocap_framerate=np.array(100.0))
    return path


def test_human_formats_are_registered_as_such():
    kinds = {c.name: c.obj.kind for c in REGISTRY.components("formats")}
    assert {name for name, kind in kinds.items() if kind == "human"} == set(HUMAN)
    assert kinds["unitree_csv"] == kinds["beyondmimic_npz"] == kinds["phuma_npy"] == kinds["gmr_pkl"] == "robot"
    assert not any(REGISTRY.get("formats", name).obj.can_write for name in HUMAN)


def test_sniffing_tells_human_files_from_robot_files_with_the_same_suffix(tmp_path):
    robot = load_robot()
    _amass(tmp_path / "amass.npz")
    REGISTRY.get("formats", "beyondmimic_npz").obj.write(make_clip(robot, frames=10), tmp_path / "g1.npz", robot)
    np.save(tmp_path / "human.npy", np.zeros((5, 69), dtype=np.float32))
    REGISTRY.get("formats", "phuma_npy").obj.write(make_clip(robot, frames=10), tmp_path / "g1.npy", robot)
    write_bvh(tmp_path / "take.bvh", make_human_motion(frames=3))
    found = {path.name: fmt.name for path, fmt in discover([tmp_path], FORMATS).files}
    assert found == {"amass.npz": "amass_npz", "g1.npz": "beyondmimic_npz", "human.npy": "phuma_smplx_npy",
                     "g1.npy": "phuma_npy", "take.bvh": "lafan1_bvh"}


def test_shared_human_files_are_found(shared_data):
    found = {path.name: fmt.name for path, fmt in discover([shared_data / "amass", shared_data / "phuma"],
                                                           FORMATS).files}
    assert found["amass_sample.npz"] == found["dmpl_sample.npz"] == "amass_npz"
    assert found["kick_human_smplx.npy"] == found["kick_chunk_0000_human_preprocessed.npy"] == "phuma_smplx_npy"
    assert found["kick_chunk_0000_g1.npy"] == "phuma_npy"
    (motion,) = REGISTRY.get("formats", "amass_npz").obj.read_human(shared_data / "amass" / "dmpl_sample.npz")
    assert motion.gender == "female" and motion.length == 235


def test_human_files_are_read_as_human_motion_and_refused_as_robot_motion(tmp_path):
    write_bvh(tmp_path / "take.bvh", make_human_motion(frames=3))
    np.save(tmp_path / "human.npy", np.zeros((5, 73), dtype=np.float32))
    files = {"amass_npz": _amass(tmp_path / "a.npz"), "lafan1_bvh": tmp_path / "take.bvh",
             "phuma_smplx_npy": tmp_path / "human.npy"}
    for name, path in files.items():
        fmt = REGISTRY.get("formats", name).obj
        (motion,) = fmt.read_human(path)
        assert motion.positions.shape[1:] == (len(motion.skeleton.joints), 3) and motion.length in (3, 5)
        with pytest.raises(MotionFileError, match=f"holds human motion \\({name}\\), not g1 motion: retarget it "
                                                  f"first \\(limmt retarget\\)") as error:
            fmt.read(path, load_robot())
        assert error.value.path == path
