"""What a controller reports each step besides its brake torque commands.

The flags vector (:data:`Flag`) is the second output of every loop
controller (:mod:`frabs.sim.hooks`); the simulation logs it (telemetry
columns ``ABS_FRONT_ON_OFF``, ``ABS_REAR_ON_OFF``, ``abs_beta``,
``selected``, ``mu_hat``, ``mu_beta``) and the generated C fills the same vector.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from frabs.layout import layout

Flag = layout(
    "Flag",
    [
        ("ABS_FRONT", 1, "1 while the ABS modulates a front wheel"),
        ("ABS_REAR", 1, "1 while the ABS modulates a rear wheel"),
        ("BETA", 1, "row of the ABS parameter set in use (-1: none)"),
        ("SELECTED", 1, "road model the friction estimator selects (-1: none)"),
        ("MU_HAT", 1, "the estimator's friction estimate [-] (NaN: none)"),
        ("MU_BETA", 1, "friction of the beta in force [-]: its class's, or where a read placed it"),
        ("STATUS", 1, "input status bits of the step (0: accepted; frabs.abs.guard)"),
        ("FAULTS", 1, "fault bits of the channels at fault in the step (frabs.abs.guard)"),
    ],
    doc="A controller's flags.",
)


@nb.njit(cache=True, _nrt=False, inline="always")
def no_flags(flags):
    """The flags of no ABS: nothing modulated, no beta, no estimate."""
    flags[Flag.ABS_FRONT] = 0.0
    flags[Flag.ABS_REAR] = 0.0
    flags[Flag.BETA] = -1.0
    flags[Flag.SELECTED] = -1.0
    flags[Flag.MU_HAT] = np.nan
    flags[Flag.MU_BETA] = np.nan
    flags[Flag.STATUS] = 0.0
    flags[Flag.FAULTS] = 0.0
