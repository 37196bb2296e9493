"""Curves given by one expression per coordinate in the parameter ``t``.

The derivatives are generated code from SymPy when they stay small (:mod:`.symbolic`), a
tape run by the compiled interpreter otherwise (:mod:`.tape`); either way the components
are checked to be finite, continuous and periodic before anything is compiled.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import sympy as sp

from ..codegen import code_printer
from ..errors import CurveError, SpecError
from .curve_base import _NO_BREAKS, _NO_COEFS, TWO_PI, Curve
from .expression_limits import MAX_CURVE_OPS, N_FINITE_CHECK
from .expressions import parse_expression
from .symbolic import generated, small_derivatives
from .tape import Tape, build_tape
from .tape_bounds import discontinuity
from .tape_callbacks import compile_callback
from .tape_interpreter import tape_values

__all__ = ["ExpressionCurve"]

_T = sp.Symbol("t", real=True)

#: sigma, sigma', sigma'' must repeat after a period to this fraction of their size.
PERIOD_TOLERANCE = 1e-9
#: A mismatch at the period no larger than what moving t by this many float64 spacings
#: does is float64 rounding (a frequency too high), not a curve that fails to close.
ROUNDING_SHIFTS = 64


class ExpressionCurve(Curve):
    """Curve given by one expression per coordinate in the parameter ``t``.

    Derivatives of every order are taken symbolically (SymPy) and compiled (numba).
    """

    def __init__(
        self,
        components: Sequence[str],
        period: float = TWO_PI,
        *,
        spec: dict[str, Any] | None = None,
        where: str = "curve",
    ) -> None:
        self.where = where
        if not isinstance(components, list | tuple) or len(components) < 2:
            raise SpecError(
                f"expected a list of at least 2 expression strings, got {components!r}",
                f"{where}.components",
            )
        exprs = [
            parse_expression(c, ["t"], where=f"{where}.components[{i}]", symbols={"t": _T})
            for i, c in enumerate(components)
        ]
        self.p = len(exprs)
        self.period = float(period)
        self.kmax = max(3, self.p + 1) + 1
        self.expressions = exprs
        self.spec = spec or {
            "type": "expression",
            "components": list(components),
            "period": self.period,
        }
        self._kind = 2
        tape = self._tape(exprs)
        self._check_smooth(exprs, tape)
        self.eval_cost = tape.n_ops
        module = None
        if small_derivatives(exprs, [_T], self.kmax):  # as generated code (see .symbolic)
            module = generated("curve", lambda: _derivs_source(exprs, self.kmax))
        self._fn = compile_callback(tape, "derivs") if module is None else module.derivs
        self._prm = np.zeros(4)
        self._breaks, self._coefs = _NO_BREAKS, _NO_COEFS
        self._check_periodic()
        self._finish()

    def _tape(self, exprs: list[sp.Expr]) -> Tape:
        """The tape of the components (:mod:`.tape`), after bounding its size and checking
        that every derivative is finite on a dense grid, before anything is compiled."""
        where = f"{self.where}.components"
        for i, e in enumerate(exprs):  # name the component that is too large
            build_tape([e], [_T], where=f"{where}[{i}]", max_ops=MAX_CURVE_OPS)
        tape = build_tape(exprs, [_T], where=where, max_ops=MAX_CURVE_OPS)
        lam = np.linspace(0.0, self.period, N_FINITE_CHECK, endpoint=False)
        values = tape_values(tape, lam, self.kmax)  # (p, kmax + 1, n)
        bad = ~np.all(np.isfinite(values), axis=(0, 1))
        if not bad.any():  # poles between the grid points (tan(t) is finite at fl(pi/2))
            x = discontinuity(tape, 0.0, self.period)
            if x is not None:
                raise CurveError(
                    f"the curve is not continuous: a component has a pole or leaves the domain "
                    f"of a function near t = {x:.6g} (division by zero, tan at pi/2, log or "
                    "sqrt of a negative number?)", self.where)
        if bad.any():
            i = int(np.argmax(bad))
            comp, order = np.argwhere(~np.isfinite(values[:, :, i]))[0]
            what = "its value" if order == 0 else f"its derivative of order {order}"
            raise CurveError(
                f"the curve is not finite: {what} of components[{comp}] is "
                f"{values[comp, order, i]} at t = {lam[i]:.6g} (division by zero, log or "
                "sqrt of a negative number, overflow?)", self.where)
        return tape

    def _check_smooth(self, exprs: list[sp.Expr], tape: Tape) -> None:
        """Refuse a kink: where the argument of an ``abs`` changes sign, the derivatives of
        the curve up to the order the geometry uses (``kmax - 1``) must not jump.

        A jump is a difference of the one-sided derivatives at ``t0 +- delta`` that does
        not shrink with ``delta`` (1e-6 P, then 1e-7 P), above 1e-8 of that derivative's
        size on the curve; a smooth derivative changes by O(delta) there.
        """
        args = sorted({a.args[0] for e in exprs for a in e.atoms(sp.Abs)}, key=sp.default_sort_key)
        if not args:
            return
        P = self.period
        lam = np.linspace(0.0, P, N_FINITE_CHECK + 1)
        g = tape_values(build_tape(args, [_T], where=f"{self.where}.components"), lam, 0)[:, 0]
        order = self.kmax - 1
        size = np.max(np.abs(tape_values(tape, lam[:-1], order)), axis=(0, 2))
        for arg, gi in zip(args, g, strict=True):
            for i in np.nonzero(np.sign(gi[:-1]) * np.sign(gi[1:]) < 0)[0]:
                t0 = self._root(arg, float(lam[i]), float(lam[i + 1]))
                jumps = []
                for delta in (1e-6 * P, 1e-7 * P):
                    v = tape_values(tape, np.array([t0 - delta, t0 + delta]), order)
                    jumps.append(np.max(np.abs(v[:, :, 1] - v[:, :, 0]), axis=0))
                kink = (jumps[1] > 0.5 * jumps[0]) & (jumps[1] > 1e-8 * (1.0 + size))
                kink[0] = False  # the value itself is continuous (abs is)
                if kink.any():
                    k = int(np.argmax(kink))
                    raise CurveError(
                        f"the curve is not smooth at t = {t0:.6g}: abs({sp.sstr(arg)}) changes "
                        f"sign there and the derivative of order {k} of the curve jumps by "
                        f"{jumps[1][k]:.3g}" + (" (a corner or a reversal)" if k == 1 else "")
                        + f"; the path coordinates need the derivatives up to order {order} "
                        "to be continuous", self.where)

    @staticmethod
    def _root(arg: sp.Expr, a: float, b: float) -> float:
        """A sign change of ``arg(t)`` in [a, b], by bisection to the last bit."""
        tp = build_tape([arg], [_T])
        fa = tape_values(tp, np.array([a]), 0)[0, 0, 0]
        for _ in range(80):
            m = 0.5 * (a + b)
            if m in (a, b):
                break
            fm = tape_values(tp, np.array([m]), 0)[0, 0, 0]
            if np.sign(fm) == np.sign(fa):
                a, fa = m, fm
            else:
                b = m
        return 0.5 * (a + b)

    def _check_periodic(self) -> None:
        """sigma, sigma' and sigma'' at t + period must equal those at t, to 1e-9 of their
        size on the curve. A mismatch that a shift of t by a few float64 roundings explains
        (sin(1e9*t): 1e9 * fl(2 pi) is not a multiple of 2 pi to float64 precision) is said
        as such, not as a curve that fails to close."""
        P = self.period
        lam = np.linspace(0.0, P, 7)[:-1]
        d0 = self.derivatives(lam, 3)  # (order, sample, component)
        d1 = self.derivatives(lam + P, 3)
        diff = np.abs(d1[:3] - d0[:3])
        gap = np.max(diff, axis=(1, 2)) / (1.0 + np.max(np.abs(d0[:3]), axis=(1, 2)))
        bad = gap > PERIOD_TOLERANCE
        if not bad.any():
            return
        k = int(np.argmax(bad))
        i, c = np.unravel_index(int(np.argmax(diff[k])), diff[k].shape)
        t0, t1 = float(lam[i]), float(lam[i] + P)
        what = "sigma" if k == 0 else f"its derivative of order {k}"
        # float64 rounding, if moving t by a few float64 spacings changes components[c] as
        # much as the gap (by its next derivative there: a kink at t has no effect on it,
        # and a sampled maximum of a fast oscillation would alias)
        u = float(np.spacing(t1))
        steps = ROUNDING_SHIFTS * u
        rate = max(abs(float(d0[k + 1, i, c])), abs(float(d1[k + 1, i, c])))
        wobble = rate * steps
        name = f"components[{c}]" if k == 0 else f"the derivative of order {k} of components[{c}]"
        if wobble >= diff[k, i, c]:
            raise CurveError(
                f"the curve is periodic only up to float64 rounding: {what} differs by "
                f"{diff[k, i, c]:.3g} between t = {t0:.6g} and t + period = {t1:.6g} (relative "
                f"{gap[k]:.2g}, tolerance {PERIOD_TOLERANCE:g}), but {name} changes at "
                f"{rate:.3g} per unit of t there, so moving t by {ROUNDING_SHIFTS} float64 "
                f"spacings ({steps:.2g}) already changes it by about {wobble:.3g}: it "
                "oscillates too fast for float64 to repeat after the period; expected "
                f"components that are {P:.12g}-periodic in t to {PERIOD_TOLERANCE:g} in "
                "float64, with frequencies below about 1e+05 per unit of t",
                self.where)
        if k == 0:
            raise CurveError(
                f"the curve is not closed: sigma(t + period) != sigma(t) (gap "
                f"{np.max(diff[0, i]):.3g} m at t = {t0:.6g} with period = {P:.12g}); expected "
                f"components that are {P:.12g}-periodic in t",
                self.where,
            )
        raise CurveError(
            f"the curve is closed but not smooth at the period: {what} differs by "
            f"{np.max(diff[k, i]):.3g} between t = {t0:.6g} and t + period = {t1:.6g} (relative "
            f"{gap[k]:.2g}, tolerance {PERIOD_TOLERANCE:g}), so it is not {P:.12g}-periodic; "
            f"expected components whose derivatives up to order 2 are {P:.12g}-periodic in t "
            "too (no corner where the curve closes)",
            self.where,
        )


def _derivs_source(exprs: list[sp.Expr], kmax: int) -> str:
    """Module text of a ``derivs`` callback for expression curves (DERIVS_SIG).

    Two common-subexpression-eliminated blocks: orders 0..2 (projection) and 0..kmax.
    """
    printer = code_printer()

    def block(order: int, indent: str) -> list[str]:
        items = []
        for k in range(order + 1):
            for c, e in enumerate(exprs):
                items.append(((k, c), sp.diff(e, _T, k) if k else e))
        subs, reduced = sp.cse([e for _, e in items], symbols=sp.numbered_symbols("w"))
        lines = [f"{indent}{printer.doprint(sym)} = {printer.doprint(val)}" for sym, val in subs]
        for ((k, c), _), e in zip(items, reduced, strict=True):
            guard = f"if nrows > {k}: " if k else ""
            value = printer.doprint(sp.Float(e) if e.is_number else e)
            lines.append(f"{indent}{guard}out[{k}, {c}] = {value}")
        return lines

    body = ["    out = carray(outp, (nrows, p))", "    if nrows <= 3:"]
    body += block(2, "        ")
    body += ["    else:", *block(kmax, "        ")]
    return "\n".join(
        [
            "import math",
            "from numba import carray, cfunc",
            "from syncpath.kernel_types import DERIVS_SIG",
            "",
            "",
            '@cfunc(DERIVS_SIG, error_model="numpy", cache=CACHE)',
            "def derivs(t, outp, nrows, p):",
            *body,
            "",
        ]
    )
