"""A campaign row is read from the loop's raw log: the same row as from the telemetry frame."""

from __future__ import annotations

import math

import numpy as np

from frabs.campaign import brakings, runner, sampler
from frabs.campaign import spec as spec_module
from frabs.sim.simulator import INTEGER_COLUMNS, simulate


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b


def test_the_raw_log_columns_are_the_frame_and_give_the_same_brakings():
    spec = spec_module.load("standard")
    controllers = runner.build_controllers(("wet", "ice", "oracle"))
    for item in sampler.sample(spec.sampler, spec.seed, 4):
        scenario = sampler.resolve(item)
        plant = runner.stop_plant(item)
        peak = brakings.slip_peak_of(plant)
        for mode, ctl in controllers.items():
            result = simulate(scenario, plant, controller=ctl, seed=int(item["seed"]))
            frame, columns = result.telemetry, result.columns
            assert list(columns) == list(frame.columns)
            for name, values in columns.items():
                want = frame[name].to_numpy()
                if name in INTEGER_COLUMNS:
                    assert np.array_equal(values.astype(np.int64), want), (mode, name)
                else:
                    assert np.array_equal(values, want, equal_nan=True), (mode, name)
            names, mus = zip(*ctl.rows, strict=True)
            from_frame = brakings.braking_starts(frame, result.events, names, mus, scenario, peak)
            from_raw = brakings.braking_starts(columns, result.events, names, mus, scenario, peak)
            assert from_frame and _same(from_frame, from_raw), mode


def test_a_row_on_the_stop_plant_is_the_row_on_a_plant_of_its_own():
    spec = spec_module.load("standard")
    controllers = runner.build_controllers(("snow",))
    item = sampler.sample(spec.sampler, spec.seed, 1)[0]
    scenario = sampler.resolve(item)
    shared = runner.run_one(
        item, scenario, "snow", controllers["snow"], None, runner.stop_plant(item)
    )
    own = runner.run_one(item, scenario, "snow", controllers["snow"], None)
    for name in runner.COLUMNS:
        if name not in runner.NONDETERMINISTIC:
            assert _same(shared[name], own[name]), name
