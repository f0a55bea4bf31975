"""Magic Formula tire: golden values from the equations, physical properties, scaling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frabs.errors import FrabsError
from frabs.vehicle.tire import Tire, coefficient_array
from frabs.vehicle.tire_data import DEFAULT_TIRE as C

TIRE = Tire()


def mf(b, c, d, e, x):
    """The Magic Formula, written out: D sin(C atan(Bx - E (Bx - atan Bx)))."""
    return d * math.sin(c * math.atan(b * x - e * (b * x - math.atan(b * x))))


def test_pure_longitudinal_at_nominal_load_by_hand():
    # At F_z = F_z0: dfz = 0, so eqs. (4.E11)-(4.E18) reduce to the p*1 coefficients.
    fz = 4000.0
    cx = 1.685
    dx = 1.210 * fz  # 4840 N
    ex = 0.344
    kx = fz * 21.51  # 86040 N
    bx = kx / (cx * dx)  # 10.5499...
    shx = -0.002
    kappa = -0.1
    expected = mf(bx, cx, dx, ex, kappa + shx)
    fx, fy = TIRE.forces(kappa, 0.0, fz)
    assert fx == pytest.approx(expected, rel=1e-9)
    assert expected == pytest.approx(-4681.0785, abs=1e-3)  # the number itself, for the record
    # no slip angle: the lateral force is the combined-slip offset terms only
    assert abs(fy) < 0.05 * abs(fx)


def test_combined_slip_weighting_by_hand():
    # F_x = G_xa F_x0 with G_xa = cos(C atan(B alpha_s)) / cos(C atan(B S_Hxa)), E_xa = 0.
    fz, kappa, tan_alpha = 4000.0, -0.05, 0.04
    fx0, _ = TIRE.forces(kappa, 0.0, fz)
    bxa = 12.35 * math.cos(math.atan(-10.77 * kappa))
    cxa, shxa = 1.092, 0.007
    gxa = math.cos(cxa * math.atan(bxa * (tan_alpha + shxa))) / math.cos(
        cxa * math.atan(bxa * shxa)
    )
    fx, _ = TIRE.forces(kappa, tan_alpha, fz)
    assert fx == pytest.approx(gxa * fx0, rel=1e-9)
    assert 0.8 < gxa < 1.0


def test_pure_lateral_at_nominal_load_by_hand():
    fz, tan_alpha = 4000.0, 0.03
    cy = 1.193
    dy = -0.990 * fz
    ey_neg = -1.003 * (1.0 - (-0.083))  # sgn(alpha_y) = +1
    kya = -14.95 * fz * math.sin(2.0 * math.atan(fz / (2.130 * fz)))
    by = kya / (cy * dy)
    shy = 0.003
    svy = fz * 0.045
    fy0 = mf(by, cy, dy, ey_neg, tan_alpha + shy) + svy
    # G_yk = 1 at kappa = 0 (S_Hyk cancels), S_Vyk = 0 at kappa = 0
    _, fy = TIRE.forces(0.0, tan_alpha, fz)
    assert fy == pytest.approx(fy0, rel=1e-9)


def test_iso_sign_and_mirror_image():
    _, fy_right = TIRE.forces(0.0, 0.05)
    assert fy_right < 0  # sliding to the left pushes the tire to the right
    _, fy_left = TIRE.forces(0.0, -0.05, mirror=True)
    assert fy_left == pytest.approx(-fy_right, rel=1e-12)
    # offsets cancel between a tire and its mirror image at zero slip
    _, f0 = TIRE.forces(0.0, 0.0)
    _, f0m = TIRE.forces(0.0, 0.0, mirror=True)
    assert f0 + f0m == 0.0


def test_braking_characteristics_scale_with_road_friction():
    dry = TIRE.braking_characteristics(1.0)
    assert dry["mu_peak"] == pytest.approx(1.21, abs=1e-3)  # p_Dx1 at nominal load
    assert 0.12 < dry["slip_peak"] < 0.16
    assert dry["mu_slide"] < dry["mu_peak"]
    for mu in (0.75, 0.5, 0.25):
        road = TIRE.braking_characteristics(mu)
        assert road["mu_peak"] == pytest.approx(mu * dry["mu_peak"], rel=1e-3)
        assert road["slip_peak"] < dry["slip_peak"]  # same slip stiffness, lower peak


@settings(max_examples=200, deadline=None)
@given(
    kappa=st.floats(-1.0, 1.0),
    tan_alpha=st.floats(-0.5, 0.5),
    fz=st.floats(500.0, 9000.0),
    mu=st.floats(0.05, 1.2),
)
def test_force_never_exceeds_friction_ellipse_bound(kappa, tan_alpha, fz, mu):
    fx, fy = TIRE.forces(kappa, tan_alpha, fz, mu)
    # peak friction at this load (eqs. 4.E13, 4.E23) plus the small offset terms
    dfz = (fz - 4000.0) / 4000.0
    mux = (1.210 - 0.037 * dfz) * mu
    muy = (0.990 - 0.145 * dfz) * mu
    assert abs(fx) <= 1.05 * mux * fz + 1.0
    assert abs(fy) <= 1.10 * muy * fz + 0.06 * fz
    assert math.isfinite(fx) and math.isfinite(fy)


def test_zero_load_gives_zero_force():
    fx, fy = TIRE.forces(-0.2, 0.1, 0.0)
    assert fx == 0.0 and fy == 0.0


def test_coefficient_set_is_checked():
    with pytest.raises(FrabsError, match="unknown tire coefficient 'PXX9'"):
        coefficient_array({**C, "PXX9": 1.0})
    partial = dict(C)
    del partial["PCX1"]
    with pytest.raises(FrabsError, match="missing tire coefficient 'PCX1'"):
        coefficient_array(partial)
    assert np.array_equal(coefficient_array(C), coefficient_array())


def test_braking_peak_search_matches_the_whole_grid():
    """The coarse-then-fine peak search gives the whole grid's peak, bit for bit, for every
    shipped tire over the sampler's frictions and at light and heavy loads."""
    from frabs.vehicle.tire import PEAK_POINTS
    from frabs.vehicle.tire_sets import load_tire, tire_names

    for name in tire_names():
        tire = Tire(load_tire(name))
        for fz in (None, 0.5 * tire.nominal_load, 1.8 * tire.nominal_load):
            for mu in np.round(np.linspace(0.05, 1.2, 24), 6):
                slip, friction = tire.longitudinal_curve(mu, fz, points=PEAK_POINTS)
                k = int(np.argmax(friction))
                got = tire.braking_characteristics(mu, fz)
                assert got["mu_peak"] == friction[k], (name, fz, mu)
                assert got["slip_peak"] == slip[k], (name, fz, mu)
                assert got["mu_slide"] == friction[-1], (name, fz, mu)
