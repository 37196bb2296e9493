"""Position constraints ``eta_2 = f(eta_1)``: parsed, checked as circle maps, compiled.

A constraint relates points of two closed curves of lengths L1 and L2. It is smooth on the
circles only if ``f(s + L1) = f(s) + k L2`` for an integer winding k with L1-periodic f' and
f'' (MATH_NOTES.md 6); other constraints are accepted with a warning. The compiled callback
(:data:`~syncpath.kernel_types.CONSTRAINT_SIG`) returns ``(f, f', f'')``, evaluated on a
tape (:mod:`syncpath.geometry.tape`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from ..codegen import values_callback_source
from ..errors import SpecError
from ..geometry.expression_limits import MAX_CONSTRAINT_OPS, N_CONSTRAINT_CHECK
from ..geometry.expressions import parse_expression
from ..geometry.symbolic import generated, small_derivatives
from ..geometry.tape import build_tape
from ..geometry.tape_bounds import discontinuity
from ..geometry.tape_callbacks import compile_callback
from ..geometry.tape_interpreter import tape_values

__all__ = ["Constraint"]

_S = sp.Symbol("s", real=True)


def _constraint_source(exprs: list[sp.Expr]) -> str:
    """Module text of the constraint callback (CONSTRAINT_SIG) and its Python twin."""
    return values_callback_source("constraint", ["s"], exprs, "CONSTRAINT_SIG")


@dataclass
class Constraint:
    """A position constraint ``eta_2 = f(eta_1)`` parsed from an expression in ``s``.

    Parameters
    ----------
    text : str
        Expression in ``s``, ``L1`` and ``L2`` (the curve lengths), e.g. ``"L2/L1*s"``.
    L1, L2 : float
        Lengths of the two curves (m).
    key : str
        Setting name for error messages.
    variables : tuple of str
        The names the expression may use: ``s`` and the names of L1 and L2. A phase map
        (a circle map onto R mod 1) is the constraint ``("s", "L")`` with L2 = 1.
    """

    text: str
    L1: float
    L2: float
    key: str = "sync.constraint"
    variables: tuple[str, ...] = ("s", "L1", "L2")
    is_circle_map: bool = field(init=False)
    winding: int = field(init=False)
    linear: bool = field(init=False)
    slope_min: float = field(init=False)
    slope_max: float = field(init=False)

    def __post_init__(self) -> None:
        names = list(self.variables)
        syms = {"s": _S, **{n: sp.Symbol(n) for n in names[1:]}}
        expr = parse_expression(self.text, names, where=self.key, symbols=syms)
        # the lengths enter after parsing, as SymPy floats (1/L1^2 rounded once: the
        # coefficients, hence the runs, stay those of earlier versions)
        expr = expr.subs({syms[n]: v for n, v in zip(names[1:], (self.L1, self.L2), strict=False)})
        self.expr = expr
        self._tape = build_tape([expr], [_S], where=self.key, max_ops=MAX_CONSTRAINT_OPS)
        # before compiling: f, f', f'' finite on a dense grid, and no pole or restricted
        # domain between its points (interval arithmetic, which sampling alone can miss)
        s = np.linspace(0.0, self.L1, N_CONSTRAINT_CHECK)
        vals = tape_values(self._tape, s, 2)[0].T  # (n, 3): f, f', f''
        bad = ~np.all(np.isfinite(vals), axis=1)
        where = float(s[np.argmax(bad)]) if bad.any() else discontinuity(
            self._tape, 0.0, self.L1)
        if where is not None:
            raise SpecError(f"{_quote(self.text)} is not continuous on [0, L1] = "
                            f"[0, {self.L1:.6g}] (f, f' or f'' is not finite at or near "
                            f"s = {where:.6g})", self.key)
        self._module = None
        if small_derivatives([expr], [_S], 2):  # as generated code (geometry.symbolic)
            def source() -> str:
                d1 = sp.diff(expr, _S)
                return _constraint_source([expr, d1, sp.diff(d1, _S)])
            self._module = generated("constraint", source)
        self._callback = (compile_callback(self._tape, "constraint") if self._module is None
                          else self._module.constraint)
        self.linear = _affine(expr)
        f0, fL = vals[0, 0], vals[-1, 0]
        k = (fL - f0) / self.L2
        self.winding = round(k)
        periodic_value = abs(k - self.winding) <= 1e-9
        periodic_slope = abs(vals[-1, 1] - vals[0, 1]) <= 1e-9 * (1 + abs(vals[0, 1])) and abs(
            vals[-1, 2] - vals[0, 2]
        ) <= 1e-9 * (1 + abs(vals[0, 2]))
        self.is_circle_map = periodic_value and periodic_slope
        self.slope_min = float(np.min(vals[:, 1]))
        self.slope_max = float(np.max(vals[:, 1]))
        if not self.is_circle_map:
            warnings.warn(
                f"{self.key}: {self.text!r} is not a smooth circle map (f(s + L1) = f(s) + k L2 "
                f"with L1-periodic f', f'' fails: f(L1) - f(0) = {fL - f0:.6g}, "
                f"f'(0) = {vals[0, 1]:.6g}, f'(L1) = {vals[-1, 1]:.6g}); the velocity error e2 "
                "jumps whenever eta_1 wraps (MATH_NOTES.md 6)",
                stacklevel=2,
            )

    def __call__(self, s: float) -> tuple[float, float, float]:
        """(f, f', f'') at s."""
        if self._module is not None:
            f, d1, d2 = self._module.constraint_values(float(s))
            return float(f), float(d1), float(d2)
        v = tape_values(self._tape, np.array([float(s)]), 2)[0, :, 0]
        return float(v[0]), float(v[1]), float(v[2])

    @property
    def address(self) -> int:
        """Address of the compiled callback (:data:`~syncpath.kernel_types.CONSTRAINT_SIG`)."""
        return self._callback.address


def _affine(expr: sp.Expr) -> bool:
    """Whether ``expr`` is ``a s + b`` with numbers a, b (as SymPy writes it)."""
    rest = expr.as_independent(_S, as_Add=True)[1]
    if rest == 0:
        return True
    coef, var = rest.as_independent(_S, as_Add=False)
    return var == _S and coef.is_number


def _quote(text: str, limit: int = 80) -> str:
    return repr(text) if len(text) <= limit else repr(text[: limit - 3] + "...")
