"""The peak-force friction estimator of the adaptive ABS (frabs.abs.peak)."""

from __future__ import annotations

import numpy as np
import pytest

from frabs.abs.peak import PK, PW, pack_peak, peak_forget, peak_step, peak_top, peak_window
from frabs.vehicle.params import G, VehicleParams, tire_table
from frabs.vehicle.tire import peak_forces

CAR = VehicleParams()
DT = 1e-3


def _drive_wheel(force_n, torque_nm, decel, steps=600):
    """A front wheel braked at a steady torque while the road pushes it with ``force_n``:
    its speed follows the spin balance J dw/dt = -T + r F (the brake torque already settled)."""
    pk = pack_peak(CAR, DT)
    w = np.zeros(PW.N)
    w[PW.TORQUE] = torque_nm  # the brake's lag has settled
    omega = 80.0
    rate = (-torque_nm + CAR.wheel_radius * force_n) / CAR.wheel_inertia_front
    used = 0.0
    for _ in range(steps):
        omega += rate * DT
        used = peak_step(pk, w, omega, torque_nm, -decel)
    return pk, w, used


@pytest.mark.parametrize("force_n", [1200.0, 3000.0, 5200.0])
def test_the_friction_used_is_the_spin_balance_force_over_the_tire_peak_force(force_n):
    decel = 6.0
    pk, w, used = _drive_wheel(force_n, torque_nm=1500.0, decel=decel)
    load = pk[PK.STATIC_LOAD] + pk[PK.TRANSFER] * decel  # settled load transfer
    dx, _ = peak_forces(load, 1.0, tire_table(CAR)[0])
    assert w[PW.FORCE] == pytest.approx(force_n, rel=1e-3)
    assert used == pytest.approx(force_n / dx, rel=1e-3)


def test_the_load_is_the_static_share_plus_the_transfer_of_the_deceleration():
    pk = pack_peak(CAR, DT)
    static = 0.5 * CAR.mass * G * CAR.front_axle_share
    assert pk[PK.STATIC_LOAD] == pytest.approx(static)
    _, w, _ = _drive_wheel(2000.0, 1000.0, decel=8.0, steps=3000)
    transfer = 0.5 * CAR.mass * 8.0 * CAR.cog_height / CAR.wheelbase
    assert w[PW.LOAD] == pytest.approx(static + transfer, rel=1e-6)


def test_the_window_holds_the_largest_friction_for_half_to_one_window():
    pk = pack_peak(CAR, DT)
    w = np.zeros(PW.N)
    half = round(0.5 * pk[PK.WINDOW] / DT)
    peak_window(pk, w, 0.6)
    for _ in range(half - 2):
        peak_window(pk, w, 0.2)
    assert peak_top(w) == 0.6  # still in the current half-window
    for _ in range(half):
        peak_window(pk, w, 0.2)
    assert peak_top(w) == 0.6  # moved to the half-window before
    for _ in range(half):
        peak_window(pk, w, 0.2)
    assert peak_top(w) == 0.2  # forgotten after at most a whole window
    peak_forget(w)
    assert peak_top(w) == 0.0


def test_a_step_down_holds_engaged_wheels_at_the_new_class_bottom_line():
    """After the peak read steps down, an engaged wheel above the new class's T_bmin holds
    there (HOLD_LOW) instead of releasing on the old cycle's deep slip; a wheel already
    below it, or not engaged, keeps its torque."""
    from frabs.abs.adaptive import _settle_low
    from frabs.abs.controller import AP, AS, ROAD_FIELDS, pack
    from frabs.abs.fsm import HOLD_LOW, LOWER
    from frabs.abs.params import load

    params = load()
    pa, s_abs = pack(params, select="adaptive", fixed_road=None, radius=0.3, dt=DT)
    snow = params.roads[params.index("snow")]
    row = AP.ROADS + params.index("snow") * ROAD_FIELDS
    s_abs[AS.BETA : AS.BETA + ROAD_FIELDS] = pa[row : row + ROAD_FIELDS]  # snow's in force
    wheels = [  # (q, torque, engaged)
        (LOWER, 1500.0, 1.0),
        (LOWER, 0.5 * snow.front.t_min, 1.0),
        (LOWER, 1200.0, 1.0),
        (LOWER, 1200.0, 0.0),
    ]
    for i, (q, torque, engaged) in enumerate(wheels):
        s_abs[3 * i : 3 * i + 3] = q, torque, engaged
    _settle_low(s_abs)
    assert (s_abs[0], s_abs[1]) == (HOLD_LOW, snow.front.t_min)
    assert (s_abs[3], s_abs[4]) == (LOWER, 0.5 * snow.front.t_min)
    assert (s_abs[6], s_abs[7]) == (HOLD_LOW, snow.rear.t_min)
    assert (s_abs[9], s_abs[10]) == (LOWER, 1200.0)


def test_the_beta_in_force_is_interpolated_in_friction_between_the_classes_around_it():
    """Rule 9: between two classes every field is the linear blend at that friction; at a
    class its own row; beyond the table's ends, the end's row."""
    from frabs.abs.adaptive import _interpolate
    from frabs.abs.controller import AP, AS, RF, ROAD_FIELDS, pack
    from frabs.abs.params import load

    params = load()
    pa, s_abs = pack(params, select="adaptive", fixed_road=None, radius=0.3, dt=DT)

    def row(name):
        at = AP.ROADS + params.index(name) * ROAD_FIELDS
        return pa[at : at + ROAD_FIELDS]

    def beta(mu):
        _interpolate(pa, s_abs, mu, AS.BETA)
        return s_abs[AS.BETA : AS.BETA + ROAD_FIELDS].copy()

    wet, snow = row("wet"), row("snow")
    mid = 0.5 * (wet[RF.MU] + snow[RF.MU])
    np.testing.assert_allclose(beta(mid), 0.5 * (wet + snow))
    quarter = snow[RF.MU] + 0.25 * (wet[RF.MU] - snow[RF.MU])
    np.testing.assert_allclose(beta(quarter), 0.75 * snow + 0.25 * wet)
    np.testing.assert_allclose(beta(snow[RF.MU]), snow)
    np.testing.assert_allclose(beta(1.3), row("dry"))
    np.testing.assert_allclose(beta(0.05), row("ice"))


def test_each_side_takes_its_own_wheels_read_on_a_split_road():
    """Rule 11: front reads within SPLIT_GAP are one road (both sides at their mean); on a
    split road each side its own, the high side at most SPLIT_CAP above the low one; the
    rear wheels take the row of the side with less friction (select-low)."""
    from frabs.abs.adaptive import SPLIT_CAP, SPLIT_GAP, _interpolate, _place
    from frabs.abs.controller import AS, RF, ROAD_FIELDS, beta_row, pack
    from frabs.abs.params import load

    pa, s_abs = pack(load(), select="adaptive", fixed_road=None, radius=0.3, dt=DT)
    ref = s_abs.copy()

    def beta(mu):
        _interpolate(pa, ref, mu, AS.BETA)
        return ref[AS.BETA : AS.BETA + ROAD_FIELDS].copy()

    left_row = slice(AS.BETA, AS.BETA + ROAD_FIELDS)
    right_row = slice(AS.BETA_RIGHT, AS.BETA_RIGHT + ROAD_FIELDS)
    close = 0.5 + 0.5 * SPLIT_GAP
    _place(pa, s_abs, 0.5, close, 0.0)
    np.testing.assert_allclose(s_abs[left_row], beta(0.5 * (0.5 + close)))
    np.testing.assert_allclose(s_abs[right_row], s_abs[left_row])
    _place(pa, s_abs, 0.9, 0.3, 0.0)
    np.testing.assert_allclose(s_abs[right_row], beta(0.3))
    np.testing.assert_allclose(s_abs[left_row], beta(0.3 + SPLIT_CAP))
    apart = 0.3 + SPLIT_GAP + 0.01  # split, but within the cap: each side its own read
    _place(pa, s_abs, 0.3, apart, 0.0)
    np.testing.assert_allclose(s_abs[right_row], beta(apart))
    np.testing.assert_allclose(s_abs[left_row], beta(0.3))
    assert s_abs[AS.BETA_RIGHT + RF.MU] > s_abs[AS.BETA + RF.MU]
    assert [beta_row(s_abs, i) for i in range(4)] == [AS.BETA, AS.BETA_RIGHT, AS.BETA, AS.BETA]
    _place(pa, s_abs, 0.9, 0.3, 0.0)
    assert [beta_row(s_abs, i) for i in range(4)] == [
        AS.BETA,
        AS.BETA_RIGHT,
        AS.BETA_RIGHT,
        AS.BETA_RIGHT,
    ]
