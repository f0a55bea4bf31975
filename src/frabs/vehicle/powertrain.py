"""The electric drive: available motor torque at a motor speed."""

from __future__ import annotations

import numba as nb

from frabs.vehicle.params import VP


@nb.njit(cache=True, inline="always")
def motor_torque_limit(vp, omega_m):
    """Largest motor torque [N m] at motor speed ``omega_m`` [rad/s].

    Constant torque up to the base speed, constant power above it, nothing
    beyond the maximum speed (the usual envelope of a PMSM drive).
    """
    if omega_m >= vp[VP.MOTOR_SPEED_MAX]:
        return 0.0
    torque = vp[VP.MOTOR_TORQUE_MAX]
    if omega_m > 0.0:
        torque = min(torque, vp[VP.MOTOR_POWER_MAX] / omega_m)
    return torque
