"""Triangular fuzzy memberships (eq. 7, Fig. 3): a partition of unity, piecewise linear."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frabs.msnn.config import Hyper
from frabs.msnn.fuzzy import fuzzy_features, memberships

CENTER_SETS = [
    (0.0,),
    (0.0, 1.0),
    (0.0, 0.5, 1.0),
    (0.0, 1 / 3, 2 / 3, 1.0),
    (0.0, 0.1, 0.5, 1.0),  # uneven, as in the authors' published code
    (0.0, 0.05, 0.2, 0.45, 0.7, 1.0),
]


@pytest.mark.parametrize("centers", CENTER_SETS)
def test_memberships_sum_to_one_over_the_input_range(centers):
    x = np.linspace(-0.5, 1.5, 4001)  # inside and outside the centers' range
    psi = memberships(x, centers)
    assert psi.shape == (x.size, len(centers))
    np.testing.assert_allclose(psi.sum(axis=-1), 1.0, atol=1e-12)
    assert psi.min() >= 0.0 and psi.max() <= 1.0


@pytest.mark.parametrize("centers", CENTER_SETS[1:])
def test_each_membership_peaks_at_its_center_and_vanishes_at_the_neighbours(centers):
    psi = memberships(np.asarray(centers), centers)
    np.testing.assert_array_equal(psi, np.eye(len(centers)))
    mids = 0.5 * (np.asarray(centers[:-1]) + np.asarray(centers[1:]))
    halves = memberships(mids, centers)
    for i in range(len(mids)):  # linear between centers: 1/2 each at the midpoint
        assert halves[i, i] == pytest.approx(0.5)
        assert halves[i, i + 1] == pytest.approx(0.5)


def test_shoulders_outside_the_centers():
    psi = memberships(np.array([-3.0, 7.0]), (0.0, 0.5, 1.0))
    np.testing.assert_array_equal(psi, [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


@settings(max_examples=200, deadline=None)
@given(
    gaps=st.lists(st.floats(1e-3, 1.0), min_size=1, max_size=8),
    start=st.floats(0.0, 0.2),
    x=st.lists(st.floats(-2.0, 3.0), min_size=1, max_size=30),
)
def test_partition_of_unity_for_any_centers(gaps, start, x):
    centers = start + np.concatenate([[0.0], np.cumsum(gaps)])
    psi = memberships(np.asarray(x), centers)
    np.testing.assert_allclose(psi.sum(axis=-1), 1.0, atol=1e-9)
    assert (psi >= 0).all() and (psi <= 1).all()
    assert ((psi > 0).sum(axis=-1) <= 2).all()  # at most two neighbours are active


def test_fuzzy_features_split_each_input_among_the_local_models():
    rng = np.random.default_rng(0)
    window = rng.uniform(0.0, 300.0, size=(50, 10))
    feats = fuzzy_features(window, 300.0, (0.0, 0.5, 1.0))
    assert feats.shape == (50, 10, 3)
    # partition of unity: the local models' inputs add up to the input (eqs. 6, 8)
    np.testing.assert_allclose(feats.sum(axis=-1), window, rtol=1e-12)
    x = window[3, 4] / 300.0
    np.testing.assert_allclose(feats[3, 4], window[3, 4] * memberships(x, (0.0, 0.5, 1.0)))


def test_default_centers_are_evenly_spaced_on_the_normalised_range():
    hyper = Hyper(N=4, M=3)
    assert hyper.brake_centers_resolved == pytest.approx((0.0, 1 / 3, 2 / 3, 1.0))
    assert hyper.torque_centers_resolved == (0.0, 0.5, 1.0)
