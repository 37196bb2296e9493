"""Closed-path geometry: curves, arc length, projection, frames, implicit forms, checks."""

from .curves import Circle, Curve, Ellipse, ExpressionCurve, PathJet, WaypointCurve, curve
from .expressions import ExpressionError, parse_expression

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
