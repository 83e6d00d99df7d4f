"""Global Weighted FPS (Algorithm 1): cases worked out by hand, properties on random data, and the fast form
against the direct one."""

from __future__ import annotations

import numpy as np
import pytest

from limmt.stages.select.wfps import rank_normalize, weighted_fps, weighted_fps_direct


def test_a_case_worked_out_on_paper():
    # Four points on a line at 0, 1, 3 and 10; complexity 4, 1, 2, 3. Anchor: point 0 (most complex).
    # Step 2: distances to {0} are 1, 3, 10 -> D̂ = 0.1, 0.3, 1; Ĉ (ranks of 1, 2, 3 among 1..4) = 0, 1/3, 2/3;
    #   α = 0.5: 0.05, 0.317, 0.833 -> point 3 (at 10).
    # Step 3: nearest distances now 1, 3 (point 2 is 3 from 0, 7 from 10) -> D̂ = 1/3, 1; scores 0.167, 0.667
    #   -> point 2.
    points = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [10.0, 0.0]])
    complexity = np.array([4.0, 1.0, 2.0, 3.0])
    assert weighted_fps(points, complexity, 3, alpha=0.5).tolist() == [0, 3, 2]
    # With the complexity weight dominant (α = 0.1) the least complex point comes last whatever its distance:
    # step 2 scores 0.1·(0.1, 0.3, 1) + 0.9·(0, 1/3, 2/3) = 0.01, 0.33, 0.7 -> 3; step 3: 0.033, 0.4 -> 2.
    assert weighted_fps(points, complexity, 4, alpha=0.1).tolist() == [0, 3, 2, 1]


def test_a_square_with_a_centre():
    # Corners of a unit square and its centre; the centre is the most complex. FPS (α = 1) from the centre: all
    # corners are 0.707 away, a tie that goes to the lowest index (corner 1); then every other corner is still
    # 0.707 from the centre, nearer than from corner 1, so they tie again and corner 2 follows.
    points = np.array([[0.5, 0.5], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    complexity = np.array([9.0, 1.0, 1.0, 1.0, 1.0])
    assert weighted_fps(points, complexity, 3, alpha=1.0).tolist() == [0, 1, 2]
    # A far point breaks the tie: moved out to (3, 3), corner 4 comes second.
    points[4] = [3.0, 3.0]
    assert weighted_fps(points, complexity, 3, alpha=1.0).tolist() == [0, 4, 1]


@pytest.mark.parametrize("seed", range(4))
def test_properties_on_random_data(seed):
    rng = np.random.default_rng(seed)
    points, complexity = rng.normal(size=(400, 16)), rng.gamma(2.0, size=400)
    chosen = weighted_fps(points, complexity, 40)
    assert len(set(chosen.tolist())) == 40 and chosen[0] == np.argmax(complexity)
    np.testing.assert_array_equal(chosen, weighted_fps_direct(points, complexity, 40))
    # α = 1 is plain FPS from the same anchor: each pick is the farthest from those before it.
    fps = weighted_fps(points, complexity, 30, alpha=1.0)
    for step in range(1, 30):
        nearest = np.linalg.norm(points[:, None] - points[fps[:step]][None], axis=2).min(axis=1)
        nearest[fps[:step]] = -1
        assert fps[step] == np.argmax(nearest)
    # α = 0 is the top-K by complexity.
    top = np.argsort(-complexity, kind="stable")[:25]
    assert weighted_fps(points, complexity, 25, alpha=0.0).tolist() == top.tolist()


def test_identical_embeddings_do_not_divide_by_zero():
    points = np.ones((10, 4))
    complexity = np.arange(10.0)
    chosen = weighted_fps(points, complexity, 10)
    assert chosen.tolist() == list(range(9, -1, -1))  # distance tells nothing: by complexity, most first


def test_rank_normalisation():
    np.testing.assert_allclose(rank_normalize(np.array([5.0, 1.0, 3.0])), [1.0, 0.0, 0.5])
    np.testing.assert_allclose(rank_normalize(np.array([2.0, 2.0, 7.0, 1.0])), [0.5, 0.5, 1.0, 0.0])  # ties share
    assert rank_normalize(np.array([3.0])).tolist() == [1.0] and (rank_normalize(np.zeros(4)) == 1).all()


def test_bad_arguments():
    with pytest.raises(ValueError, match=r"count must lie in \[1, 3\]"):
        weighted_fps(np.zeros((3, 2)), np.zeros(3), 4)
    with pytest.raises(ValueError, match="alpha"):
        weighted_fps(np.zeros((3, 2)), np.zeros(3), 2, alpha=1.5)


def _clusters(rng, n, dims, clusters=12):
    centres = 4.0 * rng.normal(size=(clusters, dims))
    labels = rng.integers(0, clusters, n)
    return centres[labels] + rng.normal(size=(n, dims)) * rng.gamma(2.0, 0.2, size=(n, 1))


@pytest.mark.parametrize("alpha", [0.99, 1.0, 0.7, 0.3])
def test_clustered_data_matches_the_direct_form(alpha):
    # Large enough for every part of the fast form to run: rebuilt floors, stale points checked against their
    # cell's picks and brought up to date.
    rng = np.random.default_rng(11)
    points, complexity = _clusters(rng, 3000, 16), rng.gamma(2.0, size=3000)
    chosen = weighted_fps(points, complexity, 500, alpha)
    np.testing.assert_array_equal(chosen, weighted_fps_direct(points, complexity, 500, alpha))


def test_the_fast_form_leaves_points_behind_and_brings_them_back():
    from limmt.stages.select.wfps import _Selection

    rng = np.random.default_rng(12)
    points, complexity = rng.normal(size=(4000, 16)), rng.random(4000)
    selection = _Selection(points, 0.01 * rank_normalize(complexity), 0.99, 800)
    chosen = selection.run(int(np.argmax(complexity)))
    assert len(selection.history) > 3  # the floors came down several times
    assert selection.cell is not None  # stale points were checked against their cells' picks
    assert (selection.synced < 800).any()  # and some were never brought fully up to date
    np.testing.assert_array_equal(chosen, weighted_fps_direct(points, complexity, 800))


@pytest.mark.parametrize("alpha", [0.99, 0.5, 1.0])
def test_duplicates_match_the_direct_form_to_the_last_pick(alpha):
    # 60 distinct points, each repeated: once all are taken every remaining distance is 0 and complexity decides.
    rng = np.random.default_rng(13)
    base = _clusters(rng, 60, 8, clusters=5)
    points = base[rng.integers(0, 60, 900)]
    complexity = rng.integers(0, 4, 900).astype(float)  # ties in complexity too
    chosen = weighted_fps(points, complexity, 900, alpha)
    assert sorted(chosen.tolist()) == list(range(900))
    np.testing.assert_array_equal(chosen, weighted_fps_direct(points, complexity, 900, alpha))


@pytest.mark.parametrize("alpha", [0.99, 0.8, 1.0])
def test_lattice_ties_go_to_the_lowest_index_as_in_the_direct_form(alpha):
    # Integer lattice points: distances tie all the time, exactly.
    rng = np.random.default_rng(14)
    points = rng.integers(0, 5, size=(2500, 3)).astype(float)
    complexity = rng.integers(0, 3, 2500).astype(float)
    chosen = weighted_fps(points, complexity, 700, alpha)
    np.testing.assert_array_equal(chosen, weighted_fps_direct(points, complexity, 700, alpha))


def test_points_far_from_the_origin_and_uneven_axes():
    rng = np.random.default_rng(15)
    points = 1e4 + rng.normal(size=(2000, 6)) * np.array([1e-3, 1e-2, 1.0, 10.0, 1e-3, 3.0])
    complexity = rng.random(2000)
    np.testing.assert_array_equal(weighted_fps(points, complexity, 400), weighted_fps_direct(points, complexity, 400))


def test_layout_and_dtype_do_not_change_the_selection():
    rng = np.random.default_rng(16)
    points, complexity = rng.normal(size=(1500, 12)), rng.random(1500)
    chosen = weighted_fps(points, complexity, 300)
    np.testing.assert_array_equal(weighted_fps(np.asfortranarray(points), complexity, 300), chosen)
    np.testing.assert_array_equal(weighted_fps_direct(np.asfortranarray(points), complexity, 300), chosen)
    single = points.astype(np.float32)
    np.testing.assert_array_equal(weighted_fps(single, complexity, 300), weighted_fps_direct(single, complexity, 300))


def test_small_inputs():
    assert weighted_fps(np.zeros((1, 3)), np.zeros(1), 1).tolist() == [0]
    assert weighted_fps(np.array([[0.0], [1.0]]), np.array([0.0, 1.0]), 2).tolist() == [1, 0]
    points = np.random.default_rng(17).normal(size=(50, 2))
    np.testing.assert_array_equal(weighted_fps(points, np.ones(50), 50), weighted_fps_direct(points, np.ones(50), 50))


def test_non_finite_embeddings_are_refused():
    points = np.zeros((3, 2))
    points[1, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        weighted_fps(points, np.zeros(3), 2)
