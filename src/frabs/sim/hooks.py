"""The controller hook of the simulation loop: what a controller receives and returns.

Every 1 ms step the loop hands the controller

* the sensor readings (:class:`frabs.vehicle.measurements.Meas`: speed,
  acceleration, wheel speeds, pedals, motor torque, slope), and
* the brake torque the driver's pedal requests at each wheel [N m];

the controller's own parameters and state arrays carry everything else it
knows: its commands of the last steps and its calibration
(:class:`frabs.abs.knowledge.ControllerKnowledge`), packed when it was built.
It returns the brake torque to command at each wheel and its flags
(:data:`frabs.abs.outputs.Flag`: ABS active front, rear; the ABS parameter set in
use; the road model the friction estimator selects; the estimated friction). Nothing of the plant
reaches it, with two documented exceptions, both references and not controllers: the
``oracle`` is told the true mean friction under the car (``true_mu``), which is what
makes it an oracle, and the probe ``paper-onset-oracle`` (the paper's scheme) is told
it at the onset of each hard braking (:func:`frabs.abs.choose.told_road`).

Controllers are selected by an integer kind so the whole loop stays one
compiled function; the numba controllers are called by the address of their entry
(:mod:`frabs.sim.entries`), which the hook carries, so that the loop's compiled code
(and its compile key) holds none of theirs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numba as nb
import numpy as np

from frabs.abs.outputs import Flag, no_flags
from frabs.layout import layout
from frabs.sim.native import call_c_step, call_entry
from frabs.vehicle.measurements import Meas

CTRL_NONE = 0  # the brake torque follows the pedal
CTRL_STANDARD = 1  # frabs.abs.standard: a fixed beta, or the oracle's (behind frabs.abs.guard)
CTRL_ADAPTIVE = 2  # frabs.abs.adaptive: beta chosen online by the estimator (behind the guard)
CTRL_C = 3  # frabs.deploy: the generated C of the adaptive ABS (its address in params[0])
CTRL_EXTERNAL = 4  # frabs.sim.stepper: the caller wrote the commands and flags before the step
CTRL_ONSET_ORACLE = 5  # CTRL_ADAPTIVE told the true road's class at each hard braking's onset


#: One step of the hook's traffic, as the loop records it (``simulate(record_hook=True)``):
#: everything the controller received, and what it returned.
HookRecord = layout(
    "HookRecord",
    [
        ("MEAS", int(Meas.N), "the sensor readings (frabs.vehicle.measurements.Meas)"),
        ("TRUE_MU", 1, "true mean friction under the car (read by the oracle alone)"),
        ("REQUESTED", 4, "the driver's brake torque request per wheel [N m]"),
        ("COMMAND", 4, "the controller's brake torque commands [N m]"),
        ("FLAGS", int(Flag.N), "its flags (frabs.abs.outputs.Flag)"),
    ],
    doc="A row of the controller hook's record.",
)


class Hook(NamedTuple):
    """The controller in the loop's hook: its kind, its parameter and state arrays, and the
    address of its entry (:func:`hook_of`; 0 for a kind without one)."""

    kind: int
    params: np.ndarray
    state: np.ndarray  # moves with every step
    entry: int


#: The entry (:mod:`frabs.sim.entries`) of each numba controller kind.
_ENTRIES = {
    CTRL_STANDARD: "standard_entry",
    CTRL_ADAPTIVE: "adaptive_entry",
    CTRL_ONSET_ORACLE: "onset_oracle_entry",
}


def hook_of(kind: int, params: np.ndarray, state: np.ndarray) -> Hook:
    """The loop's hook of a controller of ``kind`` on these arrays (``state`` moves)."""
    kind = int(kind)
    if kind not in _ENTRIES:
        return Hook(kind, params, state, 0)
    # Here, not at the top: the loop's kernels must not depend on the controllers'
    # sources (their compile keys, frabs._jit), and a command that simulates nothing
    # does not load the controllers.
    from frabs.sim import entries

    return Hook(kind, params, state, entries.address(_ENTRIES[kind]))


@dataclass(frozen=True)
class Controller:
    """A controller for the loop's hook: its kind, its parameter and state arrays, its step.

    ``label`` names it in logs and errors (``wet``, ``adaptive``, ``paper`` ...); ``dt`` is
    the step [s] it was packed for (the loop refuses another); ``rows`` are the classes of
    its beta table, (name, friction) in row order: what its ``BETA`` flag indexes.
    """

    kind: int = CTRL_NONE
    params: np.ndarray = field(default_factory=lambda: np.zeros(1))
    state: np.ndarray = field(default_factory=lambda: np.zeros(1))
    label: str = "off"
    dt: float = 1e-3
    rows: tuple[tuple[str, float], ...] = ()

    def hook(self) -> Hook:
        """The loop's hook of a run of this controller (on a copy of its state)."""
        return hook_of(self.kind, self.params, self.state.copy())


@nb.njit(cache=True, inline="always")  # once a step in the loop
def controller_step(hook, meas, true_mu, requested, command, flags):
    """Fill ``command`` (brake torque per wheel [N m], >= 0) and ``flags``."""
    kind, params, state = hook.kind, hook.params, hook.state
    if hook.entry != 0:  # the standard, adaptive and onset-oracle controllers
        call_entry(hook.entry, params, state, meas, true_mu, requested, command, flags)
        return
    if kind == CTRL_C:
        call_c_step(int(params[0]), state, meas, requested, command, flags)
        return
    if kind == CTRL_EXTERNAL:
        return
    for i in range(4):
        command[i] = requested[i]
    no_flags(flags)
