"""The thesis's own numbers, typed in from the thesis (``spec/thesis.md``), for comparison.

Nothing here is computed: these are the values printed in the thesis, kept apart from
everything ``syncpath reproduce`` computes so that the two can be put side by side.

* Tables 5.1 and 5.2 (section 5.2): 2% settling times and steady-state errors of the
  path error and of the orientation error of the dynamic unicycle on the unit circle, under
  the regular-chart law (5.1) (column ``v_u``) and the singular-chart law (5.2) (column
  ``u0``), for five initial conditions ``x(0) = (x1, x2, x3, x4)``.
* The curve lengths stated in section 6.2.2 (``L_u``, ``L_r`` of the linear and of the
  nonlinear constraint). Section 6.2.1 states no length.
* The set-up of section 5.2 and of Figure 5.6.
"""

from __future__ import annotations

import math
from typing import NamedTuple

__all__ = [
    "FIGURE_5_1_INITIAL_STATE",
    "FIGURE_5_6",
    "INITIAL_CONDITIONS",
    "SECTION_5_2",
    "STATED_LENGTHS",
    "TABLE_5_1",
    "TABLE_5_2",
    "StatedLength",
    "TableRow",
]


class TableRow(NamedTuple):
    """One row of Table 5.1 or 5.2.

    Attributes
    ----------
    initial_condition : str
        As printed, ``"(1.1, 0, pi/2, 0.1)"``.
    x0 : tuple of float
        The same, as numbers: position (m), heading (rad), speed (m/s).
    settling_regular, settling_singular : float
        2% settling time (s) under (5.1) and under (5.2).
    steady_regular, steady_singular : float
        Steady-state error under (5.1) and under (5.2) (units of the error concerned).
    """

    initial_condition: str
    x0: tuple[float, float, float, float]
    settling_regular: float
    settling_singular: float
    steady_regular: float
    steady_singular: float


_PI = math.pi

#: The five initial conditions of Tables 5.1 and 5.2, as printed and as numbers.
INITIAL_CONDITIONS: tuple[tuple[str, tuple[float, float, float, float]], ...] = (
    ("(1.1, 0, pi/2, 0.1)", (1.1, 0.0, _PI / 2, 0.1)),
    ("(0.8, 0, pi/4, 0.2)", (0.8, 0.0, _PI / 4, 0.2)),
    ("(0, 1.2, pi, 0.2)", (0.0, 1.2, _PI, 0.2)),
    ("(-1.2, 0, -pi/2, 0.1)", (-1.2, 0.0, -_PI / 2, 0.1)),
    ("(0, -0.9, 0, 0.1)", (0.0, -0.9, 0.0, 0.1)),
)

#: Table 5.1: "Simulation results of path error under different path following control laws".
TABLE_5_1: tuple[TableRow, ...] = (
    TableRow(*INITIAL_CONDITIONS[0], 8.79, 19.12, 1.87e-5, -1.94e-4),
    TableRow(*INITIAL_CONDITIONS[1], 8.42, 15.19, 1.85e-5, -2.06e-4),
    TableRow(*INITIAL_CONDITIONS[2], 8.80, 18.20, 1.86e-5, -3.12e-4),
    TableRow(*INITIAL_CONDITIONS[3], 8.85, 17.43, 1.88e-5, -3.87e-4),
    TableRow(*INITIAL_CONDITIONS[4], 9.05, 21.49, 1.87e-5, -3.24e-4),
)

#: Table 5.2: "Simulation results of orientation error under different path following
#: control laws".
TABLE_5_2: tuple[TableRow, ...] = (
    TableRow(*INITIAL_CONDITIONS[0], 7.87, 20.66, -2.66e-6, 8.02e-5),
    TableRow(*INITIAL_CONDITIONS[1], 9.18, 16.39, -2.39e-6, 8.54e-5),
    TableRow(*INITIAL_CONDITIONS[2], 9.95, 19.18, -2.78e-6, 1.29e-5),
    TableRow(*INITIAL_CONDITIONS[3], 10.01, 18.36, -2.89e-6, 1.60e-5),
    TableRow(*INITIAL_CONDITIONS[4], 10.13, 23.60, -1.73e-6, -1.34e-5),
)

#: The start of Figures 5.1-5.3 ("the unicycle is initialized at x(0) = (1.2, 0, pi/4, 0.1)").
FIGURE_5_1_INITIAL_STATE: tuple[float, float, float, float] = (1.2, 0.0, _PI / 4, 0.1)

#: The set-up of section 5.2.
SECTION_5_2: dict[str, object] = {
    "curve": "unit circle sigma(lam) = (cos lam, sin lam), s(y) = y1^2 + y2^2 - 1",
    "K1": -1.0,  # K_u^1 of (5.1)
    "K2": -1.0,  # K_u^2 of (5.1)
    "a": 1.0,  # of (5.2)
    "b": math.sqrt(2.0),  # of (5.2)
    "speed": 0.2,  # v_par = -(eta_2 - 0.2)
    "speed_gain": 1.0,
}

#: Figure 5.6: the rotational double integrator (5.11) under (5.13).
FIGURE_5_6: dict[str, object] = {
    "alpha": 1.0 / 3.0,
    "L": 4.0,
    "equilibria": ((-4.0, 0.0), (0.0, 0.0), (4.0, 0.0)),
}


class StatedLength(NamedTuple):
    """A curve length stated in the thesis.

    Attributes
    ----------
    experiment : str
        Where it is stated.
    symbol : str
        ``"L_u"`` (vehicle) or ``"L_r"`` (arm).
    value : float
        The value as printed (m).
    curve_printed_with : str
        The curve printed next to it.
    """

    experiment: str
    symbol: str
    value: float
    curve_printed_with: str


#: The four lengths stated in section 6.2.2 (section 6.2.1 states none).
STATED_LENGTHS: tuple[StatedLength, ...] = (
    StatedLength("6.2.2 linear constraint", "L_u", 2.1010,
                 "(0.2 + 0.3 cos l)(cos l, sin l)"),
    StatedLength("6.2.2 linear constraint", "L_r", 1.6891,
                 "((0.2 + 0.05 c) c, (0.2 + 0.05 c) s + 0.6, (0.25 + 0.1 c) c)"),
    StatedLength("6.2.2 nonlinear constraint", "L_u", 2.9065, "(0.6 cos l, 0.3 sin l)"),
    StatedLength("6.2.2 nonlinear constraint", "L_r", 3.1622,
                 "(0.4 cos l, 0.4 sin l, 0.2 cos l + 0.07)"),
)
