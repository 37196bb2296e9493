"""Position constraints ``eta_2 = f(eta_1)``: parsed, checked as circle maps, compiled.

A constraint relates points of two closed curves of lengths L1 and L2. It is smooth on the
circles only if ``f(s + L1) = f(s) + k L2`` for an integer winding k with L1-periodic f' and
f'' (MATH_NOTES.md 6); other constraints are accepted with a warning. The compiled callback
(:data:`~syncpath.kernel_types.CONSTRAINT_SIG`) returns ``(f, f', f'')``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from ..codegen import load_generated, values_callback_source
from ..errors import SpecError
from ..geometry.expressions import parse_expression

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
        expr = expr.subs({syms[n]: v for n, v in zip(names[1:], (self.L1, self.L2), strict=False)})
        try:  # poles or a restricted domain inside [0, L1] (sampling alone can miss them)
            domain = sp.calculus.util.continuous_domain(expr, _S, sp.Interval(0, self.L1))
            whole = domain == sp.Interval(0, self.L1)
        except (NotImplementedError, TypeError, ValueError):
            whole = True
        if not whole:
            raise SpecError(f"{self.text!r} is not continuous on [0, L1] = [0, {self.L1:.6g}] "
                            f"(continuous only on {domain})", self.key)
        d1 = sp.diff(expr, _S)
        d2 = sp.diff(d1, _S)
        self.expr = expr
        self._module = load_generated("constraint", _constraint_source([expr, d1, d2]))
        self._f = self._module.constraint_values
        self.linear = bool(d2 == 0 and d1.is_number)
        s = np.linspace(0.0, self.L1, 1001)
        vals = np.array([self._f(x) for x in s])
        if not np.all(np.isfinite(vals)):
            raise SpecError(
                f"{self.text!r} is not finite on [0, L1] = [0, {self.L1:.6g}]", self.key
            )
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
        return self._f(float(s))

    @property
    def address(self) -> int:
        """Address of the compiled callback (:data:`~syncpath.kernel_types.CONSTRAINT_SIG`)."""
        return int(self._module.constraint.address)
