"""The controller hook of the simulation loop.

Every 1 ms step the loop hands the controller the sensor readings and the
brake torque the driver's pedal requests at each wheel; the controller
returns the brake torque to command (never more than requested is the ABS's
own rule, not the hook's) and its per-axle activity flags. Controllers are
selected by an integer kind so the whole loop stays one compiled function.
"""

from __future__ import annotations

from enum import IntEnum

import numba as nb


class Meas(IntEnum):
    """Index of each reading in the measurement vector handed to the controller."""

    TIME = 0  # [s]
    SPEED = 1  # [m/s] measured vehicle speed
    ACC = 2  # [m/s^2] measured longitudinal acceleration
    OMEGA_FL = 3  # [rad/s] measured wheel speeds
    OMEGA_FR = 4
    OMEGA_RL = 5
    OMEGA_RR = 6
    BRAKE_PEDAL = 7  # [0..1] measured brake pedal
    MOTOR_TORQUE = 8  # [N m] measured motor torque
    SLOPE = 9  # [rad] road slope (map or inclinometer)
    TRUE_MU = 10  # [-] true mean friction under the car (oracle controllers only)


N_MEAS = len(Meas)

CTRL_NONE = 0


@nb.njit(cache=True)
def controller_step(kind, params, state, meas, requested, command, flags):
    """Fill ``command`` (brake torque per wheel, N m >= 0) and ``flags`` (ABS front, rear)."""
    for i in range(4):
        command[i] = requested[i]
    flags[0] = 0.0
    flags[1] = 0.0
