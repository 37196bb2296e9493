"""Compiled callbacks of a fixed signature that evaluate a tape (:mod:`.tape`).

A callback is a two-line cfunc, compiled in memory, that calls one of the generic
callbacks of :mod:`.tape_interpreter` with the address of the tape's header (through the
intrinsics here); callbacks of equal tapes are reused.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from . import tape_interpreter
from .tape import Tape
from .tape_interpreter import _f8, _i8, _p8

__all__ = ["TapeCallback", "compile_callback"]


def _codegen(arg_types: list[ir.Type]):
    """Code of a call through an address: (address, header address, *arguments)."""
    fnty = ir.FunctionType(ir.VoidType(), [ir.IntType(64), *arg_types])

    def codegen(context, builder, signature, args):
        fptr = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(fptr, args[1:])
        return context.get_dummy_value()

    return codegen


_dbl = ir.DoubleType()
_dptr = ir.PointerType(_dbl)
_i64 = ir.IntType(64)


@intrinsic
def call_generic_derivs(typingctx, addr, header, t, out, nrows, p):
    """Call the generic ``derivs`` callback (at ``addr``) for the tape at ``header``."""
    return (types.void(_i8, _i8, _f8, _p8, types.intp, types.intp),
            _codegen([_dbl, _dptr, _i64, _i64]))


@intrinsic
def call_generic_implicit(typingctx, addr, header, x, y, out):
    """Call the generic ``implicit`` callback (at ``addr``) for the tape at ``header``."""
    return types.void(_i8, _i8, _f8, _f8, _p8), _codegen([_dbl, _dbl, _dptr])


@intrinsic
def call_generic_jet(typingctx, addr, header, s, out):
    """Call the generic ``jet`` callback (at ``addr``) for the tape at ``header``."""
    return types.void(_i8, _i8, _f8, _p8), _codegen([_dbl, _dptr])


_TRAMPOLINES = {
    "derivs": ("DERIVS_SIG", "t, outp, nrows, p", "call_generic_derivs", "derivs",
               "t, outp, nrows, p"),
    "implicit": ("IMPLICIT_SIG", "x, y, outp", "call_generic_implicit", "implicit",
                 "x, y, outp"),
    "constraint": ("CONSTRAINT_SIG", "s, outp", "call_generic_jet", "jet", "s, outp"),
}


@dataclass
class TapeCallback:
    """A compiled callback of a fixed signature (:mod:`syncpath.kernel_types`) evaluating a
    tape; it keeps the tape's arrays alive.

    Attributes
    ----------
    tape : Tape
    header : ndarray of int64, shape (7,)
    cfunc : numba CFunc
    """

    tape: Tape
    header: np.ndarray
    cfunc: object

    @property
    def address(self) -> int:
        """Address of the compiled callback."""
        return int(self.cfunc.address)  # type: ignore[attr-defined]


def compile_callback(tape: Tape, kind: str) -> TapeCallback:
    """The ``kind`` callback ("derivs", "implicit" or "constraint") of ``tape``.

    The callback is a two-line cfunc calling the generic one with the address of the
    tape's header; it is compiled in memory (its text holds addresses of this process),
    in a few tens of milliseconds whatever the size of the tape, and reused for equal
    tapes (the most recent :data:`MAX_CACHED_CALLBACKS`).

    Raises
    ------
    GeneratedCodeError
        If it cannot be compiled.
    """
    from ..codegen import GeneratedCodeError

    key = (kind, tape.code.tobytes(), tape.consts.tobytes(), tape.outputs.tobytes(),
           tape.n_slots)
    if key in _CALLBACKS:
        _CALLBACKS[key] = _CALLBACKS.pop(key)  # most recently used last
        return _CALLBACKS[key]
    sig, params, caller, generic, call_args = _TRAMPOLINES[kind]
    header = np.array([tape.code.ctypes.data, tape.code.shape[0], tape.consts.ctypes.data,
                       tape.consts.shape[0], tape.outputs.ctypes.data, tape.outputs.shape[0],
                       tape.n_slots], dtype=np.int64)
    target = int(tape_interpreter.generic_callback(generic).address)
    source = "\n".join([
        "from numba import cfunc",
        f"from syncpath.kernel_types import {sig}",
        f"from syncpath.geometry.tape_callbacks import {caller}",
        "",
        f'@cfunc({sig}, error_model="numpy")',
        f"def callback({params}):",
        f"    {caller}({target}, {int(header.ctypes.data)}, {call_args})",
        "",
    ])
    namespace: dict[str, object] = {"__name__": f"syncpath_tape_{kind}"}
    try:
        exec(compile(source, f"<tape {kind}>", "exec"), namespace)  # generated, no user text
    except Exception as exc:  # numba or LLVM errors
        raise GeneratedCodeError(f"the callback of this expression cannot be compiled "
                                 f"({type(exc).__name__}: {' '.join(str(exc).split())[:200]})"
                                 ) from None
    out = TapeCallback(tape, header, namespace["callback"])
    _CALLBACKS[key] = out
    while len(_CALLBACKS) > MAX_CACHED_CALLBACKS:
        _CALLBACKS.pop(next(iter(_CALLBACKS)))
    return out


#: Callbacks kept for reuse by tapes with the same operations (a process that builds the
#: same curve or constraint again compiles nothing).
MAX_CACHED_CALLBACKS = 256
_CALLBACKS: dict[tuple, TapeCallback] = {}
