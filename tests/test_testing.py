from __future__ import annotations

import numpy as np

from limmt.robot.spec import load_robot
from limmt.testing import make_clip


def test_make_clip_is_deterministic_smooth_and_inside_the_joint_ranges():
    robot = load_robot()
    clip = make_clip(frames=300, seed=7)
    np.testing.assert_array_equal(clip.qpos, make_clip(frames=300, seed=7).qpos)
    assert not np.array_equal(clip.qpos, make_clip(frames=300, seed=8).qpos)
    joints = clip.qpos[:, 7:]
    assert np.all(joints >= robot.position_limits[:, 0]) and np.all(joints <= robot.position_limits[:, 1])
    np.testing.assert_allclose(np.linalg.norm(clip.qpos[:, 3:7], axis=1), 1.0, atol=1e-6)
    speed = np.abs(np.diff(joints, axis=0)) * clip.fps
    assert np.all(speed < robot.velocity_limits)


def test_tiny_corpus_fixture(limmt_tiny_corpus):
    assert limmt_tiny_corpus.n_clips == 5 and set(limmt_tiny_corpus.summary()["sources"]) == {"alpha", "beta"}


def test_fixtures_reach_a_plugin_authors_test_suite(pytester):
    """A third-party suite gets the fixtures through limmt's pytest11 entry point, with no conftest of its own."""
    pytester.makepyfile(
        """
        import limmt
        from limmt.plugins import get_registry

        class Scorer:
            name = "mine"

        class Plugin:
            @limmt.hookimpl
            def register_scorers(self, register):
                register(Scorer)

        def test_register(limmt_plugin_manager, limmt_tiny_corpus):
            limmt_plugin_manager.register(Plugin())
            assert get_registry().names("scorers") == ["physics", "mine"]
            assert limmt_tiny_corpus.n_clips == 5

        def test_next_test_starts_clean(limmt_plugin_manager):
            assert get_registry().names("scorers") == ["physics"]
        """
    )
    result = pytester.runpytest_subprocess()
    result.assert_outcomes(passed=2)
