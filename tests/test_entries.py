"""The loop's controllers called by address: each entry steps as its kernel called directly."""

from __future__ import annotations

import numpy as np
import pytest

from deploy_fixtures import recorded_drive, road_model_dirs, session_root
from frabs.abs.choose import told_road
from frabs.abs.guard import Held, guarded_adaptive_step, guarded_standard_step
from frabs.abs.outputs import Flag
from frabs.deploy.replay import replay
from frabs.sim import entries
from frabs.sim.controllers import make_controller
from frabs.sim.hooks import CTRL_ADAPTIVE, CTRL_EXTERNAL, CTRL_ONSET_ORACLE, CTRL_STANDARD, hook_of


@pytest.fixture(scope="module")
def drive(tmp_path_factory):
    root = session_root(tmp_path_factory)
    return road_model_dirs(root), recorded_drive(root)


def _direct(controller, rec) -> np.ndarray:
    """Every row's command and flags from the kernel itself, called from Python."""
    p, state = controller.params, controller.state.copy()
    out = np.zeros((rec.meas.shape[0], 4 + Flag.N))
    command, flags = np.zeros(4), np.zeros(Flag.N)
    for k in range(rec.meas.shape[0]):
        meas, requested, true_mu = rec.meas[k], rec.requested[k], rec.true_mu[k]
        if controller.kind == CTRL_STANDARD:
            guarded_standard_step(p, state, meas, true_mu, requested, command, flags)
        else:
            if controller.kind == CTRL_ONSET_ORACLE:
                told_road(p, state[Held.N :], meas, true_mu)
            guarded_adaptive_step(p, state, meas, requested, command, flags)
        out[k, :4], out[k, 4:] = command, flags
    return out


@pytest.mark.parametrize("mode", ["snow", "oracle", "adaptive", "paper", "paper-onset-oracle"])
def test_each_entry_steps_bit_for_bit_as_its_kernel(drive, mode):
    models, rec = drive
    estimating = mode not in ("snow", "oracle")
    controller = make_controller(mode, models=models if estimating else None)
    by_address = replay(controller, rec.meas, rec.requested, rec.true_mu)
    assert np.array_equal(by_address, _direct(controller, rec), equal_nan=True)
    assert np.count_nonzero(by_address[:, :4] != rec.requested) > 0  # the ABS acted


def test_a_hook_carries_its_kinds_entry_and_no_other():
    params, state = np.zeros(1), np.zeros(1)
    assert hook_of(CTRL_STANDARD, params, state).entry == entries.address("standard_entry")
    assert hook_of(CTRL_ADAPTIVE, params, state).entry == entries.address("adaptive_entry")
    onset = hook_of(CTRL_ONSET_ORACLE, params, state).entry
    assert onset == entries.address("onset_oracle_entry") != 0
    assert hook_of(CTRL_EXTERNAL, params, state).entry == 0  # the caller writes the commands
