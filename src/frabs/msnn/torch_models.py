"""PyTorch forward passes of the architectures, with hand-derived gradients for training.

Each architecture is a small object with three methods:

* ``features(windows)``: the fixed, weight-independent inputs of every sample
  (normalised windows, the fuzzy products ``x ⊙ psi(x)`` of
  :mod:`frabs.msnn.fuzzy`, ``g cos(theta)``...), computed once in numpy;
* ``forward(w, X)``: the prediction [m/s^2] from the named weights ``w``
  (tensors, or Python floats for scalars) and the features ``X``; it is
  ordinary differentiable PyTorch code;
* ``backward(w, X, cache, dout, g)``: the gradient of ``sum(dout * out)``
  with respect to every weight, derived by hand; array gradients are written
  into the preallocated arrays ``g`` (stacked pairs under the names of
  :data:`JOINT`), scalar gradients are returned as floats.

Training (:mod:`frabs.msnn.training`) calls ``forward`` and ``backward`` on
mini-batches without building an autograd graph: for these tiny networks
PyTorch's per-operation autograd bookkeeping costs more than the arithmetic,
and the hand-written backward pass makes 200 epochs on 6000 samples several
times faster. ``tests/test_msnn_models.py`` checks ``backward`` against
``torch.autograd`` and ``forward`` against :mod:`frabs.msnn.reference`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from frabs.errors import require
from frabs.msnn.config import ModelConfig
from frabs.msnn.fuzzy import fuzzy_features
from frabs.msnn.reference import LIMIT_X_MAX, gpnn_inputs
from frabs.msnn.windows import Windows

torch = require("torch", "training or running a net in PyTorch")
Tensor = torch.Tensor
Weights = dict[str, Any]  # name -> Tensor, or float for 0-d weights


def joint(w: Weights, name: str, first: str, second: str) -> Tensor:
    """Two weight arrays stacked row-wise (``W1`` over ``b1``, ``F_f`` over ``F_r``).

    Training passes the stacked array itself (a view of the flat parameter
    vector, key ``name``); otherwise it is built from the two arrays.
    """
    if name in w:
        return w[name]
    a, b = w[first], w[second]
    if b.ndim == 1 and a.ndim == 2:  # weights over biases
        return torch.cat([a, b[None, :]])
    return torch.stack([a.reshape(-1), b.reshape(-1)])


#: Stacked weight pairs of each architecture: (name, first, second). Training keeps
#: each pair adjacent in its flat parameter vector and passes the stacked view.
JOINT: dict[str, tuple[tuple[str, str, str], ...]] = {
    "msnn": (("F_fr", "F_f", "F_r"), ("W1b", "W1", "b1"), ("W3b", "W3", "b3")),
    "msnn-fl": (("F_fr", "F_f", "F_r"), ("W1b", "W1", "b1"), ("W3b", "W3", "b3")),
    "msnn-authors": (),
    "msnn18": (),
    "gpnn": (("W1b", "W1", "b1"),),
}


def _ones_column(a: np.ndarray) -> np.ndarray:
    return np.concatenate([a, np.ones((a.shape[0], 1))], axis=1)


def _relu_mask(z: Tensor) -> Tensor:
    return z > 0  # bool; multiplying a float tensor by it promotes to float


class _Scratch:
    """Small tensors a forward pass refills from Python floats at every call.

    Training calls ``forward`` with Python-float scalars thousands of times: writing
    the coefficients into a kept tensor (through its numpy view) costs less than
    building a new one with ``torch.tensor`` and ``torch.cat``, and stores the same
    values. A buffer is valid until the next ``forward`` (the ``cache`` it returns
    refers to it); one set per dtype and per inference mode (torch refuses in-place
    writes into an inference tensor outside inference mode).
    """

    def __init__(self) -> None:
        self._store: dict[tuple, tuple[Tensor, np.ndarray]] = {}

    def get(self, name: str, size: int, dtype) -> tuple[Tensor, np.ndarray]:
        """The buffer ``name`` of ``size`` elements and its numpy view."""
        key = (name, size, dtype, torch.is_inference_mode_enabled())
        hit = self._store.get(key)
        if hit is None:
            buffer = torch.empty(size, dtype=dtype)
            hit = self._store[key] = (buffer, buffer.numpy())
        return hit


def smooth_limit_torch(x: Tensor, p: float) -> tuple[Tensor, Tensor]:
    """``f(x) = x (1 + x^p)^(-1/p)`` and ``f'(x) = (1 + x^p)^(-1/p - 1)`` for ``x >= 0``.

    ``x`` is clipped at ``LIMIT_X_MAX`` first, as in the numpy reference.
    """
    xc = torch.clamp(x, max=LIMIT_X_MAX)
    q = 1.0 + xc**p
    qi = q ** (-1.0 / p)
    return xc * qi, qi / q


class MSNNTorch:
    """The paper's MS-NN (``msnn``, Fig. 2, eqs. 1-8) and its ``msnn-fl`` extension.

    ``msnn``: ``a = a_model + a_dd_brake + a_dd_torque`` (eq. 1) with the
    model-based part of eq. (5) fed by the local models (6), (8).

    ``msnn-fl``: the braking deceleration ``d = -(a_model_brake + a_dd_brake)``
    passes through a smooth friction limit,
    ``a_brake = -L f(d / L)``, ``L = mu_lim g cos(theta)``,
    ``f(x) = x (1 + x^p)^(-1/p)``; the brake FIR weights are <= 0 and the
    F2 weights >= 0 (no F2 bias), so that braking can only decelerate.

    Eq. (5) is linear in the torques, so it is evaluated as two dot
    products per sample: ``a_model_brake = phib . c_b`` with
    ``c_b = (F_f / r_f + F_r / r_r) / (m D)`` and
    ``a_model_rest + b = [phie, v^2, v, g cos, g sin, 1] . c_r`` with
    ``c_r = [F_e / (r_r m D), -k_d / (m D), -c_v / (m D), -c_r / D, -1 / D, b]``
    (``b = b4`` in ``msnn-fl``, ``b2 + b4`` in ``msnn``),
    where ``m D = m + 2 (I_wf / r_f^2 + I_wr / r_r^2)``.
    """

    def __init__(self, cfg: ModelConfig):
        self.cfg = cfg
        self.fl = cfg.arch == "msnn-fl"
        self.rf = cfg.r_f
        self.rr = cfg.r_r
        self.p = float(cfg.hyper.fl_sharpness)
        self._scratch = _Scratch()

    def features(self, win: Windows) -> dict[str, np.ndarray]:
        cfg = self.cfg
        h = cfg.hyper
        S = win.samples
        phib = fuzzy_features(win.pb, cfg.brake_scale, h.brake_centers_resolved)
        phie = fuzzy_features(win.te, cfg.torque_scale, h.torque_centers_resolved)
        gcos = cfg.g * np.cos(win.theta)
        rest = np.column_stack([win.v**2, win.v, gcos, cfg.g * np.sin(win.theta), np.ones(S)])
        return {
            "phib": phib.reshape(S, -1),  # x * psi_i(x) of the pedal window, eq. (6)
            "xr": np.concatenate([phie.reshape(S, -1), rest], axis=1),  # eq. (8a), (5), bias
            "pbn1": _ones_column(win.pb / cfg.brake_scale),  # [pedal window, 1]
            "ten1": _ones_column(win.te / cfg.torque_scale),  # [torque window, 1]
            "gcos": gcos,
        }

    def forward(self, w: Weights, X: dict[str, Tensor]) -> tuple[Tensor, dict[str, Any]]:
        rf, rr = self.rf, self.rr
        m = w["m"]
        mD = m + 2.0 * (w["I_wf"] / rf**2 + w["I_wr"] / rr**2)  # m times the denominator of (5)
        D = mD / m
        bias = w["b4"] if self.fl else w["b4"] + w["b2"]  # the constant terms of (1)
        F_e = w["F_e"].reshape(-1)
        if isinstance(mD, float):  # training's path: the scalars are Python floats
            dtype, n_e = X["xr"].dtype, F_e.shape[0]
            radii, radii_np = self._scratch.get("radii", 2, dtype)
            c_r, c_r_np = self._scratch.get("c_r", n_e + 5, dtype)
            radii_np[:] = (1.0 / (rf * mD), 1.0 / (rr * mD))
            torch.mul(F_e, 1.0 / (rr * mD), out=c_r[:n_e])
            c_r_np[n_e:] = (-w["k_d"] / mD, -w["c_v"] / mD, -w["c_r"] / D, -1.0 / D, bias)
        else:  # differentiable path: physical parameters are tensors
            radii = torch.stack([1.0 / (rf * mD), 1.0 / (rr * mD)])
            coef = torch.stack([-w["k_d"] / mD, -w["c_v"] / mD, -w["c_r"] / D, -1.0 / D, bias])
            c_r = torch.cat([F_e * (1.0 / (rr * mD)), coef])
        c_b = torch.mv(joint(w, "F_fr", "F_f", "F_r").t(), radii)
        a_mb = torch.mv(X["phib"], c_b)  # braking part of eq. (5), <= 0 when braking
        a_mr = torch.mv(X["xr"], c_r)  # drive torque, drag, rolling, slope (+ the biases)
        z1 = torch.mm(X["pbn1"], joint(w, "W1b", "W1", "b1"))
        h1 = torch.relu(z1)
        s1 = torch.mv(h1, w["W2"])  # the brake branch is F2(-relu(F1 p_b)) = -s1 (+ b2)
        z3 = torch.mm(X["ten1"], joint(w, "W3b", "W3", "b3"))
        h3 = torch.tanh(z3)
        base = torch.add(a_mr, torch.mv(h3, w["W4"]))  # a_model_rest + a_dd_torque
        cache = {
            "mD": mD,
            "D": D,
            "radii": radii,
            "a_mb": a_mb,
            "a_mr": a_mr,
            "z1": z1,
            "h1": h1,
            "h3": h3,
            "bias": bias,
        }
        if not self.fl:
            return base + (a_mb - s1), cache
        demand = torch.relu(s1 - a_mb)  # d = -(a_model_brake + a_dd_brake)
        L = w["mu_lim"] * X["gcos"]
        x = demand / L
        f, fp = smooth_limit_torch(x, self.p)
        cache.update(demand=demand, L=L, x=x, f=f, fp=fp)
        return torch.addcmul(base, L, f, value=-1.0), cache

    def backward(
        self,
        w: Weights,
        X: dict[str, Tensor],
        c: dict[str, Any],
        dout: Tensor,
        g: dict[str, Tensor],
    ) -> dict[str, float]:
        """Write the array gradients of ``sum(dout * out)`` into ``g``; return the scalars'."""
        rf, rr = self.rf, self.rr
        mD, D = c["mD"], c["D"]
        scalars: dict[str, float] = {}
        if self.fl:
            dpre = dout * c["fp"] * (c["demand"] > 0)  # d a_brake / d(a_mb + a_dd_brake)
            # d a_brake / d mu_lim = (x f'(x) - f(x)) g cos(theta)
            scalars["mu_lim"] = float(torch.dot(dout * X["gcos"], c["x"] * c["fp"] - c["f"]))
        else:
            dpre = dout
        # data-driven brake branch: a_dd_brake = -relu(z1) . W2
        ndpre = -dpre
        torch.mv(c["h1"].t(), ndpre, out=g["W2"])
        dz1 = torch.outer(ndpre, w["W2"]) * (c["z1"] > 0)
        torch.mm(X["pbn1"].t(), dz1, out=g["W1b"])
        # model-based braking part: a_mb = phib . (radii @ F_fr)
        torch.outer(c["radii"], torch.mv(X["phib"].t(), dpre), out=g["F_fr"])
        # model-based rest: a_mr = xr . c_r
        gx = torch.mv(X["xr"].t(), dout)
        n_e = gx.shape[0] - 5
        torch.mul(gx[:n_e], 1.0 / (rr * mD), out=g["F_e"].view(-1))
        v2, v1, gc, gs, total = gx[n_e:].tolist()
        scalars["b4"] = total  # the ones column: sum of dout
        if not self.fl:
            scalars["b2"] = total
        s_mr = float(torch.dot(dout, c["a_mr"])) - total * c["bias"]  # without the biases
        s_mb = float(torch.dot(dpre, c["a_mb"]))
        scalars["k_d"] = -v2 / mD
        scalars["c_v"] = -v1 / mD
        scalars["c_r"] = -gc / D
        # With mD = m + 2 (I_wf/r_f^2 + I_wr/r_r^2) and D = mD / m, the model-based part is
        # (B + U - C m) / mD where B, U, C do not depend on m or the inertias
        # (C = c_r g cos + g sin): d/dmD = -a_model / mD, and d/dm at fixed mD = -C / mD.
        d_mD = -(s_mb + s_mr) / mD
        scalars["m"] = d_mD - (w["c_r"] * gc + gs) / mD
        scalars["I_wf"] = d_mD * 2.0 / rf**2
        scalars["I_wr"] = d_mD * 2.0 / rr**2
        # data-driven torque branch: a_dd_torque = tanh(z3) . W4 + b4
        h3 = c["h3"]
        torch.mv(h3.t(), dout, out=g["W4"])
        dz3 = torch.outer(dout, w["W4"]) * (1.0 - h3 * h3)
        torch.mm(X["ten1"].t(), dz3, out=g["W3b"])
        return scalars


class AuthorsTorch:
    """The authors' architecture (``msnn-authors``): (model-based + data-driven) / 2.

    Model-based: ``a_m = (U - c_r g m) / (m + K)`` with
    ``U = T_b (1/r_f + 1/r_r) + T_e / r_r - k_d v^2 - c_v v`` and the constant
    ``K = 2 (I_wf / r_f^2 + I_wr / r_r^2)`` (the authors' function multiplied
    through by ``m``); ``T_b = phib . F_b``, ``T_e = phie . F_e``. Data-driven:
    ``tanh(-relu(p W1)) W2 + b2 + tanh(T W3) W4 + k_v2 v^2 + b_v2 + k_v v + b_v``.

    Given ``m``, everything but the two tanh branches is linear in the
    weights: one dot product per sample with the features
    ``xl = [phib, phie, v^2, v, 1]`` and the coefficients ``c`` built from the
    weights (fewer, larger tensor operations: they are what costs here).
    """

    def __init__(self, cfg: ModelConfig):
        self.cfg = cfg
        self.cb = 1.0 / cfg.r_f + 1.0 / cfg.r_r  # a brake torque acts on both axles
        self.ce = 1.0 / cfg.r_r
        self.K = 2.0 * (cfg.I_wf / cfg.r_f**2 + cfg.I_wr / cfg.r_r**2)
        self.nb = cfg.hyper.n * cfg.hyper.N
        self._scratch = _Scratch()

    def features(self, win: Windows) -> dict[str, np.ndarray]:
        cfg = self.cfg
        brake, torque = cfg.hyper.centers_for(cfg.arch)
        S = win.samples
        phib = fuzzy_features(win.pb, cfg.brake_scale, brake).reshape(S, -1)
        phie = fuzzy_features(win.te, cfg.torque_scale, torque).reshape(S, -1)
        return {
            "xl": np.concatenate([phib, phie, np.column_stack([win.v**2, win.v, np.ones(S)])], 1),
            "pb": win.pb,
            "te": win.te,
        }

    def _coefficients(self, w: Weights, dtype) -> tuple[Tensor, Any]:
        m = w["m"]
        mK = m + self.K
        scalars = [
            -w["k_d"] / mK + w["k_v2"],
            -w["c_v"] / mK + w["k_v"],
            -w["c_r"] * self.cfg.g * m / mK + w["b2"] + w["b_v2"] + w["b_v"],
        ]
        F_b, F_e = w["F_b"].reshape(-1), w["F_e"].reshape(-1)
        if not isinstance(mK, float):  # differentiable path: physical parameters are tensors
            return torch.cat([F_b * (self.cb / mK), F_e * (self.ce / mK), torch.stack(scalars)]), mK
        nb, ne = F_b.shape[0], F_e.shape[0]
        coef, coef_np = self._scratch.get("coef", nb + ne + 3, dtype)
        torch.mul(F_b, self.cb / mK, out=coef[:nb])
        torch.mul(F_e, self.ce / mK, out=coef[nb : nb + ne])
        coef_np[nb + ne :] = scalars
        return coef, mK

    def forward(self, w: Weights, X: dict[str, Tensor]) -> tuple[Tensor, dict[str, Any]]:
        coef, mK = self._coefficients(w, X["xl"].dtype)
        z1 = torch.mm(X["pb"], w["W1"])
        h1 = torch.tanh(-torch.relu(z1))
        h3 = torch.tanh(torch.mm(X["te"], w["W3"]))
        total = torch.mv(X["xl"], coef) + torch.mv(h1, w["W2"]) + torch.mv(h3, w["W4"])
        return 0.5 * total, {"mK": mK, "z1": z1, "h1": h1, "h3": h3}

    def backward(
        self,
        w: Weights,
        X: dict[str, Tensor],
        c: dict[str, Any],
        dout: Tensor,
        g: dict[str, Tensor],
    ) -> dict[str, float]:
        """Write the array gradients of ``sum(dout * out)`` into ``g``; return the scalars'."""
        half = 0.5 * dout
        mK = c["mK"]
        m = w["m"]
        gx = torch.mv(X["xl"].t(), half)  # gradient of every linear coefficient
        nb = self.nb
        ne = gx.shape[0] - 3 - nb
        torch.mul(gx[:nb], self.cb / mK, out=g["F_b"].view(-1))
        torch.mul(gx[nb : nb + ne], self.ce / mK, out=g["F_e"].view(-1))
        g_v2, g_v, total = gx[nb + ne :].tolist()
        # sum(half * U), U = mK a_m + c_r g m, from the same sums (no pass over the batch)
        s_u = (
            float(torch.dot(gx[:nb], w["F_b"].reshape(-1))) * self.cb
            + float(torch.dot(gx[nb : nb + ne], w["F_e"].reshape(-1))) * self.ce
            - w["k_d"] * g_v2
            - w["c_v"] * g_v
        )
        grav = self.cfg.g
        scalars = {
            "k_d": -g_v2 / mK,
            "c_v": -g_v / mK,
            "c_r": -grav * m * total / mK,
            "m": -(w["c_r"] * grav * self.K * total + s_u) / mK**2,  # d a_m / d m
            "b2": total,
            "b_v2": total,
            "b_v": total,
            "k_v2": g_v2,
            "k_v": g_v,
        }
        h1, h3 = c["h1"], c["h3"]
        torch.mv(h1.t(), half, out=g["W2"])
        dz1 = torch.outer(half, w["W2"]).mul_(h1 * h1 - 1.0).mul_(c["z1"] > 0)
        torch.mm(X["pb"].t(), dz1, out=g["W1"])
        torch.mv(h3.t(), half, out=g["W4"])
        dz3 = torch.outer(half, w["W4"]).mul_(1.0 - h3 * h3)
        torch.mm(X["te"].t(), dz3, out=g["W3"])
        return scalars


class MSNN18Torch:
    """Benchmark MS-NN of [18, Sec. 5.2] (Fig. 10a): four branches summed.

    ``a = (k_v2 (v/v_s)^2 + c_0) - relu(p_b . f_b) + k_theta theta + (T_e/T_s) . f_e``:
    F_M1 the quadratic speed (aerodynamic drag) branch with its bias, F_M2 the
    brake FIR behind a negated relu, F_M3 the slope, F_M4 the motor-torque FIR.
    """

    def __init__(self, cfg: ModelConfig):
        self.cfg = cfg

    def features(self, win: Windows) -> dict[str, np.ndarray]:
        cfg = self.cfg
        return {
            "v2n": (win.v / cfg.speed_scale) ** 2,
            "pbn": win.pb / cfg.brake_scale,
            "ten": win.te / cfg.torque_scale,
            "theta": win.theta,
        }

    def forward(self, w: Weights, X: dict[str, Tensor]) -> tuple[Tensor, dict[str, Any]]:
        zb = torch.mv(X["pbn"], w["f_b"])
        out = (
            w["k_v2"] * X["v2n"]
            + w["c_0"]
            - torch.relu(zb)
            + w["k_theta"] * X["theta"]
            + torch.mv(X["ten"], w["f_e"])
        )
        return out, {"zb": zb}

    def backward(
        self,
        w: Weights,
        X: dict[str, Tensor],
        c: dict[str, Any],
        dout: Tensor,
        g: dict[str, Tensor],
    ) -> dict[str, float]:
        """Write the array gradients of ``sum(dout * out)`` into ``g``; return the scalars'."""
        torch.mv(X["pbn"].t(), -dout * _relu_mask(c["zb"]), out=g["f_b"])
        torch.mv(X["ten"].t(), dout, out=g["f_e"])
        return {
            "k_v2": float(torch.dot(dout, X["v2n"])),
            "c_0": float(dout.sum()),
            "k_theta": float(torch.dot(dout, X["theta"])),
        }


class GPNNTorch:
    """General-purpose benchmark of [18, Sec. 5.1] (Fig. 10b): concat -> FC relu -> FC 1."""

    def __init__(self, cfg: ModelConfig):
        self.cfg = cfg

    def features(self, win: Windows) -> dict[str, np.ndarray]:
        return {"x1": _ones_column(gpnn_inputs(self.cfg, win.pb, win.te, win.v, win.theta))}

    def forward(self, w: Weights, X: dict[str, Tensor]) -> tuple[Tensor, dict[str, Any]]:
        z = torch.mm(X["x1"], joint(w, "W1b", "W1", "b1"))
        h = torch.relu(z)
        return torch.mv(h, w["W2"]) + w["b2"], {"z": z, "h": h}

    def backward(
        self,
        w: Weights,
        X: dict[str, Tensor],
        c: dict[str, Any],
        dout: Tensor,
        g: dict[str, Tensor],
    ) -> dict[str, float]:
        """Write the array gradients of ``sum(dout * out)`` into ``g``; return the scalars'."""
        dz = torch.outer(dout, w["W2"]) * _relu_mask(c["z"])
        torch.mv(c["h"].t(), dout, out=g["W2"])
        torch.mm(X["x1"].t(), dz, out=g["W1b"])
        return {"b2": float(dout.sum())}


def make_arch(cfg: ModelConfig):
    """The PyTorch implementation of ``cfg.arch``."""
    if cfg.arch in ("msnn", "msnn-fl"):
        return MSNNTorch(cfg)
    if cfg.arch == "msnn-authors":
        return AuthorsTorch(cfg)
    if cfg.arch == "msnn18":
        return MSNN18Torch(cfg)
    return GPNNTorch(cfg)


def to_tensors(features: dict[str, np.ndarray], dtype=torch.float64) -> dict[str, Tensor]:
    """Contiguous tensors from numpy feature arrays."""
    return {k: torch.as_tensor(np.ascontiguousarray(v), dtype=dtype) for k, v in features.items()}


def predict_torch(
    cfg: ModelConfig, weights: dict[str, np.ndarray], win: Windows, dtype=torch.float64
) -> np.ndarray:
    """PyTorch forward pass for saved weights (the counterpart of ``predict_numpy``)."""
    arch = make_arch(cfg)
    X = to_tensors(arch.features(win), dtype)
    w: Weights = {}
    for name, value in weights.items():
        value = np.asarray(value, dtype=float)
        w[name] = float(value) if value.ndim == 0 else torch.as_tensor(value, dtype=dtype)
    with torch.no_grad():
        out, _ = arch.forward(w, X)
    return out.numpy().astype(float)
