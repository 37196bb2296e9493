"""The thesis's own numbers and statements, typed in from the thesis, for comparison.

Nothing here is computed: these are the values printed in the thesis, kept apart from
everything ``syncpath reproduce`` computes so that the two can be put side by side. Every
entry says where in the thesis it is printed (:data:`WHERE`, :attr:`Quote.where`); the
report's *thesis* columns hold only these values, the statements of :data:`CLAIMS`, or
"not stated".

* Tables 5.1 and 5.2 (section 5.2): 2% settling times and steady-state errors of the
  path error and of the orientation error of the dynamic unicycle on the unit circle, under
  the regular-chart law (5.1) (column ``v_u``) and the singular-chart law (5.2) (column
  ``u0``), for five initial conditions ``x(0) = (x1, x2, x3, x4)``.
* The curve lengths stated in section 6.2.2 (``L_u``, ``L_r`` of the linear and of the
  nonlinear constraint). Section 6.2.1 states no length.
* The set-up of section 5.2 and of Figure 5.6, the singular band of section 6.2.2 and the
  limacons of Figure 4.2.
* Statements of chapters 4-6 that the report compares with (:data:`CLAIMS`), transcribed
  from the copy's LaTeX into the report's plain-text notation (``e_{1}`` as ``e1``,
  ``xi_{1}^{u}`` as ``xi1``), otherwise word for word.
"""

from __future__ import annotations

import math
from typing import NamedTuple

__all__ = [
    "CLAIMS",
    "FIGURE_4_2",
    "FIGURE_5_1_INITIAL_STATE",
    "FIGURE_5_6",
    "INITIAL_CONDITIONS",
    "SECTION_5_2",
    "SINGULAR_BAND",
    "STATED_LENGTHS",
    "TABLE_5_1",
    "TABLE_5_2",
    "WHERE",
    "Quote",
    "StatedLength",
    "TableRow",
    "cell",
    "table_range",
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

#: The singular band delta (m/s) of section 6.2.2: "singularity boundary delta = 0.01"
#: (Figures 6.4, 6.5) and "M_0 = {x in R^4 : |x4| <= 0.01}" (Figures 6.7, 6.8).
SINGULAR_BAND = 0.01

#: The limacons of Example 4.2.1 and Figure 4.2, sigma(l) = ((a0 + a cos l) cos l,
#: (b0 + b cos l) sin l, (c0 + c cos l) cos l). The copy interleaves the two sub-captions;
#: de-interleaved, (a) has a = b = c = 0.15 and a0 = b0 = c0 = 0.2, (b) a = 0.05, b = 0.05,
#: c = 0.1, a0 = 0.2, b0 = 0.2 and c0 = 0.25.
FIGURE_4_2: dict[str, dict[str, float]] = {
    "a": {"a": 0.15, "b": 0.15, "c": 0.15, "a0": 0.2, "b0": 0.2, "c0": 0.2},
    "b": {"a": 0.05, "b": 0.05, "c": 0.1, "a0": 0.2, "b0": 0.2, "c0": 0.25},
}

#: Where each constant of this module is printed in the thesis.
WHERE: dict[str, str] = {
    "TABLE_5_1": "section 5.2, Table 5.1",
    "TABLE_5_2": "section 5.2, Table 5.2",
    "INITIAL_CONDITIONS": "section 5.2, Tables 5.1 and 5.2, column 'Initial condition'",
    "FIGURE_5_1_INITIAL_STATE": "section 5.2, text before Figure 5.1",
    "SECTION_5_2": "section 5.2: s_u(y_u), v_u^par = -(eta_2^u - 0.2), a = 1, b = sqrt 2, "
                   "K_u^1 = K_u^2 = -1",
    "FIGURE_5_6": "section 5.3.3, text around Figure 5.6 (alpha = 1/3, L_r = 4)",
    "STATED_LENGTHS": "section 6.2.2, 'Linear' and 'Nonlinear position synchronization "
                      "constraint'",
    "SINGULAR_BAND": "section 6.2.2, before Figure 6.5 and before Figure 6.7",
    "FIGURE_4_2": "section 4.2, Example 4.2.1 and the caption of Figure 4.2",
}


class Quote(NamedTuple):
    """A statement of the thesis.

    Attributes
    ----------
    text : str
        As printed, in the report's plain-text notation.
    where : str
        Section, figure or table.
    """

    text: str
    where: str


#: The thesis's statements that the report's *thesis* columns quote.
CLAIMS: dict[str, Quote] = {
    "5.2_conclusion": Quote(
        "The path error and orientation error under control law (5.1) converge to zero in "
        "less time", "5.2, about Figure 5.1"),
    "switching_rule": Quote(
        "M0 := {x in R^4 : |x4| <= delta} and M := {x in R^4 : |x4| > delta}. In region M, "
        "we can apply the control law (2.7)", "2.2.1"),
    "5.6_dots": Quote(
        "the three solid dots represent three identical states (+-4, 0) and (0, 0) which "
        "are all the local stable equilibrium", "5.3.3, Figure 5.6"),
    "5.6_nL": Quote(
        "has locally stable equilibrium at (n L_r, 0), n in Z", "5.3.3, Figure 5.6"),
    "6.2_follow": Quote(
        "The unicycle and the manipulator are following their curves in Figure 6.2(a) and "
        "6.2(b)", "6.2.1"),
    "6.2_ev": Quote("converging to 0 in Figure 6.2(d)", "6.2.1"),
    "6.2_speeds": Quote("the velocities approach to same but varying", "6.2.1"),
    "6.3_follow": Quote(
        "the unicycle and robotic manipulator get on and follow their desired paths",
        "6.2.2, Figure 6.3(a), (b)"),
    "6.3_e1": Quote("the synchronization error converging to 0 in Figure 6.3(c)", "6.2.2"),
    "6.3_jumps": Quote(
        "The jumps of e1 in Figure 6.3(c) coincide with robots passing through their "
        "starting points", "6.2.2"),
    "6.4_invariant": Quote("xi1 and xi2 remain 0 under the control law (2.9)",
                           "6.2.2, Figure 6.4"),
    "6.5_e1": Quote("the convergence of the synchronization error to zero",
                    "6.2.2, Figure 6.5"),
    "6.5_paths": Quote("the systems synchronize without ever leaving their respective paths",
                       "6.2.2, Figures 6.4, 6.5"),
    "6.5_continuous": Quote(
        "The synchronization error e1 is continuous under the switching scheme",
        "captions of Figures 6.5 and 6.8"),
    "6.6_f": Quote("f: R mod L_u -> R mod L_r", "6.2.2, nonlinear constraint"),
    "6.6_e1": Quote("The synchronization error converging to 0 in Figure 6.6(c)", "6.2.2"),
    "6.6_jumps": Quote(
        "The jumps of e1 in Figure 6.6(c) coincide with the eta1 states passing through the "
        "starting points", "6.2.2"),
    "6.7_paths": Quote(
        "the system remain on their path following manifolds synchronizing their positions "
        "when the switching occurs", "6.2.2, Figures 6.7, 6.8"),
    "assumption_3": Quote("The curve sigma_r: R -> R^p is a Frenet curve",
                          "4.2, Assumption 3"),
}


def cell(key: str) -> str:
    """A *thesis* table cell quoting ``CLAIMS[key]``: the statement and where it is."""
    q = CLAIMS[key]
    return f'"{q.text}" ({q.where})'


def table_range(rows: tuple[TableRow, ...], field: str, fmt: str = "{:.2f}") -> str:
    """The range of a column of Table 5.1 or 5.2 as printed, e.g. ``"8.42-9.05"``
    (``"1.85e-05 to 1.88e-05"`` in scientific notation)."""
    vals = [getattr(r, field) for r in rows]
    lo, hi = min(vals), max(vals)
    sep = " to " if "e" in fmt else "-"  # "-" would read as a sign in 1.85e-05-1.88e-05
    return fmt.format(lo) + ("" if lo == hi else sep + fmt.format(hi))

