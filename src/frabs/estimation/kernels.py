import frabs._jit  # noqa: F401, I001  (first: numba cache keyed by each module's sources)
import math
from typing import NamedTuple

import numba as nb
import numpy as np

from frabs.estimation.layout import (
    EP,
    ES,
    FLAG_ACC,
    FLAG_INPUTS,
    METHOD_WTA,
    ModelField,
    MODEL_FIELDS,
)
from frabs.estimation.nets import net_predict

__doc__ = """The in-loop friction estimator: one compiled step per sample at ``Ts``.

:func:`estimator_step` is the interface the adaptive ABS calls from inside
the compiled 1 kHz simulation loop, once every ``Ts``; :func:`run_log` loops
the same step over a whole log (the batch estimate). Both read the constant
array ``ep`` and update the state array ``es`` (layouts in
:mod:`frabs.estimation.layout`, packed by
:func:`frabs.estimation.pack.pack_estimator`).

Per step ``k`` (paper Sec. IV-C):

1. push the raw inputs (brake pedal, motor torque) into the ring buffers;
   until the first sample has arrived the windows do not exist, and the
   first one fills the whole window (as ``TrainedModel.predict`` pads a log);
2. run the ``Q`` nets on the windows ending at ``k`` and the speed and slope
   at ``k``: predictions ``a_hat_i,k``;
3. errors against the acceleration measured at the same step ``k``,
   ``e_i,k = a_x,k - a_hat_i,k`` (9a), evidences
   ``eps_i,k = exp(-e_i,k^2 / (2 sigma_e^2))`` (9b);
4. WTA: the model of highest evidence (smallest ``|e|``); MSPRT: saliences
   ``S_i,k`` = mean evidence over the last ``N_s`` steps (10), likelihoods
   ``L_i,k = exp(S_i,k - log sum_j exp(S_j,k))`` (11), and the threshold
   rule (12): switch to ``argmax_i L_i,k`` if it exceeds ``L_th``, else hold;
5. outputs: selection, likelihoods (WTA: normalised evidences),
   ``mu_hat = sum_i L_i mu_i`` and a confidence.

Missing data (NaN or infinity in any input): the selection, likelihoods and
friction estimate are held and ``es[ES.FLAGGED]`` says which input was
missing. A missing pedal, torque, speed or slope repeats the last valid
pedal and torque in the windows (zero-order hold keeps them aligned in
time; nothing non-finite ever enters them); after ``EP.REFILL_GAP``
consecutive missing steps the windows restart from the next valid sample. A
missing acceleration alone still advances the windows and the predictions,
but adds no evidence.
"""


@nb.njit(cache=True, _nrt=False)
def estimator_reset(ep, es):
    """Put ``es`` in its initial state: no sample seen, the initial model selected.

    Parameters
    ----------
    ep : ndarray of float64
        Parameter array (:class:`frabs.estimation.layout.EP`).
    es : ndarray of float64
        State array of length ``ep[EP.ES_SIZE]``, overwritten.
    """
    q = int(ep[EP.Q])
    for j in range(es.shape[0]):
        es[j] = 0.0
    es[ES.SELECTED] = ep[EP.INITIAL]
    mu_hat = 0.0
    for i in range(q):
        es[ES.LIKELIHOOD + i] = 1.0 / q
        mu_hat += ep[EP.MODELS + i * MODEL_FIELDS + ModelField.MU] / q
        es[int(ep[EP.ES_PRED]) + i] = math.nan
        es[int(ep[EP.ES_ERROR]) + i] = math.nan
        es[int(ep[EP.ES_EVIDENCE]) + i] = math.nan
        es[int(ep[EP.ES_SALIENCE]) + i] = math.nan
    es[ES.MU_HAT] = mu_hat
    es[ES.HISTORY_HEAD] = ep[EP.WINDOW] - 1.0


@nb.njit(cache=True, _nrt=False)
def _push(ep, es, brake_pedal, motor_torque, refill):
    """Write one input sample into the rings; ``refill`` fills the whole window with it."""
    ring = int(ep[EP.RING])
    pb_at = int(ep[EP.ES_PB])
    te_at = int(ep[EP.ES_TE])
    if refill:
        for j in range(ring):
            es[pb_at + j] = brake_pedal
            es[te_at + j] = motor_torque
        es[ES.HEAD] = ring - 1
        es[ES.FILLED] = 1.0
        return
    head = int(es[ES.HEAD]) + 1
    if head == ring:
        head = 0
    es[pb_at + head] = brake_pedal
    es[te_at + head] = motor_torque
    es[ES.HEAD] = head
    es[ES.FILLED] = min(es[ES.FILLED] + 1.0, float(ring))


@nb.njit(cache=True, _nrt=False)
def _confidence(likelihood, q, upper):
    """Map the selected model's likelihood from [1/Q, upper] onto [0, 1]."""
    value = (likelihood - 1.0 / q) / (upper - 1.0 / q)
    return min(max(value, 0.0), 1.0)


@nb.njit(cache=True, _nrt=False)
def _select_wta(ep, es, q, selected):
    err_at = int(ep[EP.ES_ERROR])
    best = selected
    best_abs = abs(es[err_at + selected])
    for i in range(q):
        if abs(es[err_at + i]) < best_abs:  # strict: ties keep the current model
            best = i
            best_abs = abs(es[err_at + i])
    # normalised evidence eps_i / sum_j eps_j, computed from log eps (no underflow)
    inv = 1.0 / (2.0 * ep[EP.SIGMA] ** 2)
    top = -(best_abs**2) * inv
    total = 0.0
    for i in range(q):
        value = math.exp(-(es[err_at + i] ** 2) * inv - top)
        es[ES.LIKELIHOOD + i] = value
        total += value
    for i in range(q):
        es[ES.LIKELIHOOD + i] /= total
    es[ES.CONFIDENCE] = _confidence(es[ES.LIKELIHOOD + best], q, 1.0)
    return best


@nb.njit(cache=True, _nrt=False)
def _select_msprt(ep, es, q, selected):
    window = int(ep[EP.WINDOW])
    ev_at = int(ep[EP.ES_EVIDENCE])
    sal_at = int(ep[EP.ES_SALIENCE])
    hist_at = int(ep[EP.ES_HISTORY])
    row = int(es[ES.HISTORY_HEAD]) + 1
    if row == window:
        row = 0
    for i in range(q):
        es[hist_at + row * q + i] = es[ev_at + i]
    es[ES.HISTORY_HEAD] = row
    count = min(int(es[ES.HISTORY_COUNT]) + 1, window)
    es[ES.HISTORY_COUNT] = count
    # salience, eq. (10): mean evidence over the last N_s steps (fewer at the start)
    top = -math.inf
    for i in range(q):
        total = 0.0
        for r in range(count):
            total += es[hist_at + r * q + i]
        es[sal_at + i] = total / count
        top = max(top, es[sal_at + i])
    # likelihood, eq. (11): a softmax of the saliences
    lse = 0.0
    for i in range(q):
        lse += math.exp(es[sal_at + i] - top)
    lse = top + math.log(lse)
    best = selected
    for i in range(q):
        es[ES.LIKELIHOOD + i] = math.exp(es[sal_at + i] - lse)
    for i in range(q):
        if es[ES.LIKELIHOOD + i] > es[ES.LIKELIHOOD + best]:
            best = i
    # threshold rule, eq. (12)
    if best != selected and es[ES.LIKELIHOOD + best] > ep[EP.THRESHOLD]:
        selected = best
    # the largest likelihood eq. (11) allows for saliences in [0, 1]: e / (e + Q - 1)
    es[ES.CONFIDENCE] = _confidence(es[ES.LIKELIHOOD + selected], q, math.e / (math.e + q - 1.0))
    return selected


@nb.njit(cache=True, _nrt=False)
def _evidence_step(ep, es, acc, flags):
    """Steps 3-5 of the module docstring, from the predictions already in ``es``."""
    q = int(ep[EP.Q])
    selected = int(es[ES.SELECTED])
    pred_at = int(ep[EP.ES_PRED])
    err_at = int(ep[EP.ES_ERROR])
    ev_at = int(ep[EP.ES_EVIDENCE])
    if flags == 0:
        inv = 1.0 / (2.0 * ep[EP.SIGMA] ** 2)
        for i in range(q):
            e = acc - es[pred_at + i]  # eq. (9a): same time step
            es[err_at + i] = e
            es[ev_at + i] = math.exp(-e * e * inv)  # eq. (9b)
        if int(ep[EP.METHOD]) == METHOD_WTA:
            new = _select_wta(ep, es, q, selected)
        else:
            new = _select_msprt(ep, es, q, selected)
        if new != selected:
            es[ES.SWITCHES] += 1.0
            selected = new
        es[ES.SELECTED] = selected
        mu_hat = 0.0
        for i in range(q):
            mu_hat += es[ES.LIKELIHOOD + i] * ep[EP.MODELS + i * MODEL_FIELDS + ModelField.MU]
        es[ES.MU_HAT] = mu_hat
    else:
        for i in range(q):
            es[err_at + i] = math.nan
            es[ev_at + i] = math.nan
        es[ES.FLAGGED_STEPS] += 1.0
    es[ES.FLAGGED] = flags
    return selected


@nb.njit(cache=True, _nrt=False)
def estimator_step(ep, es, brake_pedal, motor_torque, speed, slope, acc):
    """Advance the estimator by one sample (every ``Ts``) and return the selected model.

    Parameters
    ----------
    ep : ndarray of float64
        Constants (:class:`frabs.estimation.layout.EP`), from ``pack_estimator``.
    es : ndarray of float64
        State and outputs (:class:`frabs.estimation.layout.ES`), updated in place.
    brake_pedal : float
        Brake pedal position at this step [0..1].
    motor_torque : float
        Motor torque at this step [N m].
    speed : float
        Measured longitudinal speed [m/s].
    slope : float
        Road slope [rad], positive uphill (0 if unknown).
    acc : float
        Measured longitudinal acceleration at this same step [m/s^2].

    Returns
    -------
    int
        Index of the selected model, ``0 .. Q-1`` (also ``es[ES.SELECTED]``).

    Notes
    -----
    Eqs. (9a), (9b) (evidence), WTA, (10) (salience), (11) (likelihood) and
    (12) (threshold rule) of the paper, Sec. IV-C; the measured acceleration
    is compared with the prediction for the same step. No allocation; safe to
    call from another ``numba.njit`` function.
    """
    q = int(ep[EP.Q])
    es[ES.STEPS] += 1.0
    flags = 0
    inputs_ok = (
        math.isfinite(brake_pedal)
        and math.isfinite(motor_torque)
        and math.isfinite(speed)
        and math.isfinite(slope)
    )
    if not inputs_ok:
        flags |= FLAG_INPUTS
    if not math.isfinite(acc):
        flags |= FLAG_ACC
    pred_at = int(ep[EP.ES_PRED])
    if inputs_ok:
        refill = es[ES.FILLED] == 0.0 or es[ES.GAP] >= ep[EP.REFILL_GAP]
        _push(ep, es, brake_pedal, motor_torque, refill)
        es[ES.GAP] = 0.0
        ring = int(ep[EP.RING])
        head = int(es[ES.HEAD])
        pb_at = int(ep[EP.ES_PB])
        te_at = int(ep[EP.ES_TE])
        work_at = int(ep[EP.ES_WORK]) + 2
        es[work_at - 2] = math.cos(slope)  # once for the Q nets
        es[work_at - 1] = math.sin(slope)
        for i in range(q):
            net = int(ep[EP.MODELS + i * MODEL_FIELDS + ModelField.NET])
            es[pred_at + i] = net_predict(
                ep, net, es, pb_at, te_at, ring, head, work_at, speed, slope
            )
    else:
        es[ES.GAP] += 1.0
        if es[ES.FILLED] > 0.0 and es[ES.GAP] < ep[EP.REFILL_GAP]:
            # zero-order hold keeps the windows aligned in time
            ring = int(ep[EP.RING])
            head = int(es[ES.HEAD])
            pb_last = es[int(ep[EP.ES_PB]) + head]
            te_last = es[int(ep[EP.ES_TE]) + head]
            _push(ep, es, pb_last, te_last, False)
        for i in range(q):
            es[pred_at + i] = math.nan
    return _evidence_step(ep, es, acc, flags)


class LogSignals(NamedTuple):
    """A log's estimator inputs at every sample (at ``Ts``), float64 arrays of shape (S,)."""

    brake_pedal: np.ndarray  # [-]
    motor_torque: np.ndarray  # [N m]
    speed: np.ndarray  # [m/s]
    slope: np.ndarray  # [rad]
    acc: np.ndarray  # measured acceleration [m/s^2]


class LogEstimate(NamedTuple):
    """The estimator's outputs at every sample of a log (:func:`log_estimate`)."""

    selected: np.ndarray  # (S,) int64: selected model index
    likelihood: np.ndarray  # (S, Q): likelihoods (WTA: normalised evidences)
    mu_hat: np.ndarray  # (S,): friction estimate [-]
    confidence: np.ndarray  # (S,) [-]
    flagged: np.ndarray  # (S,) int64: missing-data flags of each step
    pred: np.ndarray  # (S, Q): the nets' predictions [m/s^2]


def log_estimate(samples: int, q: int) -> LogEstimate:
    """Zeroed outputs of :func:`run_log` for ``samples`` samples and ``q`` models."""
    return LogEstimate(
        selected=np.zeros(samples, np.int64),
        likelihood=np.zeros((samples, q)),
        mu_hat=np.zeros(samples),
        confidence=np.zeros(samples),
        flagged=np.zeros(samples, np.int64),
        pred=np.zeros((samples, q)),
    )


@nb.njit(cache=True, _nrt=False)
def run_log(ep, es, signals, estimate):
    """Run :func:`estimator_step` over a whole log (the batch estimate).

    ``ep``, ``es`` as for :func:`estimator_step` (``es`` continues from its current state);
    ``signals`` (:class:`LogSignals`) at every sample; ``estimate`` (:class:`LogEstimate`)
    receives the outputs.
    """
    q = int(ep[EP.Q])
    pred_at = int(ep[EP.ES_PRED])
    pb, te, v, theta, acc = signals
    for k in range(pb.shape[0]):
        estimate.selected[k] = estimator_step(ep, es, pb[k], te[k], v[k], theta[k], acc[k])
        for i in range(q):
            estimate.likelihood[k, i] = es[ES.LIKELIHOOD + i]
            estimate.pred[k, i] = es[pred_at + i]
        estimate.mu_hat[k] = es[ES.MU_HAT]
        estimate.confidence[k] = es[ES.CONFIDENCE]
        estimate.flagged[k] = int(es[ES.FLAGGED])


@nb.njit(cache=True, _nrt=False)
def select_log(ep, es, pred, acc, selected):
    """The selection alone (steps 3-5) over a log whose predictions are known.

    For tuning: ``pred`` (S, Q) [m/s^2] are the networks' predictions (from
    :func:`run_log` with any options; they do not depend on them), ``acc``
    (S,) the measured acceleration; ``selected`` (S,) int64 receives the
    selection. The sequence equals :func:`run_log`'s for the same ``ep``.
    """
    q = int(ep[EP.Q])
    pred_at = int(ep[EP.ES_PRED])
    for k in range(acc.shape[0]):
        es[ES.STEPS] += 1.0
        flags = 0
        for i in range(q):
            es[pred_at + i] = pred[k, i]
            if not math.isfinite(pred[k, i]):
                flags = FLAG_INPUTS
        if not math.isfinite(acc[k]):
            flags |= FLAG_ACC
        selected[k] = _evidence_step(ep, es, acc[k], flags)


@nb.njit(cache=True, _nrt=False, inline="always")
def estimator_selected(es):
    """The model selected now (index)."""
    return int(es[ES.SELECTED])


@nb.njit(cache=True, _nrt=False, inline="always")
def estimator_mu_hat(es):
    """The friction estimate sum_i L_i mu_i [-]."""
    return es[ES.MU_HAT]


@nb.njit(cache=True, _nrt=False, inline="always")
def estimator_salience(ep, es, i):
    """Model ``i``'s salience S_i, eq. (10) (MSPRT; NaN before any evidence)."""
    return es[int(ep[EP.ES_SALIENCE]) + i]


@nb.njit(cache=True, _nrt=False, inline="always")
def estimator_force(es, model):
    """Overrule the selection: model ``model`` is selected from now on (the evidence is
    kept; the selection moves again by eq. 12 from the next step)."""
    es[ES.SELECTED] = model


@nb.njit(cache=True, _nrt=False, inline="always")
def estimator_forget(ep, es):
    """Drop the evidence gathered so far (the MSPRT's history): a caller that changed what
    the car does (a new beta) makes the old evidence void."""
    es[ES.HISTORY_COUNT] = 0.0
    es[ES.HISTORY_HEAD] = ep[EP.WINDOW] - 1.0
