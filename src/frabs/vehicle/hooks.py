"""The controller hook of the simulation loop.

Every 1 ms step the loop hands the controller the sensor readings
(:class:`frabs.vehicle.measurements.Meas`) and the brake torque the driver's
pedal requests at each wheel; the controller returns the brake torque to
command and its flags (ABS active front, rear; index of the ABS parameter set
in use; road model selected by the friction estimator; estimated friction).
Controllers are selected by an integer kind so the whole loop stays one
compiled function.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from frabs.abs.adaptive import adaptive_step
from frabs.abs.controller import abs_step
from frabs.deploy.native import call_c_step

CTRL_NONE = 0  # the brake torque follows the pedal
CTRL_ABS = 1  # frabs.abs.controller: standard (fixed beta) or oracle ABS
CTRL_ADAPTIVE = 2  # frabs.abs.adaptive: beta chosen online by the friction estimator
CTRL_C = 3  # frabs.deploy: the generated C of the adaptive ABS (its address in params[0])


@nb.njit(cache=True)
def controller_step(kind, params, state, meas, requested, command, flags):
    """Fill ``command`` (brake torque per wheel [N m], >= 0) and ``flags``."""
    if kind == CTRL_ABS:
        abs_step(params, state, meas, requested, command, flags)
        return
    if kind == CTRL_ADAPTIVE:
        adaptive_step(params, state, meas, requested, command, flags)
        return
    if kind == CTRL_C:
        call_c_step(int(params[0]), state, meas, requested, command, flags)
        return
    for i in range(4):
        command[i] = requested[i]
    flags[0] = 0.0
    flags[1] = 0.0
    flags[2] = -1.0
    flags[3] = -1.0
    flags[4] = np.nan
