"""Double-track multibody model of the car: forces, derivatives and the fixed step.

Equations (body frame, x forward, y left, z up; wheels fl, fr, rl, rr at
(+l_f, +t_f/2), (+l_f, -t_f/2), (-l_r, +t_r/2), (-l_r, -t_r/2)):

* planar body (Genta & Morello, The Automotive Chassis, Vol. 2, 2009, Ch. 25;
  Guiggiani, The Science of Vehicle Dynamics, 2nd ed. 2018, Ch. 3)::

      m (dv_x/dt - Omega v_y) = sum F_x,i - k_d v_x |v_x| - m g sin(theta) cos(psi)
      m (dv_y/dt + Omega v_x) = sum F_y,i + m g sin(theta) sin(psi)
      I_z dOmega/dt          = sum (x_i F_y,i - y_i F_x,i)

* wheel spin: I_w,i domega_i/dt = T_i - r F_x,i^w - c_r F_z,i r sgn(omega_i),
  with brake torques acting as friction (they oppose the spin and can hold
  the wheel at rest, never turn it backwards);
* transient slips (first-order relaxation; Pacejka 2012, Sec. 7.2)::

      sigma_kappa dkappa/dt = omega r - V_cx - |V_cx| kappa
      sigma_alpha dalpha/dt = V_cy - |V_cx| alpha

  with sigma = slip stiffness / carcass stiffness (or the relaxation lengths
  of the tire's file, :func:`frabs.vehicle.tire.relaxation_lengths`), which keeps the model
  well-posed through wheel lock and standstill, and the MF-Tyre low-speed
  damping below V_low (kappa_eff = kappa + k_Vlow (omega r - V_cx) / K_xkappa).
  Below V_low the slip states also act as carcass deflections (u = sigma
  kappa), which cannot exceed the deflection at which the patch slides,
  u_max = D / c: their magnitude is capped, blending from D / K at rest to
  1 at V_low. Without the cap a wheel locked at speed would keep kappa = -1
  (a 20 cm "deflection") after the car stops and push it backwards;
* vertical loads: first-order lag towards the static load plus the
  longitudinal and lateral transfer of the tire forces acting h below the
  centre of mass (roll moment split by chi_f);
* steering at the ground: first-order lag of delta towards delta_D.

:func:`rhs` is the continuous-time model, for validation and reference
integration. :func:`step` is the integrator the simulator uses; see its
docstring for why it is built the way it is.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from frabs.vehicle.params import VP, G
from frabs.vehicle.states import ALPHA0, FZ0, KAPPA0, N_STATES, OMEGA0, S, U
from frabs.vehicle.tire import mf_forces, peak_forces, relaxation_lengths, slip_stiffness

# Layout of the per-step work array: blocks of 4 per-wheel values, scalars, then the
# relaxation lengths (4 + 4).
(_VXW, _VYW, _FX, _FY, _FXB, _FYB, _KXK, _KYA, _KLOW, _MRR, _FZT, _FZU, _KS, _AS) = (
    4 * k for k in range(14)
)
_SUM_FX, _SUM_FY, _MZ, _AX, _AY, _COS_D, _SIN_D, _COS_P, _SIN_P = range(56, 65)
_STEP_H, _DECAY_Z, _DECAY_D = 65, 66, 67  # per-step constants cached by step()
_SK, _SA = 68, 72  # relaxation lengths sigma_kappa, sigma_alpha of each wheel [m]
N_WORK = 76

#: Rolling speed [m/s] over which the rolling-resistance moment changes sign smoothly.
ROLL_SIGN_SPEED = 0.1
#: Wheel speed [rad/s] over which :func:`rhs` blends a brake torque's sign.
BRAKE_SIGN_OMEGA = 0.05


@nb.njit(cache=True, inline="always")
def _corner(vp, i):
    """Position (x_i, y_i) of wheel i in the body frame [m]."""
    front = i < 2
    left = (i % 2) == 0
    xi = vp[VP.LF] if front else -vp[VP.LR]
    half = 0.5 * (vp[VP.TRACK_FRONT] if front else vp[VP.TRACK_REAR])
    return xi, (half if left else -half)


@nb.njit(cache=True, inline="always")
def evaluate(x, u, vp, tp, mu, slope, w):
    """Tire forces, load targets and body accelerations at state ``x``.

    Fills the work array ``w`` (length :data:`N_WORK`). ``tp`` holds the tire
    coefficients of the front (row 0) and rear (row 1) axle, ``mu`` the road
    friction scale under each wheel, ``slope`` the road slope at the centre of
    mass [rad, positive uphill].
    """
    delta = x[S.STEER]
    cd = math.cos(delta)
    sd = math.sin(delta)
    w[_COS_D] = cd
    w[_SIN_D] = sd
    vx = x[S.VX]
    vy = x[S.VY]
    om = x[S.YAW_RATE]
    r = vp[VP.WHEEL_RADIUS]
    m = vp[VP.MASS]
    k0 = 2.0 * vp[VP.LOW_SPEED_DAMPING_RATIO] * math.sqrt(vp[VP.CARCASS_STIFFNESS_X] * 0.25 * m)
    vlow = vp[VP.LOW_SPEED_LIMIT]
    sum_fx = 0.0
    sum_fy = 0.0
    mz = 0.0
    for i in range(4):
        xi, yi = _corner(vp, i)
        vcx = vx - om * yi
        vcy = vy + om * xi
        if i < 2:  # front wheels are steered
            vxw = vcx * cd + vcy * sd
            vyw = -vcx * sd + vcy * cd
        else:
            vxw = vcx
            vyw = vcy
        fz = max(x[FZ0 + i], 0.0)
        omega = x[OMEGA0 + i]
        tc = tp[0] if i < 2 else tp[1]  # the axle's tire coefficients
        speed = abs(vxw)
        kappa = x[KAPPA0 + i]
        klow = 0.0
        if speed < vlow:  # low-speed damping and the deflection caps of step()
            klow = 0.5 * k0 * (1.0 + math.cos(math.pi * speed / vlow))
            kxk_low, kya_low = slip_stiffness(fz, tc)
            if kxk_low > 0.0:
                kappa = kappa + klow * (omega * r - vxw) / kxk_low
            dmax_x, dmax_y = peak_forces(fz, mu[i], tc)
            w[_KS + i] = dmax_x / kxk_low if kxk_low > 0.0 else 0.0
            w[_AS + i] = dmax_y / abs(kya_low) if kya_low != 0.0 else 0.0
        fx, fy, kxk, kya = mf_forces(
            kappa, x[ALPHA0 + i], vp[VP.CAMBER], fz, mu[i], tc, (i % 2) == 0
        )
        w[_SK + i], w[_SA + i] = relaxation_lengths(
            fz,
            kxk,
            kya,
            vp[VP.CAMBER],
            tc,
            vp[VP.CARCASS_STIFFNESS_X],
            vp[VP.CARCASS_STIFFNESS_Y],
        )
        if i < 2:
            fxb = fx * cd - fy * sd
            fyb = fx * sd + fy * cd
        else:
            fxb = fx
            fyb = fy
        rolling = omega * r
        w[_VXW + i] = vxw
        w[_VYW + i] = vyw
        w[_FX + i] = fx
        w[_FY + i] = fy
        w[_FXB + i] = fxb
        w[_FYB + i] = fyb
        w[_KXK + i] = kxk
        w[_KYA + i] = kya
        w[_KLOW + i] = klow
        w[_FZU + i] = fz
        w[_MRR + i] = (
            vp[VP.ROLLING_RESISTANCE]
            * fz
            * r
            * rolling
            / math.sqrt(rolling * rolling + ROLL_SIGN_SPEED * ROLL_SIGN_SPEED)
        )
        sum_fx += fxb
        sum_fy += fyb
        mz += xi * fyb - yi * fxb
    psi = x[S.YAW]
    cp = math.cos(psi)
    sp = math.sin(psi)
    w[_COS_P] = cp
    w[_SIN_P] = sp
    sin_t = math.sin(slope)
    cos_t = math.cos(slope)
    drag = vp[VP.DRAG_COEFFICIENT] * vx * abs(vx)
    w[_SUM_FX] = sum_fx
    w[_SUM_FY] = sum_fy
    w[_MZ] = mz
    w[_AX] = (sum_fx - drag) / m - G * sin_t * cp
    w[_AY] = sum_fy / m + G * sin_t * sp
    # vertical load targets: static share plus transfer of the ground forces (h below CoG)
    weight = m * G * cos_t
    length = vp[VP.WHEELBASE]
    h = vp[VP.COG_HEIGHT]
    static_f = 0.5 * weight * vp[VP.LR] / length
    static_r = 0.5 * weight * vp[VP.LF] / length
    long_dz = 0.5 * sum_fx * h / length
    chi = vp[VP.ROLL_STIFFNESS_SHARE_FRONT]
    lat_f = chi * sum_fy * h / vp[VP.TRACK_FRONT]
    lat_r = (1.0 - chi) * sum_fy * h / vp[VP.TRACK_REAR]
    w[_FZT + 0] = static_f - long_dz - lat_f
    w[_FZT + 1] = static_f - long_dz + lat_f
    w[_FZT + 2] = static_r + long_dz - lat_r
    w[_FZT + 3] = static_r + long_dz + lat_r


@nb.njit(cache=True, inline="always")
def _inertia(vp, i):
    return vp[VP.WHEEL_INERTIA_FRONT] if i < 2 else vp[VP.WHEEL_INERTIA_REAR]


@nb.njit(cache=True, inline="always")
def _sigmas(vp, w, i):
    smin = vp[VP.RELAXATION_LENGTH_MIN]
    return max(w[_SK + i], smin), max(w[_SA + i], smin)


@nb.njit(cache=True)
def rhs(x, u, vp, tp, mu, slope):
    """Time derivative of the 23 states (continuous-time model).

    Brake torques (negative entries of ``u``) act as friction with a sign
    blended over :data:`BRAKE_SIGN_OMEGA`, so this function is smooth; the
    simulator's :func:`step` treats the same friction exactly instead.
    """
    w = np.empty(N_WORK)
    evaluate(x, u, vp, tp, mu, slope, w)
    dx = np.zeros(N_STATES)
    psi = x[S.YAW]
    vx = x[S.VX]
    vy = x[S.VY]
    om = x[S.YAW_RATE]
    dx[S.X] = vx * math.cos(psi) - vy * math.sin(psi)
    dx[S.Y] = vx * math.sin(psi) + vy * math.cos(psi)
    dx[S.YAW] = om
    dx[S.VX] = w[_AX] + om * vy
    dx[S.VY] = w[_AY] - om * vx
    dx[S.YAW_RATE] = w[_MZ] / vp[VP.YAW_INERTIA]
    tau_z = vp[VP.LOAD_TRANSFER_TIME]
    r = vp[VP.WHEEL_RADIUS]
    for i in range(4):
        dx[FZ0 + i] = (w[_FZT + i] - x[FZ0 + i]) / tau_z
        omega = x[OMEGA0 + i]
        torque = u[U.TORQUE_FL + i]
        if torque < 0.0:
            torque = torque * omega / math.sqrt(omega * omega + BRAKE_SIGN_OMEGA**2)
        dx[OMEGA0 + i] = (torque - r * w[_FX + i] - w[_MRR + i]) / _inertia(vp, i)
        s_k, s_a = _sigmas(vp, w, i)
        vxw = w[_VXW + i]
        dx[KAPPA0 + i] = (omega * r - vxw - abs(vxw) * x[KAPPA0 + i]) / s_k
        dx[ALPHA0 + i] = (w[_VYW + i] - abs(vxw) * x[ALPHA0 + i]) / s_a
    dx[S.STEER] = (u[U.STEER_D] - x[S.STEER]) / vp[VP.STEER_TIME_CONSTANT]
    return dx


@nb.njit(cache=True, inline="always")
def _relax(y, rate, forcing, h):
    """Exact step of dy/dt = forcing - rate * y over h, forcing and rate held."""
    z = rate * h
    if z < 1e-6:
        return y + h * (forcing - rate * y)
    decay = math.exp(-z)
    return y * decay + forcing * (1.0 - decay) / rate


@nb.njit(cache=True)  # not inlined: an edit of the loop then recompiles the loop, not the car
def step(x, u, vp, tp, mu, slope, h, w):
    """Advance the state ``x`` in place by one fixed step ``h`` [s].

    One force evaluation per step, then a splitting that is stable and first
    order at h = 1 ms for every mode of the model:

    1. wheel speeds: explicit, with the stiff low-speed tire damping taken
       implicitly (the factor 1 + h r^2 k_Vlow / I_w) and the brake torque as
       exact Coulomb friction (the wheel stops and holds at zero when the
       brake can hold it, so a braked wheel never turns backwards);
    2. body velocities: explicit Euler with the same forces;
    3. pose: with the new velocities (symplectic Euler, so the car-on-tire
       spring mode at standstill does not gain energy);
    4. slips, loads and steering: the exact exponential solution of their
       linear relaxation, with the new wheel and body speeds (stable for any
       relaxation time, however short at high speed or low load).

    ``w`` is a work array of length :data:`N_WORK` (filled as in :func:`evaluate`).
    """
    evaluate(x, u, vp, tp, mu, slope, w)
    r = vp[VP.WHEEL_RADIUS]
    # 1. wheel spin
    for i in range(4):
        inertia = _inertia(vp, i)
        damp = 1.0 + h * r * r * w[_KLOW + i] / inertia
        gain = h / (inertia * damp)
        torque = u[U.TORQUE_FL + i]
        drive = torque if torque > 0.0 else 0.0
        brake = -torque if torque < 0.0 else 0.0
        omega = x[OMEGA0 + i] + gain * (drive - r * w[_FX + i] - w[_MRR + i])
        if brake > 0.0:
            hold = gain * brake
            if omega > hold:
                omega -= hold
            elif omega < -hold:
                omega += hold
            else:
                omega = 0.0
        x[OMEGA0 + i] = omega
    # 2. body velocities
    vx = x[S.VX]
    vy = x[S.VY]
    om = x[S.YAW_RATE]
    x[S.VX] = vx + h * (w[_AX] + om * vy)
    x[S.VY] = vy + h * (w[_AY] - om * vx)
    x[S.YAW_RATE] = om + h * w[_MZ] / vp[VP.YAW_INERTIA]
    # 3. pose, with the new velocities
    vx = x[S.VX]
    vy = x[S.VY]
    om = x[S.YAW_RATE]
    cp = w[_COS_P]
    sp = w[_SIN_P]
    x[S.X] += h * (vx * cp - vy * sp)
    x[S.Y] += h * (vx * sp + vy * cp)
    x[S.YAW] += h * om
    # 4. slips with the new speeds, then loads and steering
    cd = w[_COS_D]
    sd = w[_SIN_D]
    for i in range(4):
        xi, yi = _corner(vp, i)
        vcx = vx - om * yi
        vcy = vy + om * xi
        if i < 2:
            vxw = vcx * cd + vcy * sd
            vyw = -vcx * sd + vcy * cd
        else:
            vxw = vcx
            vyw = vcy
        s_k, s_a = _sigmas(vp, w, i)
        speed = abs(vxw)
        kappa = _relax(x[KAPPA0 + i], speed / s_k, (x[OMEGA0 + i] * r - vxw) / s_k, h)
        alpha = x[ALPHA0 + i]
        if alpha != 0.0 or vyw != 0.0:  # (exactly zero stays zero in straight motion)
            alpha = _relax(alpha, speed / s_a, vyw / s_a, h)
        vlow = vp[VP.LOW_SPEED_LIMIT]
        if speed < vlow:  # deflection cap of the slip states at low speed
            blend = speed / vlow
            cap_k = w[_KS + i] + (1.0 - w[_KS + i]) * blend
            cap_a = w[_AS + i] + (1.0 - w[_AS + i]) * blend
            kappa = min(max(kappa, -cap_k), cap_k)
            alpha = min(max(alpha, -cap_a), cap_a)
        x[KAPPA0 + i] = kappa
        x[ALPHA0 + i] = alpha
    if w[_STEP_H] != h:
        w[_STEP_H] = h
        w[_DECAY_Z] = math.exp(-h / vp[VP.LOAD_TRANSFER_TIME])
        w[_DECAY_D] = math.exp(-h / vp[VP.STEER_TIME_CONSTANT])
    for i in range(4):
        target = w[_FZT + i]
        x[FZ0 + i] = target + (x[FZ0 + i] - target) * w[_DECAY_Z]
    x[S.STEER] = u[U.STEER_D] + (x[S.STEER] - u[U.STEER_D]) * w[_DECAY_D]


def initial_state(vp_array: np.ndarray, speed: float, slope: float = 0.0) -> np.ndarray:
    """State of the car rolling straight at ``speed`` [m/s] with static loads."""
    x = np.zeros(N_STATES)
    x[S.VX] = speed
    r = vp_array[VP.WHEEL_RADIUS]
    weight = vp_array[VP.MASS] * G * math.cos(slope)
    length = vp_array[VP.WHEELBASE]
    front = 0.5 * weight * vp_array[VP.LR] / length
    rear = 0.5 * weight * vp_array[VP.LF] / length
    x[FZ0 : FZ0 + 4] = (front, front, rear, rear)
    x[OMEGA0 : OMEGA0 + 4] = speed / r
    return x


# Work-array offsets the simulator reads (forces for logging, body acceleration).
WORK_FX = _FX
WORK_AX = _AX
WORK_VXW = _VXW
WORK_COS_YAW = _COS_P
WORK_SIN_YAW = _SIN_P
