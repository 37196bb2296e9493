"""Curve specifications shared by the geometry tests (non-unit, non-symmetric on purpose)."""

from __future__ import annotations

import math

import numpy as np

ELLIPSE = {"type": "ellipse", "a": 0.6, "b": 0.3}
CIRCLE = {"type": "circle", "radius": 0.7, "center": [0.3, -0.2]}
#: non-convex planar expression curve (a rounded trefoil), centre offset
TREFOIL = {
    "type": "expression",
    "components": ["(1 + 0.3*cos(3*t))*cos(t) + 0.2", "(1 + 0.3*cos(3*t))*sin(t) - 0.1"],
}
#: the thesis's 6.2.2 linear-constraint arm curve
ARM_LIMACON = {
    "type": "expression",
    "components": [
        "(0.2 + 0.05*cos(t))*cos(t)",
        "(0.2 + 0.05*cos(t))*sin(t) + 0.6",
        "(0.25 + 0.1*cos(t))*cos(t)",
    ],
}
#: the thesis's 6.2.1 arm ellipse
ARM_ELLIPSE = {
    "type": "expression",
    "components": ["0.6*cos(t)", "0.3*sin(t)", "0.3*cos(t) + 0.07"],
}
#: the thesis's 6.2.2 nonlinear-constraint arm curve
ARM_TILTED = {
    "type": "expression",
    "components": ["0.4*cos(t)", "0.4*sin(t)", "0.2*cos(t) + 0.07"],
}
#: a planar waypoint curve (rounded, non-symmetric pentagon)
WAYPOINTS_2D = {
    "type": "waypoints",
    "points": [[1.0, 0.0], [0.4, 0.9], [-0.6, 0.7], [-0.9, -0.3], [-0.1, -0.8], [0.7, -0.6]],
}
#: a spatial waypoint curve
WAYPOINTS_3D = {
    "type": "waypoints",
    "points": [
        [0.5 * math.cos(a), 0.35 * math.sin(a) + 0.4, 0.3 + 0.08 * math.sin(2 * a + 0.3)]
        for a in np.linspace(0.0, 2.0 * math.pi, 9)[:-1]
    ],
}
#: a curve in R^4 (a torus knot-like Frenet curve)
CURVE_4D = {
    "type": "expression",
    "components": ["cos(t)", "0.8*sin(t)", "0.3*cos(2*t)", "0.25*sin(2*t) + 0.1*sin(t)"],
}
#: the thesis limacon of the linear-constraint vehicle (self-intersecting)
LIMACON = {
    "type": "expression",
    "components": ["(0.2 + 0.3*cos(t))*cos(t)", "(0.2 + 0.3*cos(t))*sin(t)"],
}
#: a spatial waypoint curve inside the 4-DOF arm's workspace, away from its base axis
ARM_WAYPOINTS = {
    "type": "waypoints",
    "points": [
        [0.45 + 0.12 * math.cos(a), 0.15 * math.sin(a) + 0.3, 0.25 + 0.06 * math.sin(2 * a + 0.3)]
        for a in np.linspace(0.0, 2.0 * math.pi, 9)[:-1]
    ],
}
