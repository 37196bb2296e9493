"""Closed periodic quintic interpolating splines through waypoints (C^4 curves)."""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import CurveError, SpecError
from . import curve_record as _rec
from .curve_base import Curve

__all__ = ["MAX_COORDINATE", "WaypointCurve"]

#: Largest waypoint coordinate (m), far beyond any workspace: the parameter is the
#: cumulative chord length, whose small steps float64 must still resolve next to it.
MAX_COORDINATE = 1e15


class WaypointCurve(Curve):
    """Closed periodic quintic interpolating spline through waypoints.

    The parameter is cumulative chord length (period = closed polygon length). A
    periodic quintic B-spline is C^4: sigma, ..., sigma'''' are continuous, which is what
    the exact jet needs in R^3 (the Frenet frame's second derivative uses sigma'''').
    """

    DEGREE = 5

    def __init__(
        self,
        points: Sequence[Sequence[float]],
        *,
        spec: dict[str, Any] | None = None,
        where: str = "curve",
    ) -> None:
        from scipy.interpolate import PPoly, make_interp_spline

        self.where = where
        if isinstance(points, list | tuple) and not all(
                isinstance(pt, list | tuple) and all(
                    isinstance(x, numbers.Real) and not isinstance(x, bool) for x in pt)
                for pt in points):
            raise SpecError(f"expected a list of points (lists of numbers), got {points!r:.80}",
                            f"{where}.points")
        try:
            P = np.asarray(points, dtype=float)
        except (TypeError, ValueError):
            raise SpecError(
                f"expected a list of points (lists of numbers), got {points!r}", f"{where}.points"
            ) from None
        if P.ndim != 2 or P.shape[1] < 2 or P.shape[0] < 4:
            raise SpecError(
                f"expected at least 4 points of equal dimension >= 2, got shape {P.shape}",
                f"{where}.points",
            )
        if not np.all(np.isfinite(P)):
            raise SpecError("points must be finite numbers", f"{where}.points")
        if np.max(np.abs(P)) > MAX_COORDINATE:
            raise SpecError(f"coordinates must be at most {MAX_COORDINATE:g} m in magnitude, "
                            f"got "
                            f"{np.max(np.abs(P)):.4g}", f"{where}.points")
        if np.linalg.norm(P[0] - P[-1]) == 0.0:
            P = P[:-1]  # closing point given explicitly
            if P.shape[0] < 4:
                raise SpecError(f"expected at least 4 distinct points, got {P.shape[0]} and "
                                "the closing point", f"{where}.points")
        chords = np.linalg.norm(np.diff(np.vstack([P, P[:1]]), axis=0), axis=1)
        if np.min(chords) <= 0.0:
            i = int(np.argmin(chords))
            raise CurveError(
                f"consecutive waypoints {i} and {(i + 1) % len(P)} coincide", f"{where}.points"
            )
        x = np.concatenate([[0.0], np.cumsum(chords)])
        if np.min(np.diff(x)) <= 1e-12 * x[-1]:
            i = int(np.argmin(np.diff(x)))
            raise CurveError(
                f"waypoints {i} and {(i + 1) % len(P)} are {chords[i]:.3g} m apart, too close "
                f"for a curve {x[-1]:.3g} m long (spacings must be above 1e-12 of the "
                "length)", f"{where}.points")
        self.p = P.shape[1]
        self.period = float(x[-1])
        self.kmax = max(3, self.p + 1) + 1
        self.points = P
        self.spec = spec or {"type": "waypoints", "points": P.tolist()}
        Pc = np.vstack([P, P[:1]])
        coefs = []
        for c in range(self.p):
            spl = make_interp_spline(x, Pc[:, c], k=self.DEGREE, bc_type="periodic")
            pp = PPoly.from_spline(spl)
            keep = (pp.x[:-1] >= -1e-12) & (pp.x[:-1] < self.period - 1e-12)
            coefs.append(pp.c[:, keep])
            brk = pp.x[:-1][keep]
        self._breaks = np.ascontiguousarray(np.concatenate([brk, [self.period]]))
        self._coefs = np.ascontiguousarray(np.stack(coefs, axis=-1))  # (deg+1, nseg, p)
        self._kind = 1
        self._fn = _rec.no_derivs
        self._prm = np.zeros(4)
        self._finish()
