"""The co-simulation stepper: frabs's car stepped from outside gives simulate's run."""

from __future__ import annotations

import numpy as np
import pytest

from frabs import scenarios
from frabs.abs.outputs import Flag
from frabs.errors import FrabsError
from frabs.sim.controllers import make_controller
from frabs.sim.hooks import controller_step, hook_of
from frabs.sim.simulator import simulate
from frabs.sim.stepper import PlantStepper


def _same(a, b) -> list[str]:
    return [
        c
        for c in a.telemetry.columns
        if not np.array_equal(a.telemetry[c].to_numpy(), b.telemetry[c].to_numpy(), equal_nan=True)
    ]


@pytest.fixture(scope="module")
def snowy_stop():
    return scenarios.load("straight-brake", road="snow", v0=20.0)


def test_a_controller_answering_from_outside_gives_simulates_run_bit_for_bit(snowy_stop):
    ctrl = make_controller("snow")
    reference = simulate(snowy_stop, controller=ctrl, seed=3)
    plant = PlantStepper(snowy_stop, seed=3)
    state = ctrl.state.copy()
    command, flags = np.zeros(4), np.zeros(Flag.N)
    while not plant.done:
        readings, requested = plant.readings, plant.requested
        hook = hook_of(ctrl.kind, ctrl.params, state)
        controller_step(hook, readings, np.nan, requested, command, flags)
        plant.step(command, flags)
    result = plant.result()
    assert not _same(reference, result)
    assert result.braking_distance_m == reference.braking_distance_m
    assert result.duration_s == reference.duration_s
    assert plant.steps == round(result.duration_s / 1e-3)


def test_a_loop_controller_run_inside_the_stepper_gives_the_same_run(snowy_stop):
    reference = simulate(snowy_stop, controller=make_controller("snow"), seed=5)
    plant = PlantStepper(snowy_stop, seed=5)
    ctrl = make_controller("snow")
    assert plant.run_controller(ctrl, 300) == 300 and plant.steps == 300
    plant.run_controller(ctrl, 10**9)  # its state array carries on
    assert plant.done
    assert not _same(reference, plant.result())


def test_pedal_following_commands_brake_and_stop_the_car(snowy_stop):
    plant = PlantStepper(snowy_stop, seed=0)
    while not plant.done:
        plant.step(plant.requested)
    result = plant.result()
    assert result.events and result.events[0].stopped
    assert plant.true_speed < 0.05
    assert plant.odometer_m > result.braking_distance_m > 10.0
    assert result.wheel_lock  # snow, no ABS, full pedal: the wheels lock


def test_skip_to_braking_hands_over_when_the_stop_begins():
    scen = scenarios.load("straight-brake", road="dry", v0=15.0)
    plant = PlantStepper(scen, skip_to_braking=True)
    assert plant.requested.max() > 0.0
    assert plant.time_s > 0.5  # the cruise was run inside
    assert plant.true_speed == pytest.approx(15.0, abs=0.3)


def test_bad_commands_and_steps_after_the_end_are_one_line_errors(snowy_stop):
    plant = PlantStepper(snowy_stop)
    for bad in ([1.0, 2.0, 3.0], [0.0, 0.0, -1.0, 0.0], [np.nan, 0, 0, 0], [0, 0, np.inf, 0]):
        with pytest.raises(FrabsError, match="four finite torques"):
            plant.step(bad)
    plant.result()
    with pytest.raises(FrabsError, match="no step is due"):
        plant.step([0.0] * 4)
