"""Adaptive Ratio Selection on embeddings built with a known number of independent directions."""

from __future__ import annotations

import numpy as np
import pytest

from limmt.stages.select.ars import adaptive_ratio, effective_dimension


@pytest.mark.parametrize("directions", [1, 3, 7, 12, 16])
def test_d_eff_recovers_the_independent_directions(directions):
    # Equal-variance directions: d − 1 of them explain (d − 1)/d < 95 % of the variance for d ≤ 19, so all d count.
    rng = np.random.default_rng(directions)
    latent = rng.normal(size=(3000, directions))
    mixing = np.linalg.qr(rng.normal(size=(16, 16)))[0][:directions]  # orthonormal directions in 16-D
    values = latent @ mixing + 1e-4 * rng.normal(size=(3000, 16))
    assert effective_dimension(values, standardize=False) == directions
    result = adaptive_ratio(values, standardize=False)
    assert result.d_eff == directions and result.dimension == 16
    assert result.ratio == pytest.approx(0.5 * (directions / 16) ** 2)
    assert result.count == max(1, round(result.ratio * 3000))


def test_the_papers_amass_row():
    # Table "ARS predictions": AMASS, d_eff / D = 15 / 32, EDR 0.47, r* = 11.0 % (c = 0.5). Fifteen directions of
    # equal variance need all fifteen for 95 % (fourteen explain 93 %).
    rng = np.random.default_rng(15)
    values = rng.normal(size=(2000, 15)) @ np.linalg.qr(rng.normal(size=(32, 32)))[0][:15]
    result = adaptive_ratio(values, standardize=False)
    assert (result.d_eff, round(result.edr, 2)) == (15, 0.47) and result.ratio == pytest.approx(0.110, abs=0.001)


def test_standardising_counts_directions_whatever_their_units():
    rng = np.random.default_rng(0)
    values = rng.normal(size=(2000, 4)) * np.array([100.0, 1.0, 1.0, 1.0])  # one axis in other units
    assert effective_dimension(values, standardize=False) == 1
    assert effective_dimension(values) == 4


def test_degenerate_embeddings():
    assert effective_dimension(np.ones((10, 5))) == 1
    assert adaptive_ratio(np.ones((1, 5))).count == 1
