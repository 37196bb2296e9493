"""Closed-path geometry: curves, arc length, projection, frames, implicit forms, checks.

Imports are lazy: ``syncpath.geometry.expressions`` (the safe parser the scenario schema
validates expressions with) loads with sympy alone, without numba or scipy, so that an
invalid expression is reported in a fraction of a second.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__all__ = [
    "Circle",
    "Curve",
    "Ellipse",
    "ExpressionCurve",
    "ExpressionError",
    "PathJet",
    "WaypointCurve",
    "curve",
    "parse_expression",
]

_LAZY = {
    "Circle": ".ellipse",
    "Curve": ".curve_base",
    "Ellipse": ".ellipse",
    "ExpressionCurve": ".expression_curve",
    "ExpressionError": ".expressions",
    "PathJet": ".curve_base",
    "WaypointCurve": ".waypoint_curve",
    "curve": ".curves",
    "parse_expression": ".expressions",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
