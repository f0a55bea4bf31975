import frabs._jit  # noqa: F401, I001  (first: the numba cache keyed by each module's sources)
from typing import NamedTuple

import numba as nb
import numpy as np

from frabs.abs.outputs import Flag
from frabs.sim.hooks import controller_step, hook_of
from frabs.vehicle.measurements import Meas

__doc__ = """Recorded controller inputs, and any loop controller replayed over them.

:func:`record` runs a scenario with the loop recording its controller hook
(:data:`frabs.sim.hooks.HookRecord`): the readings, the driver's request and
the true friction of every 1 ms step, exactly what the controller received.
:func:`inputs_from_telemetry` rebuilds inputs from a logged drive instead
(the true wheel speeds the telemetry logs, the request from the pedal): close
to what a controller saw, for logs that have no hook record.

:func:`replay` runs any controller of the loop (Python, numba or the generated
C) over such rows, open loop, through the loop's own hook
:func:`frabs.sim.hooks.controller_step`.
"""

_FLAG_SIZE = int(Flag.N)  # a plain int: numba allocates with ints

#: Telemetry column of each reading of :class:`Meas`.
MEAS_COLUMNS = {
    Meas.TIME: "time",
    Meas.SPEED: "speed",
    Meas.ACC: "acc",
    Meas.OMEGA_FL: "omega_fl",
    Meas.OMEGA_FR: "omega_fr",
    Meas.OMEGA_RL: "omega_rl",
    Meas.OMEGA_RR: "omega_rr",
    Meas.BRAKE_PEDAL: "brake_pedal",
    Meas.MOTOR_TORQUE: "motor_torque",
    Meas.SLOPE: "slope",
    Meas.GAS_PEDAL: "gas_pedal",
}


class Recording(NamedTuple):
    """Controller inputs at every loop step.

    Attributes
    ----------
    meas : ndarray, shape (rows, Meas.N)
        The readings the controller received (:class:`Meas`).
    requested : ndarray, shape (rows, 4)
        The driver's brake torque request per wheel [N m].
    true_mu : ndarray, shape (rows,)
        The true mean friction under the car (the oracle's input; no other controller's).
    result : SimResult
        The run they come from.
    """

    meas: np.ndarray
    requested: np.ndarray
    true_mu: np.ndarray
    result: object


def inputs_from_telemetry(frame, vehicle=None) -> tuple[np.ndarray, np.ndarray]:
    """Readings and requested torques from telemetry rows (columns of :data:`MEAS_COLUMNS`;
    ``vehicle``: the car whose pedal-to-torque gains rebuild the request)."""
    from frabs.vehicle.params import VehicleParams

    vehicle = vehicle or VehicleParams()
    meas = np.zeros((len(frame), Meas.N))
    for index, column in MEAS_COLUMNS.items():
        meas[:, index] = frame[column].to_numpy(dtype=np.float64)
    gains = np.array([vehicle.brake_torque_max_front] * 2 + [vehicle.brake_torque_max_rear] * 2)
    requested = meas[:, Meas.BRAKE_PEDAL, None] * gains[None, :]
    return meas, np.ascontiguousarray(requested)


def record(scenario, controller=None, *, plant=None, seed: int = 0) -> Recording:
    """Simulate ``scenario``; the inputs the controller received at every loop step."""
    from frabs.sim.hooks import HookRecord
    from frabs.sim.simulator import simulate

    result = simulate(scenario, plant, controller=controller, seed=seed, record_hook=True)
    hook = result.hook_record
    meas = np.ascontiguousarray(hook[:, HookRecord.MEAS : HookRecord.MEAS + Meas.N])
    requested = np.ascontiguousarray(hook[:, HookRecord.REQUESTED : HookRecord.REQUESTED + 4])
    true_mu = np.ascontiguousarray(hook[:, HookRecord.TRUE_MU])
    return Recording(meas, requested, true_mu, result)


@nb.njit(cache=True)
def _replay(hook, meas, true_mu, requested, out):
    command = np.zeros(4)
    flags = np.zeros(_FLAG_SIZE)
    for k in range(meas.shape[0]):
        controller_step(hook, meas[k], true_mu[k], requested[k], command, flags)
        for i in range(4):
            out[k, i] = command[i]
        for i in range(Flag.N):
            out[k, 4 + i] = flags[i]


#: Columns of :func:`replay`'s output: the command, then the controller's flags.
COLUMNS = (
    "torque_fl",
    "torque_fr",
    "torque_rl",
    "torque_rr",
    *(name.lower() for name in Flag.__members__ if name != "N"),
)


def replay(
    controller, meas: np.ndarray, requested: np.ndarray, true_mu: np.ndarray | None = None
) -> np.ndarray:
    """Run a loop controller over recorded rows, open loop, from its initial state.

    Parameters
    ----------
    controller : Controller
        Any loop controller (:class:`frabs.sim.hooks.Controller`; its state is copied).
    meas, requested, true_mu : ndarray
        As in :class:`Recording` (``true_mu`` only matters to the oracle; default NaN).

    Returns
    -------
    ndarray, shape (rows, len(COLUMNS))
        Columns :data:`COLUMNS`: brake torques [N m] and flags after each step.
    """
    meas = np.ascontiguousarray(meas, dtype=np.float64)
    requested = np.ascontiguousarray(requested, dtype=np.float64)
    if true_mu is None:
        true_mu = np.full(meas.shape[0], np.nan)
    true_mu = np.ascontiguousarray(true_mu, dtype=np.float64)
    out = np.zeros((meas.shape[0], len(COLUMNS)))
    state = np.array(controller.state, dtype=np.float64, copy=True)
    _replay(hook_of(controller.kind, controller.params, state), meas, true_mu, requested, out)
    return out
