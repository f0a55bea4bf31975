import frabs._jit  # noqa: F401, I001  (first: numba cache keyed by each module's sources)

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

__doc__ = """Calling a compiled C step function from numba code, by its address.

The simulation loop (:mod:`frabs.sim.loop`) is one cached numba function;
the generated C controller (:mod:`frabs.deploy.c_codegen`) is a shared library
loaded at run time. :func:`call_c_step` bridges them without a Python object:
the function's address is plain data (a float64 in the controller's parameter
array, exact below 2**53), so the loop compiles and caches once, whatever
library it later calls.

The callee has the C signature of ``frabs_step_meas`` in the generated header::

    unsigned frabs_step_meas(frabs_state *st, const double *meas,
                             const double *requested, double *command, double *flags);

:func:`call_entry` calls the loop's numba controllers the same way, by the address of
their C-callable entry (:mod:`frabs.sim.entries`), so that the loop's compiled code does
not depend on the controllers' sources: an edit of one ABS rule recompiles that
controller, not the loop around it.
"""

_ARGS = 5  # state, meas, requested, command, flags


@intrinsic
def call_c_step(typingctx, address, state, meas, requested, command, flags):
    """``frabs_step_meas(state, meas, requested, command, flags)`` at ``address``; its status.

    Parameters
    ----------
    address : int64
        Address of the C function (``ctypes.cast(lib.frabs_step_meas, c_void_p).value``).
    state, meas, requested, command, flags : 1-d float64 arrays
        Passed as ``double *`` (their data pointers; the arrays must be contiguous
        and as long as the C code expects: ``FRABS_STATE_DOUBLES``, ``FRABS_N_MEAS``,
        4, 4 and 5 values).

    Returns
    -------
    int32
        The step's status bits (``FRABS_OK`` = 0).
    """
    arrays = (state, meas, requested, command, flags)
    if not isinstance(address, types.Integer) or not all(map(_is_vector, arrays)):
        return None
    sig = types.int32(address, *arrays)

    def codegen(context, builder, signature, args):
        types_, values = signature.args[1:], args[1:]
        pointers = [_data(context, builder, ty, v) for ty, v in zip(types_, values, strict=True)]
        fnty = ir.FunctionType(ir.IntType(32), [_DOUBLE_PTR] * _ARGS)
        fn = builder.inttoptr(args[0], fnty.as_pointer())
        return builder.call(fn, pointers)

    return sig, codegen


@intrinsic
def call_entry(typingctx, address, params, state, meas, true_mu, requested, command, flags):
    """The controller entry at ``address`` (:data:`frabs.sim.entries.ENTRY_SIGNATURE`) on
    these arrays: ``(params, len(params), state, len(state), meas, true_mu, requested,
    command, flags)``, each array as its ``double *`` (1-d, contiguous float64)."""
    arrays = (params, state, meas, requested, command, flags)
    if not isinstance(address, types.Integer) or not all(map(_is_vector, arrays)):
        return None
    if not isinstance(true_mu, types.Float):
        return None
    sig = types.void(address, params, state, meas, true_mu, requested, command, flags)

    def codegen(context, builder, signature, args):
        at, p, s, m, mu, r, c, f = args
        ty = dict(zip(("p", "s", "m", "mu", "r", "c", "f"), signature.args[1:], strict=True))
        p = context.make_array(ty["p"])(context, builder, p)
        s = context.make_array(ty["s"])(context, builder, s)
        meas, requested, command, flags = (
            _data(context, builder, ty[k], v) for k, v in (("m", m), ("r", r), ("c", c), ("f", f))
        )
        true_mu = context.cast(builder, mu, ty["mu"], types.float64)
        n = context.get_value_type(types.intp)
        fnty = ir.FunctionType(
            ir.VoidType(),
            [_DOUBLE_PTR, n, _DOUBLE_PTR, n, _DOUBLE_PTR, ir.DoubleType()] + [_DOUBLE_PTR] * 3,
        )
        fn = builder.inttoptr(at, fnty.as_pointer())
        builder.call(
            fn, [p.data, p.nitems, s.data, s.nitems, meas, true_mu, requested, command, flags]
        )
        return context.get_dummy_value()

    return sig, codegen


_DOUBLE_PTR = ir.DoubleType().as_pointer()


def _is_vector(ty) -> bool:
    """A 1-d contiguous float64 array: what a ``double *`` stands for."""
    return (
        isinstance(ty, types.Array)
        and ty.ndim == 1
        and ty.layout == "C"
        and ty.dtype == types.float64
    )


def _data(context, builder, ty, value):
    return context.make_array(ty)(context, builder, value).data
