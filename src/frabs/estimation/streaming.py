"""The streaming estimator: one sample per ``Ts`` in, the selected road out.

A thin object over the compiled step :func:`frabs.estimation.kernels.estimator_step`:
it owns the ``ep`` and ``es`` arrays, converts the inputs to floats (one
compiled signature) and wraps the outputs in a :class:`StepResult`.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from frabs.estimation.kernels import estimator_reset, estimator_step
from frabs.estimation.layout import EP, ES
from frabs.estimation.pack import (
    DEFAULT_SIGMA,
    DEFAULT_WINDOW,
    ModelInfo,
    load_models,
    model_infos,
    pack_estimator,
)
from frabs.msnn.model import TrainedModel


class StepResult(NamedTuple):
    """What one step of the estimator returns.

    Attributes
    ----------
    index : int
        Selected model, ``0 .. Q-1``.
    road : str
        Its label (road name, made unique if two models share one).
    likelihoods : ndarray, shape (Q,)
        Likelihoods of eq. (11) (MSPRT) or normalised evidences (WTA); sum 1.
    mu_hat : float
        Friction estimate ``sum_i L_i mu_i`` [-].
    confidence : float
        0 (no model preferred) .. 1 (all the evidence on the selected model).
    flagged : bool
        True when this step's data were incomplete (selection held).
    """

    index: int
    road: str
    likelihoods: np.ndarray
    mu_hat: float
    confidence: float
    flagged: bool


class StreamingEstimator:
    """Online road-friction estimation by model selection (paper Sec. IV-C).

    Parameters
    ----------
    models : sequence of TrainedModel or model directories
        ``Q >= 2`` road models sharing one ``Ts``, each with a road label.
    method : {"msprt", "wta"}
        Selection rule.
    sigma, window, threshold : float, int, float
        ``sigma_e`` [m/s^2] (eq. 9b), ``N_s`` [samples] (eq. 10), ``L_th`` [-] (eq. 12);
        ``threshold=None``: :func:`frabs.estimation.pack.default_threshold` for the
        number of models (0.42 for four).
    initial : int or str, optional
        Model selected before any evidence (default: the driest road).

    Examples
    --------
    >>> est = StreamingEstimator(["dry", "wet", "snow", "ice"])     # model directories
    >>> r = est.step(0.4, 0.0, 22.0, acc=-4.8)                      # every Ts = 0.05 s
    >>> r.road, r.mu_hat, r.likelihoods
    """

    def __init__(
        self,
        models: Sequence[TrainedModel | str | os.PathLike],
        *,
        method: str = "msprt",
        sigma: float = DEFAULT_SIGMA,
        window: int = DEFAULT_WINDOW,
        threshold: float | None = None,
        initial: int | str | None = None,
    ) -> None:
        nets = load_models(models)
        self.models: list[ModelInfo] = model_infos(nets)
        self.method = method.lower() if isinstance(method, str) else method
        self.ep, self.es = pack_estimator(
            nets, method=method, sigma=sigma, window=window, threshold=threshold, initial=initial
        )
        self.Ts = float(self.ep[EP.TS])
        self._labels = tuple(m.label for m in self.models)
        self._lik = slice(int(ES.LIKELIHOOD), int(ES.LIKELIHOOD) + len(self._labels))

    @property
    def labels(self) -> tuple[str, ...]:
        """Model labels, in index order."""
        return self._labels

    @property
    def mus(self) -> np.ndarray:
        """Road friction of each model [-]."""
        return np.array([m.mu for m in self.models])

    @property
    def predictions(self) -> np.ndarray:
        """The ``Q`` predicted accelerations of the last step [m/s^2] (NaN if none)."""
        at = int(self.ep[EP.ES_PRED])
        return self.es[at : at + len(self._labels)].copy()

    @property
    def switches(self) -> int:
        """Selection changes so far."""
        return int(self.es[ES.SWITCHES])

    def step(
        self,
        brake_pedal: float,
        motor_torque: float,
        speed: float,
        *,
        acc: float,
        slope: float = 0.0,
    ) -> StepResult:
        """Feed one sample (every ``Ts``) and get the selection.

        Parameters
        ----------
        brake_pedal : float
            Brake pedal [0..1].
        motor_torque : float
            Motor torque [N m].
        speed : float
            Measured speed [m/s].
        acc : float
            Measured longitudinal acceleration at this step [m/s^2] (keyword).
        slope : float
            Road slope [rad] (keyword; default flat).

        NaN or infinite values are allowed: the step is flagged and the
        selection held.
        """
        index = estimator_step(
            self.ep,
            self.es,
            float(brake_pedal),
            float(motor_torque),
            float(speed),
            float(slope),
            float(acc),
        )
        es = self.es
        return StepResult(
            index,
            self._labels[index],
            es[self._lik].copy(),
            float(es[ES.MU_HAT]),
            float(es[ES.CONFIDENCE]),
            es[ES.FLAGGED] != 0.0,
        )

    def reset(self) -> None:
        """Forget every sample: empty windows, the initial model selected."""
        estimator_reset(self.ep, self.es)

    def __repr__(self) -> str:
        return f"StreamingEstimator({', '.join(self._labels)}; method={self.method})"
