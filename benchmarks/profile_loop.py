"""Cost of the compiled loop's parts per 1 ms step, by calling each kernel alone.

Run::

    python benchmarks/profile_loop.py [--stops 10] [--repeat 3]

For the first ``--stops`` stops of ``--spec standard`` (nominal car, the sampler's
scenarios), builds the loop's records as :func:`frabs.sim.simulator.simulate` does and
times, best of ``--repeat``, per step of each stop's own length:

* the whole loop without a controller (``off``: road, driver, motor, sensors at the log
  rate, hydraulics, the vehicle step, slip statistics, events, the log);
* the whole loop with a standard ABS (``wet``) and with the sensors read every step;
* the vehicle step alone (:func:`frabs.vehicle.dynamics.step`) along the ``off`` run's
  trajectory (its states recorded, then stepped again one by one);
* the sensor readings (:func:`frabs.sim.loop._measure`, nine normal deviates), the road
  under the wheels and the slope (five table look-ups), the log row, per call;
* the ``wet`` loop run to its step limit (past the stop rule) with one stage left out at
  a time. Leaving out a stage that moves the car (the request, the hydraulics, the
  controller, the sensors the controller reads) changes the run itself (no braking: a
  cruise at speed), so those differences are rough; the log and the statistics are not.

The kernels of the loop are ``inline="always"``: here they are compiled into small
loops of their own, so a figure is what the kernel costs where it is inlined, give or
take what the compiler shares between neighbours in the real loop.
"""

from __future__ import annotations

import argparse
import os
import time

import numba as nb
import numpy as np


def _best(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stops", type=int, default=10)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    from frabs.campaign import runner, sampler
    from frabs.campaign import spec as spec_module
    from frabs.campaign.plants import build_plant, nominal_draw
    from frabs.sim import loop
    from frabs.sim.hooks import Controller
    from frabs.sim.simulator import LoopArrays, _copied
    from frabs.vehicle.dynamics import N_WORK, step

    measure, road_under, interp = loop._measure, loop._road_under_wheels, loop._interp
    log_row = loop._log_row

    @nb.njit
    def states_along(scene, run_state, hook, out, xs, us, mus, thetas):
        """The off run, recording the vehicle step's inputs at each step."""
        loop.start(scene, run_state)
        st = run_state.state[0]
        n = 0
        while not st.done and n < xs.shape[0]:
            xs[n] = st.x
            mus[n] = st.mu
            thetas[n] = st.theta
            loop.drive(scene, run_state, hook, out, 1, False)
            us[n] = st.u
            n += 1
        return n

    @nb.njit
    def drive_without(scene, run_state, hook, out, skip):
        """:func:`frabs.sim.loop.drive` over the whole run with the stage ``skip`` left out
        (0: none; 1 request (road, driver, motor), 2 controller, 3 log, 4 hydraulics,
        5 slip statistics, 6 events, 7 sensors); the run ends at the step limit."""
        loop.start(scene, run_state)
        opt, st = scene.options[0], run_state.state[0]
        while st.k < opt.n_steps:
            if skip != 2:
                loop._control(hook, st, out.record)
            if skip != 3:
                loop._write_log_row(st, out.log)
            if skip != 4:
                loop._hydraulics(st, run_state.ring, scene.vp, opt.brake_delay_steps)
            loop._vehicle(st, scene, opt.dt)
            if skip != 5:
                loop._slip_statistics(st, out.events, opt)
            if skip != 6:
                loop._braking_events(st, out.events, opt)
            if skip != 7:
                loop._sense(st, scene, run_state.rng, opt)
            if skip != 1:
                loop._request(st, scene, opt)
        return st.k

    @nb.njit
    def steps_alone(xs, us, mus, thetas, vp, tp, n, h):
        w = np.zeros(N_WORK)
        x = np.empty(xs.shape[1])
        for k in range(n):
            x[:] = xs[k]
            step(x, us[k], vp, tp, mus[k], thetas[k], h, w)
        return x[0]

    @nb.njit
    def copies_alone(xs, n):
        x = np.empty(xs.shape[1])
        for k in range(n):
            x[:] = xs[k]
        return x[0]

    @nb.njit
    def measures(st, sp, rng, n):
        for k in range(n):
            measure(st, sp, rng, k * 1e-3)
        return st.meas[0]

    @nb.njit
    def roads(st, scene, n):
        acc = 0.0
        for _ in range(n):
            road_under(st, scene.vp, scene.road, 1.0, 0.0)
            acc += interp(scene.slope.x, scene.slope.y, st.x[0], st.hint, 4)
        return acc

    @nb.njit
    def log_rows(row, st, n):
        for _ in range(n):
            log_row(row, st)
        return row[0]

    spec = spec_module.load("standard")
    controllers = runner.build_controllers(("off", "wet"))
    controllers["off"] = Controller()  # the pedal straight to the brakes
    items = sampler.sample(spec.sampler, spec.seed, args.stops)
    plant = build_plant(nominal_draw(), None)
    totals: dict[str, float] = {}
    steps_total = 0
    limit_total = 0

    def profile_stop(item) -> tuple[int, int]:
        """Time every part on one stop; add to ``totals``; returns its steps and limit."""
        scenario = sampler.resolve(item)
        arrays = {
            mode: LoopArrays.build(
                scenario, plant, controllers[mode].kind, seed=int(item["seed"]), dt=1e-3
            )
            for mode in ("off", "wet")
        }
        hooks = {mode: controllers[mode].hook() for mode in ("off", "wet")}
        base = arrays["off"]
        n = base.n_steps
        xs = np.zeros((n + 1, 23))
        us = np.zeros((n + 1, base.state["u"].shape[0]))
        mus = np.zeros((n + 1, 4))
        thetas = np.zeros(n + 1)
        probe = _copied((base.scene, base.run_state, hooks["off"], base.out))
        n = states_along(*probe, xs, us, mus, thetas)

        def whole(mode):
            a = arrays[mode]
            pack = (a.scene, a.run_state, hooks[mode], a.out)
            return lambda: loop.run(*_copied(pack))  # a fresh run each time

        st = _copied(base.run_state).state[0]
        rng = base.run_state.rng.copy()
        row = np.zeros(len(loop.LOG_COLUMNS))
        parts = {
            "loop, off": whole("off"),
            "loop, standard ABS (wet)": whole("wet"),
            "vehicle step alone": lambda: steps_alone(
                xs, us, mus, thetas, base.scene.vp, base.scene.tp, n, 1e-3
            ),
            "(state copies of the above)": lambda: copies_alone(xs, n),
            "sensor readings, every step": lambda: measures(st, base.scene.sp, rng, n),
            "road under the wheels + slope": lambda: roads(st, base.scene, n),
            "log row, every step": lambda: log_rows(row, st, n),
        }
        stages = ("request", "controller", "log", "hydraulics", "slip statistics", "events")
        for skip, stage in enumerate(("none", *stages, "sensors")):
            a = arrays["wet"]
            pack = (a.scene, a.run_state, hooks["wet"], a.out)
            parts[f"wet loop to its step limit, without {stage}"] = lambda pack=pack, skip=skip: (
                drive_without(*_copied(pack), skip)
            )
        for name, fn in parts.items():
            fn()  # compile / warm
            totals[name] = totals.get(name, 0.0) + _best(fn, args.repeat)
        return n, base.n_steps

    for item in items:
        n, limit = profile_stop(item)
        steps_total += n
        limit_total += limit
    print(
        f"{len(items)} stops, {steps_total} steps; best of {args.repeat}; "
        f"load {os.getloadavg()[0]:.1f}"
    )
    print(f"{'part':52s} {'us/step':>8s}")
    for name, total in totals.items():
        per = limit_total if "step limit" in name else steps_total
        print(f"{name:52s} {total / per * 1e6:8.3f}")


if __name__ == "__main__":
    main()
