"""Layout of the estimator's two flat arrays: ``ep`` (constants) and ``es`` (state).

The in-loop estimator is one compiled function,
:func:`frabs.estimation.kernels.estimator_step` ``(ep, es, brake_pedal,
motor_torque, speed, slope, acc) -> int``. Everything it needs lives in two
float64 arrays so that it can run inside another compiled loop (the
simulator's) with no Python object and no allocation:

``ep`` (parameters, never written by the kernel)
    A fixed header (:data:`EP`), then one row of :data:`MODEL_FIELDS`
    values per model (:data:`ModelField`: where its net block starts, its window
    length, its road friction), then the net blocks. A net block starts with
    a fixed header (:data:`NF`: architecture, sizes, scales, constants,
    scalar weights and the absolute ``ep`` offsets of its weight arrays),
    followed by its arrays flattened in row-major order.

``es`` (state and outputs, written every step)
    A fixed header (:data:`ES`: selected index, friction estimate,
    confidence, flags, counters), then the ``Q`` likelihoods at
    ``ES.LIKELIHOOD`` (so ``es[ES.LIKELIHOOD + i]`` for any ``Q``), then
    variable-size blocks whose offsets are stored in ``ep``
    (``EP.ES_PRED`` ...): the ``Q`` predictions, evidences and saliences, the
    two input ring buffers, the nets' scratch and the evidence history (last).

All indices are stored as floats and read with ``int()``. Each layout is declared with
:func:`frabs.layout.layout` (offsets counted, ``N`` the length). This module only
defines names; :mod:`frabs.estimation.pack` fills the arrays.
"""

from __future__ import annotations

from frabs.layout import layout

#: ``ep[EP.METHOD]``: winner takes all (Sec. IV-C.1).
METHOD_WTA = 0
#: ``ep[EP.METHOD]``: multi-hypothesis sequential probability ratio test (Sec. IV-C.2).
METHOD_MSPRT = 1

#: Method names accepted by the Python API and the command line, by code.
METHODS: dict[str, int] = {"wta": METHOD_WTA, "msprt": METHOD_MSPRT}

#: Architecture codes in ``ep[net + NF.ARCH]`` (the names of :mod:`frabs.msnn`).
ARCH_MSNN = 0
ARCH_MSNN_FL = 1
ARCH_MSNN18 = 2
ARCH_GPNN = 3
ARCH_MSNN_AUTHORS = 4
ARCH_CODES: dict[str, int] = {
    "msnn": ARCH_MSNN,
    "msnn-fl": ARCH_MSNN_FL,
    "msnn18": ARCH_MSNN18,
    "gpnn": ARCH_GPNN,
    "msnn-authors": ARCH_MSNN_AUTHORS,
}

#: Bits of ``es[ES.FLAGGED]`` (0 when the step's data were complete).
FLAG_INPUTS = 1  # a network input (pedal, torque, speed, slope) was NaN or infinite
FLAG_ACC = 2  # the measured acceleration was NaN or infinite

#: Version of this layout; stored in ``ep[EP.VERSION]`` and checked by the packer's users.
#: 2: ``NF.K_V`` (``msnn-authors``) lengthens the net header by one.
#: 3: ``EP.ES_WORK``, the nets' scratch in ``es``, lengthens the header by one.
LAYOUT_VERSION = 3


EP = layout(
    "EP",
    [
        ("VERSION", 1, "LAYOUT_VERSION"),
        ("Q", 1, "number of models"),
        ("METHOD", 1, "METHOD_WTA or METHOD_MSPRT"),
        ("SIGMA", 1, "sigma_e of eq. (9b) [m/s^2]"),
        ("WINDOW", 1, "N_s of eq. (10) [samples]"),
        ("THRESHOLD", 1, "L_th of eq. (12) [-]"),
        ("INITIAL", 1, "model selected before any evidence (index)"),
        ("RING", 1, "length of the input ring buffers: the longest window of the Q nets"),
        ("TS", 1, "sampling time of every net [s] (informative: the caller steps at it)"),
        ("REFILL_GAP", 1, "missing input samples after which the windows restart (refill)"),
        ("ES_SIZE", 1, "length of es"),
        ("ES_PRED", 1, "es offset of the Q predictions [m/s^2]"),
        ("ES_ERROR", 1, "es offset of the Q prediction errors e_i = a_x - a_hat_i [m/s^2]"),
        ("ES_EVIDENCE", 1, "es offset of the Q evidences eps_i, eq. (9b)"),
        ("ES_SALIENCE", 1, "es offset of the Q saliences S_i, eq. (10)"),
        ("ES_PB", 1, "es offset of the brake-pedal ring buffer (RING values)"),
        ("ES_TE", 1, "es offset of the motor-torque ring buffer (RING values)"),
        ("ES_HISTORY", 1, "es offset of the evidence history (WINDOW rows of Q values)"),
        ("ES_WORK", 1, "es offset of the nets' scratch: cos, sin of the slope, 2 RING values"),
        ("MODELS", 0, "first model row (model i at MODELS + i * MODEL_FIELDS); the header size"),
    ],
    doc="Header of the parameter array ``ep``.",
)

ModelField = layout(
    "ModelField",
    [
        ("NET", 1, "ep offset of the model's net block"),
        ("WINDOW", 1, "its window length n [samples]"),
        ("MU", 1, "friction coefficient of its road [-]"),
    ],
    doc="Fields of one model row of ``ep`` (model i at ``EP.MODELS + i * MODEL_FIELDS``).",
)

MODEL_FIELDS = int(ModelField.N)

NF = layout(
    "NF",
    [
        ("ARCH", 1, "ARCH_* code"),
        ("WINDOW", 1, "window length n"),
        ("NB", 1, "brake local models N (msnn*)"),
        ("NE", 1, "torque local models M (msnn*)"),
        ("W", 1, "data-driven width w (msnn*) or hidden width (gpnn)"),
        ("BRAKE_SCALE", 1, ""),
        ("TORQUE_SCALE", 1, ""),
        ("SPEED_SCALE", 1, ""),
        ("R_F", 1, "[m]"),
        ("R_R", 1, "[m]"),
        ("G", 1, "[m/s^2]"),
        ("SHARPNESS", 1, "p of the friction limit (msnn-fl)"),
        ("MASS", 1, "m [kg]"),
        ("C_V", 1, "[N s/m]"),
        ("K_D", 1, "[kg/m]"),
        ("C_R", 1, "[-]"),
        ("I_WF", 1, "[kg m^2]"),
        ("I_WR", 1, "[kg m^2]"),
        ("MU_LIM", 1, "friction limit (msnn-fl)"),
        ("B2", 1, "F2 bias (msnn), output bias (gpnn)"),
        ("B4", 1, "F4 bias (msnn*)"),
        ("K_V2", 1, "msnn18, msnn-authors"),
        ("C_0", 1, "msnn18; msnn-authors: its output biases summed"),
        ("K_THETA", 1, "msnn18"),
        ("BRAKE_CENTERS_AT", 1, "(N,)"),
        ("TORQUE_CENTERS_AT", 1, "(M,)"),
        ("F_F_AT", 1, "(n, N)"),
        ("F_R_AT", 1, "(n, N)"),
        ("F_E_AT", 1, "(n, M) msnn*; (n,) f_e of msnn18"),
        ("W1_AT", 1, "(n, w) msnn*; (2n+2, width) gpnn"),
        ("B1_AT", 1, "(w,)"),
        ("W2_AT", 1, "(w,)"),
        ("W3_AT", 1, "(n, w)"),
        ("B3_AT", 1, "(w,)"),
        ("W4_AT", 1, "(w,)"),
        ("F_B_AT", 1, "(n,) msnn18"),
        ("K_V", 1, "msnn-authors: linear layer on v [1/s]"),
        ("SIZE", 0, "header size"),
    ],
    doc="""Header of a net block in ``ep`` (offsets relative to the block start).

    Scalars a net does not use are 0; ``*_AT`` fields hold absolute ``ep``
    offsets of the weight arrays (row-major, FIR rows are taps, oldest first).
    ``msnn-authors`` keeps its fixed wheel inertias in ``I_WF``, ``I_WR``, its
    brake local models ``F_b`` at ``F_F_AT``, ``k_v2`` in ``K_V2``, ``k_v`` in
    ``K_V`` and the sum of its three output biases ``b2 + b_v2 + b_v`` in ``C_0``.
    """,
)

ES = layout(
    "ES",
    [
        ("SELECTED", 1, "selected model index i_k (0 .. Q-1), eq. (12) or WTA"),
        ("MU_HAT", 1, "friction estimate sum_i L_i mu_i [-]"),
        ("CONFIDENCE", 1, "0 (no preference) .. 1 (all evidence on the selected model)"),
        ("FLAGGED", 1, "FLAG_* bits of this step (0: complete data)"),
        ("FLAGGED_STEPS", 1, "steps flagged so far"),
        ("SWITCHES", 1, "selection changes so far"),
        ("STEPS", 1, "calls so far"),
        ("FILLED", 1, "input samples in the windows (0 until the first finite one)"),
        ("HEAD", 1, "ring index of the newest input sample"),
        ("GAP", 1, "consecutive steps with missing inputs"),
        ("HISTORY_COUNT", 1, "evidence rows stored (at most WINDOW)"),
        ("HISTORY_HEAD", 1, "history row of the newest evidence"),
        ("LIKELIHOOD", 0, "first of the Q likelihoods"),
    ],
    doc="""Header of the state array ``es``: the outputs first.

    ``es[ES.LIKELIHOOD + i]``, ``i = 0 .. Q-1``, are the likelihoods of
    eq. (11) (MSPRT) or the normalised evidences ``eps_i / sum_j eps_j``
    (WTA); they sum to 1.
    """,
)
