import frabs._jit  # noqa: F401, I001  (first: numba cache keyed by each module's sources)

__doc__ = """The loop's numba controllers as C-callable entries, which the loop calls by address.

The simulation loop (:mod:`frabs.sim.loop`) reaches a controller through the hook
(:func:`frabs.sim.hooks.controller_step`), which calls the entry whose address the hook
carries (:func:`frabs.sim.native.call_entry`). So the loop's compiled code does not
contain the controllers', and its compile key (:mod:`frabs._jit`) does not hold their
sources: an edit of one ABS rule recompiles the controller and its entry here, not the
loop around it. The hook imports this module only when it builds a hook, never at the top.

Every entry has :data:`ENTRY_SIGNATURE`::

    void entry(double *params, intptr n_params, double *state, intptr n_state,
               double *meas, double true_mu, double *requested, double *command,
               double *flags);

and runs the same kernel the loop called before, on views of the same arrays
(``numba.carray``), so its results are the same bits. An entry is compiled (or loaded
from the cache) when :func:`address` first asks for it: a run loads its own controller's.
"""

import functools

import numba as nb
from numba import types

from frabs.abs.choose import told_road
from frabs.abs.guard import Held, guarded_adaptive_step, guarded_standard_step
from frabs.abs.outputs import Flag
from frabs.vehicle.measurements import Meas

_PTR = types.CPointer(types.float64)
#: The C signature of every entry (see the module's docstring).
ENTRY_SIGNATURE = types.void(
    _PTR, types.intp, _PTR, types.intp, _PTR, types.float64, _PTR, _PTR, _PTR
)

_MEAS_N = int(Meas.N)
_FLAG_N = int(Flag.N)


def standard_entry(params, n_params, state, n_state, meas, true_mu, requested, command, flags):
    """:func:`frabs.abs.guard.guarded_standard_step` (a fixed beta, or the oracle's)."""
    guarded_standard_step(
        nb.carray(params, n_params),
        nb.carray(state, n_state),
        nb.carray(meas, _MEAS_N),
        true_mu,
        nb.carray(requested, 4),
        nb.carray(command, 4),
        nb.carray(flags, _FLAG_N),
    )


def adaptive_entry(params, n_params, state, n_state, meas, true_mu, requested, command, flags):
    """:func:`frabs.abs.guard.guarded_adaptive_step` (beta chosen by the estimator)."""
    guarded_adaptive_step(
        nb.carray(params, n_params),
        nb.carray(state, n_state),
        nb.carray(meas, _MEAS_N),
        nb.carray(requested, 4),
        nb.carray(command, 4),
        nb.carray(flags, _FLAG_N),
    )


def onset_oracle_entry(params, n_params, state, n_state, meas, true_mu, requested, command, flags):
    """The reference probe: told the true road's class at each hard braking's onset
    (:func:`frabs.abs.choose.told_road`), then the adaptive step."""
    p = nb.carray(params, n_params)
    s = nb.carray(state, n_state)
    m = nb.carray(meas, _MEAS_N)
    told_road(p, s[Held.N :], m, true_mu)
    guarded_adaptive_step(
        p, s, m, nb.carray(requested, 4), nb.carray(command, 4), nb.carray(flags, _FLAG_N)
    )


@functools.cache
def address(name: str) -> int:
    """The address of the entry ``name`` (``standard_entry`` ...), compiled on first use."""
    return nb.cfunc(ENTRY_SIGNATURE, cache=True)(_ENTRIES[name]).address


def load_all() -> None:
    """Compile (or load from the cache) every entry here, before worker processes need
    them: on a cold cache they would each compile the same ones."""
    for name in _ENTRIES:
        address(name)


_ENTRIES = {f.__name__: f for f in (standard_entry, adaptive_entry, onset_oracle_entry)}
