"""Pack trained networks and estimator options into the kernel's ``ep`` and ``es`` arrays.

:func:`pack_estimator` is the one place where Python objects become the
flat float64 arrays of :mod:`frabs.estimation.layout`; it validates
everything first and raises a one-line :class:`~frabs.errors.FrabsError`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from frabs.errors import FrabsError
from frabs.estimation.layout import (
    ARCH_CODES,
    EP,
    ES,
    LAYOUT_VERSION,
    METHODS,
    MODEL_FIELDS,
    NF,
    ModelField,
)
from frabs.msnn.model import TrainedModel
from frabs.validation import number

#: Table 2 of the paper: sigma_e [m/s^2], N_s [samples], L_th [-].
PAPER_SIGMA, PAPER_WINDOW, PAPER_THRESHOLD = 0.18, 10, 0.26

#: frabs defaults [m/s^2, samples, -], chosen by the grid search on drives spliced from
#: training logs only (:mod:`frabs.tuning.msprt_logs`, docs/estimation.md): Table 2's
#: values switch about 100 times per 100 s there, these 2-3 times.
DEFAULT_SIGMA, DEFAULT_WINDOW, DEFAULT_THRESHOLD = 0.7, 2, 0.42

#: The salience lead [-] that ``DEFAULT_THRESHOLD`` asks of the best model over the
#: others (level among themselves) when ``Q = 4``: ``L = e^m / (e^m + Q - 1)``.
DEFAULT_MARGIN = math.log(3.0 * DEFAULT_THRESHOLD / (1.0 - DEFAULT_THRESHOLD))


def default_threshold(q: int) -> float:
    """The default ``L_th`` for ``Q`` models: the same salience lead as 0.42 asks for Q = 4.

    Eq. (11) puts the likelihoods of ``Q`` level models at ``1/Q``, so one
    threshold cannot fit every ``Q`` (0.42 is below 1/2: with two models it
    would switch at every step). The lead ``DEFAULT_MARGIN`` of the best
    salience over the others is what the tuning fixed; this is its threshold.
    """
    lift = math.exp(DEFAULT_MARGIN)
    return round(lift / (lift + q - 1), 12)  # exactly DEFAULT_THRESHOLD for Q = 4


@dataclass(frozen=True)
class ModelInfo:
    """How the estimator labels one model.

    Attributes
    ----------
    label : str
        Unique name (the road name; ``_2``, ``_3`` ... appended to repeats).
    road : str
        Road name of the model's saved config.
    mu : float
        Friction coefficient of that road [-].
    arch : str
        Architecture.
    source : str
        Where the model was loaded from.
    """

    label: str
    road: str
    mu: float
    arch: str
    source: str


def load_models(models: Sequence[TrainedModel | str | os.PathLike]) -> list[TrainedModel]:
    """Models as :class:`TrainedModel` (paths are loaded and validated)."""
    from frabs.msnn.io import load_model

    if isinstance(models, (str, os.PathLike, TrainedModel)):
        models = [models]
    out = []
    for model in models:
        if isinstance(model, TrainedModel):
            out.append(model)
        elif isinstance(model, (str, os.PathLike)):
            out.append(load_model(model))
        else:
            raise FrabsError(f"not a model or a model directory: {model!r}")
    return out


def model_infos(models: Sequence[TrainedModel]) -> list[ModelInfo]:
    """Labels, roads and frictions of the models; checks that they can run together.

    Raises
    ------
    FrabsError
        Fewer than two models, a model without a road label, or models whose
        sampling times differ.
    """
    if len(models) < 2:
        raise FrabsError(f"model selection needs at least 2 models, got {len(models)}")
    Ts = models[0].config.Ts
    infos = []
    seen: dict[str, int] = {}
    for model in models:
        cfg = model.config
        if cfg.road_name is None:
            raise FrabsError(
                f"{model.source}: the model has no road label (train it with --road R)"
            )
        if abs(cfg.Ts - Ts) > 1e-9 * Ts:
            raise FrabsError(
                f"{model.source}: Ts = {cfg.Ts:g} s, but {models[0].source} has Ts = {Ts:g} s; "
                "all models must share one sampling time"
            )
        seen[cfg.road_name] = seen.get(cfg.road_name, 0) + 1
        repeat = seen[cfg.road_name]
        label = cfg.road_name if repeat == 1 else f"{cfg.road_name}_{repeat}"
        infos.append(ModelInfo(label, cfg.road_name, float(cfg.road_mu), cfg.arch, model.source))
    labels = [i.label for i in infos]
    if len(set(labels)) != len(labels):  # "wet_2" given as a road name and generated
        infos = [
            ModelInfo(f"{i.label}_{k + 1}", i.road, i.mu, i.arch, i.source)
            for k, i in enumerate(infos)
        ]
    return infos


def pack_net(model: TrainedModel, base: int) -> np.ndarray:
    """One net block (:class:`NF` header then arrays) for a block starting at ``ep[base]``.

    Parameters
    ----------
    model : TrainedModel
        A validated network of any architecture of :mod:`frabs.msnn`.
    base : int
        Absolute offset of the block in ``ep`` (the ``*_AT`` fields are absolute).

    Returns
    -------
    ndarray of float64
    """
    cfg = model.config
    hyper = cfg.hyper
    w = {k: np.asarray(v, dtype=np.float64) for k, v in model.weights.items()}
    header = np.zeros(NF.SIZE)
    header[NF.ARCH] = ARCH_CODES[cfg.arch]
    header[NF.WINDOW] = cfg.n
    header[NF.BRAKE_SCALE] = cfg.brake_scale
    header[NF.TORQUE_SCALE] = cfg.torque_scale
    header[NF.SPEED_SCALE] = cfg.speed_scale
    header[NF.R_F] = cfg.r_f
    header[NF.R_R] = cfg.r_r
    header[NF.G] = cfg.g
    arrays: list[tuple[NF, np.ndarray]] = []
    if cfg.arch in ("msnn", "msnn-fl"):
        header[NF.NB] = hyper.N
        header[NF.NE] = hyper.M
        header[NF.W] = hyper.w
        header[NF.SHARPNESS] = hyper.fl_sharpness
        for field, name in (
            (NF.MASS, "m"),
            (NF.C_V, "c_v"),
            (NF.K_D, "k_d"),
            (NF.C_R, "c_r"),
            (NF.I_WF, "I_wf"),
            (NF.I_WR, "I_wr"),
            (NF.B4, "b4"),
        ):
            header[field] = float(w[name])
        if cfg.arch == "msnn":
            header[NF.B2] = float(w["b2"])
        else:
            header[NF.MU_LIM] = float(w["mu_lim"])
        arrays = [
            (NF.BRAKE_CENTERS_AT, np.asarray(hyper.brake_centers_resolved, dtype=np.float64)),
            (NF.TORQUE_CENTERS_AT, np.asarray(hyper.torque_centers_resolved, dtype=np.float64)),
            (NF.F_F_AT, w["F_f"]),
            (NF.F_R_AT, w["F_r"]),
            (NF.F_E_AT, w["F_e"]),
            (NF.W1_AT, w["W1"]),
            (NF.B1_AT, w["b1"]),
            (NF.W2_AT, w["W2"]),
            (NF.W3_AT, w["W3"]),
            (NF.B3_AT, w["b3"]),
            (NF.W4_AT, w["W4"]),
        ]
    elif cfg.arch == "msnn-authors":
        header[NF.NB] = hyper.N
        header[NF.NE] = hyper.M
        header[NF.W] = hyper.w
        header[NF.I_WF] = cfg.I_wf
        header[NF.I_WR] = cfg.I_wr
        for field, name in (
            (NF.MASS, "m"),
            (NF.C_V, "c_v"),
            (NF.K_D, "k_d"),
            (NF.C_R, "c_r"),
            (NF.K_V2, "k_v2"),
            (NF.K_V, "k_v"),
        ):
            header[field] = float(w[name])
        header[NF.C_0] = float(w["b2"]) + float(w["b_v2"]) + float(w["b_v"])
        brake, torque = hyper.centers_for(cfg.arch)
        arrays = [
            (NF.BRAKE_CENTERS_AT, np.asarray(brake, dtype=np.float64)),
            (NF.TORQUE_CENTERS_AT, np.asarray(torque, dtype=np.float64)),
            (NF.F_F_AT, w["F_b"]),
            (NF.F_E_AT, w["F_e"]),
            (NF.W1_AT, w["W1"]),
            (NF.W2_AT, w["W2"]),
            (NF.W3_AT, w["W3"]),
            (NF.W4_AT, w["W4"]),
        ]
    elif cfg.arch == "msnn18":
        for field, name in ((NF.K_V2, "k_v2"), (NF.C_0, "c_0"), (NF.K_THETA, "k_theta")):
            header[field] = float(w[name])
        arrays = [(NF.F_B_AT, w["f_b"]), (NF.F_E_AT, w["f_e"])]
    elif cfg.arch == "gpnn":
        header[NF.W] = hyper.width
        header[NF.B2] = float(w["b2"])
        arrays = [(NF.W1_AT, w["W1"]), (NF.B1_AT, w["b1"]), (NF.W2_AT, w["W2"])]
    else:  # pragma: no cover - ModelConfig rejects unknown architectures
        raise FrabsError(f"{model.source}: architecture {cfg.arch!r} has no compiled kernel")
    parts = [header]
    at = base + NF.SIZE
    for field, array in arrays:
        header[field] = at
        flat = np.ascontiguousarray(array, dtype=np.float64).reshape(-1)
        parts.append(flat)
        at += flat.size
    return np.concatenate(parts)


def _method_code(method: str) -> int:
    if not isinstance(method, str) or method.lower() not in METHODS:
        raise FrabsError(f"unknown method {method!r} (use {', '.join(METHODS)})")
    return METHODS[method.lower()]


#: Range of sigma_e [m/s^2]: below 1e-3 is under any accelerometer's noise; measured
#: accelerations lie within +-60 m/s^2 (telemetry PLAUSIBLE_RANGE), so a sigma_e over
#: 100 m/s^2 makes every model equally likely.
SIGMA_RANGE = (1e-3, 100.0)
#: Longest salience window N_s [samples] (1.4 h at 20 Hz).
MAX_WINDOW = 100000


def _check_options(sigma: float, window: int, threshold: float) -> tuple[float, int, float]:
    low, high = SIGMA_RANGE
    return (
        number(sigma, "sigma_e", low=low, high=high, unit="m/s^2"),
        number(window, "the salience window N_s", low=1, high=MAX_WINDOW, whole=True),
        number(threshold, "the likelihood threshold L_th", low=0.0, high=1.0, below=True),
    )


def initial_index(infos: Sequence[ModelInfo], initial: int | str | None) -> int:
    """Index of the model selected before any evidence.

    ``None``: the driest road (highest friction; the first such model), as
    the paper starts on dry asphalt. An ``int`` is an index, a ``str`` a
    model label or road name.
    """
    if initial is None:
        top = max(i.mu for i in infos)
        return next(k for k, i in enumerate(infos) if i.mu == top)
    if isinstance(initial, str):
        for key in ("label", "road"):
            for k, info in enumerate(infos):
                if getattr(info, key) == initial:
                    return k
        if initial.strip().lstrip("-").isdigit():
            initial = int(initial)
        else:
            labels = ", ".join(i.label for i in infos)
            raise FrabsError(f"initial model {initial!r} is none of the models ({labels})")
    if isinstance(initial, bool) or not isinstance(initial, (int, np.integer)):
        raise FrabsError(f"initial model must be an index or a road name, got {initial!r}")
    if not 0 <= int(initial) < len(infos):
        raise FrabsError(f"initial model index {initial} outside [0, {len(infos) - 1}]")
    return int(initial)


def pack_estimator(
    models: Sequence[TrainedModel | str | os.PathLike],
    *,
    method: str = "msprt",
    sigma: float = DEFAULT_SIGMA,
    window: int = DEFAULT_WINDOW,
    threshold: float | None = DEFAULT_THRESHOLD,
    initial: int | str | None = None,
    refill_gap: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Build the constant and state arrays of :func:`frabs.estimation.kernels.estimator_step`.

    Parameters
    ----------
    models : sequence of TrainedModel or model directories
        ``Q >= 2`` networks sharing one ``Ts``, each with a road label; model
        ``i`` of the list is index ``i`` of the selection.
    method : {"msprt", "wta"}
        Selection rule (Sec. IV-C).
    sigma : float
        ``sigma_e`` of the evidence, eq. (9b) [m/s^2].
    window : int
        ``N_s``, salience window of eq. (10) [samples] (MSPRT).
    threshold : float or None
        ``L_th`` of the threshold rule, eq. (12) [-] (MSPRT). The default 0.42
        is the tuned value for ``Q = 4``; ``None`` gives :func:`default_threshold`
        for the number of models (0.42 for four, 0.685 for two), which is what
        the streaming, batch and command-line defaults use.
    initial : int or str, optional
        Model selected before any evidence (index, label or road name);
        default the driest road (highest friction).
    refill_gap : int, optional
        Consecutive steps with missing inputs after which the windows restart
        from the next valid sample (default: the longest window ``n``).

    Returns
    -------
    ep : ndarray of float64
        Constants (:class:`frabs.estimation.layout.EP`).
    es : ndarray of float64
        Initial state (:class:`frabs.estimation.layout.ES`).

    Examples
    --------
    >>> ep, es = pack_estimator(["models/dry", "models/wet", "models/snow", "models/ice"])
    >>> i = estimator_step(ep, es, 0.3, 0.0, 20.0, 0.0, -3.1)   # every Ts
    >>> es[ES.MU_HAT], es[ES.LIKELIHOOD:ES.LIKELIHOOD + 4]
    """
    from frabs.estimation.kernels import estimator_reset

    nets = load_models(models)
    infos = model_infos(nets)
    code = _method_code(method)
    if threshold is None:
        threshold = default_threshold(len(nets))
    sigma, window, threshold = _check_options(sigma, window, threshold)
    start = initial_index(infos, initial)
    q = len(nets)
    ring = max(m.config.n for m in nets)
    if refill_gap is None:
        refill_gap = ring
    if isinstance(refill_gap, bool) or not isinstance(refill_gap, (int, np.integer)):
        raise FrabsError(f"refill_gap must be a positive integer, got {refill_gap!r}")
    if refill_gap < 1:
        raise FrabsError(f"refill_gap must be a positive integer, got {refill_gap}")
    header = np.zeros(EP.MODELS + q * MODEL_FIELDS)
    header[EP.VERSION] = LAYOUT_VERSION
    header[EP.Q] = q
    header[EP.METHOD] = code
    header[EP.SIGMA] = sigma
    header[EP.WINDOW] = window
    header[EP.THRESHOLD] = threshold
    header[EP.INITIAL] = start
    header[EP.RING] = ring
    header[EP.TS] = nets[0].config.Ts
    header[EP.REFILL_GAP] = refill_gap
    at = ES.LIKELIHOOD + q
    for field in (EP.ES_PRED, EP.ES_ERROR, EP.ES_EVIDENCE, EP.ES_SALIENCE):
        header[field] = at
        at += q
    header[EP.ES_PB] = at
    header[EP.ES_TE] = at + ring
    header[EP.ES_WORK] = at + 2 * ring
    header[EP.ES_HISTORY] = at + 4 * ring + 2
    header[EP.ES_SIZE] = at + 4 * ring + 2 + window * q
    blocks = []
    base = header.size
    for i, (net, info) in enumerate(zip(nets, infos, strict=True)):
        row = EP.MODELS + i * MODEL_FIELDS
        header[row + ModelField.NET] = base
        header[row + ModelField.WINDOW] = net.config.n
        header[row + ModelField.MU] = info.mu
        block = pack_net(net, base)
        blocks.append(block)
        base += block.size
    ep = np.concatenate([header, *blocks])
    es = np.zeros(int(header[EP.ES_SIZE]))
    estimator_reset(ep, es)
    return ep, es


def with_options(
    ep: np.ndarray,
    *,
    method: str | None = None,
    sigma: float | None = None,
    window: int | None = None,
    threshold: float | None = None,
) -> np.ndarray:
    """A copy of ``ep`` with other selection options (the nets stay); make a new ``es`` for it.

    Parameters not given keep their value in ``ep``.
    """
    out = np.array(ep, dtype=np.float64, copy=True)
    sigma, window, threshold = _check_options(
        out[EP.SIGMA] if sigma is None else sigma,
        int(out[EP.WINDOW]) if window is None else window,
        out[EP.THRESHOLD] if threshold is None else threshold,
    )
    if method is not None:
        out[EP.METHOD] = _method_code(method)
    out[EP.SIGMA] = sigma
    out[EP.WINDOW] = window
    out[EP.THRESHOLD] = threshold
    out[EP.ES_SIZE] = out[EP.ES_HISTORY] + window * out[EP.Q]  # the history is the last block
    return out


def new_state(ep: np.ndarray) -> np.ndarray:
    """A fresh state array for ``ep`` (the initial model selected, no sample seen)."""
    from frabs.estimation.kernels import estimator_reset

    es = np.zeros(int(ep[EP.ES_SIZE]))
    estimator_reset(ep, es)
    return es


def offsets(ep: np.ndarray) -> dict[str, int]:
    """Offsets in ``es`` of every output block for this ``ep`` (the variable-size ones too)."""
    q = int(ep[EP.Q])
    return {
        "selected": int(ES.SELECTED),
        "mu_hat": int(ES.MU_HAT),
        "confidence": int(ES.CONFIDENCE),
        "flagged": int(ES.FLAGGED),
        "likelihood": int(ES.LIKELIHOOD),
        "pred": int(ep[EP.ES_PRED]),
        "error": int(ep[EP.ES_ERROR]),
        "evidence": int(ep[EP.ES_EVIDENCE]),
        "salience": int(ep[EP.ES_SALIENCE]),
        "q": q,
    }
