"""Policies for the emergency-stop environments: random, and any loop controller.

:class:`ControllerPolicy` runs a controller of :mod:`frabs.sim.controllers`
(the standard ABS of a road class, the friction-aware ABS) on the
environment's observations through the loop's controller hook
(:func:`frabs.sim.hooks.controller_step`: ``guarded_adaptive_step`` for the
adaptive ABS), nothing of the plant, and turns its torque commands into the
action of ``frabs/EmergencyStop-v0`` (the fraction of the driver's request).
"""

from __future__ import annotations

import numpy as np

from frabs.abs.outputs import Flag
from frabs.gym.env import _MEAS_AT, Obs
from frabs.sim.hooks import controller_step
from frabs.vehicle.measurements import Meas


class RandomPolicy:
    """Uniform random actions from ``space``, seeded."""

    def __init__(self, space, seed: int = 0):
        self.space = space
        self.space.seed(seed)

    def reset(self) -> None:
        """Nothing to forget."""

    def __call__(self, obs) -> np.ndarray:
        return self.space.sample()


class ControllerPolicy:
    """A loop controller (:class:`frabs.sim.hooks.Controller`) as a policy."""

    def __init__(self, controller):
        self.controller = controller
        self._hook = controller.hook()  # on a copy of its state
        self._meas = np.zeros(Meas.N)
        self._command = np.zeros(4)
        self._flags = np.zeros(Flag.N)

    @property
    def state(self) -> np.ndarray:
        """The controller's state, moved by every step."""
        return self._hook.state

    def reset(self) -> None:
        """A fresh controller state (a new stop)."""
        self._hook = self.controller.hook()

    def __call__(self, obs) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        self._meas[_MEAS_AT] = obs[: Obs.REQUESTED]
        requested = np.ascontiguousarray(obs[Obs.REQUESTED : Obs.COMMAND])
        controller_step(self._hook, self._meas, np.nan, requested, self._command, self._flags)
        fraction = np.divide(self._command, requested, out=np.ones(4), where=requested > 0.0)
        return (2.0 * np.clip(fraction, 0.0, 1.0) - 1.0).astype(np.float32)
