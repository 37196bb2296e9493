"""Ellipses and circles: curves in closed form, with their geometric checks in closed form."""

from __future__ import annotations

import inspect
import math
from collections.abc import Sequence
from functools import cached_property
from typing import Any

import numpy as np

from . import curve_record as _rec
from .curve_base import _NO_BREAKS, _NO_COEFS, TWO_PI, Curve

__all__ = ["Circle", "Ellipse"]


class Ellipse(Curve):
    """Axis-aligned ellipse ``c + (a cos lam, b sin lam)``, counter-clockwise, period 2 pi."""

    def __init__(
        self,
        a: float,
        b: float,
        center: Sequence[float] = (0.0, 0.0),
        *,
        spec: dict[str, Any] | None = None,
        where: str = "curve",
    ) -> None:
        self.where = where
        self.a, self.b = float(a), float(b)
        self.center = np.asarray(center, dtype=float)
        self.p = 2
        self.period = TWO_PI
        self.kmax = 8
        self.spec = spec or {
            "type": "ellipse",
            "a": self.a,
            "b": self.b,
            "center": self.center.tolist(),
        }
        self._kind = 0
        self._fn = _rec.no_derivs
        self._prm = np.array([self.a, self.b, float(self.center[0]), float(self.center[1])])
        self._breaks, self._coefs = _NO_BREAKS, _NO_COEFS
        self._finish()

    def check(self, **kwargs: Any):
        """The geometric checks in closed form (no sampling; ``n_samples`` forces sampling).

        An ellipse with a, b > 0 is closed, regular, simple and planar. With ``a >= b`` its
        speed ``|sigma'|`` is smallest (b) at lam = 0 and its curvature largest (a / b^2)
        at lam = 0 too; its reach is its smallest radius of curvature ``b^2 / a``: the
        medial axis is the segment between the centres of curvature of the two vertices
        on the major axis, so no bottleneck is shorter. With ``a < b`` the roles swap at
        lam = pi / 2.
        """
        from .checks import CurveReport, _fmt, check_curve

        unknown = sorted(set(kwargs) - set(inspect.signature(check_curve).parameters) - {"c"})
        if unknown:  # as check_curve itself says for any other curve
            raise TypeError(f"check() got an unexpected keyword argument {unknown[0]!r}")
        if kwargs.get("n_samples") is not None:
            return super().check(**kwargs)

        lo, hi = min(self.a, self.b), max(self.a, self.b)
        at = 0.0 if self.a >= self.b else 0.5 * math.pi
        return CurveReport(closed=True, regular=True, min_speed=lo, min_speed_at=at,
                           simple=True, crossings=[], frenet=None, frenet_fail_at=[],
                           max_curvature=hi / lo**2, reach=lo**2 / hi,
                           reach_reason=f"curvature at lam={_fmt(at)}", messages=[],
                           length=self.length, n_samples=0)


class Circle(Ellipse):
    """Circle ``c + R (cos lam, sin lam)``, counter-clockwise, period 2 pi."""

    def __init__(
        self,
        radius: float,
        center: Sequence[float] = (0.0, 0.0),
        *,
        spec: dict[str, Any] | None = None,
        where: str = "curve",
    ) -> None:
        self.radius = float(radius)
        spec = spec or {
            "type": "circle",
            "radius": self.radius,
            "center": [float(c) for c in center],
        }
        super().__init__(radius, radius, center, spec=spec, where=where)

    @cached_property
    def _arc_table(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The arc-length table in closed form, p(lam) = R lam (the kernels use that form
        itself; the table serves the record's length and any caller of the table)."""
        m = 16
        lam = np.arange(m + 1) * (TWO_PI / m)
        cum = self.radius * lam
        cum[-1] = self.radius * TWO_PI
        self.arc_table_error = 0.0
        return cum, np.full(m + 1, self.radius), np.zeros(m + 1)
