"""``frabs export`` (ONNX graph of a net, generated C of the whole stack, or its FMI 2.0 FMU)
and ``frabs bench``.

onnx, onnxruntime, torch and the compiler are only touched inside the
commands, so ``frabs --help`` stays fast.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from frabs.cli._app import app, emit, plain_console
from frabs.cli._car import car_of
from frabs.cli._options import (
    AbsParams,
    AMu,
    EstimatorParams,
    Force,
    Json,
    Models,
    Strict,
    Tire,
    Vehicle,
    option,
)
from frabs.cli._paths import check_output_file
from frabs.errors import FrabsError

FORMATS = ("onnx", "c", "fmu")


def _stack_options(
    abs_params: Path | None, estimator_params: Path | None, vehicle: str | None, tire: str | None
):
    """The ABS table, the estimator options and the calibration (the car's nominal
    knowledge) of the adaptive stack."""
    from frabs.abs import params as abs_table
    from frabs.abs.knowledge import ControllerKnowledge
    from frabs.estimation import params as est

    car = car_of(vehicle, tire)
    params = abs_table.table_for(car, abs_params)
    options = est.load(estimator_params) if estimator_params is not None else {}
    return params, {**options, "knowledge": ControllerKnowledge.of_car(car)}


def _one_net_only(*stack_options) -> None:
    """One net is exported alone: the options of the whole stack are refused."""
    if any(option is not None for option in stack_options):
        raise FrabsError(
            "--abs, --abs-params, --estimator-params, --vehicle and --tire are for the whole "
            "stack (--models)"
        )


def _export_onnx(model: Path, out: Path, seed: int) -> dict:
    from frabs.deploy.onnx_export import export_onnx

    return export_onnx(model, out, seed=seed)


def _check_out_dir(out: Path, *, net: bool, inputs: list, force: bool) -> None:
    """The C goes into the directory ``out``: only its own two files there are replaced."""
    from frabs.deploy import c_codegen as cg

    if out.exists() and not out.is_dir():
        raise FrabsError(f"--out {out}: exists and is not a directory")
    names = (cg.NET_HEADER_NAME, cg.NET_SOURCE_NAME) if net else (cg.HEADER_NAME, cg.SOURCE_NAME)
    for name in names:
        check_output_file(out / name, inputs=inputs, force=force)


def _written(source, out: Path) -> dict:
    paths = source.write(out)
    return {
        "path": str(out),
        "format": "c",
        "files": [str(p) for p in paths],
        "bytes": {p.name: p.stat().st_size for p in paths},
        "sha256": source.digest,
    }


def _export_net_c(model: Path, out: Path) -> dict:
    from frabs.deploy.c_codegen import generate_net_c

    source = generate_net_c(model)
    info = source.info
    return {
        **_written(source, out),
        "arch": info["arch"],
        "road": info["road"],
        "n": info["n"],
        "ts_s": info["ts_s"],
        "param_doubles": info["param_doubles"],
        "api": ["frabs_net_predict", "frabs_net_road"],
        "build": f"cc -std=c99 -O2 -c {source.source_name}  (link with -lm)",
    }


def _stack_rules(mode: str, fmt: str):
    """The rules of the stack's ABS mode (``--abs``: the rule preset and its ablations)."""
    from frabs.sim.controllers import is_estimating, rules_of

    if not is_estimating(mode):
        raise FrabsError(
            f"--abs {mode}: --format {fmt} exports a friction-aware ABS (adaptive, paper or "
            "adaptive-without-<rule>)"
        )
    return rules_of(mode)


def _export_fmu(models: list[Path], out: Path, params, options: dict, mode: str) -> dict:
    from frabs.deploy.fmu import build_fmu

    rules = _stack_rules(mode, "fmu")
    payload = build_fmu(list(models), out, params, rules=rules, label=mode, **options)
    info = payload.pop("info")
    return {
        **payload,
        "abs": mode,
        "rules": info["rules"],
        "q": info["q"],
        "roads": info["roads"],
        "method": info["method"],
        "dt_s": info["dt_s"],
    }


def _check_target(name: str | None):
    """The target of ``--target`` and its compiler, checked before anything is written."""
    if name is None:
        return None
    from frabs.deploy import c_targets

    t = c_targets.target(name)
    c_targets.tool(t.cc)
    c_targets.tool(t.size)
    return t


def _export_c(
    models: list[Path],
    out: Path,
    params,
    options: dict,
    mode: str,
    target_name: str | None,
    precision: str,
) -> dict:
    from frabs.deploy.c_codegen import generate_c
    from frabs.sim.controllers import rules_of

    _stack_rules(mode, "c")
    source = generate_c(
        list(models), params, rules=rules_of(mode), label=mode, precision=precision, **options
    )
    build = None
    if target_name is not None:
        from frabs.deploy.c_targets import memory

        build = memory(source, target_name)  # before writing: a failed build leaves nothing
        build.pop("sections")
    info = source.info
    return {
        **_written(source, out),
        "abs": mode,
        "rules": info["rules"],
        "q": info["q"],
        "roads": info["roads"],
        "archs": info["archs"],
        "method": info["method"],
        "ts_s": info["ts_s"],
        "dt_s": info["dt_s"],
        "steps_per_ts": info["steps_per_ts"],
        "precision": info["precision"],
        "param_doubles": info["param_doubles"],
        "state_doubles": info["state_doubles"],
        "api": ["frabs_init", "frabs_step", "frabs_step_meas", "frabs_road"],
        "build": f"cc -std=c99 -O2 -c {source.source_name}  (link with -lm)",
        "target": build,
    }


def _show_target(build: dict) -> None:
    """The build for ``--target``: flags, flash, RAM, worst-case stack."""
    stack = build["stack_bytes"]
    typer.echo(f"{build['target']}: {build['cc']} {' '.join(build['flags'])}")
    typer.echo(
        f"  flash {build['flash_bytes']} B (code and constants), static RAM "
        f"{build['ram_static_bytes']} B, state {build['state_bytes']} B (frabs_state, the "
        "caller's)"
    )
    typer.echo(
        "  worst-case stack: "
        + ", ".join(f"{name} {stack[name]} B" for name in stack)
        + f" (gcc -fstack-usage over the call graph {' -> '.join(build['stack_path'])}; "
        f"without {', '.join(build['external']) or 'nothing'})"
    )


@app.command("export")
def export_cmd(
    model: Path = typer.Option(None, "--model", help="One net's model directory (onnx or c)."),
    models: Annotated[
        list[Path] | None,
        option("--models", where="For --format c and fmu: the nets of the stack"),
    ] = None,
    fmt: str = typer.Option(
        None, "--format", help="onnx (one net), c (one net, or the stack) or fmu (the stack)."
    ),
    out: Path = typer.Option(None, "--out", help="F.onnx (onnx), a directory (c) or F.fmu."),
    abs_params: Annotated[
        Path | None, option("--abs-params", where="For --format c and fmu: the stack's ABS")
    ] = None,
    estimator_params: Annotated[
        Path | None,
        option("--estimator-params", where="For --format c and fmu: the stack's estimator"),
    ] = None,
    abs_mode: str = typer.Option(
        None,
        "--abs",
        help="The stack's ABS, its rule preset (--models): adaptive (default, every rule), "
        "paper (the published scheme, no rule) or adaptive-without-<rule>.",
    ),
    vehicle: Vehicle = None,
    tire: Tire = None,
    strict: Strict = False,
    a_mu: AMu = None,
    target_name: str = typer.Option(
        None,
        "--target",
        help="For --format c of the stack: build it for x86-64, cortex-m7 or cortex-m4f and "
        "report its flash, RAM and worst-case stack.",
    ),
    precision: str = typer.Option(
        None,
        "--precision",
        help="For --format c of the stack: double (default, the simulator's bits) or single "
        "(float throughout, for FPUs without double support).",
    ),
    seed: Annotated[int, option("--seed", help="Seed of the ONNX parity check's inputs.")] = 0,
    force: Force = False,
    json_out: Json = False,
) -> None:
    """Export a trained net as ONNX or C99, or the adaptive ABS with its nets as C99 or as an
    FMI 2.0 co-simulation FMU."""
    if fmt is None:
        raise FrabsError("missing option --format (use onnx, c or fmu)")
    fmt = fmt.lower()
    if fmt not in FORMATS:
        raise FrabsError(f"unknown --format '{fmt}' (use onnx, c or fmu)")
    if out is None:
        raise FrabsError("missing option --out")
    if (target_name is not None or precision is not None) and (fmt != "c" or model is not None):
        raise FrabsError(
            "--target and --precision are for the whole stack's C: use --format c --models"
        )
    if precision is not None and precision not in ("double", "single"):
        raise FrabsError(f"unknown --precision '{precision}' (use double or single)")
    _check_target(target_name)
    if fmt == "onnx":
        if models:
            raise FrabsError("--format onnx exports one net: give --model DIR, not --models")
        if model is None:
            raise FrabsError("missing option --model: the model directory to export")
        _one_net_only(abs_params, estimator_params, abs_mode, vehicle, tire)
        check_output_file(out, inputs=[model], force=force)
        payload = _export_onnx(model, out, seed)

        def show() -> None:
            typer.echo(
                f"wrote {payload['path']}: {payload['arch']} ({payload['nodes']} nodes, "
                f"{payload['bytes']} bytes); onnxruntime vs PyTorch max |diff| "
                f"{payload['parity_max_abs']:.2g} m/s^2"
            )

    elif fmt == "fmu":
        if model is not None or not models:
            raise FrabsError("--format fmu exports the whole stack: give --models DRY WET SNOW ICE")
        check_output_file(
            out, inputs=[models, abs_params, estimator_params, vehicle, tire], force=force
        )
        params, options = _stack_options(abs_params, estimator_params, vehicle, tire)
        payload = _export_fmu(models, out, params, options, abs_mode or "adaptive")

        def show() -> None:
            counts = payload["variables"]
            typer.echo(
                f"wrote {payload['path']}: FMI 2.0 co-simulation, {payload['platform']}, "
                f"{payload['q']} road models ({', '.join(payload['roads'])}), {payload['abs']}; "
                f"{counts.get('input', 0)} inputs, {counts.get('output', 0)} outputs, "
                f"{counts.get('parameter', 0)} parameters"
            )

    elif model is not None:
        if models:
            raise FrabsError("give --model DIR (one net) or --models DRY WET SNOW ICE, not both")
        _one_net_only(abs_params, estimator_params, abs_mode, vehicle, tire)
        _check_out_dir(out, net=True, inputs=[model], force=force)
        payload = _export_net_c(model, out)

        def show() -> None:
            typer.echo(
                f"wrote {', '.join(payload['files'])}: {payload['arch']} road model "
                f"'{payload['road']}', frabs_net_predict"
            )

    else:
        if not models:
            raise FrabsError("missing option --models (whole stack) or --model (one net)")
        inputs = [models, abs_params, estimator_params, vehicle, tire]
        _check_out_dir(out, net=False, inputs=inputs, force=force)
        params, options = _stack_options(abs_params, estimator_params, vehicle, tire)
        mode = abs_mode or "adaptive"
        payload = _export_c(models, out, params, options, mode, target_name, precision or "double")

        def show() -> None:
            typer.echo(
                f"wrote {', '.join(payload['files'])}: {payload['q']} road models "
                f"({', '.join(payload['roads'])}), MSPRT and the four-state ABS ({payload['abs']}: "
                f"{len(payload['rules'])} rules on), {payload['precision']} precision"
            )
            if payload["target"] is not None:
                _show_target(payload["target"])

    emit(payload, as_json=json_out, summary=show)


@app.command("bench")
def bench_cmd(
    models: Models = None,
    abs_params: AbsParams = None,
    estimator_params: EstimatorParams = None,
    steps: int = typer.Option(500, "--steps", help="Full steps timed for PyTorch and ONNX."),
    passes: int = typer.Option(5, "--passes", help="Replays of the drive for the C timing."),
    seed: Annotated[int, option("--seed", help="Sensor-noise seed of the recorded drive.")] = 0,
    json_out: Json = False,
) -> None:
    """Latency of one full step (Q nets + MSPRT + four ABS FSMs) in PyTorch, ONNX, numba, C."""
    if not models:
        raise FrabsError("missing option --models: the road model directories")
    if steps < 1 or steps > 100000:
        raise FrabsError(f"--steps must be in 1..100000, got {steps}")
    if passes < 1 or passes > 100:
        raise FrabsError(f"--passes must be in 1..100, got {passes}")
    from frabs.deploy.bench import run_bench
    from frabs.progress import status

    params, options = _stack_options(abs_params, estimator_params, None, None)
    options.pop("knowledge")  # the bench's drive is today's car
    with status("recording the test drive and timing the four runtimes"):
        payload = run_bench(list(models), params, steps=steps, passes=passes, seed=seed, **options)

    def show() -> None:
        from rich.table import Table

        table = Table(title=f"One full step: {payload['q']} nets + MSPRT + 4 ABS FSMs (median)")
        for name in ("runtime", "µs per step", "what"):
            table.add_column(name)
        rows = (
            ("PyTorch eager", payload["step_us_torch"], "the nets only"),
            ("onnxruntime", payload["step_us_onnx"], "the nets only"),
            ("numba from Python", payload["step_us_python"], "full step"),
            ("numba, in the loop", payload["step_us_numba"], "full step, timed compiled"),
            ("generated C", payload["step_us_c"], "full step, timed in C"),
            ("paper, C++", payload["paper_us_one_net"], "one net"),
        )
        for name, value, what in rows:
            table.add_row(name, "-" if math.isnan(value) else f"{value:.2f}", what)
        plain_console().print(table)

    emit(payload, as_json=json_out, summary=show)
