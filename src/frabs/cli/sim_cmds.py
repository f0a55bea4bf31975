"""``frabs tire`` and ``frabs simulate``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from frabs.cli._app import app, emit, plain_console
from frabs.cli._car import car_of, plant_car_of, warn_nets_of_other_car
from frabs.cli._options import (
    AbsParams,
    AMu,
    Force,
    Json,
    PlantTire,
    PlantVehicle,
    Strict,
    Tire,
    Vehicle,
    option,
)
from frabs.cli._paths import check_telemetry_output
from frabs.errors import FrabsError

#: Largest wheel load [N] of --load: a heavy truck's wheel carries about 4e4 N (a 10 t
#: axle load, the EU limit of Directive 96/53/EC, on two wheels is 4.9e4 N).
MAX_WHEEL_LOAD_N = 5e4


@app.command()
def tire(
    road: str = typer.Option("dry", "--road", help="dry, wet, snow, ice or a friction value."),
    load: float = typer.Option(
        None,
        "--load",
        help="Vertical load [N] (default: the tire's nominal; with --vehicle a front wheel's "
        "static load).",
    ),
    vehicle: Vehicle = None,
    tire_name: Tire = None,
    strict: Strict = False,
    a_mu: AMu = None,
    json_out: Json = False,
) -> None:
    """Braking side of the Magic Formula longitudinal curve on a road."""
    from frabs.road import parse_surface

    surface = parse_surface(road)
    if load is not None and not (math.isfinite(load) and 0 < load <= MAX_WHEEL_LOAD_N):
        raise FrabsError(f"--load must be a wheel load in 0..{MAX_WHEEL_LOAD_N:g} N, got {load:g}")
    from frabs.vehicle.tire import Tire  # the tire's kernels: only once the options hold

    car = car_of(vehicle, tire_name)
    model = Tire(car.tire)
    if load is not None:
        fz = load
    elif vehicle is not None:
        fz = car.vehicle.static_loads[0]
    else:
        fz = model.nominal_load
    result = {
        "road": surface.name,
        "mu_road": surface.mu,
        "tire": car.tire.name,
        "vehicle": car.name,
        "load_n": fz,
    }
    result.update(model.braking_characteristics(surface.mu, fz))
    dry_peak = model.braking_characteristics(1.0, fz)["mu_peak"]

    def show() -> None:
        from frabs.cli._show import ROAD_NOTE, print_lines, print_table

        print_table(
            ("road", "mu_road [-]", "load [N]", "mu_peak [-]", "slip_peak [-]", "mu_slide [-]"),
            [
                (
                    result["road"],
                    f"{result['mu_road']:.2f}",
                    f"{result['load_n']:.0f}",
                    f"{result['mu_peak']:.3f}",
                    f"{result['slip_peak']:.3f}",
                    f"{result['mu_slide']:.3f}",
                )
            ],
            title="Magic Formula, braking side (mu_slide: locked wheel)",
        )
        print_lines(ROAD_NOTE.format(dry_peak=dry_peak))

    emit(result, as_json=json_out, summary=show)


def _run_with_progress(run, scenario, **kwargs):
    """Run a simulation with a progress bar on stderr, and compile lines if it compiles."""
    from frabs._jit import compile_notice
    from frabs.progress import progress_bar
    from frabs.sim.simulator import is_compiled, warm_up

    if not is_compiled():
        with compile_notice("the simulation loop"):
            warm_up()  # loads the loop (compiles it on a cold cache) before the bar starts
    if kwargs.get("controller") is not None:
        with compile_notice("the controller"):
            kwargs["controller"].hook()  # loads its entry (compiles it after an edit)
    with progress_bar(f"simulating {scenario.name}", scenario.duration_s) as update:
        return run(scenario, progress=lambda done, total: update(done), **kwargs)


def _mode(scenario) -> str:
    from frabs.sim.controllers import abs_mode_of

    return abs_mode_of(scenario)


def _abs_controller(scenario, params_file, models, estimator_file, runtime="python", car=None):
    from frabs.abs import params as abs_params
    from frabs.abs.knowledge import ControllerKnowledge
    from frabs.sim.controllers import (
        REFERENCE_MODES,
        abs_mode_of,
        is_estimating,
        make_controller,
        rules_of,
    )

    mode = abs_mode_of(scenario)
    estimating = is_estimating(mode)
    if models and not estimating:
        raise FrabsError(f"--models is for a friction-aware ABS (adaptive, paper), not '{mode}'")
    if estimator_file is not None and not estimating:
        raise FrabsError("--estimator-params is for a friction-aware ABS (adaptive, paper)")
    if runtime not in ("python", "c"):
        raise FrabsError(f"unknown --controller '{runtime}' (use python or c)")
    if runtime == "c" and (not estimating or mode in REFERENCE_MODES):
        raise FrabsError(
            "--controller c runs the generated C of the friction-aware ABS: use --abs adaptive"
        )
    params = abs_params.table_for(car, params_file, [] if mode == "off" else [mode])
    knowledge = ControllerKnowledge.of_car(car)
    options = {}
    if estimator_file is not None:
        from frabs.estimation import params as estimator_params

        options = estimator_params.load(estimator_file)
    if estimating:
        warn_nets_of_other_car(models, knowledge.vehicle)
    if runtime == "c":
        from frabs.deploy.c_runtime import c_controller

        rules = rules_of(mode)
        return c_controller(knowledge, models or [], params, rules=rules, label=mode, **options)
    return make_controller(mode, knowledge, params, models=models, **options)


def _check_option(ok: bool, message: str) -> None:
    if not ok:
        raise FrabsError(message)


@app.command()
def simulate(
    scenario: str = typer.Option(
        "straight-brake", "--scenario", help="Built-in scenario name or a .toml/.yaml file."
    ),
    road: str = typer.Option(None, "--road", help="Road: dry, wet, snow, ice or a friction value."),
    v0: float = typer.Option(None, "--v0", help="Initial speed [m/s] (straight-brake)."),
    pedal: float = typer.Option(None, "--pedal", help="Brake pedal 0..1 (straight-brake)."),
    abs_mode: str = typer.Option(
        None,
        "--abs",
        help="ABS: off, dry, wet, snow, ice (standard ABS), oracle, adaptive (frabs's "
        "friction-aware ABS), paper, paper-table2 (the published scheme), the probes "
        "paper-start-<class> and paper-onset-oracle, adaptive-without-<rule>.",
    ),
    abs_params: AbsParams = None,
    models: Annotated[
        list[Path] | None, option("--models", where="For --abs adaptive or paper: their nets")
    ] = None,
    estimator_params: Annotated[
        Path | None, option("--estimator-params", where="For --abs adaptive or paper")
    ] = None,
    friction: str = typer.Option(
        None, "--friction", help='Friction along the road, "x0:mu0,x1:mu1,..." [m:-].'
    ),
    out: Path = typer.Option(
        None, "--out", help="Telemetry file to write (.csv, .parquet or .mf4)."
    ),
    seed: Annotated[int, option("--seed", help="Sensor-noise seed.")] = 0,
    runtime: str = typer.Option(
        "python",
        "--controller",
        help="Runtime of --abs adaptive: python (numba) or c (the generated C, compiled with gcc).",
    ),
    force: Force = False,
    vehicle: Vehicle = None,
    tire: Tire = None,
    strict: Strict = False,
    a_mu: AMu = None,
    plant_vehicle: PlantVehicle = None,
    plant_tire: PlantTire = None,
    road_model: str = typer.Option(
        "peak",
        "--road-model",
        help="How the roads act on the tires: peak (the friction scales the peak) or "
        "slip-stiffness (each road class also scales the slip stiffness).",
    ),
    json_out: Json = False,
) -> None:
    """Run a scenario on the simulated car and write its telemetry."""
    import dataclasses

    from frabs import scenarios
    from frabs.road import parse_surface
    from frabs.road import road_model as road_model_of

    if v0 is not None:
        _check_option(
            math.isfinite(v0) and 0.0 <= v0 <= 70.0, f"--v0 must be in 0..70 m/s, got {v0:g}"
        )
    if pedal is not None:
        _check_option(
            math.isfinite(pedal) and 0.0 <= pedal <= 1.0, f"--pedal must be in 0..1, got {pedal:g}"
        )
    if road is not None:
        parse_surface(road)  # a one-line error for an unknown road or a friction out of range
    road_model_of(road_model)  # and for an unknown road model
    raw, source = scenarios.load_raw(scenario)
    if friction is not None:
        raw = scenarios.with_friction(raw, scenarios.parse_friction_profile(friction))
    overrides = {"v0": v0, "pedal": pedal, "road": road, "abs": abs_mode}
    if friction is not None and road is not None:
        raise FrabsError("give either --road or --friction, not both")
    if friction is not None:
        overrides.pop("road")
    params = raw.get("parameters", {})
    if abs_mode is not None and "abs" not in params:
        raw = dict(raw, abs=abs_mode)
        overrides.pop("abs")
    scen = scenarios.resolve(raw, source, **overrides)
    inputs = [Path(scenario), abs_params, estimator_params, models]
    inputs += [vehicle, tire, plant_vehicle, plant_tire]
    check_telemetry_output(out, inputs=inputs, force=force)
    # the loop, the car's kernels and the telemetry writer: only once the options hold
    from frabs.sim.simulator import simulate as run
    from frabs.telemetry import write_telemetry

    car = car_of(vehicle, tire)
    plant_car = plant_car_of(car, plant_vehicle, plant_tire)
    controller = _abs_controller(scen, abs_params, models, estimator_params, runtime, car)
    plant = dataclasses.replace(plant_car.plant(), road_model=road_model_of(road_model).name)
    result = _run_with_progress(run, scen, plant=plant, seed=seed, controller=controller)
    if out is not None:
        write_telemetry(result.telemetry, out)
    payload = {
        "scenario": scen.name,
        "road": "profile" if friction is not None else scen.road_label,
        "abs": _mode(scen),
        "controller": runtime,
        "vehicle": car.name,
        "tire": car.tire.name,
        "plant": plant_car.label,
        "road_model": plant.road_model,
        "seed": seed,
        "braking_distance_m": result.braking_distance_m,
        "brake_start_x_m": result.events[0].start_x if result.events else None,
        "braking_events": [e.as_dict() for e in result.events],
        "duration_s": result.duration_s,
        "samples": result.samples,
        "wall_s": result.wall_s,
        "real_time_factor": result.real_time_factor,
        "max_slip": result.max_slip,
        "wheel_lock": result.wheel_lock,
        "speed_tracking_rmse": result.speed_tracking_rmse,
        "out": str(out) if out is not None else None,
    }
    emit(payload, as_json=json_out, summary=lambda: _show_run(payload))


def _show_run(payload: dict) -> None:
    """The readable summary of ``simulate``: the run, then one row per braking event."""
    from frabs.cli._show import number, plural, print_lines, print_table

    events = payload["braking_events"]
    print_lines(
        f"{payload['scenario']}, road {payload['road']}, ABS {payload['abs']} "
        f"({payload['controller']}), seed {payload['seed']}: "
        f"{payload['duration_s']:.1f} s simulated, {payload['samples']} samples, "
        f"in {payload['wall_s']:.2f} s ({payload['real_time_factor']:.0f}x real time)",
        f"{plural(len(events), 'braking event')}, braking distance "
        f"{number(payload['braking_distance_m'], 1)} m, max slip {payload['max_slip']:.2f}, "
        f"wheel lock: {'yes' if payload['wheel_lock'] else 'no'}; "
        f"speed tracking RMS error {number(payload['speed_tracking_rmse'], 3)} m/s",
    )
    if events:
        print_table(
            ("event", "onset [s]", "v0 [m/s]", "distance [m]", "max slip", "lock", "end"),
            [
                (
                    str(k + 1),
                    f"{e['start_s']:.2f}",
                    f"{e['v0']:.1f}",
                    f"{e['distance_m']:.1f}",
                    f"{e['max_slip']:.2f}",
                    "yes" if e["wheel_lock"] else "no",
                    "standstill" if e["stopped"] else "pedal off",
                )
                for k, e in enumerate(events)
            ],
            text_columns=(0, 5, 6),
        )
    if payload["out"] is not None:
        print_lines(f"telemetry written to {payload['out']}")


@app.command("brake-test")
def brake_test(
    v0: float = typer.Option(30.0, "--v0", help="Speed at brake onset [m/s]."),
    pedal: float = typer.Option(1.0, "--pedal", help="Brake pedal 0..1."),
    seed: Annotated[int, option("--seed", help="Sensor-noise seed.")] = 0,
    json_out: Json = False,
) -> None:
    """Emergency stop (straight-brake) on the four roads, with a table of the results."""
    _check_option(math.isfinite(v0) and 1.0 <= v0 <= 70.0, f"--v0 must be in 1..70 m/s, got {v0:g}")
    _check_option(
        math.isfinite(pedal) and 0.05 <= pedal <= 1.0, f"--pedal must be in 0.05..1, got {pedal:g}"
    )
    from frabs import scenarios
    from frabs.road import road_names
    from frabs.sim.simulator import simulate as run
    from frabs.vehicle.params import G

    rows = []
    for road in road_names():
        scen = scenarios.load("straight-brake", road=road, v0=v0, pedal=pedal)
        result = _run_with_progress(run, scen, seed=seed)
        event = result.events[0]
        rows.append(
            {
                "road": road,
                "abs": "off",
                "braking_distance_m": event.distance_m,
                "stop_time_s": event.duration_s,
                "mean_deceleration_g": event.v0 / event.duration_s / G,
                "max_slip": result.max_slip,
                "wheel_lock": result.wheel_lock,
                "real_time_factor": result.real_time_factor,
            }
        )

    def show() -> None:
        from rich.table import Table

        table = Table(title=f"Emergency stop from {v0:g} m/s, brake pedal {pedal:g}")
        names = ("road", "ABS", "dist (m)", "time (s)", "decel (g)", "max slip", "lock", "RT x")
        for name in names:
            table.add_column(name, justify="right", no_wrap=True)
        for r in rows:
            table.add_row(
                r["road"],
                r["abs"],
                f"{r['braking_distance_m']:.1f}",
                f"{r['stop_time_s']:.2f}",
                f"{r['mean_deceleration_g']:.2f}",
                f"{r['max_slip']:.2f}",
                "yes" if r["wheel_lock"] else "no",
                f"{r['real_time_factor']:.0f}",
            )
        plain_console().print(table)

    emit({"v0": v0, "pedal": pedal, "stops": rows}, as_json=json_out, summary=show)
