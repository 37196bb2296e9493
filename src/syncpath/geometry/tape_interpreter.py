"""The compiled interpreter of tapes (:mod:`.tape`): derivatives by Taylor-mode recurrences.

One compiled function, :func:`run_tape`, runs every tape; the generic callbacks
(:func:`generic_callback`: derivatives of a curve, an implicit function, a constraint's
jet) read the tape from the address of its header, and :func:`tape_values` evaluates a tape
at many points from Python.

The interpreter is compiled with ``error_model="numpy"``: a division by zero, the log or
the square root of a negative number give inf or NaN, never an exception. Integer powers
are products, so that ``x**-2`` at 0 is inf too.

Variables move along a line, ``v(h) = v + h dv``, with directions ``dv`` given at run
time: with one variable and ``dv = 1`` they are the derivatives; with two, mixed second
derivatives follow from three directions (:func:`polarize`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numba import carray, cfunc, njit, types

from ..kernel_types import as_fptr, as_iptr
from .tape import (
    ABS,
    ADD,
    ATAN,
    CONST,
    EXP,
    LOG,
    MUL,
    POW,
    RECIP,
    SCALE,
    SINCOS,
    SINHCOSH,
    TAN,
    TANH,
    VAR,
    Tape,
)

__all__ = ["MAX_ORDER", "polarize", "run_tape", "tape_values"]

#: Highest derivative order the interpreter supports.
MAX_ORDER = 7


#: Binomial coefficients C(n, k) for n, k <= MAX_ORDER.
BINOM = np.array([[math.comb(n, k) for k in range(MAX_ORDER + 1)]
                  for n in range(MAX_ORDER + 1)], dtype=np.float64)


@njit(cache=True, error_model="numpy")
def run_tape(code, consts, args, dirs, K, W, w):
    """Run a tape: ``W[s, k]`` <- k-th derivative of slot s along the line (k = 0..K).

    Parameters
    ----------
    code, consts : the tape's arrays
    args, dirs : float64 (n_args,)
        Values of the variables and their directions.
    K : int
        Highest order (<= MAX_ORDER).
    W : float64 (n_slots, K + 1)
        Output table. Every operation writes a slot no earlier operation reads, so the
        recurrences below read the derivatives of their result as they fill them.
    w : float64 (K + 1,)
        Scratch (the series 1 +- t^2 of tan and tanh, 1 + u^2 of atan).

    Notes
    -----
    The recurrences are Leibniz's rule applied to the differential equation each function
    satisfies (``c' = u' c`` for exp, ``u c' = p u' c`` for ``c = u^p``, ...), written
    for the derivatives themselves rather than the Taylor coefficients: their
    coefficients are binomials, exact in floating point, so that e.g. the derivatives of
    ``a cos(t)`` are exactly ``-a sin(t)``, ``-a cos(t)``, ...
    """
    n1 = K + 1
    B = BINOM
    for r in range(code.shape[0]):
        op = code[r, 0]
        a = code[r, 1]
        b = code[r, 2]
        d = code[r, 3]
        if op == VAR:
            W[d, 0] = args[a]
            for k in range(1, n1):
                W[d, k] = 0.0
            if K >= 1:
                W[d, 1] = dirs[a]
        elif op == CONST:
            W[d, 0] = consts[a]
            for k in range(1, n1):
                W[d, k] = 0.0
        elif op == ADD:
            for k in range(n1):
                W[d, k] = W[a, k] + W[b, k]
        elif op == MUL:  # Leibniz
            for k in range(n1):
                s = 0.0
                for j in range(k + 1):
                    s += B[k, j] * W[a, j] * W[b, k - j]
                W[d, k] = s
        elif op == SCALE:
            c = consts[b]
            for k in range(n1):
                W[d, k] = c * W[a, k]
        elif op == RECIP:  # u r = 1
            u0 = W[a, 0]
            W[d, 0] = 1.0 / u0
            for k in range(1, n1):
                s = 0.0
                for j in range(1, k + 1):
                    s += B[k, j] * W[a, j] * W[d, k - j]
                W[d, k] = -s / u0
        elif op == EXP:  # c' = u' c
            W[d, 0] = math.exp(W[a, 0])
            for k in range(1, n1):
                s = 0.0
                for j in range(k):
                    s += B[k - 1, j] * W[a, j + 1] * W[d, k - 1 - j]
                W[d, k] = s
        elif op == LOG:  # u c' = u'
            u0 = W[a, 0]
            W[d, 0] = math.log(u0)
            for k in range(1, n1):
                s = W[a, k]
                for j in range(1, k):
                    s -= B[k - 1, j] * W[a, j] * W[d, k - j]
                W[d, k] = s / u0
        elif op == POW:  # c = u^p: u c' = p u' c
            p = consts[b]
            u0 = W[a, 0]
            W[d, 0] = u0**p if u0 >= 0.0 else math.nan
            for k in range(1, n1):
                s = 0.0
                for j in range(k):
                    s += B[k - 1, j] * W[a, j + 1] * W[d, k - 1 - j]
                s *= p
                for j in range(1, k):
                    s -= B[k - 1, j] * W[a, j] * W[d, k - j]
                W[d, k] = s / u0
        elif op == SINCOS or op == SINHCOSH:  # d <- sin, b <- cos: s' = u' c, c' = -+ u' s
            hyper = op == SINHCOSH
            u0 = W[a, 0]
            sgn = 1.0 if hyper else -1.0
            W[d, 0] = math.sinh(u0) if hyper else math.sin(u0)
            W[b, 0] = math.cosh(u0) if hyper else math.cos(u0)
            for k in range(1, n1):
                s = 0.0
                c = 0.0
                for j in range(k):
                    s += B[k - 1, j] * W[a, j + 1] * W[b, k - 1 - j]
                    c += B[k - 1, j] * W[a, j + 1] * W[d, k - 1 - j]
                W[d, k] = s
                W[b, k] = sgn * c
        elif op == TAN or op == TANH:  # t' = u' w with w = 1 + t^2 (tan) or 1 - t^2 (tanh)
            sgn = -1.0 if op == TANH else 1.0
            t0 = math.tanh(W[a, 0]) if op == TANH else math.tan(W[a, 0])
            W[d, 0] = t0
            w[0] = 1.0 + sgn * t0 * t0
            for k in range(1, n1):
                s = 0.0
                for j in range(k):
                    s += B[k - 1, j] * W[a, j + 1] * w[k - 1 - j]
                W[d, k] = s
                q = 0.0
                for i in range(k + 1):
                    q += B[k, i] * W[d, i] * W[d, k - i]
                w[k] = sgn * q
        elif op == ATAN:  # w c' = u' with w = 1 + u^2
            for k in range(n1):
                s = 0.0
                for j in range(k + 1):
                    s += B[k, j] * W[a, j] * W[a, k - j]
                w[k] = s
            w[0] += 1.0
            W[d, 0] = math.atan(W[a, 0])
            for k in range(1, n1):
                s = W[a, k]
                for j in range(1, k):
                    s -= B[k - 1, j] * w[j] * W[d, k - j]
                W[d, k] = s / w[0]
        elif op == ABS:  # sign(u_0) u: the derivatives of |u| away from u = 0
            u0 = W[a, 0]
            sg = 1.0 if u0 > 0.0 else (-1.0 if u0 < 0.0 else 0.0)
            for k in range(n1):
                W[d, k] = sg * W[a, k]
        else:
            for k in range(n1):
                W[d, k] = math.nan


@njit(cache=True, error_model="numpy", inline="always")
def _header(h):
    """Views of a tape from its header (code, consts, outputs addresses and sizes)."""
    code = carray(as_iptr(h[0]), (h[1], 4))
    consts = carray(as_fptr(h[2]), (h[3],))
    outputs = carray(as_iptr(h[4]), (h[5],))
    return code, consts, outputs, h[6]


@njit(cache=True, error_model="numpy")
def _derivs(h, t, out):
    code, consts, outputs, n_slots = _header(h)
    K = out.shape[0] - 1
    n1 = K + 1
    buf = np.empty(n_slots * n1 + n1 + 2)
    W = buf[: n_slots * n1].reshape((n_slots, n1))
    w = buf[n_slots * n1: n_slots * n1 + n1]
    args = buf[n_slots * n1 + n1: n_slots * n1 + n1 + 1]
    dirs = buf[n_slots * n1 + n1 + 1:]
    args[0] = t
    dirs[0] = 1.0
    run_tape(code, consts, args, dirs, K, W, w)
    for k in range(n1):
        for c in range(out.shape[1]):
            out[k, c] = W[outputs[c], k]


@njit(cache=True, error_model="numpy")
def _implicit(h, x, y, out):
    code, consts, outputs, n_slots = _header(h)
    buf = np.empty(n_slots * 3 + 7)
    W = buf[: n_slots * 3].reshape((n_slots, 3))
    w = buf[n_slots * 3: n_slots * 3 + 3]
    args = buf[n_slots * 3 + 3: n_slots * 3 + 5]
    dirs = buf[n_slots * 3 + 5:]
    args[0] = x
    args[1] = y
    e = outputs[0]
    dirs[0] = 1.0
    dirs[1] = 0.0
    run_tape(code, consts, args, dirs, 2, W, w)
    out[0] = W[e, 0]
    out[1] = W[e, 1]
    fxx = W[e, 2]
    dirs[0] = 0.0
    dirs[1] = 1.0
    run_tape(code, consts, args, dirs, 2, W, w)
    out[2] = W[e, 1]
    fyy = W[e, 2]
    dirs[0] = 1.0
    run_tape(code, consts, args, dirs, 2, W, w)
    out[3] = fxx
    out[4] = 0.5 * (W[e, 2] - fxx - fyy)
    out[5] = fyy


@njit(cache=True, error_model="numpy")
def _jet(h, s, out):
    code, consts, outputs, n_slots = _header(h)
    buf = np.empty(n_slots * 3 + 5)
    W = buf[: n_slots * 3].reshape((n_slots, 3))
    w = buf[n_slots * 3: n_slots * 3 + 3]
    args = buf[n_slots * 3 + 3: n_slots * 3 + 4]
    dirs = buf[n_slots * 3 + 4:]
    args[0] = s
    dirs[0] = 1.0
    run_tape(code, consts, args, dirs, 2, W, w)
    e = outputs[0]
    out[0] = W[e, 0]
    out[1] = W[e, 1]
    out[2] = W[e, 2]


_i8 = types.int64
_f8 = types.float64
_p8 = types.CPointer(types.float64)


def _generic_derivs(hp, t, outp, nrows, p):  # pragma: no cover - compiled
    _derivs(carray(as_iptr(hp), (7,)), t, carray(outp, (nrows, p)))


def _generic_implicit(hp, x, y, outp):  # pragma: no cover - compiled
    _implicit(carray(as_iptr(hp), (7,)), x, y, carray(outp, (6,)))


def _generic_jet(hp, s, outp):  # pragma: no cover - compiled
    _jet(carray(as_iptr(hp), (7,)), s, carray(outp, (3,)))


#: The generic callbacks: name -> (signature, body). The tape enters through the address
#: of its header.
_GENERIC = {
    "derivs": (types.void(_i8, _f8, _p8, types.intp, types.intp), _generic_derivs),
    "implicit": (types.void(_i8, _f8, _f8, _p8), _generic_implicit),
    "jet": (types.void(_i8, _f8, _p8), _generic_jet),
}


@functools.cache
def generic_callback(kind: str) -> Any:
    """The generic callback ``kind`` (``"derivs"``, ``"implicit"`` or ``"jet"``), compiled
    on first use (loaded from numba's disk cache afterwards).

    numba compiles a ``cfunc`` when it is made: made at import, the three would cost every
    process that imports the geometry about 6 s on empty caches, including the one that
    compiles only the simulator's engine (:mod:`syncpath.sim.compile_ahead`), which never
    runs a tape.
    """
    sig, body = _GENERIC[kind]
    return cfunc(sig, error_model="numpy", cache=True)(body)


@njit(cache=True, error_model="numpy")
def tape_grid(code, consts, outputs, n_slots, X, dirs, K, out):
    """``out[e, k, i]`` <- k-th derivative of expression e along ``dirs`` at point X[i]."""
    W = np.empty((n_slots, K + 1))
    w = np.empty(K + 1)
    for i in range(X.shape[0]):
        run_tape(code, consts, X[i], dirs, K, W, w)
        for k in range(K + 1):
            for e in range(outputs.shape[0]):
                out[e, k, i] = W[outputs[e], k]


def tape_values(tape: Tape, points: np.ndarray, order: int,
                dirs: Sequence[float] | None = None) -> np.ndarray:
    """Derivatives of a tape's expressions at many points (compiled, no warnings).

    Parameters
    ----------
    tape : Tape
    points : array_like, shape (n,) or (n, n_args)
    order : int
        Highest order K.
    dirs : sequence of float, optional
        Direction of the variables (default all 1).

    Returns
    -------
    ndarray, shape (n_exprs, K + 1, n)
        Derivatives along ``dirs``; non-finite where an expression is not defined.
    """
    if not 0 <= order <= MAX_ORDER:
        raise ValueError(f"order must be in [0, {MAX_ORDER}], got {order}")
    X = np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, tape.n_args))
    d = np.ones(tape.n_args) if dirs is None else np.asarray(dirs, dtype=float)
    out = np.empty((tape.outputs.shape[0], order + 1, X.shape[0]))
    tape_grid(tape.code, tape.consts, tape.outputs, tape.n_slots, X, d, order, out)
    return out


def polarize(dx: np.ndarray, dy: np.ndarray, dxy: np.ndarray) -> np.ndarray:
    """Mixed derivative from second directional ones: ``F_xy = (D_{x+y}^2 - F_xx - F_yy) / 2``."""
    return 0.5 * (dxy - dx - dy)
