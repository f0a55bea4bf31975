"""Supervised training (Sec. IV-B.2): MSE loss, Adam, mini-batches of 128, 200 epochs.

``msnn-authors`` trains by default as the authors' script does: RMSE loss
(the square root of each mini-batch's mean squared error), no physical prior.

All input windows and their features are built once as tensors; every epoch
shuffles them with a seeded ``torch.Generator`` and walks through contiguous
mini-batches, without a DataLoader. The forward and backward passes are the
graph-free ones of :mod:`frabs.msnn.torch_models`; the optimiser is
:class:`Adam` (``torch.optim.Adam``'s update) on one flat tensor of raw parameters
(:mod:`frabs.msnn.specs` explains the parameterisation).

Determinism: the same data, options and seed give bit-identical weights
(float64 arithmetic, a fixed number of torch threads during training, one
``numpy.random.SeedSequence`` per run whose children seed the initialisation
and the shuffling).

Two options go beyond the paper and are documented in ``docs/msnn.md``:

* ``phys_prior`` (default 1e-3): adds ``phys_prior * sum(ln(p / p_nominal)^2)``
  over the physical parameters to the loss. Eq. (5) fed by learnable FIR
  torques is invariant to scaling ``m, c_v, k_d, I_wf, I_wr`` and the FIR
  weights by a common factor, and ``c_r`` trades off against the data-driven
  biases, so the data alone cannot pin these values; the prior picks, among
  equally good fits, the one closest to the nominal car. Set it to 0 for the
  paper's plain MSE.
* a validation split with early stopping (``val_fraction``, ``patience``).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from frabs import __version__
from frabs.errors import FrabsError, require
from frabs.msnn.config import (
    ARCHITECTURES,
    DEFAULT_ARCH,
    GRAVITY,
    PHYSICAL_ARCHITECTURES,
    Hyper,
    ModelConfig,
    VehicleNominal,
    authors_nominal,
)
from frabs.msnn.metrics import scores
from frabs.msnn.model import TrainedModel
from frabs.msnn.specs import ParamSpec, initial_theta, param_specs
from frabs.msnn.windows import Windows, at_rate, windows_from_telemetry
from frabs.road import Surface, parse_surface
from frabs.telemetry import Telemetry, read_telemetry


@dataclass(frozen=True)
class TrainResult:
    """A trained model and the report of its training run.

    ``report`` keys: ``arch``, ``rmse``, ``fvu``, ``samples`` (training
    split), ``val_rmse``, ``val_fvu``, ``val_samples`` (None without
    validation), ``epochs`` (run), ``best_epoch``, ``wall_s`` (training loop
    only), ``physical`` (SI, ``msnn*`` only), ``road``, ``history`` (training
    MSE per epoch), ``val_history``.
    """

    model: TrainedModel
    report: dict[str, Any]


class FlatParams:
    """All raw parameters in one flat tensor; weights and gradients as named views.

    Layout: ``exp``-kind arrays, ``exp``-kind scalars, ``lin``-kind scalars,
    ``lin``-kind arrays. The weights follow from the raw parameters in three
    vector operations, the scalars are one contiguous block (read and written
    in one operation each), and every array (or stacked pair of
    :data:`~frabs.msnn.torch_models.JOINT`) has a view in ``w_views`` and
    ``g_views`` that the architectures read and write in place.
    """

    def __init__(
        self,
        specs: Sequence[ParamSpec],
        theta0: dict[str, np.ndarray],
        torch_mod,
        joints: Sequence[tuple[str, str, str]] = (),
        prior: float = 0.0,
    ):
        torch = torch_mod
        self._torch = torch

        def group(kind: str, scalar: bool) -> list[ParamSpec]:
            return [s for s in specs if s.kind == kind and (s.shape == ()) == scalar]

        exp_a, exp_s, lin_s, lin_a = (
            group("exp", False),
            group("exp", True),
            group("lin", True),
            group("lin", False),
        )
        ordered = exp_a + exp_s + lin_s + lin_a
        self.names = [s.name for s in specs]
        self.specs = {s.name: s for s in specs}
        self.slices: dict[str, tuple[int, int]] = {}
        start = 0
        for s in ordered:
            self.slices[s.name] = (start, start + s.size)
            start += s.size
        e = sum(s.size for s in exp_a + exp_s)
        s0 = sum(s.size for s in exp_a)
        s1 = s0 + len(exp_s) + len(lin_s)
        dt = torch.float64
        self.theta = torch.tensor(
            np.concatenate([theta0[s.name].ravel() for s in ordered]), dtype=dt
        )
        base = np.concatenate([s.base.ravel() for s in ordered]).astype(np.float64)
        # the prior acts on ln(p / p_nominal), the raw parameter of exp-kind physical values
        mask = np.concatenate(
            [np.full(s.size, 1.0 if s.physical and s.kind == "exp" else 0.0) for s in ordered]
        )
        self.prior = float(prior)
        self.prior_grad = torch.tensor(2.0 * self.prior * mask, dtype=dt)
        self.w = torch.empty_like(self.theta)
        self.g = torch.zeros_like(self.theta)
        self.theta_g = torch.zeros_like(self.theta)
        # fixed views used at every step; the products, exact in IEEE arithmetic whoever
        # computes them, go through numpy, whose call costs a third of torch's
        self._theta_exp = self.theta[:e]
        self._w_exp = self.w[:e]
        self._n_theta_lin = self.theta.numpy()[e:]
        self._n_w_exp, self._n_w_lin = self.w.numpy()[:e], self.w.numpy()[e:]
        self._n_g_exp, self._n_g_lin = self.g.numpy()[:e], self.g.numpy()[e:]
        self._n_tg_exp, self._n_tg_lin = self.theta_g.numpy()[:e], self.theta_g.numpy()[e:]
        self._n_base_exp, self._n_scale_lin = base[:e], base[e:]
        self.scalar_names = [s.name for s in exp_s + lin_s]
        self._w_scalars = self.w[s0:s1]
        self._g_scalars = self.g[s0:s1].numpy()  # written from Python floats, no tensor
        self.w_views: dict[str, Any] = {}
        self.g_views: dict[str, Any] = {}
        for spec in exp_a + lin_a:
            a, b = self.slices[spec.name]
            self.w_views[spec.name] = self.w[a:b].view(spec.shape)
            self.g_views[spec.name] = self.g[a:b].view(spec.shape)
        for name, first, second in joints:
            a, b = self.slices[first][0], self.slices[second][1]
            if self.slices[first][1] != self.slices[second][0]:  # pragma: no cover
                raise RuntimeError(f"{first} and {second} must be adjacent")
            same = self.specs[first].shape == self.specs[second].shape
            shape = (2, -1) if same else (self.specs[first].shape[0] + 1, -1)
            self.w_views[name] = self.w[a:b].view(shape)
            self.g_views[name] = self.g[a:b].view(shape)
        self._fast: dict[str, Any] = dict(self.w_views)
        self.refresh()

    def refresh(self) -> None:
        """Recompute the weights from the raw parameters (in place)."""
        self._torch.exp(self._theta_exp, out=self._w_exp)  # torch's exp: not numpy's bits
        np.multiply(self._n_w_exp, self._n_base_exp, out=self._n_w_exp)
        np.multiply(self._n_theta_lin, self._n_scale_lin, out=self._n_w_lin)

    def fast_weights(self) -> dict[str, Any]:
        """Named weights: tensor views, and Python floats for the scalars.

        The same dictionary every call, its scalars updated: valid until the next call.
        """
        weights = self._fast
        weights.update(zip(self.scalar_names, self._w_scalars.tolist(), strict=True))
        return weights

    def set_scalar_grads(self, grads: dict[str, float]) -> None:
        """Store the scalar gradients returned by an architecture's ``backward``."""
        self._g_scalars[:] = [grads[name] for name in self.scalar_names]

    def theta_grad(self):
        """Gradient with respect to the raw parameters, with the physical prior's term."""
        np.multiply(self._n_g_exp, self._n_w_exp, out=self._n_tg_exp)
        np.multiply(self._n_g_lin, self._n_scale_lin, out=self._n_tg_lin)
        if self.prior:  # torch's addcmul: it may fuse the multiply-add
            self.theta_g.addcmul_(self.theta, self.prior_grad)
        return self.theta_g

    def export(self) -> dict[str, np.ndarray]:
        """Named float64 weight arrays (copies), in the specs' order."""
        w = self.w.numpy()
        out = {}
        for name in self.names:
            a, b = self.slices[name]
            out[name] = w[a:b].reshape(self.specs[name].shape).copy()
        return out


class Adam:
    """Adam (Kingma and Ba, 2015, Algorithm 1) on one flat tensor.

    The same update as ``torch.optim.Adam`` with its defaults (betas 0.9 and
    0.999, eps 1e-8 added outside the square root, no weight decay), without
    its per-step bookkeeping, which costs more than the update for a few
    hundred parameters. ``tests/test_msnn_models.py`` checks the two agree.
    The steps that are one correctly rounded operation per element (a product, a
    quotient, a sum) go through numpy views, cheaper to call, with the same bits; the
    square root (torch's and numpy's differ in the last bit for some inputs) and the
    fused steps (``lerp``, ``addcmul``, ``addcdiv``, which may use a fused
    multiply-add) stay torch's.
    """

    def __init__(
        self, theta, lr: float, betas: tuple[float, float] = (0.9, 0.999), eps: float = 1e-8
    ):
        import torch

        self._torch = torch
        self.theta = theta
        self.lr = lr
        self.b1, self.b2 = betas
        self.eps = eps
        self.m = torch.zeros_like(theta)
        self.v = torch.zeros_like(theta)
        self.denom = torch.empty_like(theta)
        self._n_v, self._n_denom = self.v.numpy(), self.denom.numpy()
        self.t = 0

    def step(self, grad) -> None:
        """One update of ``theta`` in place."""
        torch = self._torch
        self.t += 1
        self.m.lerp_(grad, 1.0 - self.b1)
        np.multiply(self._n_v, self.b2, out=self._n_v)
        self.v.addcmul_(grad, grad, value=1.0 - self.b2)
        bias1 = 1.0 - self.b1**self.t
        bias2 = 1.0 - self.b2**self.t
        torch.sqrt(self.v, out=self.denom)
        np.divide(self._n_denom, math.sqrt(bias2), out=self._n_denom)
        np.add(self._n_denom, self.eps, out=self._n_denom)
        self.theta.addcdiv_(self.m, self.denom, value=-self.lr / bias1)


def _check_int(value: Any, low: int, high: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise FrabsError(f"{what} must be an integer, got {value!r}")
    if not (low <= int(value) <= high):
        raise FrabsError(f"{what} = {value} outside [{low}, {high}]")
    return int(value)


def _check_float(value: Any, low: float, high: float, what: str) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise FrabsError(f"{what} must be a number, got {value!r}") from None
    if not (math.isfinite(out) and low <= out <= high):
        raise FrabsError(f"{what} = {value!r} outside [{low:g}, {high:g}]")
    return out


def _as_logs(data: Any, Ts: float, resample: bool, what: str) -> list[Telemetry]:
    if isinstance(data, (Telemetry, str, os.PathLike)):
        data = [data]
    if not isinstance(data, Sequence) or len(data) == 0:
        raise FrabsError(f"no {what} telemetry given")
    logs = []
    for item in data:
        if isinstance(item, Telemetry):
            logs.append(at_rate(item, Ts, resample=resample))
        else:
            logs.append(read_telemetry(item, expected_rate_hz=1.0 / Ts, resample=resample))
    return logs


def _split(win: Windows, fraction: float) -> tuple[Windows, Windows]:
    """Last ``fraction`` of every file's samples for validation (time-contiguous blocks)."""
    val = np.zeros(win.samples, dtype=bool)
    for index in np.unique(win.file):
        rows = np.flatnonzero(win.file == index)
        count = int(math.ceil(fraction * rows.size))
        if count:
            val[rows[-count:]] = True
    return win.select(~val), win.select(val)


def _normalisation(arch: str, win: Windows, scales: dict[str, float] | None) -> dict[str, float]:
    """Input scales of the network: the training data's largest values unless given.

    The pedal spans [0, 1] already (Fig. 3: ``brake_scale = 1``) except in
    ``msnn-authors``, whose brake memberships sit at fractions of the largest
    pedal, and whose torque scale is the largest (signed) torque, as in the
    authors' script; the others divide the torque by its largest magnitude.
    """
    if arch == "msnn-authors":
        out = {"brake_scale": float(np.max(win.pb)), "torque_scale": float(np.max(win.te))}
    else:
        out = {"brake_scale": 1.0, "torque_scale": float(np.max(np.abs(win.te)))}
    out["speed_scale"] = float(np.max(np.abs(win.v)))
    for key, value in (scales or {}).items():
        if key not in ("brake_scale", "torque_scale"):
            raise FrabsError(f"unknown input scale '{key}' (use brake_scale, torque_scale)")
        out[key] = _check_float(value, 1e-12, 1e12, key)
    for key, signal in (
        ("brake_scale", "brake_pedal"),
        ("torque_scale", "motor_torque"),
        ("speed_scale", "speed"),
    ):
        if not out[key] > 0:
            raise FrabsError(f"{signal} is zero in all training samples: nothing to normalise by")
    return out


def _road(road: Any) -> Surface | None:
    if road is None or isinstance(road, Surface):
        return road
    return parse_surface(road)


def _progress(enabled: bool, epochs: int):
    if not enabled:
        return None
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    bar = Progress(
        TextColumn("training"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("loss {task.fields[loss]}"),
        TimeElapsedColumn(),
        console=Console(stderr=True),
        transient=True,
    )
    bar.start()
    bar.add_task("train", total=epochs, loss="-")
    return bar


#: Losses :func:`train` minimises over each mini-batch.
LOSSES = ("mse", "rmse")


def arch_defaults(arch: str) -> dict[str, Any]:
    """Training options that depend on the architecture: ``loss`` and ``phys_prior``.

    ``msnn-authors`` trains as the authors' script: RMSE loss, no prior.
    """
    if arch == "msnn-authors":
        return {"loss": "rmse", "phys_prior": 0.0}
    return {"loss": "mse", "phys_prior": 1e-3}


@dataclass(frozen=True)
class TrainOptions:
    """How one network is trained: the schedule, the prior, the labels, the inputs' scales.

    Attributes
    ----------
    hyper
        Hyperparameters (defaults: Table 1 of the paper), a :class:`Hyper` or a mapping.
    nominal
        Initial physical values (defaults: frabs's car,
        :class:`~frabs.msnn.config.VehicleNominal`; for ``msnn-authors`` the
        authors' wheel radius and inertia, :func:`~frabs.msnn.config.authors_nominal`).
    road
        Road label stored with the network: ``dry``, ``wet``, ``snow``, ``ice`` or a
        friction coefficient. ``msnn-fl`` starts its friction limit from it.
    epochs, batch_size, lr
        Adam schedule (Sec. IV-B.2: 200 epochs, batches of 128; the learning
        rate is not given in the paper).
    seed
        Seeds initialisation and shuffling.
    val_fraction
        Hold out the last fraction of every log for validation (0: none).
    patience
        Early stopping: stop after this many epochs without a better
        validation MSE and keep the best weights (needs validation data).
    phys_prior
        Weight of the log-normal prior on the physical parameters (module
        docstring); default :func:`arch_defaults`'s.
    loss : {"mse", "rmse"}, optional
        Mini-batch loss; default :func:`arch_defaults`'s.
    scales
        ``brake_scale`` [-] and/or ``torque_scale`` [N m] that normalise the
        membership inputs, instead of the training data's largest values (for
        example the largest pedal and torque over more logs, or the motor's
        rated torque).
    resample
        Resample logs whose rate is not ``1 / hyper.Ts`` instead of failing.
    progress
        Show a progress bar on stderr.
    threads
        Torch threads during training (1 is fastest for these small networks).
    """

    hyper: Hyper | dict[str, Any] | None = None
    nominal: VehicleNominal | dict[str, float] | None = None
    road: str | float | Surface | None = None
    epochs: int = 200
    batch_size: int = 128
    lr: float = 5e-3
    seed: int = 0
    val_fraction: float = 0.0
    patience: int | None = None
    phys_prior: float | None = None
    loss: str | None = None
    scales: dict[str, float] | None = None
    resample: bool = False
    progress: bool = False
    threads: int = 1

    def checked(self, arch: str) -> TrainOptions:
        """Every option validated and every default of ``arch`` filled in (one-line errors)."""
        if arch not in ARCHITECTURES:
            raise FrabsError(f"unknown architecture '{arch}' (use {', '.join(ARCHITECTURES)})")
        hyper = self.hyper
        if hyper is None:
            hyper = Hyper()
        elif not isinstance(hyper, Hyper):
            hyper = Hyper.from_mapping(hyper)
        nominal = self.nominal
        if nominal is None:
            nominal = authors_nominal() if arch == "msnn-authors" else VehicleNominal()
        elif not isinstance(nominal, VehicleNominal):
            nominal = VehicleNominal.from_mapping(nominal)
        defaults = arch_defaults(arch)
        loss = defaults["loss"] if self.loss is None else self.loss
        if loss not in LOSSES:
            raise FrabsError(f"unknown loss {loss!r} (use {', '.join(LOSSES)})")
        prior = defaults["phys_prior"] if self.phys_prior is None else self.phys_prior
        patience = self.patience
        return replace(
            self,
            hyper=hyper,
            nominal=nominal,
            road=_road(self.road),
            epochs=_check_int(self.epochs, 1, 100_000, "epochs"),
            batch_size=_check_int(self.batch_size, 1, 1_000_000, "batch size"),
            seed=_check_int(self.seed, 0, 2**63 - 1, "seed"),
            threads=_check_int(self.threads, 1, 1024, "threads"),
            lr=_check_float(self.lr, 1e-8, 10.0, "learning rate"),
            val_fraction=_check_float(self.val_fraction, 0.0, 0.9, "validation fraction"),
            phys_prior=_check_float(prior, 0.0, 1e6, "phys_prior"),
            loss=loss,
            patience=None if patience is None else _check_int(patience, 1, 100_000, "patience"),
        )


@dataclass
class _Fit:
    """What the training loop leaves: the weights and the epochs' history."""

    weights: dict[str, np.ndarray]
    history: list[float]
    val_history: list[float]
    epochs: int  # epochs run
    best_epoch: int
    wall_s: float


def train(
    data: Telemetry | str | os.PathLike | Sequence[Telemetry | str | os.PathLike],
    arch: str = DEFAULT_ARCH,
    options: TrainOptions | None = None,
    *,
    val_data: Any = None,
) -> TrainResult:
    """Train one network on one or several logs.

    Parameters
    ----------
    data
        Telemetry objects or paths (``.csv``/``.parquet``) in the schema.
    arch : {"msnn-fl", "msnn", "msnn-authors", "msnn18", "gpnn"}
        Architecture (``docs/msnn.md``); the default is :data:`DEFAULT_ARCH`.
    options
        How (:class:`TrainOptions`; default: the paper's schedule, seed 0).
    val_data
        Separate validation logs (instead of ``options.val_fraction``).

    Returns
    -------
    TrainResult
    """
    require("torch", "training a net")
    opts = (options or TrainOptions()).checked(arch)
    logs, train_win, val_win = _windows(data, val_data, opts)
    base_cfg = _base_config(arch, opts, train_win)
    fit = _fit(arch, opts, base_cfg, train_win, val_win)
    return _result(arch, opts, base_cfg, fit, logs, train_win, val_win)


def _windows(data, val_data, opts: TrainOptions) -> tuple[list[Telemetry], Windows, Any]:
    """The training logs, and the training and validation windows (None: no validation)."""
    hyper = opts.hyper
    logs = _as_logs(data, hyper.Ts, opts.resample, "training")
    win = windows_from_telemetry(logs, hyper.n, pad=False)
    if val_data is not None:
        val_logs = _as_logs(val_data, hyper.Ts, opts.resample, "validation")
        train_win = win
        val_win: Windows | None = windows_from_telemetry(val_logs, hyper.n, pad=False)
    elif opts.val_fraction > 0:
        train_win, val_win = _split(win, opts.val_fraction)
    else:
        train_win, val_win = win, None
    if opts.patience is not None and val_win is None:
        raise FrabsError("early stopping (patience) needs validation data or a validation fraction")
    if train_win.samples < 2:
        raise FrabsError(f"only {train_win.samples} training samples with full windows")
    return logs, train_win, val_win


def _base_config(arch: str, opts: TrainOptions, train_win: Windows) -> ModelConfig:
    """The network's configuration before training (its inputs' scales from the data)."""
    nominal, surface = opts.nominal, opts.road
    return ModelConfig(
        arch=arch,
        hyper=opts.hyper,
        **_normalisation(arch, train_win, opts.scales),
        r_f=nominal.r_f,
        r_r=nominal.r_r,
        I_wf=nominal.I_wf,
        I_wr=nominal.I_wr,
        g=GRAVITY,
        nominal=nominal,
        road_name=surface.name if surface else None,
        road_mu=surface.mu if surface else None,
    )


def _fit(arch: str, opts: TrainOptions, base_cfg: ModelConfig, train_win, val_win) -> _Fit:
    """Adam over shuffled mini-batches for ``opts.epochs`` (or until early stopping)."""
    import torch

    from frabs.msnn.torch_models import JOINT, make_arch, to_tensors

    surface = opts.road
    specs = param_specs(
        arch,
        opts.hyper,
        nominal=opts.nominal,
        normalisation=base_cfg.normalisation,
        road_mu=surface.mu if surface else None,
    )
    init_ss, shuffle_ss = np.random.SeedSequence(opts.seed).spawn(2)
    init_rng = np.random.default_rng(init_ss)
    theta0 = {s.name: initial_theta(s, init_rng) for s in specs}
    impl = make_arch(base_cfg)
    old_threads = torch.get_num_threads()
    torch.set_num_threads(opts.threads)
    bar = _progress(opts.progress, opts.epochs)
    try:
        with torch.inference_mode():
            params = FlatParams(specs, theta0, torch, JOINT[arch], opts.phys_prior)
            loop = _Loop(impl, params, train_win, val_win, opts, to_tensors)
            generator = torch.Generator().manual_seed(int(shuffle_ss.generate_state(1)[0]))
            fit = loop.run(generator, bar)
    finally:
        torch.set_num_threads(old_threads)
        if bar is not None:
            bar.stop()
    return fit


class _Loop:
    """The training loop's tensors: the shuffled batches' buffers, the validation set."""

    def __init__(self, impl, params: FlatParams, train_win, val_win, opts, to_tensors):
        import torch

        self.impl, self.params, self.opts = impl, params, opts
        self.X = to_tensors(impl.features(train_win))
        self.y = torch.as_tensor(train_win.acc, dtype=torch.float64)
        self.Xv = to_tensors(impl.features(val_win)) if val_win is not None else None
        self.yv = torch.as_tensor(val_win.acc, dtype=torch.float64) if val_win is not None else None
        self.keys = list(self.X)
        self.shuffled = {k: torch.empty_like(v) for k, v in self.X.items()}
        self.y_shuffled = torch.empty_like(self.y)
        # every mini-batch's views of the shuffled buffers, built once
        splits = [torch.split(self.shuffled[k], opts.batch_size) for k in self.keys]
        y_batches = torch.split(self.y_shuffled, opts.batch_size)
        self.batches = [
            (yb, dict(zip(self.keys, parts, strict=True)))
            for yb, *parts in zip(y_batches, *splits, strict=True)
        ]
        self.optimizer = Adam(params.theta, opts.lr)

    def run(self, generator, bar) -> _Fit:
        """Every epoch; the best weights when stopping early."""
        import torch

        params, opts = self.params, self.opts
        history: list[float] = []
        val_history: list[float] = []
        best = (math.inf, None, 0)  # (val mse, theta, epoch)
        start = time.perf_counter()
        epoch = 0
        for epoch in range(1, opts.epochs + 1):
            history.append(self.epoch(generator))
            params.refresh()
            if self.Xv is not None:
                out, _ = self.impl.forward(params.fast_weights(), self.Xv)
                val_mse = float(torch.mean((out - self.yv) ** 2))
                val_history.append(val_mse)
                if opts.patience is not None:  # early stopping keeps the best weights
                    if val_mse < best[0]:
                        best = (val_mse, params.theta.clone(), epoch)
                    elif epoch - best[2] >= opts.patience:
                        break
            if bar is not None:
                bar.update(bar.task_ids[0], advance=1, loss=f"{history[-1]:.4g}")
        wall = time.perf_counter() - start
        if best[1] is not None:
            params.theta.copy_(best[1])
            params.refresh()
        if not bool(torch.isfinite(params.w).all()):
            raise FrabsError(
                f"training diverged (non-finite weights) with learning rate {opts.lr:g}; "
                "lower --lr or check the data"
            )
        best_epoch = best[2] if best[1] is not None else epoch
        return _Fit(params.export(), history, val_history, epoch, best_epoch, wall)

    def epoch(self, generator) -> float:
        """One pass over the shuffled mini-batches; the epoch's training MSE."""
        import torch

        params, impl = self.params, self.impl
        rmse_loss = self.opts.loss == "rmse"
        S = int(self.y.shape[0])
        perm = torch.randperm(S, generator=generator)
        for name, v in self.X.items():  # preallocated buffers: no page faults per epoch
            torch.index_select(v, 0, perm, out=self.shuffled[name])
        torch.index_select(self.y, 0, perm, out=self.y_shuffled)
        sse = 0.0  # float64 sums in the batches' order, as a tensor would add them
        for yb, batch in self.batches:
            params.refresh()
            w = params.fast_weights()
            out, cache = impl.forward(w, batch)
            err = out - yb
            batch_sse = float(torch.dot(err, err))
            sse += batch_sse
            if rmse_loss:  # d sqrt(mean e^2) / d out = e / (S_b rmse_b)
                factor = 1.0 / math.sqrt(max(batch_sse * yb.shape[0], 1e-300))
            else:  # d mean e^2 / d out = 2 e / S_b
                factor = 2.0 / yb.shape[0]
            params.set_scalar_grads(impl.backward(w, batch, cache, err * factor, params.g_views))
            self.optimizer.step(params.theta_grad())
        return sse / S


def _result(arch, opts: TrainOptions, base_cfg, fit: _Fit, logs, train_win, val_win):
    """The trained model with its training record, and the report."""
    import torch

    provisional = TrainedModel(base_cfg, fit.weights)
    scored = scores(
        train_win.acc,
        provisional.predict_windows(train_win.pb, train_win.te, train_win.v, train_win.theta),
    )
    if val_win is not None:
        val = scores(
            val_win.acc,
            provisional.predict_windows(val_win.pb, val_win.te, val_win.v, val_win.theta),
        )
    else:
        val = {"rmse": None, "fvu": None, "samples": None}
    meta = {
        "data": [t.source for t in logs],
        "samples": scored["samples"],
        "rmse": scored["rmse"],
        "fvu": scored["fvu"],
        "val_samples": val["samples"],
        "val_rmse": val["rmse"],
        "val_fvu": val["fvu"],
        "epochs": fit.epochs,
        "epochs_requested": opts.epochs,
        "best_epoch": fit.best_epoch,
        "batch_size": opts.batch_size,
        "optimizer": "adam",
        "lr": opts.lr,
        "loss": opts.loss,
        "scales": dict(opts.scales) if opts.scales else None,
        "phys_prior": opts.phys_prior,
        "val_fraction": opts.val_fraction,
        "patience": opts.patience,
        "seed": opts.seed,
        "wall_s": fit.wall_s,
        "frabs_version": __version__,
        "torch_version": torch.__version__,
    }
    cfg = ModelConfig(**{**base_cfg.__dict__, "training": meta})
    model = TrainedModel(cfg, fit.weights)
    report = {
        "arch": arch,
        "rmse": scored["rmse"],
        "fvu": scored["fvu"],
        "samples": scored["samples"],
        "val_rmse": val["rmse"],
        "val_fvu": val["fvu"],
        "val_samples": val["samples"],
        "epochs": fit.epochs,
        "best_epoch": fit.best_epoch,
        "wall_s": fit.wall_s,
        "road": cfg.road,
        "history": fit.history,
        "val_history": fit.val_history,
    }
    if arch in PHYSICAL_ARCHITECTURES:
        report["physical"] = model.physical
    return TrainResult(model, report)
