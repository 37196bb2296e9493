"""Closed-path geometry: curves, arc length, projection, frames, implicit forms, checks."""

from .curve_base import Curve, PathJet
from .curves import curve
from .ellipse import Circle, Ellipse
from .expression_curve import ExpressionCurve
from .expressions import ExpressionError, parse_expression
from .waypoint_curve import WaypointCurve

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
