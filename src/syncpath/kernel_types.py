"""Signatures of the compiled callbacks that connect the layers.

Generic kernels (projection, jets, normal forms, integrators) are compiled once and cached
on disk; what differs between curves, plants and constraints enters them as data arrays
and as first-class function pointers with the fixed signatures below (numba ``cfunc``s).
Pointers are to contiguous float64 buffers.
"""

from __future__ import annotations

from numba import types

__all__ = [
    "CONSTRAINT_SIG",
    "CONTROL_SIG",
    "DERIVS_SIG",
    "IMPLICIT_SIG",
    "PLANT_CFGJET_SIG",
    "PLANT_DYN_SIG",
    "PLANT_OUTJET_SIG",
]

_f8 = types.float64
_p = types.CPointer(types.float64)

#: ``derivs(lam, out, nrows, p)``: rows 0..nrows-1 of ``out`` (nrows, p) <- sigma^(k)(lam).
DERIVS_SIG = types.void(_f8, _p, types.intp, types.intp)
#: ``implicit(x, y, out)``: out[0:6] <- F, F_x, F_y, F_xx, F_xy, F_yy at (x, y).
IMPLICIT_SIG = types.void(_f8, _f8, _p)
#: ``constraint(s, out)``: out[0:3] <- f(s), f'(s), f''(s).
CONSTRAINT_SIG = types.void(_f8, _p)
#: ``output_jet(x, params, y, ydot, a, b)``: y_dd = a + b u; b is (p, m) row-major.
PLANT_OUTJET_SIG = types.void(_p, _p, _p, _p, _p, _p)
#: ``config_jet(x, params, aq, bq)``: q_dd = aq + bq tau (Euler-Lagrange plants).
PLANT_CFGJET_SIG = types.void(_p, _p, _p, _p)
#: ``dynamics(x, u, params, xdot)``.
PLANT_DYN_SIG = types.void(_p, _p, _p, _p)
#: ``control(record, x, par, u, z, zd, info)``: an agent's control law from its packed
#: record (syncpath.agent.records).
CONTROL_SIG = types.void(_p, _p, _p, _p, _p, _p, _p)


# --------------------------------------------------------------------------- calls by address
# Records passed from Python to the compiled kernels carry callbacks as integer addresses
# (``cfunc.address``): numba types an int instantly, while typing a cfunc object costs tens
# of microseconds per call. These intrinsics call such an address with the C signatures
# above. The cfunc objects must stay referenced (the records' owners keep them).

from llvmlite import ir  # noqa: E402
from numba.extending import intrinsic  # noqa: E402

_dbl = ir.DoubleType()
_dptr = ir.PointerType(ir.DoubleType())
_i64 = ir.IntType(64)


def _caller(arg_types: list[ir.Type], numba_args: tuple):
    fnty = ir.FunctionType(ir.VoidType(), arg_types)
    sig = types.void(types.int64, *numba_args)

    def codegen(context, builder, signature, args):
        fptr = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(fptr, args[1:])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def call_derivs(typingctx, addr, lam, out, nrows, p):
    """Call a DERIVS_SIG callback at ``addr``."""
    return _caller([_dbl, _dptr, _i64, _i64], (_f8, _p, types.intp, types.intp))


@intrinsic
def call_implicit(typingctx, addr, x, y, out):
    """Call an IMPLICIT_SIG callback at ``addr``."""
    return _caller([_dbl, _dbl, _dptr], (_f8, _f8, _p))


@intrinsic
def call_constraint(typingctx, addr, s, out):
    """Call a CONSTRAINT_SIG callback at ``addr``."""
    return _caller([_dbl, _dptr], (_f8, _p))


@intrinsic
def call_p4(typingctx, addr, a, b, c, d):
    """Call a callback taking four float64 pointers (PLANT_CFGJET_SIG, PLANT_DYN_SIG)."""
    return _caller([_dptr] * 4, (_p,) * 4)


@intrinsic
def call_p6(typingctx, addr, a, b, c, d, e, f):
    """Call a callback taking six float64 pointers (PLANT_OUTJET_SIG)."""
    return _caller([_dptr] * 6, (_p,) * 6)


@intrinsic
def call_p7(typingctx, addr, a, b, c, d, e, f, g):
    """Call a callback taking seven float64 pointers (CONTROL_SIG)."""
    return _caller([_dptr] * 7, (_p,) * 7)


@intrinsic
def as_fptr(typingctx, addr):
    """The float64 pointer at integer address ``addr`` (for ``numba.carray``)."""
    sig = types.CPointer(types.float64)(types.int64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.float64)))

    return sig, codegen


@intrinsic
def as_iptr(typingctx, addr):
    """The int64 pointer at integer address ``addr`` (for ``numba.carray``)."""
    sig = types.CPointer(types.int64)(types.int64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.int64)))

    return sig, codegen


@intrinsic
def as_uptr(typingctx, addr):
    """The uint64 pointer at integer address ``addr`` (for ``numba.carray``)."""
    sig = types.CPointer(types.uint64)(types.int64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.uint64)))

    return sig, codegen


def address(array) -> int:
    """Address of a C-contiguous array's data; the caller keeps the array alive."""

    if not array.flags.c_contiguous:
        raise ValueError("records need C-contiguous arrays")
    return int(array.ctypes.data)
