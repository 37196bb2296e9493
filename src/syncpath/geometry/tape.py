"""Derivatives of expressions by Taylor-mode automatic differentiation on a tape.

Curves need derivatives up to order 5 of their components, constraints and implicit
functions up to order 2. Differentiating symbolically grows with the order much faster
than the expression (the fifth derivative of a product of five factors, or of ``sin``
nested eight deep, has tens of thousands of operations and takes SymPy a minute), and
numba's compile time grows faster than linearly with the length of generated code. Here
an expression is instead turned once into a *tape*: the list of the operations of the
directed acyclic graph SymPy already shares, each reading and writing slots of a table of
derivatives ``u, u', ..., u^(K)``. One compiled interpreter (:func:`run_tape`, compiled
once and cached on disk) runs every tape with the recurrences of Taylor-mode automatic
differentiation (Griewank and Walther, *Evaluating Derivatives*, 2nd ed., SIAM 2008,
chapter 13); an operation of d inputs costs O(d K^2). So the work is linear in the size of
the expression, and nothing that depends on the expression is compiled but a two-line
trampoline (:func:`compile_callback`) that passes the address of the tape to a generic
callback, compiled in tens of milliseconds whatever the tape.

The interpreter is compiled with ``error_model="numpy"``: a division by zero, the log or
the square root of a negative number give inf or NaN, never an exception. Integer powers
are products, so that ``x**-2`` at 0 is inf too.

Variables move along a line, ``v(h) = v + h dv``, with directions ``dv`` given at run
time: with one variable and ``dv = 1`` they are the derivatives; with two, mixed second
derivatives follow from three directions (:func:`polarize`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp
from llvmlite import ir
from numba import carray, cfunc, njit, types
from numba.extending import intrinsic

from ..kernel_types import as_fptr, as_iptr
from .expressions import ExpressionError

__all__ = ["MAX_ORDER", "Tape", "TapeCallback", "build_tape", "compile_callback",
           "discontinuity", "polarize", "run_tape", "tape_bounds", "tape_values"]

# opcodes; a row of the tape is (op, a, b, dst), slots of the coefficient table
VAR, CONST, ADD, MUL, SCALE, RECIP, EXP, LOG, POW, SINCOS, SINHCOSH, TAN, TANH, ATAN, ABS = \
    range(15)
#: Highest derivative order the interpreter supports.
MAX_ORDER = 7


@dataclass(frozen=True)
class Tape:
    """Operations computing derivatives of expressions.

    Attributes
    ----------
    code : ndarray of int64, shape (n_ops, 4)
        Rows ``(op, a, b, dst)``.
    consts : ndarray of float64, shape (n_consts,)
    outputs : ndarray of int64, shape (n_exprs,)
        Slot of each expression.
    n_slots : int
    n_args : int
        Number of variables (arguments of :func:`run_tape`).
    """

    code: np.ndarray
    consts: np.ndarray
    outputs: np.ndarray
    n_slots: int
    n_args: int

    @property
    def n_ops(self) -> int:
        """Number of operations."""
        return int(self.code.shape[0])


# --------------------------------------------------------------------------- interpreter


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


# The generic callbacks, compiled once: the tape enters through the address of its header.
@cfunc(types.void(_i8, _f8, _p8, types.intp, types.intp), error_model="numpy", cache=True)
def generic_derivs(hp, t, outp, nrows, p):  # pragma: no cover - compiled
    _derivs(carray(as_iptr(hp), (7,)), t, carray(outp, (nrows, p)))


@cfunc(types.void(_i8, _f8, _f8, _p8), error_model="numpy", cache=True)
def generic_implicit(hp, x, y, outp):  # pragma: no cover - compiled
    _implicit(carray(as_iptr(hp), (7,)), x, y, carray(outp, (6,)))


@cfunc(types.void(_i8, _f8, _p8), error_model="numpy", cache=True)
def generic_jet(hp, s, outp):  # pragma: no cover - compiled
    _jet(carray(as_iptr(hp), (7,)), s, carray(outp, (3,)))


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


# --------------------------------------------------------------------------- enclosures


def _sin_bounds(lo: np.ndarray, hi: np.ndarray, shift: float) -> tuple[np.ndarray, np.ndarray]:
    """Range of sin(x + shift) over [lo, hi] (exact up to rounding)."""
    a, b = lo + shift, hi + shift
    fa, fb = np.sin(a), np.sin(b)
    low, high = np.minimum(fa, fb), np.maximum(fa, fb)
    two_pi = 2.0 * math.pi
    top = np.ceil((a - 0.5 * math.pi) / two_pi) * two_pi + 0.5 * math.pi  # first max >= a
    bottom = np.ceil((a + 0.5 * math.pi) / two_pi) * two_pi - 0.5 * math.pi
    high = np.where(top <= b, 1.0, high)
    low = np.where(bottom <= b, -1.0, low)
    return low, high


def tape_bounds(tape: Tape, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Enclosures of the expressions of a one-variable tape over intervals.

    Interval arithmetic over the tape (outward rounding is ignored: the enclosures are
    for detecting poles and domain violations, not for proofs).

    Parameters
    ----------
    tape : Tape
    lo, hi : ndarray, shape (n,)
        Intervals ``[lo, hi]`` of the variable.

    Returns
    -------
    flo, fhi : ndarray, shape (n_exprs, n)
        Bounds of the expressions; not finite (inf or NaN) where an expression may have a
        pole or leave its domain (log, power or square root of a negative number) in the
        interval.
    """
    n = lo.shape[0]
    L = np.full((tape.n_slots, n), np.nan)
    H = np.full((tape.n_slots, n), np.nan)
    with np.errstate(all="ignore"):
        for op, a, b, d in tape.code.tolist():
            al, ah = L[a], H[a]
            if op == VAR:
                L[d], H[d] = lo, hi
            elif op == CONST:
                L[d], H[d] = tape.consts[a], tape.consts[a]
            elif op == ADD:
                L[d], H[d] = al + L[b], ah + H[b]
            elif op == MUL:
                c = np.stack([al * L[b], al * H[b], ah * L[b], ah * H[b]])
                L[d], H[d] = np.min(c, axis=0), np.max(c, axis=0)
            elif op == SCALE:
                c = tape.consts[b]
                L[d], H[d] = (c * al, c * ah) if c >= 0 else (c * ah, c * al)
            elif op == RECIP:
                ok = (al > 0) | (ah < 0)
                L[d], H[d] = np.where(ok, 1.0 / ah, -np.inf), np.where(ok, 1.0 / al, np.inf)
            elif op == EXP:
                L[d], H[d] = np.exp(al), np.exp(ah)
            elif op == LOG:
                ok = al > 0
                L[d], H[d] = np.where(ok, np.log(al), np.nan), np.where(ok, np.log(ah), np.nan)
            elif op == POW:
                p = tape.consts[b]
                ok = al > 0 if p < 0 else al >= 0
                x, y = np.power(al, p), np.power(ah, p)
                L[d] = np.where(ok, np.minimum(x, y), np.nan)
                H[d] = np.where(ok, np.maximum(x, y), np.nan)
            elif op == SINCOS:
                L[d], H[d] = _sin_bounds(al, ah, 0.0)
                L[b], H[b] = _sin_bounds(al, ah, 0.5 * math.pi)
            elif op == SINHCOSH:
                L[d], H[d] = np.sinh(al), np.sinh(ah)
                ch = np.maximum(np.cosh(al), np.cosh(ah))
                L[b] = np.where((al <= 0) & (ah >= 0), 1.0, np.minimum(np.cosh(al), np.cosh(ah)))
                H[b] = ch
            elif op == TAN:
                pole = np.ceil((al - 0.5 * math.pi) / math.pi) * math.pi + 0.5 * math.pi
                ok = pole > ah
                L[d], H[d] = np.where(ok, np.tan(al), np.nan), np.where(ok, np.tan(ah), np.nan)
            elif op in (TANH, ATAN):
                f = np.tanh if op == TANH else np.arctan
                L[d], H[d] = f(al), f(ah)
            elif op == ABS:
                L[d] = np.where(al >= 0, al, np.where(ah <= 0, -ah, 0.0))
                H[d] = np.maximum(np.abs(al), np.abs(ah))
            else:
                L[d], H[d] = np.nan, np.nan
    return L[tape.outputs], H[tape.outputs]


def discontinuity(tape: Tape, a: float, b: float, *, n: int = 1024, depth: int = 48,
                  keep: int = 256) -> float | None:
    """A point of [a, b] near which one of the expressions of a one-variable tape may not
    be continuous.

    The interval is cut into ``n`` pieces; pieces whose enclosure (:func:`tape_bounds`) is
    not finite are bisected, up to ``depth`` times, keeping at most ``keep`` of them. An
    enclosure that stays infinite on a piece of width ``(b - a) / n / 2^depth`` marks a
    pole or a domain boundary; a continuous expression gives finite enclosures once the
    pieces are small enough (interval arithmetic overestimates by O(width)).

    Returns
    -------
    float or None
        The middle of such a piece, or None if every piece has a finite enclosure.
    """
    edges = np.linspace(a, b, n + 1)
    lo, hi = edges[:-1], edges[1:]
    for _ in range(depth + 1):
        flo, fhi = tape_bounds(tape, lo, hi)
        bad = ~np.all(np.isfinite(flo) & np.isfinite(fhi), axis=0)
        if not bad.any():
            return None
        lo, hi = lo[bad][:keep], hi[bad][:keep]
        mid = 0.5 * (lo + hi)
        if np.all(hi - lo <= 4.0 * np.spacing(np.maximum(np.abs(lo), np.abs(hi)))):
            break
        lo, hi = np.concatenate([lo, mid]), np.concatenate([mid, hi])
    return float(0.5 * (lo[0] + hi[0]))


# --------------------------------------------------------------------------- building


def _number(node: sp.Expr, where: str) -> float:
    try:
        value = float(node)
    except (TypeError, ValueError, OverflowError):
        raise ExpressionError(f"{where}: {sp.sstr(node)[:60]} is not a real number") from None
    if not math.isfinite(value):
        raise ExpressionError(f"{where}: the constant {sp.sstr(node)[:60]} is not finite "
                              "in floating point")
    return value


def _children(node: sp.Expr) -> tuple[sp.Expr, ...]:
    """Arguments that get slots of their own (numbers and numeric exponents do not)."""
    if node.is_number:
        return ()
    if isinstance(node, sp.Pow) and node.exp.is_number:
        return (node.base,)
    return tuple(node.args)


class _Builder:
    def __init__(self, where: str, max_ops: int | None) -> None:
        self.where = where
        self.max_ops = max_ops
        self.rows: list[tuple[int, int, int, int]] = []
        self.consts: list[float] = []
        self._const_index: dict[float, int] = {}
        self.n_slots = 0

    def slot(self) -> int:
        self.n_slots += 1
        return self.n_slots - 1

    def const_index(self, x: float) -> int:
        if x not in self._const_index:
            self._const_index[x] = len(self.consts)
            self.consts.append(x)
        return self._const_index[x]

    def op(self, op: int, a: int = 0, b: int = 0, dst: int | None = None) -> int:
        d = self.slot() if dst is None else dst
        self.rows.append((op, a, b, d))
        if self.max_ops is not None and len(self.rows) > self.max_ops:
            raise ExpressionError(
                f"{self.where}: too large: more than {self.max_ops} operations after "
                "sharing common subexpressions (simplify the expression)")
        return d

    def const(self, x: float) -> int:
        return self.op(CONST, self.const_index(x))

    def ipow(self, a: int, n: int) -> int:
        """a^n for an integer n by squaring (exact at a = 0)."""
        if n == 0:
            return self.const(1.0)
        if n < 0:
            return self.op(RECIP, self.ipow(a, -n))
        result = None
        base = a
        while True:
            if n & 1:
                result = base if result is None else self.op(MUL, result, base)
            n >>= 1
            if not n:
                break
            base = self.op(MUL, base, base)
        assert result is not None
        return result


def build_tape(exprs: Sequence[sp.Expr], variables: Sequence[sp.Symbol], *,
               where: str = "expression", max_ops: int | None = None) -> Tape:
    """The tape of ``exprs`` in ``variables``.

    Parameters
    ----------
    exprs : sequence of sympy.Expr
        Expressions built by :func:`~syncpath.geometry.parse_expression`: numbers, the
        variables, ``+ * **`` and the functions of the language.
    variables : sequence of sympy.Symbol
        The arguments, in order.
    where : str
        Setting name for error messages.
    max_ops : int, optional
        Stop with an :class:`ExpressionError` past this many operations.

    Raises
    ------
    ExpressionError
        A constant that is not a finite real number, a node outside the language, or too
        many operations.
    """
    b = _Builder(where, max_ops)
    memo: dict[sp.Expr, int] = {}
    pairs: dict[tuple[sp.Expr, bool], tuple[int, int]] = {}
    index = {v: i for i, v in enumerate(variables)}

    def emit(node: sp.Expr) -> int:
        if node.is_number:
            return b.const(_number(node, where))
        if node in index:
            return b.op(VAR, index[node])
        if isinstance(node, sp.Add):
            slots = [memo[a] for a in node.args]
            acc = slots[0]
            for s in slots[1:]:
                acc = b.op(ADD, acc, s)
            return acc
        if isinstance(node, sp.Mul):
            coef = 1.0
            acc = None
            for a in node.args:
                if a.is_number:
                    coef *= _number(a, where)
                else:
                    acc = memo[a] if acc is None else b.op(MUL, acc, memo[a])
            assert acc is not None
            if not math.isfinite(coef):
                raise ExpressionError(f"{where}: a coefficient is not finite in floating point")
            return acc if coef == 1.0 else b.op(SCALE, acc, b.const_index(coef))
        if isinstance(node, sp.Pow):
            base, ex = node.args
            if ex.is_number:
                if ex.is_Integer and abs(int(ex)) < 2**62:
                    return b.ipow(memo[base], int(ex))
                return b.op(POW, memo[base], b.const_index(_number(ex, where)))
            # u^v = exp(v log u); a constant base <= 0 has no real power
            logu = b.op(LOG, memo[base]) if not base.is_number else b.const(
                math.log(v) if (v := _number(base, where)) > 0 else math.nan)
            return b.op(EXP, b.op(MUL, memo[ex], logu))
        if isinstance(node, sp.exp):
            return b.op(EXP, memo[node.args[0]])
        if isinstance(node, sp.log):
            return b.op(LOG, memo[node.args[0]])
        if isinstance(node, sp.sin | sp.cos | sp.sinh | sp.cosh):
            hyper = isinstance(node, sp.sinh | sp.cosh)
            key = (node.args[0], hyper)
            if key not in pairs:
                s, c = b.slot(), b.slot()
                b.op(SINHCOSH if hyper else SINCOS, memo[node.args[0]], c, dst=s)
                pairs[key] = (s, c)
            s, c = pairs[key]
            return s if isinstance(node, sp.sin | sp.sinh) else c
        if isinstance(node, sp.tan):
            return b.op(TAN, memo[node.args[0]])
        if isinstance(node, sp.tanh):
            return b.op(TANH, memo[node.args[0]])
        if isinstance(node, sp.atan):
            return b.op(ATAN, memo[node.args[0]])
        if isinstance(node, sp.Abs):
            return b.op(ABS, memo[node.args[0]])
        raise ExpressionError(f"{where}: {type(node).__name__} is not in the expression "
                              f"language ({sp.sstr(node)[:60]})")

    outputs = []
    for root in exprs:  # iterative post-order over the shared graph (expressions may be deep)
        stack: list[tuple[sp.Expr, bool]] = [(root, False)]
        while stack:
            node, ready = stack.pop()
            if node in memo:
                continue
            kids = _children(node)
            if ready or not kids:
                memo[node] = emit(node)
                continue
            stack.append((node, True))
            stack.extend((k, False) for k in kids if k not in memo)
        outputs.append(memo[root])
    code = np.array(b.rows, dtype=np.int64).reshape(-1, 4)
    return Tape(code, np.array(b.consts or [0.0], dtype=np.float64),
                np.array(outputs, dtype=np.int64), max(b.n_slots, 1), len(variables))


def polarize(dx: np.ndarray, dy: np.ndarray, dxy: np.ndarray) -> np.ndarray:
    """Mixed derivative from second directional ones: ``F_xy = (D_{x+y}^2 - F_xx - F_yy) / 2``."""
    return 0.5 * (dxy - dx - dy)


# --------------------------------------------------------------------------- callbacks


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
    """Call :data:`generic_derivs` (at ``addr``) for the tape at ``header``."""
    return (types.void(_i8, _i8, _f8, _p8, types.intp, types.intp),
            _codegen([_dbl, _dptr, _i64, _i64]))


@intrinsic
def call_generic_implicit(typingctx, addr, header, x, y, out):
    """Call :data:`generic_implicit` (at ``addr``) for the tape at ``header``."""
    return types.void(_i8, _i8, _f8, _f8, _p8), _codegen([_dbl, _dbl, _dptr])


@intrinsic
def call_generic_jet(typingctx, addr, header, s, out):
    """Call :data:`generic_jet` (at ``addr``) for the tape at ``header``."""
    return types.void(_i8, _i8, _f8, _p8), _codegen([_dbl, _dptr])


_TRAMPOLINES = {
    "derivs": ("DERIVS_SIG", "t, outp, nrows, p", "call_generic_derivs", "generic_derivs",
               "t, outp, nrows, p"),
    "implicit": ("IMPLICIT_SIG", "x, y, outp", "call_generic_implicit", "generic_implicit",
                 "x, y, outp"),
    "constraint": ("CONSTRAINT_SIG", "s, outp", "call_generic_jet", "generic_jet", "s, outp"),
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
    target = int(globals()[generic].address)
    source = "\n".join([
        "from numba import cfunc",
        f"from syncpath.kernel_types import {sig}",
        f"from syncpath.geometry.tape import {caller}",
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
