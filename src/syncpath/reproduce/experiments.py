"""The experiments of thesis chapters 5 and 6, one function each.

Every function takes the output directory (where it writes its figures) and ``quick``
(horizons shortened by :data:`QUICK_FACTOR`, every table row and figure kept) and returns a
JSON-ready dict with the same keys:

``id``, ``key``, ``title``, ``thesis_section``
    What is reproduced.
``summary``
    One paragraph: what was run and what came out.
``scenarios``
    Each simulation: ``label``, ``name``, ``based_on`` (a bundled scenario), ``bundled``
    (run exactly as bundled), ``overrides`` (dotted keys changed) and ``settings`` (the
    full scenario as run).
``design_choices``
    ``choice``, ``value``, ``reason``: everything the thesis does not fix.
``definitions``
    ``term``, ``meaning``: what the reported numbers mean (settling time, steady state).
``results``
    Our numbers (structured).
``thesis``
    The thesis's numbers and claims (from :mod:`.thesis_values` and the text).
``tables``
    ``title``, ``columns``, ``rows`` (strings), ``note``: the comparisons, as shown in the
    report.
``differences``
    ``topic``, ``explanation``: one paragraph per difference from the thesis.
``figures``
    ``file``, ``caption``.
``warnings``
    What the scenario checks reported (self-intersections, non-circle-map constraints).

Nothing is tuned to match the thesis (MATH_NOTES.md 8): the stated design is simulated and
compared.
"""

from __future__ import annotations

import copy
import itertools
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import figures as rf
from . import thesis_values as tv

__all__ = [
    "BAND",
    "EXPERIMENTS",
    "HORIZONS",
    "QUICK_FACTOR",
    "analytic_settling_time",
    "curve_lengths",
    "horizon",
    "linear_constraint",
    "nonlinear_constraint",
    "path_following",
    "phase_portrait",
    "settling_time",
    "steady_state",
    "velocity_sync",
]

#: Horizons of a quick run are the full ones times this factor.
QUICK_FACTOR = 0.1
#: The settling band: 2% (of the peak magnitude, see :func:`settling_time`).
BAND = 0.02
#: Fraction of the horizon over which "max over the tail" is taken.
TAIL_FRACTION = 0.1
#: Full horizons (s).
HORIZONS: dict[str, float] = {
    "5.2": 300.0,  # Tables 5.1, 5.2 and Figure 5.1: the slow mode of (5.2) needs > 100 s
    "5.2-inputs": 60.0,  # window of Figures 5.2 and 5.3
    "5.6": 20.0,  # sampled trajectories over the phase portrait
    "6.2.1": 40.0,  # bundled velocity-sync
    "6.2.2": 60.0,  # bundled linear/nonlinear constraint scenarios
}
#: Sampling rate of the finite-time law in the phase-portrait overlay (Hz), as the simulator.
SAMPLING_RATE = 1000.0
#: Samples of an arm curve for the reachability report (docs/plants.md uses 20001).
REACH_SAMPLES = 20001


def horizon(key: str, quick: bool) -> float:
    """The horizon (s) of an experiment, shortened in a quick run."""
    full = HORIZONS[key]
    return round(full * QUICK_FACTOR, 6) if quick else full


# --------------------------------------------------------------------------- metrics


def settling_time(t: np.ndarray, signal: np.ndarray, band: float = BAND) -> float | None:
    """2% settling time: the last time ``|signal|`` is above ``band`` times its peak.

    The reference is the largest magnitude over the run (``max |signal|``), so that the
    criterion is defined for errors that start at 0 (every orientation error of Table 5.2
    but one). When the peak is the initial value it is the contract's ``settling_time``
    (2% of the initial magnitude). The band crossing is interpolated linearly between
    samples.

    Returns
    -------
    float or None
        None if the signal is identically 0 or still outside the band at the end.
    """
    s = np.abs(np.asarray(signal, dtype=float))
    ref = float(np.max(s)) if s.size else 0.0
    if not (ref > 0.0 and math.isfinite(ref)):
        return None
    thr = band * ref
    above = s > thr
    if above[-1]:
        return None
    idx = np.flatnonzero(above)
    i = int(idx[-1])
    a, b = s[i], s[i + 1]
    frac = (a - thr) / (a - b) if a != b else 0.0
    return float(t[i] + frac * (t[i + 1] - t[i]))


def _settling_initial(t: np.ndarray, signal: np.ndarray) -> float | None:
    from ..sim.metrics import settling_time as contract_settling_time

    return contract_settling_time(np.asarray(t), np.asarray(signal, dtype=float))


def _response(K1: float, K2: float, x0: float, v0: float) -> Callable[[Any], np.ndarray]:
    from ..control.transversal import linear_response

    return lambda t: linear_response(K1, K2, x0, v0, t)


def analytic_settling_time(K1: float, K2: float, x0: float, v0: float, *, band: float = BAND,
                           derivative: bool = False) -> float | None:
    """Exact 2% settling time of ``x'' = K2 x' + K1 x`` from ``(x0, v0)``.

    The same criterion as :func:`settling_time` (the last time ``|x|`` is above ``band``
    times its peak over ``t >= 0``), on the exact solution
    (:func:`syncpath.control.transversal.linear_response`): a dense grid brackets the peak
    and the last band crossing, and Brent's method refines both to 1e-13 s.

    Parameters
    ----------
    K1, K2 : float
        Gains, both negative.
    x0, v0 : float
        Initial value and rate.
    derivative : bool
        Settle ``x'`` instead of ``x``: it solves the same equation from
        ``(v0, K1 x0 + K2 v0)``.

    Returns
    -------
    float or None
        None for the zero solution or an unstable system.
    """
    from scipy.optimize import brentq

    if derivative:
        x0, v0 = v0, K1 * x0 + K2 * v0
    if x0 == 0.0 and v0 == 0.0:
        return None
    poles = np.roots([1.0, -K2, -K1])
    sigma = -float(np.max(poles.real))
    if not sigma > 0.0:
        return None
    y = _response(K1, K2, x0, v0)
    dy = _response(K1, K2, v0, K1 * x0 + K2 * v0)

    def f(s: float) -> float:
        return float(y(s))

    t = np.linspace(0.0, 60.0 / sigma, 600001)
    a = np.abs(y(t))
    k = int(np.argmax(a))
    if 0 < k < t.size - 1:
        tp = brentq(lambda s: float(dy(s)), t[k - 1], t[k + 1], xtol=1e-14, rtol=1e-15)
        peak = abs(f(tp))
    else:
        peak = float(a[k])
    thr = band * peak
    above = np.flatnonzero(a > thr)
    if above.size == 0:
        return 0.0
    i = int(above[-1])
    if i == t.size - 1:
        return None
    sign = math.copysign(1.0, f(t[i]))
    return float(brentq(lambda s: sign * f(s) - thr, t[i], t[i + 1], xtol=1e-14, rtol=1e-15))


def steady_state(t: np.ndarray, signal: np.ndarray) -> dict[str, float]:
    """The steady-state error: the value at the end of the horizon, and the tail maximum.

    Returns
    -------
    dict
        ``final`` (signed value at ``t[-1]``), ``max_abs_tail`` (largest magnitude over
        the last 10% of the horizon) and ``tail_start`` (s).
    """
    s = np.asarray(signal, dtype=float)
    t0 = float(t[-1] - TAIL_FRACTION * (t[-1] - t[0]))
    tail = t >= t0 - 1e-12
    return {"final": float(s[-1]), "max_abs_tail": float(np.max(np.abs(s[tail]))),
            "tail_start": t0}


def _error_metrics(t: np.ndarray, s: np.ndarray) -> dict[str, Any]:
    s = np.asarray(s, dtype=float)
    return {
        "initial": float(s[0]),
        "peak_abs": float(np.max(np.abs(s))),
        "settling_time": settling_time(t, s),
        "settling_time_initial_reference": _settling_initial(t, s),
        "steady_state": steady_state(t, s),
    }


# --------------------------------------------------------------------------- scenarios


def _set(data: dict[str, Any], dotted: str, value: Any) -> None:
    *head, last = dotted.split(".")
    node = data
    for k in head:
        node = node[k]
    node[last] = value


def _variant(based_on: str, label: str, overrides: Mapping[str, Any],
             name: str | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
    """A bundled scenario with some settings changed, and its record for the report."""
    from ..scenario import bundled

    data = copy.deepcopy(bundled.read(based_on))
    ov = dict(overrides)
    if name is not None and name != based_on:
        ov = {"name": name, **ov}
    for k, v in ov.items():
        _set(data, k, v)
    same = all(k == "name" for k in ov) and name in (None, based_on)
    record = {"label": label, "name": data["name"], "based_on": based_on, "bundled": same,
              "overrides": {k: v for k, v in ov.items() if k != "name"}, "settings": data}
    return data, record


def _simulate(settings: Mapping[str, Any]) -> tuple[Any, list[str]]:
    """Run a scenario dict; returns the result and the warnings of its checks."""
    from ..scenario.build import simulate

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = simulate(dict(settings))
    out = [" ".join(str(w).split()) for w in getattr(res, "warnings", [])]
    for w in caught:
        msg = " ".join(str(w.message).split())
        if issubclass(w.category, UserWarning) and msg not in out:
            out.append(msg)
    return res, out


def _arm_choices(settings: Mapping[str, Any], res: Any, reason_joints: str,
                 wrist_reason: str | None = None) -> list[dict]:
    """Design choices of an arm agent: joints, wrist set point, rigid-body model."""
    from ..plants.arm4 import ARM4_PARAM_NAMES

    arm = settings["agents"]["arm"]
    agent = res.system.agents[list(settings["agents"]).index("arm")]
    params = dict(zip(ARM4_PARAM_NAMES, map(float, agent.plant.params_array), strict=True))
    start = (f"initial_joints = {list(arm['initial_joints'])} rad"
             if "initial_joints" in arm else
             f"initial_position = {list(arm['initial_position'])} m (inverse kinematics, "
             f"elbow {arm.get('elbow', 'up')})")
    return [
        {"choice": "arm start", "value": start, "reason": reason_joints},
        {"choice": "arm wrist set point", "value": f"q4_ref = {arm.get('wrist_setpoint', 0.0)} "
         f"rad, gains {list(arm.get('wrist_gains', [1.0, 1.0]))}",
         "reason": wrist_reason or "section 3.3 stabilizes the wrist at q4 = 0, and this "
                                   "curve is reachable that way (MATH_NOTES.md 5)"},
        {"choice": "arm rigid-body model", "value": ", ".join(f"{k} = {v:g}"
                                                             for k, v in params.items()),
         "reason": "the thesis gives link lengths only (d1 = 70 mm, l2 = l3 = l4 = 335 mm); "
                   "masses and inertias are the documented assumptions of docs/plants.md "
                   "(slender rods, a point-mass tool, base yaw inertia; SI units)"},
    ]


def _fmt_s(x: float | None, horizon_s: float | None = None) -> str:
    if x is None:
        return f"not settled by {horizon_s:g} s" if horizon_s is not None else "-"
    return f"{x:.2f} s"


def _fmt_signed(x: float) -> str:
    return "0" if abs(x) < 1e-12 else f"{x:+.4f}"


def _fmt_e(x: float | None) -> str:
    return "-" if x is None else f"{x:.2e}"


def _t_switches(t: np.ndarray, chart: np.ndarray) -> tuple[list[int], list[float]]:
    idx = np.flatnonzero(np.diff(np.asarray(chart)) != 0)
    return [int(i) for i in idx], [float(t[i + 1]) for i in idx]


def _wraps(eta: np.ndarray, L: float) -> np.ndarray:
    """Indices k where eta jumps between samples k and k+1 by more than L/2 (a wrap)."""
    return np.flatnonzero(np.abs(np.diff(np.asarray(eta))) > 0.5 * L)


def _constraint_terms(res: Any, eta_u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    con = res.system.graph.constraints[0]
    vals = np.array([con(float(s)) for s in eta_u])
    return vals[:, 0], vals[:, 1]


# --------------------------------------------------------------------------- 5.2


def _circle_state_errors(x0: Sequence[float]) -> tuple[float, float]:
    """xi1 = x1^2 + x2^2 - 1 and its rate at a unicycle state (exact)."""
    x1, x2, x3, x4 = map(float, x0)
    return x1 * x1 + x2 * x2 - 1.0, 2.0 * x4 * (x1 * math.cos(x3) + x2 * math.sin(x3))


def _unicycle_row(reg: Any, sing: Any, x0: Sequence[float], K1: float, K2: float,
                  T: float) -> dict[str, Any]:
    t = reg.t
    xi0, xid0 = _circle_state_errors(x0)
    lin = _response(K1, K2, xi0, xid0)
    dlin = _response(K1, K2, xid0, K1 * xi0 + K2 * xid0)
    sr, ss = reg.signals, sing.signals
    path_r = _error_metrics(t, sr["vehicle.xi1"])
    path_r["analytic_settling_time"] = analytic_settling_time(K1, K2, xi0, xid0)
    path_r["analytic_value_at_horizon"] = float(lin(T))
    path_r["max_deviation_from_analytic"] = float(np.max(np.abs(sr["vehicle.xi1"] - lin(t))))
    orient_r = _error_metrics(t, sr["vehicle.xi1_dot"])
    orient_r["analytic_settling_time"] = analytic_settling_time(K1, K2, xi0, xid0,
                                                                derivative=True)
    orient_r["analytic_value_at_horizon"] = float(dlin(T))
    orient_r["max_deviation_from_analytic"] = float(
        np.max(np.abs(sr["vehicle.xi1_dot"] - dlin(t))))
    return {
        "x0": [float(v) for v in x0],
        "xi1_0": xi0,
        "xi1_dot_0": xid0,
        "regular": {"path_error": path_r, "orientation_error": orient_r,
                    "charts_used": sorted({int(c) for c in sr["vehicle.chart"]})},
        "singular": {"path_error": _error_metrics(sing.t, ss["vehicle.l"]),
                     "orientation_error": _error_metrics(sing.t, ss["vehicle.theta_tilde"]),
                     "charts_used": sorted({int(c) for c in ss["vehicle.chart"]})},
    }


def path_following(out_dir: Path, *, quick: bool = False) -> dict[str, Any]:
    """Section 5.2: the laws (5.1) and (5.2) on the unit circle; Tables 5.1, 5.2, Figs 5.1-5.3.

    (5.1) runs in the regular chart (the speed stays far above the singular band); (5.2)
    runs alone, in the singular chart throughout (a band of 1000 m/s). Both use the
    implicit function ``s(y) = y1^2 + y2^2 - 1`` of the thesis and ``v_par = -(eta_2 -
    0.2)``. Each of the five initial conditions of the tables and the start of Figure 5.1
    is simulated under both laws over the same horizon.
    """
    out_dir = Path(out_dir)
    T = horizon("5.2", quick)
    K1, K2 = float(tv.SECTION_5_2["K1"]), float(tv.SECTION_5_2["K2"])
    a_gain, b_gain = float(tv.SECTION_5_2["a"]), float(tv.SECTION_5_2["b"])
    speed = float(tv.SECTION_5_2["speed"])
    scenarios: list[dict[str, Any]] = []
    warns: list[str] = []

    def pair(x0: Sequence[float], label: str, tag: str) -> tuple[Any, Any]:
        out = []
        for based in ("circle-regular", "circle-singular"):
            data, rec = _variant(based, f"{label}, {based.split('-')[1]} law",
                                 {"simulation.t_final": T,
                                  "agents.vehicle.initial_state": [float(v) for v in x0]},
                                 name=f"{based}-{tag}")
            res, w = _simulate(data)
            scenarios.append(rec)
            warns.extend(x for x in w if x not in warns)
            out.append(res)
        return out[0], out[1]

    fig_reg, fig_sing = pair(tv.FIGURE_5_1_INITIAL_STATE, "Figure 5.1 start (1.2, 0, pi/4, 0.1)",
                             "figure-5-1")
    figure_row = _unicycle_row(fig_reg, fig_sing, tv.FIGURE_5_1_INITIAL_STATE, K1, K2, T)
    rows = []
    for k, (text, x0) in enumerate(tv.INITIAL_CONDITIONS, start=1):
        reg, sing = pair(x0, f"Tables 5.1/5.2 row {k} {text}", f"table-row-{k}")
        row = _unicycle_row(reg, sing, x0, K1, K2, T)
        row["initial_condition"] = text
        rows.append(row)

    # the singular-chart law linearized along the path at the regulated speed
    disc = math.sqrt(b_gain * b_gain - 4.0 * a_gain * speed * speed)
    slow = (-b_gain + disc) / 2.0
    fast = (-b_gain - disc) / 2.0
    lin52 = {"speed": speed, "poles": [slow, fast], "slow_time_constant": -1.0 / slow,
             "settling_time_of_slow_mode": math.log(1.0 / BAND) / -slow}
    reg_poles = np.roots([1.0, -K2, -K1])

    # ---- figures
    settle = {
        "path_regular": figure_row["regular"]["path_error"]["settling_time"],
        "path_singular": figure_row["singular"]["path_error"]["settling_time"],
        "orientation_regular": figure_row["regular"]["orientation_error"]["settling_time"],
        "orientation_singular": figure_row["singular"]["orientation_error"]["settling_time"],
    }
    circle = fig_reg.system.agents[0].curve
    t_in = horizon("5.2-inputs", quick)
    figs = [
        {"file": rf.unicycle_comparison_figure(
            out_dir, "fig_5_1.png", fig_reg, fig_sing, circle, settle,
            "Figure 5.1: unit circle from x(0) = (1.2, 0, pi/4, 0.1) under (5.1) and (5.2)"),
         "caption": "Figure 5.1. (a) Paths under the regular-chart law (5.1) and the "
                    "singular-chart law (5.2) with the unit circle and the start; (b) path "
                    "errors |xi1| (m^2) and |l| (m); (c) orientation errors |xi1_dot| (m^2/s) "
                    "and |theta_tilde| (rad); (d) distance to the circle (m); dashed: 2% "
                    f"settling times. Horizon {T:g} s, log scales."},
        {"file": rf.inputs_figure(out_dir, "fig_5_2.png", fig_reg, fig_sing, "u1", "m/s^2",
                                 "Figure 5.2: control signal u1 (forward acceleration)",
                                 t_max=t_in),
         "caption": f"Figure 5.2. u1 = x4' under both laws, first {t_in:g} s."},
        {"file": rf.inputs_figure(out_dir, "fig_5_3.png", fig_reg, fig_sing, "u2", "rad/s",
                                 "Figure 5.3: control signal u2 (turn rate)", t_max=t_in),
         "caption": f"Figure 5.3. u2 = x3' under both laws, first {t_in:g} s."},
    ]

    # ---- tables
    def row_cells(r: dict, thesis: tv.TableRow, which: str, analytic: bool) -> tuple[list, list]:
        reg_m = r["regular"][which]
        sing_m = r["singular"][which]
        settle_cells = [r["initial_condition"], _fmt_signed(reg_m["initial"]),
                        _fmt_signed(sing_m["initial"]),
                        f"{thesis.settling_regular:.2f} s", _fmt_s(reg_m["settling_time"], T)]
        if analytic:
            settle_cells.append(_fmt_s(reg_m["analytic_settling_time"]))
        settle_cells += [f"{thesis.settling_singular:.2f} s",
                         _fmt_s(sing_m["settling_time"], T)]
        ss_cells = [r["initial_condition"], _fmt_e(thesis.steady_regular),
                    _fmt_e(reg_m["steady_state"]["final"]),
                    _fmt_e(reg_m["steady_state"]["max_abs_tail"]),
                    _fmt_e(thesis.steady_singular),
                    _fmt_e(sing_m["steady_state"]["final"]),
                    _fmt_e(sing_m["steady_state"]["max_abs_tail"])]
        return settle_cells, ss_cells

    t51s, t51e, t52s, t52e = [], [], [], []
    for r, th1, th2 in zip(rows, tv.TABLE_5_1, tv.TABLE_5_2, strict=True):
        s_, e_ = row_cells(r, th1, "path_error", True)
        t51s.append(s_)
        t51e.append(e_)
        s_, e_ = row_cells(r, th2, "orientation_error", True)
        t52s.append(s_)
        t52e.append(e_)
    set_cols = ["x(0)", "initial (5.1)", "initial (5.2)", "thesis (5.1)", "ours (5.1)",
                "analytic (5.1)", "thesis (5.2)", "ours (5.2)"]
    ss_cols = ["x(0)", "thesis (5.1)", f"ours (5.1) at {T:g} s", "ours (5.1) max, last 10%",
               "thesis (5.2)", f"ours (5.2) at {T:g} s", "ours (5.2) max, last 10%"]
    tables = [
        {"title": "Table 5.1, path error: 2% settling time",
         "columns": set_cols, "rows": t51s,
         "note": "Path error: xi1 = x1^2 + x2^2 - 1 (m^2) under (5.1), the signed offset l (m, "
                 "positive inside) under (5.2); 'initial' is its value at t = 0. 'analytic' is "
                 "the exact settling time of xi'' = -xi' - xi from (xi1(0), xi1_dot(0))."},
        {"title": "Table 5.1, path error: steady-state error",
         "columns": ss_cols, "rows": t51e,
         "note": f"Signed value at the end of the {T:g} s horizon, and the largest magnitude "
                 "over its last 10%. Units as above."},
        {"title": "Table 5.2, orientation error: 2% settling time",
         "columns": set_cols, "rows": t52s,
         "note": "Orientation error: xi1_dot (m^2/s; xi2 in the thesis's notation) under "
                 "(5.1), the heading error theta_tilde (rad) under (5.2). Four of the five "
                 "starts have zero orientation error, so the band is 2% of the peak."},
        {"title": "Table 5.2, orientation error: steady-state error",
         "columns": ss_cols, "rows": t52e, "note": "As for Table 5.1."},
    ]

    # ---- differences
    zero_rate = [r["initial_condition"] for r in rows if abs(r["xi1_dot_0"]) < 1e-12]
    an_reg = [r["regular"]["path_error"]["analytic_settling_time"] for r in rows]
    ours_reg = [r["regular"]["path_error"]["settling_time"] for r in rows]
    dev_settle = max((abs(a - b) for a, b in zip(an_reg, ours_reg, strict=True)
                      if a is not None and b is not None), default=float("nan"))
    dev_traj = max(r["regular"]["path_error"]["max_deviation_from_analytic"] for r in rows)
    an_or = [r["regular"]["orientation_error"]["analytic_settling_time"] for r in rows]
    an_or_zero = sorted({round(x, 2) for r, x in zip(rows, an_or, strict=True)
                         if abs(r["xi1_dot_0"]) < 1e-12 and x is not None})
    peak_is_initial = all(r[law]["path_error"]["peak_abs"] == abs(r[law]["path_error"][
        "initial"]) for r in rows for law in ("regular", "singular"))
    fig_grows = [{"regular": "(5.1)", "singular": "(5.2)"}[law] for law in ("regular", "singular")
                 if figure_row[law]["path_error"]["peak_abs"] > abs(
                     figure_row[law]["path_error"]["initial"])]
    sing_set = [r["singular"]["path_error"]["settling_time"] for r in rows]
    sing_known = [x for x in sing_set if x is not None]
    ss_reg = [abs(r["regular"]["path_error"]["steady_state"]["final"]) for r in rows]
    ss_sing = [r["singular"]["path_error"]["steady_state"]["final"] for r in rows]
    if len(sing_known) == len(sing_set):
        range_txt = f"{min(sing_known):.1f}-{max(sing_known):.1f} s"
        settles_txt = f"settles in {range_txt}"
    else:
        range_txt = (f"{len(sing_set) - len(sing_known)} of {len(sing_set)} runs not settled "
                     f"within the {T:g} s horizon")
        settles_txt = f"does not settle in every run ({range_txt})"
    differences = [
        {"topic": "settling times under (5.1) (Tables 5.1 and 5.2)",
         "explanation":
            "With exact transverse feedback linearization, xi1 obeys xi'' = K2 xi' + K1 xi = "
            "-xi' - xi exactly (poles " + ", ".join(f"{p.real:.3f}{p.imag:+.3f}i"
                                                     for p in reg_poles) + "), so the settling "
            "time is fixed by (xi1(0), xi1_dot(0)). Our simulated values agree with the "
            f"analytic ones to {dev_settle:.1e} s (linear interpolation between 0.01 s "
            f"samples), and the simulated xi1 stays within {dev_traj:.1e} m^2 of the exact "
            f"response over the whole run. The starts {', '.join(zero_rate)} begin with "
            "xi1_dot = 0: their responses are scaled copies of each other and settle at the "
            f"same {an_reg[0]:.2f} s, where the thesis reports four different values "
            "(8.79-9.05 s); the fifth start gives "
            f"{an_reg[1]:.2f} s against the thesis's 8.42 s. The orientation error xi1_dot "
            "solves the same equation, from (xi1_dot(0), -xi1(0) - xi1_dot(0)); it settles in "
            + ", ".join(f"{x:.2f}" for x in an_or_zero) + " s for the starts at rest in "
            f"xi1_dot and {an_or[1]:.2f} s for the fifth, against the thesis's 7.87-10.13 s "
            "(Table 5.2), which again differ where the exact responses coincide. The thesis's "
            "numbers therefore "
            "contain effects that are not part of the stated design: its on-curve "
            "derivative of the projection (erratum 1) makes the normal form only "
            "approximately linear off the path, and its solver, tolerances, output sampling "
            "and band definition are not given. Nothing was tuned to match them."},
        {"topic": "steady-state errors under (5.1)",
         "explanation":
            f"After {T:g} s the exact response has decayed like exp(-t/2) to about "
            f"{max(abs(r['regular']['path_error']['analytic_value_at_horizon']) for r in rows):.0e}"
            f"; our final values ({min(ss_reg):.1e}-{max(ss_reg):.1e} m^2) are the "
            "integration and rounding floor (rtol 1e-10, atol 1e-12). The thesis's "
            "1.85-1.88e-5 are almost the same for starts whose xi1(0) differs by a factor "
            "2.3 and keep their sign when xi1(0) < 0, while the exact response is "
            "proportional to its initial condition, sign included: they measure a bias or a "
            "floor of the thesis's simulation at an undisclosed time, not the design."},
        {"topic": "settling times under (5.2)",
         "explanation":
            "Linearized along the path at the regulated speed x4 = 0.2 m/s, (5.2) gives "
            "l' = x4 theta_tilde, theta_tilde' = -a x4 l - b theta_tilde, with poles "
            f"{slow:.4f} and {fast:.4f} 1/s: the slow mode has a time constant of "
            f"{lin52['slow_time_constant']:.1f} s and needs "
            f"{lin52['settling_time_of_slow_mode']:.0f} s to decay to 2%. Our settling times "
            f"({range_txt}) follow from that; the thesis's 15.19-21.49 s cannot be obtained "
            "with a = 1, b = sqrt(2) and v = 0.2 m/s (they would need a slow pole about six "
            "times faster, e.g. a larger a or speed). The conclusion of section 5.2, that "
            "(5.1) converges faster than (5.2), is reproduced, by a wider margin. For the "
            "orientation error the reference of the 2% band is the peak |theta_tilde|; for "
            "the start (0.8, 0, pi/4, 0.2) that peak is the initial pi/4 and the band is "
            "reached after the fast transient, hence the short time in that row."},
        {"topic": "steady-state errors under (5.2)",
         "explanation":
            f"At {T:g} s the slow mode still carries a residual of the initial offset's "
            f"sign ({min(ss_sing):+.1e} to {max(ss_sing):+.1e} m), decaying like "
            f"exp({slow:.4f} t): the value depends on the horizon, which the thesis does not "
            "state. The thesis's values are all negative (-1.94e-4 to -3.87e-4) although "
            "two of the starts lie inside the circle and three outside; a decaying residual "
            "of this law has the sign of the start, so their common sign again points to a "
            "bias of that simulation."},
        {"topic": "what Tables 5.1 and 5.2 compare",
         "explanation":
            "The two columns of each table are different quantities in different units: "
            "xi1 = s(y) in m^2 (about -2 l near the circle) under (5.1) against the offset l "
            "in m under (5.2), and xi1_dot in m^2/s against theta_tilde in rad. We report "
            "them as the thesis does, and add the distance to the circle in Figure 5.1(d) "
            "as a common measure. 'Steady-state error' is not defined in the thesis; ours "
            f"is the signed value at the end of the stated horizon ({T:g} s), with the "
            "largest magnitude over the last 10% beside it."},
    ]

    reg_charts = sorted({c for r in rows for c in r["regular"]["charts_used"]})
    sing_charts = sorted({c for r in rows for c in r["singular"]["charts_used"]})
    summary = (
        f"Both controllers of section 5.2 were simulated on the unit circle from the five "
        f"initial conditions of Tables 5.1 and 5.2 and from the start of Figure 5.1, over "
        f"{T:g} s each. The regular-chart law (5.1) settles the path error in "
        f"{min(an_reg):.2f}-{max(an_reg):.2f} s, exactly as the linear closed loop "
        f"xi'' = -xi' - xi predicts (the thesis: 8.42-9.05 s), and to the integration floor; "
        f"the singular-chart law (5.2) {settles_txt} (the thesis: 15.19-21.49 s), "
        f"limited by a slow pole at {slow:.4f} 1/s. Charts used: (5.1) runs {reg_charts}, "
        f"(5.2) runs {sing_charts} (0 regular, 1 singular)."
    )
    return {
        "id": "5.2",
        "key": "path_following",
        "title": "Path-following controllers (5.1) and (5.2) on the unit circle",
        "thesis_section": "5.2: Tables 5.1 and 5.2, Figures 5.1-5.3",
        "summary": summary,
        "scenarios": scenarios,
        "design_choices": [
            {"choice": "curve", "value": '{type = "circle", radius = 1, implicit = '
                                         '"x^2 + y^2 - 1"}',
             "reason": "the thesis's s(y) = y1^2 + y2^2 - 1 for the unit circle"},
            {"choice": "(5.1) run", "value": "bundled circle-regular: K1 = K2 = -1, "
                                             "singular band 0.01 m/s",
             "reason": "the speed stays near 0.1-0.2 m/s, so the regular chart is used "
                       f"throughout (charts used: {reg_charts})"},
            {"choice": "(5.2) run", "value": "bundled circle-singular: a = 1, b = sqrt(2), "
                                             "singular band 1000 m/s",
             "reason": "the simulator uses (5.2) while |x4| <= band; a band far above any "
                       f"speed makes it the only law (charts used: {sing_charts})"},
            {"choice": "tangential law", "value": f"v_par = -(eta_dot - {speed:g})",
             "reason": "as in section 5.2"},
            {"choice": "horizon", "value": f"{T:g} s for every run" + (
                " (quick run: 1/10 of 300 s)" if quick else ""),
             "reason": "the same horizon for both laws; (5.2)'s slow mode needs more than "
                       "100 s to reach the 2% band. Not stated in the thesis"},
            {"choice": "integration", "value": "rtol 1e-10, atol 1e-12, output every 0.01 s",
             "reason": "the bundled scenarios' settings"},
            {"choice": "Figures 5.2, 5.3 window", "value": f"first {t_in:g} s",
             "reason": "the inputs' transients; afterwards they are constant or slowly "
                       "varying"},
        ],
        "definitions": [
            {"term": "2% settling time",
             "meaning": "the last time |e(t)| is above 2% of max_t |e(t)| over the run, "
                        "interpolated between samples (2% of the peak, because most "
                        "orientation errors start at 0); "
                        + ("for every path error of the tables the peak is the initial "
                           "value, so there it equals the contract's summary.json "
                           "settling_time (2% of |e(0)|)" if peak_is_initial else
                           "for some path errors of the tables the peak is not the initial "
                           "value")
                        + (f"; from the Figure 5.1 start the path error first grows under "
                           f"{' and '.join(fig_grows)}, so the two differ there"
                           if fig_grows else "")
                        + "; the contract's value is always recorded as "
                          "settling_time_initial_reference"},
            {"term": "steady-state error",
             "meaning": f"the signed value at the end of the horizon T = {T:g} s; "
                        "max_abs_tail is the largest |e| over [0.9 T, T]"},
            {"term": "analytic settling time",
             "meaning": "the same criterion applied to the exact solution of xi'' = K2 xi' "
                        "+ K1 xi (syncpath.control.transversal.linear_response) from the "
                        "initial (xi1, xi1_dot) of the state; for the orientation error the "
                        "derivative, which solves the same equation"},
        ],
        "results": {"horizon": T, "rows": rows, "figure_start": figure_row,
                    "path_error_peak_is_initial": peak_is_initial,
                    "regular_poles": [[float(p.real), float(p.imag)] for p in reg_poles],
                    "singular_linearization": lin52},
        "thesis": {
            "table_5_1": [r._asdict() for r in tv.TABLE_5_1],
            "table_5_2": [r._asdict() for r in tv.TABLE_5_2],
            "figure_5_1_initial_state": list(tv.FIGURE_5_1_INITIAL_STATE),
            "gains": {"K1": K1, "K2": K2, "a": a_gain, "b": b_gain, "speed": speed},
        },
        "tables": tables,
        "differences": differences,
        "figures": figs,
        "warnings": warns,
    }


# --------------------------------------------------------------------------- 5.6


def _sampled_double_integrator(e1: float, e2: float, alpha: float, L: float, t_final: float,
                               rate: float) -> tuple[np.ndarray, np.ndarray]:
    """(5.11) under (5.13) evaluated at ``rate`` and held; exact propagation between samples."""
    from ..control.sync import finite_time_input

    h = 1.0 / rate
    n = round(t_final * rate)
    E1 = np.empty(n + 1)
    E2 = np.empty(n + 1)
    E1[0], E2[0] = e1, e2
    for k in range(n):
        u = finite_time_input(e1, e2, alpha, L)
        e1 = e1 + e2 * h + 0.5 * u * h * h
        e2 = e2 + u * h
        E1[k + 1] = e1
        E2[k + 1] = e2
    return E1, E2


#: Starts of the sampled runs drawn over the phase portrait (e1 in m, e2 in m/s).
PHASE_STARTS: tuple[tuple[float, float], ...] = (
    (-5.5, 2.5), (-5.0, -1.0), (-1.0, 2.8), (1.5, -2.8), (5.5, -2.5), (3.0, 2.0))


def phase_portrait(out_dir: Path, *, quick: bool = False) -> dict[str, Any]:
    """Figure 5.6: the vector field of (5.11) under (5.13), alpha = 1/3, L = 4 (a stream plot).

    The field is not integrated (MATH_NOTES.md 7: it is not Lipschitz). A few runs of the
    law sampled at 1 kHz and held, propagated exactly between samples, are drawn over it.
    """
    from ..control.sync import finite_time_input

    out_dir = Path(out_dir)
    alpha = float(tv.FIGURE_5_6["alpha"])
    L = float(tv.FIGURE_5_6["L"])
    e1 = np.linspace(-6.0, 6.0, 241)
    e2 = np.linspace(-3.0, 3.0, 121)
    E1, E2 = np.meshgrid(e1, e2)
    ue = np.vectorize(lambda a, b: finite_time_input(float(a), float(b), alpha, L))
    U = ue(E1, E2)
    stable = [(n * L, 0.0) for n in range(-1, 2)]
    unstable = [(-1.5 * L, 0.0), (-0.5 * L, 0.0), (0.5 * L, 0.0), (1.5 * L, 0.0)]
    at_eq = [{"e1": p[0], "e2": 0.0, "u_e": float(finite_time_input(p[0], 0.0, alpha, L)),
              "kind": kind} for pts, kind in ((stable, "stable"), (unstable, "unstable"))
             for p in pts]
    u_half = next(q["u_e"] for q in at_eq if q["e1"] == 0.5 * L)
    T = horizon("5.6", quick)
    runs = []
    trajectories = []
    for s1, s2 in PHASE_STARTS:
        X1, X2 = _sampled_double_integrator(s1, s2, alpha, L, T, SAMPLING_RATE)
        trajectories.append((X1, X2))
        n = round(X1[-1] / L)
        d = np.abs(X1 - n * L)
        t = np.arange(X1.size) / SAMPLING_RATE
        late = np.flatnonzero(d > 1e-6)
        if late.size == 0:
            t_in = 0.0
        elif late[-1] == t.size - 1:
            t_in = None
        else:
            t_in = float(t[late[-1] + 1])
        tail = t >= t[-1] - min(1.0, 0.1 * T)
        runs.append({
            "start": [s1, s2], "nearest_equilibrium": [n * L, 0.0],
            "final_e1_minus_nL": float(X1[-1] - n * L), "final_e2": float(X2[-1]),
            "max_abs_e2_tail": float(np.max(np.abs(X2[tail]))),
            "tail_length": float(min(1.0, 0.1 * T)),
            "time_e1_within_1e-6": t_in,
        })
    fig = rf.phase_portrait_figure(
        out_dir, "fig_5_6.png", E1, E2, U, stable, [p for p in unstable if abs(p[0]) <= 6],
        trajectories,
        f"Figure 5.6: e1' = e2, e2' = u_e of (5.13), alpha = 1/3, L = {L:g} (stream plot)")
    chatter = max(r["max_abs_e2_tail"] for r in runs)
    settled = [r["time_e1_within_1e-6"] for r in runs]
    known = [x for x in settled if x is not None]
    sampled_txt = (
        f"All {len(runs)} sampled runs converge to one of the stable equilibria "
        f"(e1 within 1e-6 of n L after {min(known):.2f}-{max(known):.2f} s); e2 then "
        f"chatters with amplitude {chatter:.1e} m/s, the residual of holding a non-Lipschitz "
        "law for 1 ms." if len(known) == len(runs) else
        f"Within the {T:g} s horizon {len(known)} of {len(runs)} sampled runs reached e1 "
        "within 1e-6 of n L.")
    return {
        "id": "5.6",
        "key": "phase_portrait",
        "title": "Phase portrait of the rotational double integrator under (5.13)",
        "thesis_section": "5.3.3: Figure 5.6",
        "summary": (
            "The vector field (e2, u_e(e1, e2)) of (5.11) under the finite-time law (5.13) "
            "with alpha = 1/3 and L = 4 is drawn as a stream plot over e1 in [-6, 6] m, "
            "e2 in [-3, 3] m/s, with the stable equilibria (0, 0) and (+-4, 0) marked. It is "
            "not integrated. " + sampled_txt),
        "scenarios": [],
        "design_choices": [
            {"choice": "law", "value": "syncpath.control.sync.finite_time_input (the "
                                       "simulator's own (5.13), phi reduced to (-L/2, L/2])",
             "reason": "the figure shows the law that the simulations use"},
            {"choice": "grid", "value": "241 x 121 points, matplotlib streamplot",
             "reason": "a stream plot needs only the field, no integration (MATH_NOTES.md 7)"},
            {"choice": "sampled runs", "value": f"{len(PHASE_STARTS)} starts, zero-order hold "
                                                f"at {SAMPLING_RATE:g} Hz, {T:g} s, exact "
                                                "propagation e1 += e2 h + u h^2/2, e2 += u h",
             "reason": "how the law is run everywhere in syncpath: as a digital-control law"},
        ],
        "definitions": [
            {"term": "equilibria", "meaning": "zeros of the field: e2 = 0 and "
                                              "sin(2 pi e1 / L) = 0, i.e. e1 = n L / 2"},
        ],
        "results": {"alpha": alpha, "L": L, "u_e_at_equilibria": at_eq, "sampled_runs": runs,
                    "horizon": T, "rate": SAMPLING_RATE},
        "thesis": {"alpha": alpha, "L": L,
                   "equilibria": [list(p) for p in tv.FIGURE_5_6["equilibria"]],
                   "claim": "the three solid dots (+-4, 0) and (0, 0) are locally stable "
                            "equilibria; (n L, 0) are locally stable for every n"},
        "tables": [
            {"title": "Sampled runs of (5.11) under (5.13) (1 kHz hold)",
             "columns": ["start (e1, e2)", "nearest (n L, 0) at the end", "final e1 - nL (m)",
                         "max |e2| at the end (m/s)", "e1 within 1e-6 of nL after"],
             "rows": [[f"({r['start'][0]:g}, {r['start'][1]:g})",
                       f"({r['nearest_equilibrium'][0]:g}, 0)",
                       _fmt_e(r["final_e1_minus_nL"]), _fmt_e(r["max_abs_e2_tail"]),
                       _fmt_s(r["time_e1_within_1e-6"], T)] for r in runs],
             "note": f"'At the end': over the last {min(1.0, 0.1 * T):g} s. e1 - nL is at "
                     "the rounding level of n L."},
            {"title": "The field at its zeros",
             "columns": ["point", "u_e (m/s^2)", "kind"],
             "rows": [[f"({q['e1']:g}, 0)", f"{q['u_e']:.3g}", q["kind"]] for q in at_eq],
             "note": "At e1 = L/2 + n L the computed sin(2 pi phi / L) is 1.2e-16 instead of "
                     "0, and the power alpha / (2 - alpha) = 0.2 turns it into 6.6e-4."},
        ],
        "differences": [
            {"topic": "more equilibria than the three dots",
             "explanation":
                "The field vanishes wherever e2 = 0 and sin(2 pi e1 / L) = 0, i.e. at every "
                "e1 = n L / 2. The points (n L, 0) (the thesis's dots) are stable; the points "
                "(L/2 + n L, 0), here (+-2, 0) and (+-6, 0), are unstable (the sine term "
                "pushes away from them) and are marked with open circles. The thesis mentions "
                "only the stable ones. In floating point the computed u_e at (+-2, 0) is "
                f"{u_half:.1e} rather than 0 (sin(pi) = 1.2e-16 raised to the "
                "power 0.2), which is irrelevant for an unstable point but visible in the "
                "table."},
            {"topic": "no integrated trajectories of the continuous field",
             "explanation":
                "The thesis's figure looks like a phase portrait with integrated curves. (5.13) "
                "is continuous but not Lipschitz at e2 = 0 and at sin(2 pi phi / L) = 0, and "
                "adaptive integrators stall on it (MATH_NOTES.md 7), so only the field is "
                "drawn (streamlines of the field, computed by matplotlib's fixed-step "
                "streamplot, not solutions). The red curves are the law as it is run in "
                "syncpath: sampled at 1 kHz and held. " + sampled_txt},
        ],
        "figures": [{"file": fig, "caption":
                     "Figure 5.6. Streamlines of (e2, u_e) for alpha = 1/3, L = 4; filled dots: "
                     "stable equilibria (n L, 0); open dots: unstable (L/2 + n L, 0); red: "
                     f"sampled runs (1 kHz zero-order hold, {T:g} s)."}],
        "warnings": [],
    }


# --------------------------------------------------------------------------- 6.2.1


def _arc_runs(values: np.ndarray, step: float) -> list[list[float]]:
    out: list[list[float]] = []
    for v in np.sort(np.asarray(values, dtype=float)):
        if out and v - out[-1][1] <= 1.5 * step:
            out[-1][1] = float(v)
        else:
            out.append([float(v), float(v)])
    return out


def velocity_sync(out_dir: Path, *, quick: bool = False) -> dict[str, Any]:
    """Section 6.2.1 (Figure 6.2): velocity synchronization (5.4) of the vehicle and the arm.

    Runs the bundled ``velocity-sync`` scenario and reports why it holds the wrist at 1.4
    rad: the arm curve is not reachable with the wrist at 0 (MATH_NOTES.md 5).
    """
    from ..errors import SpecError

    out_dir = Path(out_dir)
    T = horizon("6.2.1", quick)
    data, rec = _variant("velocity-sync", "velocity synchronization",
                         {"simulation.t_final": T} if quick else {})
    res, warns = _simulate(data)
    t = res.t
    sig = res.signals
    arm_agent = res.system.agents[1]
    arm, curve = arm_agent.plant, arm_agent.curve
    q4_ref = float(data["agents"]["arm"]["wrist_setpoint"])

    # ---- reachability with the wrist at 0 and at the set point
    lam = np.linspace(0.0, curve.period, REACH_SAMPLES)
    pts = np.asarray(curve(lam), dtype=float)
    s = np.asarray(curve.arc_length(lam), dtype=float)
    d = np.hypot(np.hypot(pts[:, 0], pts[:, 1]), pts[:, 2] - arm.d1)

    def intervals(q4: float, margin: float) -> list[dict[str, Any]]:
        return [{"start": iv.start, "end": iv.end, "reason": iv.reason}
                for iv in arm.check_reachable(pts, s, q4, margin=margin)]

    at0 = intervals(0.0, 0.01)
    at0_nomargin = intervals(0.0, 0.0)
    at_ref = intervals(q4_ref, 0.01)
    grid = np.linspace(-np.pi, np.pi, 181)
    feasible = _arc_runs(arm.feasible_wrist_setpoints(pts, s, grid), float(grid[1] - grid[0]))
    bad, _ = _variant("velocity-sync", "rejected", {"agents.arm.wrist_setpoint": 0.0})
    try:
        from ..scenario.build import build

        build(bad)
        rejection = None
    except SpecError as exc:
        rejection = str(exc)
    shell0 = arm.reachable_shell(0.0)
    shell_ref = arm.reachable_shell(q4_ref)

    # ---- velocity error against the closed form
    K = [float(k) for k in data["sync"]["gains"]]
    ev = np.asarray(sig["sync.error"], dtype=float)
    model = ev[0] * np.exp((K[0] + K[1]) * t)
    dev = float(np.max(np.abs(ev - model)))
    total = sig["vehicle.eta_dot"] + sig["arm.eta_dot"]
    ev_metrics = _error_metrics(t, ev)
    analytic_settle = math.log(1.0 / BAND) / abs(K[0] + K[1])
    results = {
        "horizon": T,
        "e_v": {**ev_metrics, "analytic_settling_time": analytic_settle,
                "max_abs_deviation_from_closed_form": dev},
        "gains": K,
        "speeds_final": {"vehicle": float(sig["vehicle.eta_dot"][-1]),
                         "arm": float(sig["arm.eta_dot"][-1])},
        "speed_sum_variation": float(np.ptp(total)),
        "speed_sum": float(total[0]),
        "speeds_after_settling_variation": {
            k: float(np.ptp(sig[f"{k}.eta_dot"][t >= t[-1] - TAIL_FRACTION * t[-1]]))
            for k in ("vehicle", "arm")},
        "dist_final": {k: float(sig[f"{k}.dist"][-1]) for k in ("vehicle", "arm")},
        "xi1_settling_time": {k: _settling_initial(t, sig[f"{k}.xi1"])
                              for k in ("vehicle", "arm")},
        "reachability": {
            "curve_distance_from_shoulder": [float(d.min()), float(d.max())],
            "shell_wrist_0": list(map(float, shell0)),
            "shell_wrist_setpoint": list(map(float, shell_ref)),
            "unreachable_wrist_0_margin_0.01": at0,
            "unreachable_wrist_0_margin_0": at0_nomargin,
            "unreachable_at_setpoint": at_ref,
            "feasible_setpoints": feasible,
            "scenario_error_with_wrist_0": rejection,
            "wrist_setpoint": q4_ref,
            "samples": REACH_SAMPLES,
        },
    }

    def panel_c(ax: Any) -> None:
        ax.plot(t, sig["vehicle.eta_dot"], color=rf.COLORS["vehicle"], lw=1.3,
                label="vehicle eta_dot (m/s)")
        ax.plot(t, sig["arm.eta_dot"], color=rf.COLORS["arm"], lw=1.3,
                label="arm eta_dot (m/s)")
        ax.plot(t, 0.5 * total, color="0.4", ls="--", lw=0.9,
                label="mean of the two (conserved, K1 = K2)")
        ax.set_ylabel("eta_dot (m/s)")
        ax.set_title("(c) arc-length rates")
        ax.legend(loc="best", fontsize="small")

    def panel_d(ax: Any) -> None:
        rf._log(ax, t, ev, color=rf.COLORS["sync"], lw=2.0, label="|e_v| simulated")
        rf._log(ax, t, model, color="k", ls="--", lw=1.0,
               label=f"|e_v(0)| exp(({K[0]:g} + {K[1]:g}) t)")
        ax.set_ylabel("|e_v| (m/s)")
        ax.set_title("(d) velocity error e_v = eta_dot_u - eta_dot_r (log scale)")
        ax.legend(loc="best", fontsize="small")

    fig = rf.pair_figure(out_dir, "fig_6_2.png", res, panel_c, panel_d,
                        "Figure 6.2: velocity synchronized path following (5.4), (5.1)")
    iv_txt = ", ".join(f"[{iv['start']:.3f}, {iv['end']:.3f}] m" for iv in at0_nomargin)
    iv_txt_m = ", ".join(f"[{iv['start']:.3f}, {iv['end']:.3f}] m" for iv in at0)
    feas_txt = " and ".join(f"[{a:.3f}, {b:.3f}] rad" for a, b in feasible)
    summary = (
        "The bundled velocity-sync scenario runs (5.4) with K_vs1 = K_vs2 = -1 between the "
        "vehicle on (0.6 cos l, 0.3 sin l) and the arm on (0.6 cos l, 0.3 sin l, 0.3 cos l + "
        f"0.07), for {T:g} s. The velocity error follows e_v(0) exp(-2 t) to {dev:.1e} m/s and "
        f"settles in {_fmt_s(ev_metrics['settling_time_initial_reference'], T)} (analytic "
        f"{analytic_settle:.2f} s). The arm curve is not reachable with the wrist at q4 = 0: it "
        f"comes within {d.min():.3f} m of the shoulder, inside the shell "
        f"[{shell0[0]:.3f}, {shell0[1]:.3f}] m, for arc lengths {iv_txt}; the scenario holds "
        f"the wrist at {q4_ref:g} rad.")
    return {
        "id": "6.2.1",
        "key": "velocity_sync",
        "title": "Velocity synchronization of the vehicle and the arm",
        "thesis_section": "6.2.1: Figure 6.2",
        "summary": summary,
        "scenarios": [rec],
        "design_choices": [
            {"choice": "vehicle start",
             "value": f"x(0) = {data['agents']['vehicle']['initial_state']}",
             "reason": "not given in the thesis: 0.05 m outside the ellipse (its reach is "
                       "0.15 m), heading along it at 0.2 m/s"},
            *_arm_choices(data, res, "not given in the thesis: inverse kinematics (q4 = 1.4, "
                                     "elbow up) of a point 0.02 m from the curve at l = 0, "
                                     "at rest",
                          wrist_reason=f"the curve is unreachable at q4 = 0 ({iv_txt_m} with "
                                       "the checker's 0.01 m margin; MATH_NOTES.md 5); "
                                       f"feasible set points: {feas_txt}; {q4_ref:g} is near "
                                       "the middle of the positive range"),
            {"choice": "gains", "value": f"K_vs = {K}, transversal K1 = K2 = -1",
             "reason": "the thesis gives no values for this experiment; those of section 5.2"},
            {"choice": "horizon", "value": f"{T:g} s", "reason": "the bundled scenario's"
                                                                  + (" / 10 (quick)" if quick
                                                                     else "")},
        ],
        "definitions": [
            {"term": "e_v", "meaning": "eta_dot_u - eta_dot_r, the sync.error column (m/s)"},
            {"term": "settling time of e_v",
             "meaning": "the contract's: last time |e_v| is above 2% of |e_v(0)|; analytic "
                        "ln(50) / |K_vs1 + K_vs2|"},
        ],
        "results": results,
        "thesis": {"claims": ["the vehicle and the arm follow their curves (Figure 6.2(a), (b))",
                              "the velocities approach each other and e_v -> 0 (Figure 6.2(c), "
                              "(d))",
                              "since the curves are not unit-speed parametrized, the "
                              "velocities approach the same but varying value"],
                   "numbers": "none stated"},
        "tables": [
            {"title": "Reachability of the 6.2.1 arm curve",
             "columns": ["wrist q4", "reachable shell (m)", "unreachable arc lengths"],
             "rows": [["0 (no margin)", f"[{shell0[0]:.3f}, {shell0[1]:.3f}]", iv_txt or "none"],
                      ["0 (0.01 m margin)", f"[{shell0[0]:.3f}, {shell0[1]:.3f}]",
                       iv_txt_m or "none"],
                      [f"{q4_ref:g} rad (0.01 m margin)",
                       f"[{shell_ref[0]:.3f}, {shell_ref[1]:.3f}]",
                       ", ".join(f"[{iv['start']:.3f}, {iv['end']:.3f}]" for iv in at_ref)
                       or "none"]],
             "note": f"The curve's distance from the shoulder (0, 0, {arm.d1:g}) ranges over "
                     f"[{d.min():.3f}, {d.max():.3f}] m. Building the scenario with "
                     f"wrist_setpoint = 0 fails with: {rejection}"},
            {"title": "Velocity synchronization",
             "columns": ["quantity", "ours", "closed form / expected", "thesis"],
             "rows": [["e_v(0) (m/s)", f"{ev[0]:.4f}", "-", "-"],
                      ["2% settling time of e_v",
                       _fmt_s(ev_metrics["settling_time_initial_reference"], T),
                       f"{analytic_settle:.2f} s", "not stated"],
                      ["max |e_v - e_v(0) exp((K1+K2) t)| (m/s)", f"{dev:.1e}", "0", "-"],
                      [f"e_v at {T:g} s (m/s)", _fmt_e(ev[-1]), _fmt_e(model[-1]), "-> 0"],
                      ["final speeds, vehicle / arm (m/s)",
                       f"{sig['vehicle.eta_dot'][-1]:.6f} / {sig['arm.eta_dot'][-1]:.6f}",
                       f"{0.5 * total[0]:.6f} each (mean conserved)", "'same but varying'"],
                      ["variation of eta_dot_u + eta_dot_r (m/s)", f"{np.ptp(total):.1e}", "0",
                       "-"],
                      ["final distance to the curve, vehicle / arm (m)",
                       f"{sig['vehicle.dist'][-1]:.1e} / {sig['arm.dist'][-1]:.1e}", "0", "-"]],
             "note": ""},
        ],
        "differences": [
            {"topic": "the arm curve with the wrist locked",
             "explanation":
                "Section 3.3 stabilizes the wrist at q4 = 0, and Figure 6.2(b) shows the arm "
                "following this curve. With q4 = 0 the links 3 and 4 act as one 0.67 m link "
                f"and the end effector reaches distances [{shell0[0]:.3f}, {shell0[1]:.3f}] m "
                f"from the shoulder, but the curve comes to {d.min():.3f} m (near l = pi/2 and "
                f"3 pi/2): it is unreachable for arc lengths {iv_txt}. The figure cannot have "
                "been produced with the printed design. syncpath generalizes the wrist law to a "
                f"set point (v = -K1 (q4 - q4_ref) - K2 q4') and holds q4_ref = {q4_ref:g} rad, "
                f"which shrinks the shell to [{shell_ref[0]:.3f}, {shell_ref[1]:.3f}] m and "
                "makes the curve reachable away from singularities."},
            {"topic": "speeds 'the same but varying'",
             "explanation":
                "The thesis attributes varying synchronized speeds to the curves not being "
                "unit-speed parametrized. In syncpath eta is the arc length (eta = p(lam*)), so "
                "eta'' = v_par holds exactly, (5.4) conserves eta_dot_u + eta_dot_r when K_vs1 = "
                f"K_vs2 (it varies by {np.ptp(total):.1e} m/s over the run) and both speeds "
                f"settle at the constant {0.5 * total[0]:.4f} m/s. Varying speeds would come "
                "from using the parameter rate instead of the arc-length rate, or from the "
                "on-curve projection derivative (erratum 1), which leaves the tangential and "
                "transversal motions coupled off the path."},
            {"topic": "initial conditions and gains",
             "explanation":
                "The thesis gives no initial states, no K_vs and no inertias for this "
                "experiment, so its figure cannot be compared number by number; the choices "
                "are listed above. e_v(t) = e_v(0) exp((K_vs1 + K_vs2) t) of Lemma 5.3.2 holds "
                f"to {dev:.1e} m/s, from any start in the tubes (Remark 5.3.1)."},
        ],
        "figures": [{"file": fig, "caption":
                     "Figure 6.2. (a) the vehicle and (b) the arm's end effector with their "
                     "curves and starts; (c) arc-length rates; (d) |e_v| against the closed "
                     "form of Lemma 5.3.2 (log scale)."}],
        "warnings": warns,
    }


# --------------------------------------------------------------------------- 6.2.2


def _position_sync_metrics(res: Any) -> dict[str, Any]:
    t = res.t
    sig = res.signals
    veh, arm = res.system.agents
    L1, L2 = veh.length, arm.length
    e1 = np.asarray(sig["sync.error"], dtype=float)
    f, fp = _constraint_terms(res, sig["vehicle.eta"])
    e2 = sig["arm.eta_dot"] - fp * sig["vehicle.eta_dot"]
    de1 = np.abs(np.diff(e1))
    dt = float(t[1] - t[0])
    return {
        "L_u": float(L1), "L_r": float(L2),
        "e1": _error_metrics(t, e1),
        "e1_max_step": float(np.max(de1)),
        "e1_step_bound": float(np.max(np.abs(e2)) * dt),
        "wraps": {"vehicle": int(_wraps(sig["vehicle.eta"], L1).size),
                  "arm": int(_wraps(sig["arm.eta"], L2).size)},
        "dist_final": {k: float(sig[f"{k}.dist"][-1]) for k in ("vehicle", "arm")},
        "dist_max_tail": {k: steady_state(t, sig[f"{k}.dist"])["max_abs_tail"]
                          for k in ("vehicle", "arm")},
        "_e2": e2, "_f": f, "_fp": fp,
    }


def _public(m: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in m.items() if not k.startswith("_")}


def _on_manifold_metrics(res: Any, pos: dict[str, Any]) -> dict[str, Any]:
    t = res.t
    sig = res.signals
    chart = np.asarray(sig["vehicle.chart"])
    idx, t_sw = _t_switches(t, chart)
    e1 = np.asarray(sig["sync.error"], dtype=float)
    e2 = pos["_e2"]
    dt = float(t[1] - t[0])
    jumps = [{"after_sample_time": t_sw[k], "to_chart": int(chart[i + 1]),
              "x4": float(sig["vehicle.x4"][i + 1]),
              "e1_step": float(e1[i + 1] - e1[i]),
              "e2_dt": float(0.5 * (e2[i] + e2[i + 1]) * dt)} for k, i in enumerate(idx)]
    singular = chart == 1
    return {
        "switches": len(idx),
        "switch_times": t_sw,
        "e1_across_switches": jumps,
        "max_abs": {k: float(np.max(np.abs(sig[f"vehicle.{k}"])))
                    for k in ("xi1", "xi1_dot", "dist")},
        "max_abs_in_singular_chart": ({k: float(np.max(np.abs(sig[f"vehicle.{k}"][singular])))
                                       for k in ("xi1", "xi1_dot", "l", "theta_tilde")}
                                      if singular.any() else None),
        "arm_max_dist": float(np.max(sig["arm.dist"])),
        "t_switch": t_sw,
    }


def _eta_panel(res: Any, pos: dict[str, Any]) -> Callable[[Any], None]:
    t = res.t
    sig = res.signals
    L1, L2 = pos["L_u"], pos["L_r"]

    def panel(ax: Any) -> None:
        def broken(y: np.ndarray, L: float) -> np.ndarray:
            y = np.asarray(y, dtype=float).copy()
            y[_wraps(y, L) + 1] = np.nan
            return y

        fr = np.mod(pos["_f"], L2)
        ax.plot(t, broken(sig["vehicle.eta"], L1), color=rf.COLORS["vehicle"], lw=1.3,
                label="eta_u, vehicle (m)")
        ax.plot(t, broken(sig["arm.eta"], L2), color=rf.COLORS["arm"], lw=1.3,
                label="eta_r, arm (m)")
        ax.plot(t, broken(fr, L2), color="k", ls="--", lw=0.9, label="f(eta_u) mod L_r (m)")
        ax.set_ylabel("arc length (m)")
        ax.set_title("(d) tangential states (wrapped into [0, L))")
        ax.legend(loc="best", fontsize="small")

    return panel


def _e1_panel(res: Any, label: str, wraps_at: Sequence[float] = ()) -> Callable[[Any], None]:
    t = res.t

    def panel(ax: Any) -> None:
        rf._log(ax, t, res.signals["sync.error"], color=rf.COLORS["sync"], lw=1.3,
               label="|e1| (m), e1 wrapped into (-L_r/2, L_r/2]")
        for k, tw in enumerate(wraps_at):
            ax.axvline(tw, color="0.5", ls=":", lw=0.9,
                       label="eta_u wraps (vehicle passes l = 0)" if k == 0 else None)
        ax.set_ylabel("|e1| (m)")
        ax.set_title(f"(c) synchronization error, {label} (log scale)")
        ax.legend(loc="best", fontsize="small")

    return panel


def _on_manifold_figures(out_dir: Path, res: Any, om: dict[str, Any], n1: str, n2: str,
                         what: str) -> list[dict[str, str]]:
    band = float(res.system.agents[0].singular.band)
    f1 = rf.on_manifold_transversal_figure(
        out_dir, n1, res, om["t_switch"], band,
        f"Figure {n1[4:7].replace('_', '.')}: {what}, started on the paths: chart switches")
    f2 = rf.on_manifold_error_figure(
        out_dir, n2, res, om["t_switch"],
        f"Figure {n2[4:7].replace('_', '.')}: {what}: e1 is continuous across the switches")
    return [
        {"file": f1, "caption": f"(a) |xi1|, |xi1_dot| and the distance of the vehicle to its "
                                f"path (log scale); (b) its speed x4 with the band +-{band:g} "
                                "m/s and the active chart. Dotted: chart switches."},
        {"file": f2, "caption": "(a) |e1| over the run (log scale); (b) e1 at every output "
                                "sample around the switches (linear scale)."},
    ]


def _switch_rows(om: dict[str, Any]) -> list[list[str]]:
    return [[f"{j['after_sample_time']:.2f} s", str(j["to_chart"]), f"{j['x4']:+.4f}",
             f"{j['e1_step']:+.2e}", f"{j['e2_dt']:+.2e}"] for j in om["e1_across_switches"]]


_SWITCH_COLS = ["first sample after the switch", "to chart", "x4 there (m/s)",
                "e1 step over that sample (m)", "e2 dt over that sample (m)"]


def _crossing_info(curve: Any) -> dict[str, Any]:
    rep = curve.check(allow_self_intersection=True)
    out = []
    for la, lb, pt in rep.crossings:
        sa, sb = np.asarray(curve.arc_length(np.array([la, lb])), dtype=float)
        out.append({"lam": [float(la), float(lb)], "arc_length": [float(sa), float(sb)],
                    "point": [float(v) if abs(v) > 1e-12 else 0.0 for v in pt]})
    return {"simple": bool(rep.simple), "crossings": out, "reach": float(rep.reach),
            "max_curvature": float(rep.max_curvature),
            "messages": [" ".join(m.split()) for m in rep.messages]}


def _projection_comparison(res: Any, crossings: list[dict[str, Any]]) -> dict[str, Any]:
    veh = res.system.agents[0]
    c = veh.curve
    lam_t = np.asarray(res.private["vehicle._lam"], dtype=float)
    Y = rf.output_path(res, "vehicle")
    lam_g, _ = c.closest_parameter(Y)
    P = c.period
    diff = np.mod(np.asarray(lam_g) - lam_t + 0.5 * P, P) - 0.5 * P
    passes = 0
    for cr in crossings:
        for la in cr["lam"]:
            k = np.floor((lam_t - la) / P)
            passes += int(np.count_nonzero(np.diff(k) != 0))
    return {"samples": int(lam_t.size), "tracked_parameter_range": [float(lam_t.min()),
                                                                    float(lam_t.max())],
            "passes_through_the_crossing": passes,
            "samples_where_global_differs": int(np.count_nonzero(np.abs(diff) > 1e-6)),
            "max_parameter_difference": float(np.max(np.abs(diff)))}


def linear_constraint(out_dir: Path, *, quick: bool = False) -> dict[str, Any]:
    """Section 6.2.2, linear constraint (Figures 6.3-6.5).

    The bundled ``linear-constraint`` (limacons, (5.12), the arm paces) and
    ``linear-constraint-on-manifold`` (started on the paths, unsynchronized, the vehicle
    reversing through the singular chart).
    """
    out_dir = Path(out_dir)
    T = horizon("6.2.2", quick)
    ov = {"simulation.t_final": T} if quick else {}
    data, rec = _variant("linear-constraint", "linear constraint (Figure 6.3)", ov)
    res, warns = _simulate(data)
    data2, rec2 = _variant("linear-constraint-on-manifold",
                           "linear constraint on the manifold (Figures 6.4, 6.5)", ov)
    res2, warns2 = _simulate(data2)
    warns += [w for w in warns2 if w not in warns]
    veh = res.system.agents[0]
    cross = _crossing_info(veh.curve)
    proj = _projection_comparison(res, cross["crossings"])
    pos = _position_sync_metrics(res)
    pos2 = _position_sync_metrics(res2)
    om = _on_manifold_metrics(res2, pos2)
    stated = {s.symbol: s.value for s in tv.STATED_LENGTHS
              if s.experiment == "6.2.2 linear constraint"}
    node = cross["crossings"][0] if cross["crossings"] else None
    marks = ([(np.asarray(node["point"]), "self-intersection (0, 0)", "kx")] if node else [])
    fig = rf.pair_figure(out_dir, "fig_6_3.png", res, _e1_panel(res, "linear constraint"),
                        _eta_panel(res, pos),
                        "Figure 6.3: position synchronization, eta_r = (L_r / L_u) eta_u, "
                        "linear law (5.12)", vehicle_marks=marks)
    figs = [{"file": fig, "caption": "Figure 6.3. (a) vehicle on its limacon (crossing "
                                     "marked), (b) arm, (c) |e1| (log scale), (d) eta_u, eta_r "
                                     "and f(eta_u)."}]
    figs += _on_manifold_figures(out_dir, res2, om, "fig_6_4.png", "fig_6_5.png",
                                 "linear constraint")
    figs[1]["caption"] = "Figure 6.4. " + figs[1]["caption"]
    figs[2]["caption"] = "Figure 6.5. " + figs[2]["caption"]
    e1m, e1m2 = pos["e1"], pos2["e1"]
    node_txt = (f"({node['point'][0]:g}, {node['point'][1]:g}) at l = {node['lam'][0]:.6f} "
                f"and {node['lam'][1]:.6f} (arc lengths {node['arc_length'][0]:.4f} and "
                f"{node['arc_length'][1]:.4f} m)" if node else "none found")
    sw_steps = [abs(j["e1_step"]) for j in om["e1_across_switches"]]
    sw_txt = (f"the largest step of e1 over a sample containing a switch is "
              f"{max(sw_steps):.1e} m, no more than the motion e2 dt over that sample, and "
              f"the largest step over the whole run is {pos2['e1_max_step']:.1e} m"
              if sw_steps else "no switch occurred within the horizon")
    d0 = {k: float(res.signals[f"{k}.dist"][0]) for k in ("vehicle", "arm")}
    summary = (
        f"Both linear-constraint scenarios were run for {T:g} s. With the vehicle "
        f"{100 * d0['vehicle']:.1f} cm off its limacon and the arm {100 * d0['arm']:.1f} cm "
        f"off its curve, e1 settles from {e1m['initial']:+.3f} "
        f"m in {_fmt_s(e1m['settling_time_initial_reference'], T)} to "
        f"{e1m['steady_state']['final']:.1e} m. "
        f"The vehicle's limacon crosses itself at {node_txt}; the tracked projection follows "
        f"the vehicle through the crossing {proj['passes_through_the_crossing']} times. "
        f"Started on the paths, the vehicle passes through the singular chart "
        f"({om['switches']} switches) with |xi1| <= {om['max_abs']['xi1']:.1e} m; "
        f"{sw_txt}.")
    return {
        "id": "6.2.2-linear",
        "key": "linear_constraint",
        "title": "Position synchronization with the linear constraint",
        "thesis_section": "6.2.2 (linear constraint): Figures 6.3, 6.4 and 6.5",
        "summary": summary,
        "scenarios": [rec, rec2],
        "design_choices": [
            {"choice": "constraint and law",
             "value": f"f(s) = (L2/L1) s with the computed L1 = {pos['L_u']:.6f}, L2 = "
                      f"{pos['L_r']:.6f} m; linear law (5.12), k_e1 = k_e2 = -1; the arm paces: "
                      "v_r = -(eta_r' - 0.1) - e1, v_u = (L_u/L_r)(v_r - u_e)",
             "reason": "the split printed in 6.2.2 (MATH_NOTES.md 8); gains not given in the "
                       "thesis, those of section 5.2"},
            {"choice": "vehicle start (Figure 6.3)",
             "value": f"x(0) = {data['agents']['vehicle']['initial_state']}",
             "reason": "not given in the thesis: 0.015 m outside the outer loop at l = 0, within "
                       "1/max curvature (0.025 m) because the limacon's reach is 0"},
            *_arm_choices(data, res, "not given in the thesis: inverse kinematics (q4 = 0, "
                                     "elbow up) of a point 0.015 m off the curve near l = pi/2"),
            {"choice": "projection", "value": "tracked (window P/16 around the last parameter)",
             "reason": "the vehicle's limacon crosses itself, so the global closest-point map "
                       "jumps at the crossing (MATH_NOTES.md 4)"},
            {"choice": "on-manifold run (Figures 6.4, 6.5)",
             "value": f"vehicle x(0) = {data2['agents']['vehicle']['initial_state']} (on the "
                      "path at l = pi/2, backing up at 0.05 m/s), arm on its curve at l = 0, "
                      "e1(0) = " + f"{e1m2['initial']:+.3f} m; singular band 0.01 m/s, "
                      "hysteresis 2",
             "reason": "the thesis does not give the starts; backing up makes the vehicle stop "
                       "and reverse, so it passes through the singular chart as in Figure 6.4"},
            {"choice": "horizon", "value": f"{T:g} s", "reason": "the bundled scenarios'"
                                                                  + (" / 10 (quick)" if quick
                                                                     else "")},
        ],
        "definitions": [
            {"term": "e1", "meaning": "eta_r - f(eta_u) wrapped into (-L_r/2, L_r/2] (the "
                                      "sync.error column); e2 = eta_r' - f'(eta_u) eta_u'"},
            {"term": "settling time of e1", "meaning": "the contract's: last time |e1| is above "
                                                       "2% of |e1(0)|"},
            {"term": "switch", "meaning": "a change of the vehicle's chart between two output "
                                          "samples (0.01 s apart)"},
        ],
        "results": {"horizon": T, "self_intersection": cross, "projection": proj,
                    "sync": _public(pos), "on_manifold": {"sync": _public(pos2),
                                                          **{k: v for k, v in om.items()
                                                             if k != "t_switch"}}},
        "thesis": {"L_u": stated.get("L_u"), "L_r": stated.get("L_r"),
                   "singular_band": 0.01,
                   "claims": ["the robots get on and follow their paths; e1 -> 0 (Figure 6.3)",
                              "the jumps of e1 coincide with the robots passing their starting "
                              "points and do not spoil its continuity",
                              "started on the manifolds, xi1 and xi2 stay 0 through the "
                              "switches (Figure 6.4) and e1 -> 0 (Figure 6.5)"]},
        "tables": [
            {"title": "Linear constraint (Figure 6.3)",
             "columns": ["quantity", "ours", "thesis"],
             "rows": [["L_u (m)", f"{pos['L_u']:.6f}", f"{stated.get('L_u', float('nan')):.4f}"],
                      ["L_r (m)", f"{pos['L_r']:.6f}", f"{stated.get('L_r', float('nan')):.4f}"],
                      ["self-intersection of the vehicle's limacon", node_txt,
                       "not mentioned (Assumption 1 requires Jordan curves)"],
                      ["passes through the crossing / samples where the global projection "
                       "would pick another branch",
                       f"{proj['passes_through_the_crossing']} / "
                       f"{proj['samples_where_global_differs']}", "-"],
                      ["e1(0) (m)", f"{e1m['initial']:+.4f}", "not stated"],
                      ["2% settling time of e1",
                       _fmt_s(e1m["settling_time_initial_reference"], T), "not stated"],
                      [f"e1 at {T:g} s (m)", _fmt_e(e1m["steady_state"]["final"]), "-> 0"],
                      ["largest step of e1 between samples (m)", f"{pos['e1_max_step']:.1e}",
                       "jumps at the start points"],
                      ["wraps of eta_u / eta_r", f"{pos['wraps']['vehicle']} / "
                                                 f"{pos['wraps']['arm']}", "-"],
                      ["final distance to the curve, vehicle / arm (m)",
                       f"{pos['dist_final']['vehicle']:.1e} / {pos['dist_final']['arm']:.1e}",
                       "0"]],
             "note": ""},
            {"title": "Started on the paths (Figures 6.4, 6.5)",
             "columns": ["quantity", "ours", "thesis"],
             "rows": [["chart switches", str(om["switches"]), "several (Figure 6.4)"],
                      ["max |xi1| / |xi1_dot| of the vehicle over the run",
                       f"{om['max_abs']['xi1']:.1e} m / {om['max_abs']['xi1_dot']:.1e} m/s",
                       "0"],
                      ["max |l| / |theta_tilde| in the singular chart",
                       (f"{om['max_abs_in_singular_chart']['l']:.1e} m / "
                        f"{om['max_abs_in_singular_chart']['theta_tilde']:.1e} rad")
                       if om["max_abs_in_singular_chart"] else "never in it", "0"],
                      ["max distance of the arm to its curve (m)", f"{om['arm_max_dist']:.1e}",
                       "0"],
                      ["e1(0) (m)", f"{e1m2['initial']:+.4f}", "not stated"],
                      ["2% settling time of e1",
                       _fmt_s(e1m2["settling_time_initial_reference"], T), "not stated"],
                      [f"e1 at {T:g} s (m)", _fmt_e(e1m2["steady_state"]["final"]), "-> 0"]],
             "note": ""},
            {"title": "e1 across the chart switches", "columns": _SWITCH_COLS,
             "rows": _switch_rows(om),
             "note": "A jump of e1 would show as a step much larger than e2 dt."},
        ],
        "differences": [
            {"topic": "the vehicle's path is not a Jordan curve",
             "explanation":
                "r = 0.2 + 0.3 cos l is negative for cos l < -2/3, so the limacon has an inner "
                f"loop and crosses itself at {node_txt}; its reach is 0 and the thesis's "
                "Assumption 1 fails for its own example. The global closest-point map jumps "
                "between branches there. syncpath tracks the projection (warm start, window "
                f"P/16): the vehicle passes the crossing {proj['passes_through_the_crossing']} "
                "times and stays on its branch; at "
                f"{proj['samples_where_global_differs']} of {proj['samples']} samples (at the "
                "node itself) the global projection would have returned the other branch, "
                f"{proj['max_parameter_difference']:.2f} rad of parameter away. The scenario "
                "check warns about the crossing."},
            {"topic": "jumps of e1",
             "explanation":
                "The thesis's e1 jumps whenever a robot passes its starting point, because it "
                "is not wrapped. On the cylinder e1 and e1 + L_r are the same configuration; "
                "syncpath wraps e1 into (-L_r/2, L_r/2], and the largest step between samples "
                f"is {pos['e1_max_step']:.1e} m over {pos['wraps']['vehicle']} wraps of eta_u "
                f"and {pos['wraps']['arm']} of eta_r, within the bound max|e2| dt = "
                f"{pos['e1_step_bound']:.1e} m."},
            {"topic": "lengths",
             "explanation":
                f"The computed L_u = {pos['L_u']:.6f} m and L_r = {pos['L_r']:.6f} m agree with "
                "the stated 2.1010 and 1.6891 to their four decimals; the constraint uses the "
                "computed values."},
            {"topic": "the on-manifold run",
             "explanation":
                "The thesis does not give the starts of Figures 6.4 and 6.5. Here the vehicle "
                "starts on its path backing up, stops and reverses; in the band |x4| <= 0.01 "
                "m/s the singular chart's (5.2) keeps l and theta_tilde at their initial 0 "
                f"(max {om['max_abs']['xi1']:.1e} m off the path over the run), and "
                f"{sw_txt}: e1 is continuous across the switches, as in Figure 6.5."},
        ],
        "figures": figs,
        "warnings": warns,
    }


def nonlinear_constraint(out_dir: Path, *, quick: bool = False) -> dict[str, Any]:
    """Section 6.2.2, nonlinear constraint ``f = L2 s^2 / L1^2`` (Figures 6.6-6.8).

    ``f`` is not a circle map (MATH_NOTES.md 6): ``e2`` jumps by ``(2 L2 / L1) eta_u'``
    whenever ``eta_u`` wraps; the jumps are measured and compared with that value.
    """
    out_dir = Path(out_dir)
    T = horizon("6.2.2", quick)
    ov = {"simulation.t_final": T} if quick else {}
    data, rec = _variant("nonlinear-constraint", "nonlinear constraint (Figure 6.6)", ov)
    res, warns = _simulate(data)
    data2, rec2 = _variant("nonlinear-constraint-on-manifold",
                           "nonlinear constraint on the manifold (Figures 6.7, 6.8)", ov)
    res2, warns2 = _simulate(data2)
    warns += [w for w in warns2 if w not in warns]
    pos = _position_sync_metrics(res)
    pos2 = _position_sync_metrics(res2)
    om = _on_manifold_metrics(res2, pos2)
    con = res.system.graph.constraints[0]
    L1, L2 = pos["L_u"], pos["L_r"]
    f0, fp0, _ = con(0.0)
    fL, fpL, fppL = con(L1)

    def e2_jumps(r: Any, p: dict[str, Any]) -> list[dict[str, float]]:
        eta, etad = r.signals["vehicle.eta"], r.signals["vehicle.eta_dot"]
        out = []
        for i in _wraps(eta, p["L_u"]):
            pred = -(p["_fp"][i + 1] - p["_fp"][i]) * 0.5 * (etad[i] + etad[i + 1])
            out.append({"time": float(r.t[i + 1]), "observed": float(p["_e2"][i + 1] -
                                                                     p["_e2"][i]),
                        "predicted": float(pred), "eta_u_dot": float(etad[i])})
        return out

    jumps = e2_jumps(res, pos)
    jumps2 = e2_jumps(res2, pos2)
    wrap_times = [j["time"] for j in jumps]
    stated = {s.symbol: s.value for s in tv.STATED_LENGTHS
              if s.experiment == "6.2.2 nonlinear constraint"}
    arm_621 = float(_curve_length({"type": "expression", "components": [
        "0.6*cos(t)", "0.3*sin(t)", "0.3*cos(t)+0.07"]}))

    fig = rf.pair_figure(out_dir, "fig_6_6.png", res, _e1_panel(res, "nonlinear constraint",
                                                             wrap_times),
                        _eta_panel(res, pos),
                        "Figure 6.6: position synchronization, eta_r = L_r eta_u^2 / L_u^2, "
                        "linear law (5.12)")
    e2fig = _e2_figure(out_dir, "fig_6_6_e2.png", res, pos, jumps)
    figs = [{"file": fig, "caption": "Figure 6.6. (a) vehicle, (b) arm, (c) |e1| (log scale; "
                                     "dotted: wraps of eta_u), (d) eta_u, eta_r and f(eta_u)."},
            {"file": e2fig, "caption": "The velocity error e2 = eta_r' - f'(eta_u) eta_u' "
                                       "jumps at every wrap of eta_u (not a thesis figure)."}]
    figs += _on_manifold_figures(out_dir, res2, om, "fig_6_7.png", "fig_6_8.png",
                                 "nonlinear constraint")
    figs[2]["caption"] = "Figure 6.7. " + figs[2]["caption"]
    figs[3]["caption"] = "Figure 6.8. " + figs[3]["caption"]
    e1m, e1m2 = pos["e1"], pos2["e1"]
    rel = [abs(j["observed"] - j["predicted"]) / abs(j["predicted"]) for j in jumps
           if j["predicted"] != 0.0]
    if jumps:
        obs = ", ".join(f"{j['observed']:+.4f}" for j in jumps)
        when = ", ".join(f"{j['time']:.2f}" for j in jumps)
        pred = ", ".join(f"{j['predicted']:+.4f}" for j in jumps)
        jump_txt = (f"e2 jumps by {obs} m/s at t = {when} s, against the predicted "
                    f"(2 L_r / L_u) eta_u' = {pred} m/s (within {max(rel):.1%}; the rest is "
                    "the continuous change of e2 over one 0.01 s sample)")
    else:
        jump_txt = f"eta_u does not wrap within the {T:g} s horizon, so no jump of e2 occurs"
    sw_steps = [abs(j["e1_step"]) for j in om["e1_across_switches"]]
    summary = (
        f"Both nonlinear-constraint scenarios were run for {T:g} s. f(s) = L_r s^2 / L_u^2 "
        f"with the computed L_u = {L1:.6f} m and L_r = {L2:.6f} m (not the stated 3.1622) "
        f"has f'(0) = {fp0:g} but f'(L_u) = {fpL:.4f}: it is not a circle map. {jump_txt}. "
        f"e1 stays continuous (largest step {pos['e1_max_step']:.1e} m)"
        + (", but it is kicked away from 0 at each wrap, so it does not converge"
           if jumps else "") +
        f": max |e1| over the last 10% is {e1m['steady_state']['max_abs_tail']:.1e} m. "
        f"Started on the paths, the vehicle "
        f"switches charts {om['switches']} times and stays within "
        f"{om['max_abs']['dist']:.1e} m of its path.")
    return {
        "id": "6.2.2-nonlinear",
        "key": "nonlinear_constraint",
        "title": "Position synchronization with the nonlinear constraint",
        "thesis_section": "6.2.2 (nonlinear constraint): Figures 6.6, 6.7 and 6.8",
        "summary": summary,
        "scenarios": [rec, rec2],
        "design_choices": [
            {"choice": "constraint and law",
             "value": "f(s) = L2/L1^2 s^2 with computed lengths; linear law (5.12), k_e1 = k_e2 "
                      "= -1; the vehicle paces, v_u = -(eta_u' - 0.2) - e1, the arm enforces "
                      "v_r = u_e + f'' eta_u'^2 + f' v_u",
             "reason": "the thesis's split; it does not say which u_e it used; f' = 0 at s = 0 "
                       "rules out the arm as pacer (division by f')"},
            {"choice": "vehicle start (Figure 6.6)",
             "value": f"x(0) = {data['agents']['vehicle']['initial_state']}",
             "reason": "not given in the thesis: 0.1 m outside the ellipse at l = 0"},
            *_arm_choices(data, res, "not given in the thesis: inverse kinematics (q4 = 0, "
                                     "elbow up) of a point 0.02 m off the curve at l = 0.4"),
            {"choice": "on-manifold run (Figures 6.7, 6.8)",
             "value": f"vehicle x(0) = {data2['agents']['vehicle']['initial_state']}, arm on its "
                      f"curve at l = pi/2, e1(0) = {e1m2['initial']:+.3f} m",
             "reason": "the thesis does not give the starts; the pacer's coupling to e1 makes "
                       "the vehicle brake and reverse, through the singular chart"},
            {"choice": "horizon", "value": f"{T:g} s", "reason": "the bundled scenarios'"
                                                                  + (" / 10 (quick)" if quick
                                                                     else "")},
        ],
        "definitions": [
            {"term": "e1, e2", "meaning": "e1 = eta_r - f(eta_u) wrapped into (-L_r/2, L_r/2]; "
                                          "e2 = eta_r' - f'(eta_u) eta_u' with eta_u wrapped "
                                          "into [0, L_u) (computed from the recorded signals)"},
            {"term": "jump of e2", "meaning": "e2 after minus e2 before, over the output sample "
                                              "in which eta_u wraps; predicted -(f'(after) - "
                                              "f'(before)) eta_u'"},
        ],
        "results": {"horizon": T,
                    "constraint": {"f(0)": float(f0), "f(L_u)": float(fL), "f'(0)": float(fp0),
                                   "f'(L_u)": float(fpL), "f''": float(fppL),
                                   "is_circle_map": bool(con.is_circle_map),
                                   "winding": int(con.winding)},
                    "e2_jumps": jumps, "sync": _public(pos),
                    "on_manifold": {"sync": _public(pos2), "e2_jumps": jumps2,
                                    **{k: v for k, v in om.items() if k != "t_switch"}}},
        "thesis": {"L_u": stated.get("L_u"), "L_r": stated.get("L_r"),
                   "printed_v_r": "u_e + 2 (L_r/L_u^2) eta_u'^2 + (L_r/L_u^2) eta_u v_u",
                   "claims": ["e1 converges to 0 (Figure 6.6(c))",
                              "the jumps of e1 coincide with the eta_1 states passing their "
                              "starting points",
                              "started on the manifolds, the systems stay on their paths and "
                              "synchronize through the switches (Figures 6.7, 6.8)"]},
        "tables": [
            {"title": "Nonlinear constraint (Figure 6.6)",
             "columns": ["quantity", "ours", "thesis"],
             "rows": [["L_u (m)", f"{L1:.6f}", f"{stated.get('L_u', float('nan')):.4f}"],
                      ["L_r (m)", f"{L2:.6f}", f"{stated.get('L_r', float('nan')):.4f}"],
                      ["f(L_u) - f(0) (m)", f"{fL - f0:.6f}", "L_r"],
                      ["f'(0), f'(L_u)", f"{fp0:g}, {fpL:.4f}", "-"],
                      ["circle map", str(bool(con.is_circle_map)), "assumed"],
                      ["e1(0) (m)", f"{e1m['initial']:+.4f}", "not stated"],
                      [f"max |e1| over the last 10% of {T:g} s (m)",
                       _fmt_e(e1m["steady_state"]["max_abs_tail"]), "-> 0"],
                      ["largest step of e1 between samples (m)", f"{pos['e1_max_step']:.1e}",
                       "jumps at the start points"],
                      ["wraps of eta_u / eta_r", f"{pos['wraps']['vehicle']} / "
                                                 f"{pos['wraps']['arm']}", "-"],
                      ["final distance to the curve, vehicle / arm (m)",
                       f"{pos['dist_final']['vehicle']:.1e} / {pos['dist_final']['arm']:.1e}",
                       "0"]],
             "note": ""},
            {"title": "Jumps of e2 at the wraps of eta_u",
             "columns": ["run", "t (s)", "eta_u' (m/s)", "observed jump (m/s)",
                         "predicted -(f'(after) - f'(before)) eta_u' (m/s)"],
             "rows": [[run, f"{j['time']:.2f}", f"{j['eta_u_dot']:+.4f}",
                       f"{j['observed']:+.4f}", f"{j['predicted']:+.4f}"]
                      for run, js in (("Figure 6.6", jumps), ("on the manifold", jumps2))
                      for j in js] or [["-", "no wrap within the horizon", "-", "-", "-"]],
             "note": "The observed value also contains the continuous change of e2 over one "
                     "0.01 s output sample."},
            {"title": "Started on the paths (Figures 6.7, 6.8)",
             "columns": ["quantity", "ours", "thesis"],
             "rows": [["chart switches", str(om["switches"]), "several (Figure 6.7)"],
                      ["max |xi1| / |xi1_dot| of the vehicle over the run",
                       f"{om['max_abs']['xi1']:.1e} m / {om['max_abs']['xi1_dot']:.1e} m/s",
                       "0"],
                      ["max distance of the arm to its curve (m)", f"{om['arm_max_dist']:.1e}",
                       "0"],
                      ["e1(0) (m)", f"{e1m2['initial']:+.4f}", "not stated"],
                      [f"max |e1| over the last 10% of {T:g} s (m)",
                       _fmt_e(e1m2["steady_state"]["max_abs_tail"]), "-> 0"],
                      ["largest step of e1 at a switch / over the run (m)",
                       (f"{max(sw_steps):.1e}" if sw_steps else "no switch") +
                       f" / {pos2['e1_max_step']:.1e}", "continuous"]],
             "note": ""},
            {"title": "e1 across the chart switches (on the manifold)", "columns": _SWITCH_COLS,
             "rows": _switch_rows(om), "note": ""},
        ],
        "differences": [
            {"topic": "the constraint is not a circle map",
             "explanation":
                "A constraint between the circles R mod L_u and R mod L_r is smooth only if "
                "f(s + L_u) = f(s) + k L_r with L_u-periodic f' and f''. Here f(L_u) - f(0) = "
                f"L_r (k = 1) and f'' = {fppL:.4f} 1/m is constant, but f'(0) = 0 while "
                f"f'(L_u) = 2 L_r / L_u = {fpL:.4f}. Each forward wrap of eta_u therefore "
                f"changes e2 = eta_r' - f'(eta_u) eta_u' by +(2 L_r / L_u) eta_u': {jump_txt}. "
                "The law then pulls e1 back, so e1 never converges to 0 as the thesis's Figure "
                "6.6(c) suggests: it settles between wraps and is kicked again at the next one. "
                "The scenario check warns about this (MATH_NOTES.md 6)."},
            {"topic": "jumps of e1",
             "explanation":
                "The thesis's e1 jumps at the start points because it is not wrapped; with "
                "f(L_u) = L_r the wrapped e1 is continuous (largest step between samples "
                f"{pos['e1_max_step']:.1e} m, bound max|e2| dt = {pos['e1_step_bound']:.1e} m). "
                "What does jump here is e2, which the thesis does not plot."},
            {"topic": "the stated L_r",
             "explanation":
                f"The arm's curve (0.4 cos l, 0.4 sin l, 0.2 cos l + 0.07) is {L2:.6f} m long; "
                f"the stated 3.1622 is the length of the 6.2.1 arm curve ({arm_621:.6f} m). "
                "With 3.1622 the constraint would map one lap of the vehicle onto "
                f"{3.1622 / L2:.3f} laps of the arm and would not even be continuous on the "
                "circle; syncpath uses the computed length."},
            {"topic": "the printed tangential law",
             "explanation":
                "The printed v_r = u_e + 2 (L_r/L_u^2) eta_u'^2 + (L_r/L_u^2) eta_u v_u "
                "has the correct f'' eta_u'^2 term but lacks a factor 2 in f'(eta_u) = "
                "2 (L_r/L_u^2) eta_u. syncpath uses f' and f'' from the compiled derivatives of "
                "the constraint expression."},
            {"topic": "the on-manifold run",
             "explanation":
                f"Started on the paths, the vehicle switches charts {om['switches']} times; "
                f"its distance to the path stays below {om['max_abs']['dist']:.1e} m and e1 "
                "is continuous across the switches "
                + (f"(largest step at a switch {max(sw_steps):.1e} m)" if sw_steps else
                   "(no switch within the horizon)") + ". The e2 jumps at the wraps occur here "
                "too, so e1 does not converge to 0 either."},
        ],
        "figures": figs,
        "warnings": warns,
    }


def _e2_figure(out_dir: Path, name: str, res: Any, pos: dict[str, Any],
               jumps: list[dict[str, float]]) -> str:
    t = res.t
    e2 = pos["_e2"]
    fig = rf.new_figure((9.0, 7.0))
    top, bottom = fig.subplots(2, 1)
    top.plot(t, e2, color=rf.COLORS["sync"], lw=1.0, label="e2 = eta_r' - f'(eta_u) eta_u' (m/s)")
    for k, j in enumerate(jumps):
        top.axvline(j["time"], color="0.5", ls=":", lw=0.9,
                    label="eta_u wraps" if k == 0 else None)
    top.set_xlabel("t (s)")
    top.set_ylabel("e2 (m/s)")
    top.set_title("(a) velocity error over the run")
    top.legend(loc="best", fontsize="small")
    if jumps:
        tj = jumps[0]["time"]
        keep = (t >= tj - 0.3) & (t <= tj + 0.3)
        bottom.plot(t[keep], e2[keep], ".-", color=rf.COLORS["sync"], ms=4, lw=0.8,
                    label="e2 at the output samples")
        i = int(np.argmin(np.abs(t - tj)))
        bottom.plot([t[i], t[i]], [e2[i - 1], e2[i - 1] + jumps[0]["predicted"]], color="k",
                    lw=2.0, label=f"predicted jump (2 L_r/L_u) eta_u' = "
                                  f"{jumps[0]['predicted']:+.4f} m/s")
        bottom.set_title(f"(b) around the first wrap of eta_u (t = {tj:.2f} s)")
    else:
        bottom.text(0.5, 0.5, "eta_u does not wrap within the horizon", ha="center",
                    va="center", transform=bottom.transAxes)
        bottom.set_title("(b) around the first wrap of eta_u")
    bottom.set_xlabel("t (s)")
    bottom.set_ylabel("e2 (m/s)")
    bottom.legend(loc="best", fontsize="small")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    fig.suptitle("Nonlinear constraint f = L_r s^2 / L_u^2: e2 jumps when eta_u wraps")
    return rf.save(fig, out_dir, name)


# --------------------------------------------------------------------------- lengths


#: The six curves of the thesis (MATH_NOTES.md 3), with the length stated beside each.
THESIS_CURVES: tuple[tuple[str, dict[str, Any], float | None], ...] = (
    ("6.2.1 velocity sync, vehicle", {"type": "ellipse", "a": 0.6, "b": 0.3}, None),
    ("6.2.1 velocity sync, arm", {"type": "expression", "components": [
        "0.6*cos(t)", "0.3*sin(t)", "0.3*cos(t)+0.07"]}, None),
    ("6.2.2 linear constraint, vehicle (L_u)", {"type": "expression", "components": [
        "(0.2 + 0.3*cos(t))*cos(t)", "(0.2 + 0.3*cos(t))*sin(t)"]}, tv.STATED_LENGTHS[0].value),
    ("6.2.2 linear constraint, arm (L_r)", {"type": "expression", "components": [
        "(0.2 + 0.05*cos(t))*cos(t)", "(0.2 + 0.05*cos(t))*sin(t) + 0.6",
        "(0.25 + 0.1*cos(t))*cos(t)"]}, tv.STATED_LENGTHS[1].value),
    ("6.2.2 nonlinear constraint, vehicle (L_u)", {"type": "ellipse", "a": 0.6, "b": 0.3},
     tv.STATED_LENGTHS[2].value),
    ("6.2.2 nonlinear constraint, arm (L_r)", {"type": "expression", "components": [
        "0.4*cos(t)", "0.4*sin(t)", "0.2*cos(t)+0.07"]}, tv.STATED_LENGTHS[3].value),
)


def _curve_length(spec: Mapping[str, Any]) -> float:
    from ..geometry import curve

    return float(curve(dict(spec)).length)


def _quadrature_length(spec: Mapping[str, Any]) -> float:
    """An independent length: adaptive quadrature of |sigma'| over one period."""
    from scipy.integrate import quad

    from ..geometry import curve

    c = curve(dict(spec))

    def speed(lam: float) -> float:
        return float(np.linalg.norm(c.derivatives(np.array([lam]), 1)[1, 0]))

    n = 16
    edges = np.linspace(0.0, c.period, n + 1)
    return float(sum(quad(speed, a, b, epsabs=1e-14, epsrel=1e-13, limit=200)[0]
                     for a, b in itertools.pairwise(edges)))


def curve_lengths(out_dir: Path, *, quick: bool = False) -> dict[str, Any]:
    """MATH_NOTES.md 3: the lengths of the six thesis curves, stated against computed.

    Computed as ``syncpath.curve(spec).length`` and, independently, by adaptive quadrature
    of ``|sigma'|``. No figure.
    """
    rows = []
    for label, spec, stated in THESIS_CURVES:
        L = _curve_length(spec)
        q = _quadrature_length(spec)
        rows.append({"curve": label, "spec": spec, "length": L, "quadrature": q,
                     "stated": stated, "difference": None if stated is None else L - stated})
    by_label = {r["curve"]: r for r in rows}
    arm621 = by_label["6.2.1 velocity sync, arm"]["length"]
    nl_arm = by_label["6.2.2 nonlinear constraint, arm (L_r)"]
    table = [[r["curve"], f"{r['length']:.6f}", f"{r['quadrature']:.9f}",
              "(not stated)" if r["stated"] is None else f"{r['stated']:.4f}",
              "-" if r["difference"] is None else f"{r['difference']:+.6f}"] for r in rows]
    agree = [r for r in rows if r["stated"] is not None and abs(r["difference"]) < 5e-5]
    return {
        "id": "lengths",
        "key": "curve_lengths",
        "title": "Curve lengths",
        "thesis_section": "6.2.2 (stated L_u, L_r); MATH_NOTES.md 3",
        "summary": (
            f"The six curves of chapter 6 were measured. {len(agree)} of the "
            f"{len(tv.STATED_LENGTHS)} stated lengths agree with the computed ones to their "
            "four decimals; the stated "
            f"L_r = 3.1622 of the nonlinear experiment does not: that curve is "
            f"{nl_arm['length']:.6f} m long, and 3.1622 is the length of the 6.2.1 arm curve "
            f"({arm621:.6f} m)."),
        "scenarios": [],
        "design_choices": [
            {"choice": "method", "value": "syncpath.curve(spec).length (arc-length table refined "
                                          "to 1e-14 relative) and scipy quad of |sigma'| on 16 "
                                          "sub-intervals",
             "reason": "two independent computations; lengths are always computed from the "
                       "curve, never taken from the thesis"},
        ],
        "definitions": [],
        "results": {"curves": rows},
        "thesis": {"stated_lengths": [s._asdict() for s in tv.STATED_LENGTHS]},
        "tables": [{"title": "Lengths of the thesis's curves (m)",
                    "columns": ["curve", "syncpath", "quadrature", "stated in the thesis",
                                "syncpath - stated"],
                    "rows": table,
                    "note": "Section 6.2.1 states no length. 3.1622 belongs to the 6.2.1 arm "
                            f"curve ({arm621:.6f} m)."}],
        "differences": [
            {"topic": "L_r = 3.1622 of the nonlinear constraint",
             "explanation":
                f"The curve printed with it, (0.4 cos l, 0.4 sin l, 0.2 cos l + 0.07), is "
                f"{nl_arm['length']:.6f} m long (difference {nl_arm['difference']:+.4f} m). "
                f"3.1622 is the length of the 6.2.1 arm curve (0.6 cos l, 0.3 sin l, 0.3 cos l "
                f"+ 0.07), {arm621:.6f} m, rounded: the value was carried over from the other "
                "experiment. The other three stated lengths are right to four decimals."},
        ],
        "figures": [],
        "warnings": [],
    }


#: The experiments in report order: (label for the progress line, function).
EXPERIMENTS: tuple[tuple[str, Callable[..., dict[str, Any]]], ...] = (
    ("path-following controllers (5.2)", path_following),
    ("phase portrait (Figure 5.6)", phase_portrait),
    ("velocity synchronization (6.2.1)", velocity_sync),
    ("linear position constraint (6.2.2)", linear_constraint),
    ("nonlinear position constraint (6.2.2)", nonlinear_constraint),
    ("curve lengths (6.2.2)", curve_lengths),
)
