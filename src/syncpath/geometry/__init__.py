"""Closed-path geometry: curves, arc length, projection, frames, implicit forms, checks.

Imports are lazy: ``syncpath.geometry.expressions`` (the safe parser the scenario schema
validates expressions with) loads with sympy alone, without numba or scipy, so that an
invalid expression is reported in a fraction of a second.
"""

from __future__ import annotations

from ..lazy_exports import lazy_exports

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

__getattr__ = lazy_exports(__name__, _LAZY)
