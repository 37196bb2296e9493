"""Taylor-mode automatic differentiation of expressions on a tape: the tape and its building.

Curves need derivatives up to order 5 of their components, constraints and implicit
functions up to order 2. Differentiating symbolically grows with the order much faster
than the expression (the fifth derivative of a product of five factors, or of ``sin``
nested eight deep, has tens of thousands of operations and takes SymPy a minute), and
numba's compile time grows faster than linearly with the length of generated code. Here
an expression is instead turned once into a *tape*: the list of the operations of the
directed acyclic graph SymPy already shares, each reading and writing slots of a table of
derivatives ``u, u', ..., u^(K)``. One compiled interpreter
(:func:`~.tape_interpreter.run_tape`, compiled once and cached on disk) runs every tape
with the recurrences of Taylor-mode automatic differentiation (Griewank and Walther,
*Evaluating Derivatives*, 2nd ed., SIAM 2008, chapter 13); an operation of d inputs costs
O(d K^2). So the work is linear in the size of the expression, and nothing that depends on
the expression is compiled but a two-line trampoline
(:func:`~.tape_callbacks.compile_callback`) that passes the address of the tape to a generic
callback, compiled in tens of milliseconds whatever the tape.

This module holds the tape's format (the opcodes, :class:`Tape`) and :func:`build_tape`,
which turns SymPy expressions into one. The tape is run by :mod:`.tape_interpreter`,
enclosed over intervals by :mod:`.tape_bounds` and called through a compiled callback of
a fixed signature made by :mod:`.tape_callbacks`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from .expressions import ExpressionError

__all__ = ["Tape", "build_tape"]

# opcodes; a row of the tape is (op, a, b, dst), slots of the coefficient table
VAR, CONST, ADD, MUL, SCALE, RECIP, EXP, LOG, POW, SINCOS, SINHCOSH, TAN, TANH, ATAN, ABS = \
    range(15)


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
