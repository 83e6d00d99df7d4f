from __future__ import annotations

import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.robot.model import load_mujoco
from limmt.robot.reference import SelfContacts, reference_model, self_contacts
from tests.poses import standing

# Two balls of radius 0.1 m on free joints above a floor: analytic depths.
BALLS = """<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="b_ball"><freejoint/><geom type="sphere" size="0.1"/></body>
    <body name="a_ball"><freejoint/><geom type="sphere" size="0.1"/></body>
  </worldbody>
</mujoco>"""


@pytest.fixture
def balls(tmp_path):
    path = tmp_path / "balls.xml"
    path.write_text(BALLS)
    return reference_model(path)


def ball_poses(gaps: list[float], height: float = 0.5) -> np.ndarray:
    """(T, 14) qpos: the balls ``gap`` m apart centre to centre along x, their centres ``height`` m up."""
    qpos = np.zeros((len(gaps), 14))
    qpos[:, [3, 10]] = 1.0
    qpos[:, [2, 9]] = height
    qpos[:, 7] = gaps
    return qpos


def test_two_balls_overlap_by_the_sum_of_radii_less_their_distance(balls):
    contacts = self_contacts(balls, ball_poses([0.15, 0.19, 0.25]))
    assert isinstance(contacts, SelfContacts) and contacts.length == 3
    np.testing.assert_allclose(contacts.summed, [0.05, 0.01, 0.0], atol=1e-9)
    np.testing.assert_allclose(contacts.deepest, contacts.summed)
    assert list(contacts.pairs) == [("a_ball", "b_ball")]  # sorted by name, not by body order
    np.testing.assert_allclose(contacts.pairs[("a_ball", "b_ball")], [0.05, 0.01, 0.0], atol=1e-9)


def test_the_floor_is_not_a_self_contact(balls):
    sunk = self_contacts(balls, ball_poses([0.5], height=0.05))  # both balls 5 cm into the floor, apart
    assert sunk.summed[0] == 0.0 and sunk.pairs == {}


def test_near_misses_inside_the_margin_do_not_count(tmp_path):
    path = tmp_path / "margin.xml"
    path.write_text(BALLS.replace('size="0.1"/>', 'size="0.1" margin="0.05"/>'))
    contacts = self_contacts(reference_model(path), ball_poses([0.22, 0.18]))
    np.testing.assert_allclose(contacts.summed, [0.0, 0.02], atol=1e-9)


def test_limmt_model_zero_pose_has_no_self_contact_and_scene_gives_the_same():
    contacts = self_contacts(load_mujoco("g1", scene=False), standing(2))
    assert not contacts.summed.any() and not contacts.deepest.any() and contacts.pairs == {}
    scene = self_contacts(load_mujoco("g1", scene=True), standing(2))  # the floor is a plane: left out
    assert not scene.summed.any()


def test_missing_and_broken_files_are_named(tmp_path):
    with pytest.raises(LimmtError, match="nowhere.xml"):
        reference_model(tmp_path / "nowhere.xml")
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><geom type='mesh' mesh='absent'/></worldbody></mujoco>")
    with pytest.raises(LimmtError, match="broken.xml"):
        reference_model(broken)


def test_qpos_of_the_wrong_width_is_refused(balls):
    with pytest.raises(ValueError, match=r"\(T, 14\)"):
        self_contacts(balls, np.zeros((3, 7)))
