"""Building closed curves in R^p from specification dicts: the factory :func:`curve`.

Build one with :func:`curve` from a specification dict (the same dicts as in scenario
files, see ``docs/curves.md``): a circle or an ellipse (:mod:`.ellipse`), an expression
curve (:mod:`.expression_curve`) or a periodic spline through waypoints
(:mod:`.waypoint_curve`), all subclasses of :class:`~.curve_base.Curve`. The curve types
are re-exported here.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import SpecError
from ..plain_data import plain
from .curve_base import TWO_PI, Curve
from .ellipse import Circle, Ellipse
from .expression_curve import ExpressionCurve
from .waypoint_curve import WaypointCurve

__all__ = [
    "Circle",
    "Curve",
    "Ellipse",
    "ExpressionCurve",
    "WaypointCurve",
    "curve",
]


# --------------------------------------------------------------------------- helpers


def _number(
    spec: Mapping[str, Any],
    key: str,
    where: str,
    *,
    positive: bool = False,
    default: float | None = None,
) -> float:
    if key not in spec:
        if default is not None:
            return float(default)
        raise SpecError(f"missing required key {key!r}", f"{where}")
    v = spec[key]
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise SpecError(f"expected a number, got {v!r:.60}", f"{where}.{key}")
    try:
        v = float(v)
    except OverflowError:
        v = math.inf
    if not math.isfinite(v):
        raise SpecError(f"expected a finite number, got {v!r}", f"{where}.{key}")
    if positive and v <= 0.0:
        raise SpecError(f"expected a positive number, got {v!r}", f"{where}.{key}")
    return v


#: Range of the radius and semi-axes of circles and ellipses (m): from a nanometre to
#: beyond any workspace (their curvature, length and reach stay far from over- and
#: underflow).
SIZE_RANGE = (1e-9, 1e15)


def _size(spec: Mapping[str, Any], key: str, where: str) -> float:
    v = _number(spec, key, where, positive=True)
    lo, hi = SIZE_RANGE
    if not lo <= v <= hi:
        raise SpecError(f"expected a size in [{lo:g}, {hi:g}] m, got {v!r}", f"{where}.{key}")
    return v


def _vector(
    spec: Mapping[str, Any], key: str, where: str, n: int, default: Sequence[float] | None = None
) -> np.ndarray:
    if key not in spec:
        if default is None:
            raise SpecError(f"missing required key {key!r}", where)
        return np.asarray(default, dtype=float)
    v = spec[key]
    if not isinstance(v, list | tuple) or len(v) != n:
        raise SpecError(f"expected a list of {n} numbers, got {v!r}", f"{where}.{key}")
    out = []
    for i, x in enumerate(v):
        ok = not isinstance(x, bool) and isinstance(x, numbers.Real)
        try:
            ok = ok and math.isfinite(float(x))
        except OverflowError:
            ok = False
        if not ok:
            raise SpecError(f"expected a finite number at index {i}, got {x!r:.60}",
                            f"{where}.{key}")
        out.append(float(x))
    return np.asarray(out)


def _check_keys(spec: Mapping[str, Any], allowed: set[str], where: str) -> None:
    unknown = sorted(set(spec) - allowed)
    if unknown:
        raise SpecError(
            f"unknown key {unknown[0]!r}; expected one of {', '.join(sorted(allowed))}", where
        )


# --------------------------------------------------------------------------- factory

_TYPES = ("circle", "ellipse", "expression", "waypoints")


def curve(spec: Mapping[str, Any] | Curve, *, where: str = "curve") -> Curve:
    """Build a curve from a specification dict.

    Parameters
    ----------
    spec : mapping
        One of ``{"type": "circle", "radius": R, "center": [cx, cy]}``,
        ``{"type": "ellipse", "a": A, "b": B, "center": [cx, cy]}``,
        ``{"type": "expression", "components": [...], "period": P}``,
        ``{"type": "waypoints", "points": [[x, y(, z)], ...]}``; planar curves may add
        ``"implicit": "F(x, y)"``. A :class:`Curve` is returned as is.
    where : str
        Dotted name of the setting, used in error messages.

    Returns
    -------
    Curve

    Raises
    ------
    SpecError
        For unknown types or keys, missing keys, values of the wrong type or range.
    CurveError
        If the curve is not closed (expression curves).
    """
    if isinstance(spec, Curve):
        return spec
    if not isinstance(spec, Mapping):
        raise SpecError(f"expected a table with a 'type' key, got {spec!r}", where)
    spec = plain(spec)  # numpy arrays and scalars of a dict built in Python
    kind = spec.get("type")
    if kind is None:
        raise SpecError(f"missing required key 'type' (one of {', '.join(_TYPES)})", where)
    if kind not in _TYPES:
        raise SpecError(
            f"unknown curve type {kind!r}; expected one of {', '.join(_TYPES)}", f"{where}.type"
        )
    imp = {"implicit"}
    sp_ = dict(spec)
    if "implicit" in sp_ and not isinstance(sp_["implicit"], str):
        raise SpecError(
            f"expected an expression string in x and y, got {sp_['implicit']!r}",
            f"{where}.implicit",
        )
    if kind == "circle":
        _check_keys(spec, {"type", "radius", "center"} | imp, where)
        c: Curve = Circle(
            _size(spec, "radius", where),
            _vector(spec, "center", where, 2, (0.0, 0.0)),
            spec=sp_,
            where=where,
        )
    elif kind == "ellipse":
        _check_keys(spec, {"type", "a", "b", "center"} | imp, where)
        c = Ellipse(
            _size(spec, "a", where),
            _size(spec, "b", where),
            _vector(spec, "center", where, 2, (0.0, 0.0)),
            spec=sp_,
            where=where,
        )
    elif kind == "expression":
        _check_keys(spec, {"type", "components", "period"} | imp, where)
        if "components" not in spec:
            raise SpecError("missing required key 'components'", where)
        c = ExpressionCurve(
            spec["components"],
            _number(spec, "period", where, positive=True, default=TWO_PI),
            spec=sp_,
            where=where,
        )
    else:
        _check_keys(spec, {"type", "points"} | imp, where)
        if "points" not in spec:
            raise SpecError("missing required key 'points'", where)
        c = WaypointCurve(spec["points"], spec=sp_, where=where)
    return c
