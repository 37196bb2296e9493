"""What could produce the thesis's settling times of Tables 5.1 and 5.2: a search.

Under (5.1) the transversal loop of the stated design is exactly linear, so the exact 2%
settling times are 8.08 s (four starts) and 7.62 s (one), where the thesis reports
8.42-9.05 s. This module recomputes the five rows of the tables under candidate
explanations, each a change of *how* the thesis may have simulated or measured, not of the
design: the thesis's own tangential row, other bands, other signals, coarse output
sampling, a sampled controller and a loose variable-step solver.

It uses its own model of the experiment, independent of the simulator: the dynamic
unicycle (2.1) on the unit circle with the thesis's coordinates ``xi1 = s(y) = |y|^2 - 1``,
``xi2 = L_f s = 2 x4 <y, e>`` and ``eta1 = atan2(y2, y1)`` (the arc length of the unit
circle), the tangential law ``v_par = -(eta2 - 0.2)`` and (5.1) with ``K1 = K2 = -1``. The
tangential row of the decoupling matrix is either exact (``eta2 = x4 <T, e> / |y|``, as
syncpath) or the thesis's on-curve one (``eta2 = x4 <T, e>``, (6.2), erratum 1). The xi row
is exact either way, so both give ``xi1'' = -xi1' - xi1`` exactly; this is what
:func:`candidates` shows first.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .common import BAND
from .metrics import analytic_settling_time, linear_solution, settling_time

__all__ = [
    "HORIZON",
    "SOLVER_MAX_STEP",
    "candidates",
    "closed_loop",
    "first_sample_settling",
    "transversal_errors",
    "zoh_run",
]

#: Horizon (s) of every run of the search (not shortened in a quick run: it is cheap, and
#: the settling times are near 9 s).
HORIZON = 40.0
#: Output spacing (s) of the tightly integrated runs.
OUTPUT_DT = 0.01
#: The loose solver's step cap (s): with it the steady-state xi1 is of the thesis's size.
SOLVER_MAX_STEP = 0.8
#: Period (s) of the sampled-controller candidate.
ZOH_PERIOD = 0.1
#: Spacing (s) of the coarse-output candidate.
COARSE_OUTPUT = 0.5

_K1 = -1.0
_K2 = -1.0
_SPEED = 0.2


def closed_loop(row: str = "thesis") -> Callable[[float, np.ndarray], list[float]]:
    """The right-hand side ``f(t, x)`` of the unicycle on the unit circle under (5.1).

    Parameters
    ----------
    row : {"thesis", "exact"}
        The tangential row of the decoupling matrix: the thesis's on-curve
        ``eta2 = x4 sin(x3 - lam)`` or the exact ``eta2 = x4 sin(x3 - lam) / |y|``.

    Returns
    -------
    callable
        ``f(t, x) -> [x1', x2', x3', x4']`` for ``x = (x1, x2, x3, x4)`` (m, m, rad, m/s).
    """
    if row not in ("thesis", "exact"):
        raise ValueError(f"expected row 'thesis' or 'exact', got {row!r}")
    exact = row == "exact"

    def f(t: float, x: np.ndarray) -> list[float]:
        u1, u2 = control(x, exact)
        return [x[3] * math.cos(x[2]), x[3] * math.sin(x[2]), u2, u1]

    return f


def control(x: Sequence[float], exact: bool) -> tuple[float, float]:
    """The inputs ``(u1, u2)`` (m/s^2, rad/s) of (5.1) and the tangential law at ``x``."""
    x1, x2, x3, x4 = (float(v) for v in x)
    r = math.hypot(x1, x2)
    lam = math.atan2(x2, x1)
    s, c = math.sin(x3 - lam), math.cos(x3 - lam)
    ye = x1 * math.cos(x3) + x2 * math.sin(x3)
    yp = -x1 * math.sin(x3) + x2 * math.cos(x3)
    if exact:
        eta2, a11, a12, b1 = x4 * s / r, s / r, x4 * c / r, -2.0 * x4 * x4 * s * c / (r * r)
    else:
        eta2, a11, a12, b1 = x4 * s, s, x4 * c, -x4 * x4 * c * s
    a21, a22, b2 = 2.0 * ye, 2.0 * x4 * yp, 2.0 * x4 * x4
    xi1, xi2 = x1 * x1 + x2 * x2 - 1.0, 2.0 * x4 * ye
    r1 = -(eta2 - _SPEED) - b1
    r2 = _K1 * xi1 + _K2 * xi2 - b2
    det = a11 * a22 - a12 * a21
    return (r1 * a22 - a12 * r2) / det, (a11 * r2 - a21 * r1) / det


def transversal_errors(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``xi1 = x1^2 + x2^2 - 1`` (m^2) and ``xi1_dot = 2 x4 <y, e>`` (m^2/s) of states (4, n)."""
    x1, x2, x3, x4 = np.asarray(X, dtype=float)
    return x1 * x1 + x2 * x2 - 1.0, 2.0 * x4 * (x1 * np.cos(x3) + x2 * np.sin(x3))


def singular_errors(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The singular chart's ``l = 1 - |y|`` (m) and ``theta_tilde`` (rad) of states (4, n)."""
    x1, x2, x3, _ = np.asarray(X, dtype=float)
    d = x3 - np.arctan2(x2, x1) - 0.5 * np.pi
    return 1.0 - np.hypot(x1, x2), np.arctan2(np.sin(d), np.cos(d))


def _hold(x: np.ndarray, u1: float, u2: float, tau: float) -> np.ndarray:
    """The exact state after ``tau`` s under constant inputs (the unicycle's closed form)."""
    x1, x2, x3, x4 = x
    w = u2
    if abs(w * tau) > 1e-6:
        e0, e1 = complex(math.cos(x3), math.sin(x3)), complex(math.cos(w * tau),
                                                                math.sin(w * tau))
        z = e0 * (((x4 + u1 * tau) * e1 - x4) / (1j * w) + u1 * (e1 - 1.0) / (w * w))
    else:  # series to second order in w tau
        z = complex(math.cos(x3), math.sin(x3)) * (
            x4 * tau + 0.5 * u1 * tau**2
            + 1j * w * (0.5 * x4 * tau**2 + u1 * tau**3 / 3.0)
            - 0.5 * w * w * (x4 * tau**3 / 3.0 + 0.25 * u1 * tau**4))
    return np.array([x1 + z.real, x2 + z.imag, x3 + w * tau, x4 + u1 * tau])


def zoh_run(x0: Sequence[float], period: float, t_final: float, *, row: str = "thesis",
            dt_out: float = OUTPUT_DT) -> tuple[np.ndarray, np.ndarray]:
    """(5.1) evaluated every ``period`` s and held, propagated exactly in between.

    Returns
    -------
    t : ndarray, shape (n,)
        Output times (s), every ``dt_out``.
    X : ndarray, shape (4, n)
        States.
    """
    sub = round(period / dt_out)
    if sub < 1 or abs(sub * dt_out - period) > 1e-12:
        raise ValueError("expected period to be a multiple of dt_out")
    n = round(t_final / period)
    x = np.asarray(x0, dtype=float)
    out = [x]
    for _ in range(n):
        u1, u2 = control(x, row == "exact")
        for j in range(1, sub + 1):
            out.append(_hold(x, u1, u2, j * dt_out))
        x = out[-1]
    return np.arange(n * sub + 1) * dt_out, np.array(out).T


def first_sample_settling(t: np.ndarray, signal: np.ndarray,
                          band: float = BAND) -> float | None:
    """The settling time read off samples without interpolation: the first sample after the
    last one whose magnitude exceeds ``band`` times the largest sampled magnitude (s)."""
    a = np.abs(np.asarray(signal, dtype=float))
    above = np.flatnonzero(a > band * float(np.max(a)))
    if above.size == 0 or above[-1] == a.size - 1:
        return None
    return float(t[above[-1] + 1])


def _tight(x0: Sequence[float], row: str) -> tuple[np.ndarray, np.ndarray]:
    from scipy.integrate import solve_ivp

    t = np.linspace(0.0, HORIZON, round(HORIZON / OUTPUT_DT) + 1)
    sol = solve_ivp(closed_loop(row), (0.0, HORIZON), list(x0), method="DOP853",
                    rtol=1e-11, atol=1e-13, t_eval=t)
    return sol.t, sol.y


def _loose(x0: Sequence[float], max_step: float = SOLVER_MAX_STEP
           ) -> tuple[np.ndarray, np.ndarray]:
    from scipy.integrate import solve_ivp

    sol = solve_ivp(closed_loop("thesis"), (0.0, HORIZON), list(x0), method="RK45",
                    rtol=1e-3, atol=1e-6, max_step=max_step)
    return sol.t, sol.y


def candidates(starts: Sequence[Sequence[float]]) -> dict[str, Any]:
    """The settling times of Tables 5.1 and 5.2 for ``starts`` under each candidate.

    Parameters
    ----------
    starts : sequence of (x1, x2, x3, x4)
        The initial conditions (m, m, rad, m/s).

    Returns
    -------
    dict
        ``horizon`` (s) and ``candidates``: a list of ``{"key", "name", "path",
        "orientation", "final_xi1"}`` with, per start, the settling time of the path error
        and of the orientation error (s; None if not settled) and ``xi1`` at the end of the
        horizon (m^2; None where the candidate does not integrate). Also
        ``max_deviation_thesis_row``: the largest ``|xi1 - linear response|`` of the runs
        with the thesis's tangential row (m^2); ``loose_solver_final_xi1_by_step``: the
        loose solver's final ``xi1`` from the first start for step caps 0.5, 0.8 and 1 s.
        The settling times are those of :func:`~.metrics.settling_time` (interpolated
        between samples) except for the coarse-output candidate.
    """
    xi0 = []
    for x0 in starts:
        x1, x2, x3, x4 = (float(v) for v in x0)
        xi0.append((x1 * x1 + x2 * x2 - 1.0,
                    2.0 * x4 * (x1 * math.cos(x3) + x2 * math.sin(x3))))
    rows: list[dict[str, Any]] = []

    def add(key: str, name: str, path: list, orient: list, final: list | None = None) -> None:
        rows.append({"key": key, "name": name, "path": path, "orientation": orient,
                     "final_xi1": final if final is not None else [None] * len(path)})

    # exact response: what syncpath simulates
    add("exact", "syncpath: exact linearization (analytic response)",
        [analytic_settling_time(_K1, _K2, a, b) for a, b in xi0],
        [analytic_settling_time(_K1, _K2, a, b, derivative=True) for a, b in xi0],
        [float(linear_solution(_K1, _K2, a, b)(HORIZON)) for a, b in xi0])
    # the thesis's on-curve tangential row, integrated tightly
    tight = [_tight(x0, "thesis") for x0 in starts]
    dev = 0.0
    path, orient, final = [], [], []
    for (t, X), (a, b) in zip(tight, xi0, strict=True):
        e1, e2 = transversal_errors(X)
        dev = max(dev, float(np.max(np.abs(e1 - linear_solution(_K1, _K2, a, b)(t)))))
        path.append(settling_time(t, e1))
        orient.append(settling_time(t, e2))
        final.append(float(e1[-1]))
    add("thesis_row", "the thesis's on-curve tangential row (6.2), integrated to rtol 1e-11",
        path, orient, final)
    sing = [singular_errors(X) for _, X in tight]
    add("singular_signals", "the signals of (5.2), l and theta_tilde, for xi1 and xi1_dot",
        [settling_time(t, lt[0]) for (t, _), lt in zip(tight, sing, strict=True)],
        [settling_time(t, lt[1]) for (t, _), lt in zip(tight, sing, strict=True)])
    for band in (0.01, 0.05):
        add(f"band_{band:g}", f"a {100 * band:g}% band instead of 2% (exact response)",
            [analytic_settling_time(_K1, _K2, a, b, band=band) for a, b in xi0],
            [analytic_settling_time(_K1, _K2, a, b, band=band, derivative=True)
             for a, b in xi0])
    tc = np.linspace(0.0, HORIZON, round(HORIZON / COARSE_OUTPUT) + 1)
    add("coarse_output", f"output every {COARSE_OUTPUT:g} s, read at the first sample in the "
                         "band (exact response)",
        [first_sample_settling(tc, linear_solution(_K1, _K2, a, b)(tc)) for a, b in xi0],
        [first_sample_settling(tc, linear_solution(_K1, _K2, b, _K1 * a + _K2 * b)(tc))
         for a, b in xi0])
    path, orient, final = [], [], []
    for x0 in starts:
        t, X = zoh_run(x0, ZOH_PERIOD, HORIZON)
        e1, e2 = transversal_errors(X)
        path.append(settling_time(t, e1))
        orient.append(settling_time(t, e2))
        final.append(float(e1[-1]))
    add("zoh", f"(5.1) sampled every {ZOH_PERIOD:g} s and held", path, orient, final)
    loose = [_loose(x0) for x0 in starts]
    solver = ("a Dormand-Prince 5(4) solver (scipy RK45) at rtol 1e-3, atol 1e-6, steps up to "
              f"{SOLVER_MAX_STEP:g} s")
    for band in (BAND, 0.01):
        errs = [transversal_errors(X) for _, X in loose]
        add("loose_solver" if band == BAND else "loose_solver_band_0.01",
            solver + ("" if band == BAND else f", and a {100 * band:g}% band"),
            [settling_time(t, e[0], band) for (t, _), e in zip(loose, errs, strict=True)],
            [settling_time(t, e[1], band) for (t, _), e in zip(loose, errs, strict=True)],
            [float(e[0][-1]) for e in errs])
    # the steady-state xi1 of the loose solver grows with its step cap (first start)
    by_step = []
    for cap in (0.5, SOLVER_MAX_STEP, 1.0):
        _, X = _loose(starts[0], cap)
        by_step.append({"max_step": cap, "final_xi1": float(transversal_errors(X)[0][-1])})
    return {"horizon": HORIZON, "candidates": rows, "max_deviation_thesis_row": dev,
            "loose_solver_final_xi1_by_step": by_step}
