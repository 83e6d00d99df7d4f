from __future__ import annotations

import numpy as np
import pytest

from limmt.errors import LimmtError, MotionFileError
from limmt.formats.unitree_csv import UnitreeCsv
from limmt.robot.spec import load_robot
from limmt.testing import make_clip
from tests.formats_helpers import assert_round_trip, assert_unit_continuous

FMT = UnitreeCsv()
ROBOT = load_robot()


@pytest.mark.parametrize("name, frames", [("walk1_subject1", 7840), ("dance1_subject2", 3945),
                                          ("run1_subject2", 7135)])
def test_reads_unitree_lafan1_retargets(shared_data, name, frames, tmp_path):
    path = shared_data / "lafan1_g1_csv" / f"{name}.csv"
    (clip,) = FMT.read(path, ROBOT)
    raw = np.loadtxt(path, delimiter=",")
    assert clip.length == frames and clip.fps == 30 and clip.name == name and clip.missing_joints == ()
    # Scalar-last in the file, scalar-first in the corpus (up to the sign that continuity may flip).
    quat_wxyz = raw[:, [6, 3, 4, 5]] / np.linalg.norm(raw[:, 3:7], axis=1, keepdims=True)
    np.testing.assert_allclose(np.abs(np.sum(clip.qpos[:, 3:7] * quat_wxyz, axis=1)), 1.0, atol=1e-6)
    np.testing.assert_allclose(clip.qpos[:, 7:], raw[:, 7:], atol=1e-6)
    np.testing.assert_allclose(clip.qpos[:, :3], raw[:, :3], atol=1e-6)
    assert_unit_continuous(clip.qpos)
    assert_round_trip(FMT, clip, tmp_path)


def test_round_trip_of_a_generated_clip(tmp_path):
    clip = make_clip(frames=90, seed=3)
    assert_round_trip(FMT, clip, tmp_path)


def test_other_frame_rates_are_resampled_to_30(tmp_path):
    clip = make_clip(frames=101, fps=50)  # 2 s
    FMT.write(clip, tmp_path / "x.csv", ROBOT)
    (back,) = FMT.read(tmp_path / "x.csv", ROBOT)
    assert back.fps == 30 and back.length == 61
    np.testing.assert_allclose(back.qpos[[0, -1]], clip.qpos[[0, -1]], atol=1e-6)
    np.testing.assert_allclose(back.qpos[3], clip.qpos[5], atol=1e-6)  # 0.1 s: a frame of both rates
    with pytest.raises(LimmtError, match="no header to carry a rate and is read as 30 fps; got 50"):
        FMT.write(clip, tmp_path / "x.csv", ROBOT, FMT.write_options({"fps": 50}))


def _write(tmp_path, text):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    return path


def test_bad_files_name_the_file_and_the_problem(tmp_path):
    good_row = ",".join(["0", "0", "0.79", "0", "0", "0", "1"] + ["0.1"] * 29)
    cases = {
        "": "empty file",
        ",".join(["0"] * 35) + "\n": "35 columns per row; expected 36",
        good_row + "\n" + good_row.replace("0.79", "nan") + "\n": "root position is not finite .* at frame 1",
        good_row + "\n" + good_row.rsplit(",", 1)[0] + "\n": "line 2 has 35 values where the lines before it have 36",
        "# a comment\n\na,b,c\n": "line 3, value 1: 'a' is not a number",
        ",".join(["0"] * 36) + "\n": "zero norm at frame 0",
    }
    for text, message in cases.items():
        with pytest.raises(MotionFileError, match=message) as caught:
            FMT.read(_write(tmp_path, text), ROBOT)
        assert str(caught.value).startswith(str(tmp_path / "bad.csv"))


def test_a_23_joint_table_is_read_as_the_23dof_variant(tmp_path):
    row = ",".join(["0", "0", "0.79", "0", "0", "0", "1"] + ["0.2"] * 23)
    (clip,) = FMT.read(_write(tmp_path, row + "\n" + row + "\n"), ROBOT)
    assert len(clip.missing_joints) == 6 and clip.qpos.shape == (2, 36)
    wrist = ROBOT.joint_names.index("left_wrist_roll_joint")
    assert clip.qpos[0, 7 + wrist] == 0 and clip.qpos[0, 7] == pytest.approx(0.2)
