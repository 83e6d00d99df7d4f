"""limmt.formats.pickled: plain motion pickles read as data (the pickles it refuses, holding code, are issue 18's:
tests/reliability/test_code_from_data.py)."""

from __future__ import annotations

from limmt.formats.gmr_pkl import GmrPkl
from limmt.formats.phuma_npy import PhumaNpy
from limmt.formats.pickled import load_npy_object
from limmt.robot.spec import load_robot
from limmt.testing import make_clip


def test_a_plain_gmr_pickle_and_a_phuma_npy_read_as_data(tmp_path):
    robot = load_robot()
    GmrPkl().write(make_clip(frames=20), tmp_path / "a.pkl", robot)
    PhumaNpy().write(make_clip(frames=20), tmp_path / "b.npy", robot)
    assert GmrPkl().read(tmp_path / "a.pkl", robot)[0].length == 20
    assert PhumaNpy().read(tmp_path / "b.npy", robot)[0].length == 20
    assert load_npy_object(tmp_path / "b.npy").keys() >= {"root_trans", "root_ori", "dof_pos", "fps"}
