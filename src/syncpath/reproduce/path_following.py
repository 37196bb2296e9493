"""Section 5.2: the path-following laws (5.1) and (5.2) on the unit circle.

Tables 5.1 and 5.2 and Figures 5.1-5.3: both laws from the five initial conditions of the
tables and from the start of Figure 5.1, compared with the thesis's numbers and with the
exact response of the linear closed loop.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import figures as rf
from . import settling_search
from . import thesis_values as tv
from .common import BAND, fmt_e, fmt_s, fmt_signed, horizon, simulate, variant
from .metrics import analytic_settling_time, error_metrics, linear_solution

__all__ = ["path_following"]


# --------------------------------------------------------------------------- 5.2


def _circle_state_errors(x0: Sequence[float]) -> tuple[float, float]:
    """xi1 = x1^2 + x2^2 - 1 and its rate at a unicycle state (exact)."""
    x1, x2, x3, x4 = map(float, x0)
    return x1 * x1 + x2 * x2 - 1.0, 2.0 * x4 * (x1 * math.cos(x3) + x2 * math.sin(x3))


def _unicycle_row(reg: Any, sing: Any, x0: Sequence[float], K1: float, K2: float,
                  T: float) -> dict[str, Any]:
    t = reg.t
    xi0, xid0 = _circle_state_errors(x0)
    lin = linear_solution(K1, K2, xi0, xid0)
    dlin = linear_solution(K1, K2, xid0, K1 * xi0 + K2 * xid0)
    sr, ss = reg.signals, sing.signals
    path_r = error_metrics(t, sr["vehicle.xi1"])
    path_r["analytic_settling_time"] = analytic_settling_time(K1, K2, xi0, xid0)
    path_r["analytic_value_at_horizon"] = float(lin(T))
    path_r["max_deviation_from_analytic"] = float(np.max(np.abs(sr["vehicle.xi1"] - lin(t))))
    orient_r = error_metrics(t, sr["vehicle.xi1_dot"])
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
        "singular": {"path_error": error_metrics(sing.t, ss["vehicle.l"]),
                     "orientation_error": error_metrics(sing.t, ss["vehicle.theta_tilde"]),
                     "charts_used": sorted({int(c) for c in ss["vehicle.chart"]})},
    }


def _count(n: int) -> str:
    """A small count in words (as the report's prose writes them)."""
    return {1: "one", 2: "two", 3: "three", 4: "four", 5: "five"}.get(n, str(n))


def _search_table(search: dict[str, Any]) -> dict[str, Any]:
    """The table of :func:`.settling_search.candidates`, the thesis's numbers first."""

    def t(x: float | None) -> str:
        return "-" if x is None else f"{x:.2f}"

    def final(xs: list[float | None]) -> str:
        known = [x for x in xs if x is not None]
        if not known:
            return "-"
        lo, hi = f"{min(known):+.1e}", f"{max(known):+.1e}"
        return lo if lo == hi else f"{lo} to {hi}"

    rows = [["thesis (Tables 5.1 / 5.2)",
             *[f"{a.settling_regular:.2f} / {b.settling_regular:.2f}"
               for a, b in zip(tv.TABLE_5_1, tv.TABLE_5_2, strict=True)],
             tv.table_range(tv.TABLE_5_1, "steady_regular", "{:.2e}") + " (time not stated)"]]
    rows += [[c["name"], *[f"{t(p)} / {t(o)}" for p, o in zip(c["path"], c["orientation"],
                                                              strict=True)],
              final(c["final_xi1"])] for c in search["candidates"]]
    return {
        "title": "What could produce the thesis's (5.1) settling times",
        "columns": ["candidate", *[text for text, _ in tv.INITIAL_CONDITIONS],
                    f"xi1 at {search['horizon']:g} s (m^2)"],
        "rows": rows,
        "note": "2% settling times (s) of the path error xi1 / the orientation error xi1_dot "
                "under (5.1), from an independent model of the experiment "
                "(syncpath.reproduce.settling_search), over "
                f"{search['horizon']:g} s (also in a quick run); the first row is the "
                "thesis's. Each candidate changes one thing from the exact response, the last "
                "two; '-': not integrated."}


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
            data, rec = variant(based, f"{label}, {based.split('-')[1]} law",
                                 {"simulation.t_final": T,
                                  "agents.vehicle.initial_state": [float(v) for v in x0]},
                                 name=f"{based}-{tag}")
            res, w = simulate(data)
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

    # what could produce the thesis's (5.1) settling times (an independent model)
    search = settling_search.candidates([x0 for _, x0 in tv.INITIAL_CONDITIONS])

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
        settle_cells = [r["initial_condition"], fmt_signed(reg_m["initial"]),
                        fmt_signed(sing_m["initial"]),
                        f"{thesis.settling_regular:.2f} s", fmt_s(reg_m["settling_time"], T)]
        if analytic:
            settle_cells.append(fmt_s(reg_m["analytic_settling_time"]))
        settle_cells += [f"{thesis.settling_singular:.2f} s",
                         fmt_s(sing_m["settling_time"], T)]
        ss_cells = [r["initial_condition"], fmt_e(thesis.steady_regular),
                    fmt_e(reg_m["steady_state"]["final"]),
                    fmt_e(reg_m["steady_state"]["max_abs_tail"]),
                    fmt_e(thesis.steady_singular),
                    fmt_e(sing_m["steady_state"]["final"]),
                    fmt_e(sing_m["steady_state"]["max_abs_tail"])]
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
        _search_table(search),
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
    cands = {c["key"]: c for c in search["candidates"]}
    thesis_path = [r.settling_regular for r in tv.TABLE_5_1]
    thesis_orient = [r.settling_regular for r in tv.TABLE_5_2]
    one = cands["band_0.01"]
    gaps = [(abs(ours - th), table, text, th, ours)
            for table, ours_list, th_list in (("5.1", one["path"], thesis_path),
                                              ("5.2", one["orientation"], thesis_orient))
            for (text, _), ours, th in zip(tv.INITIAL_CONDITIONS, ours_list, th_list,
                                           strict=True)]
    near = [g for g in gaps if g[0] <= 0.1]
    mid = [g for g in gaps if 0.1 < g[0] <= 0.3]
    far = [g for g in gaps if g[0] > 0.3]
    far_txt = "; ".join(f"Table {tb}, {text}: the thesis's {th:.2f} s against {ours:.2f} s"
                        for _, tb, text, th, ours in far)
    loose = cands["loose_solver"]
    loose1 = cands["loose_solver_band_0.01"]
    zoh = cands["zoh"]
    by_step = search["loose_solver_final_xi1_by_step"]
    zero_idx = [k for k, r in enumerate(rows) if abs(r["xi1_dot_0"]) < 1e-12]
    odd = next(k for k in range(len(rows)) if k not in zero_idx)
    # starts with the same (xi1, xi1_dot), hence the same xi1(t) (rows 3 and 4 of the tables)
    twins = next(([i, j] for i in range(len(rows)) for j in range(i + 1, len(rows))
                  if abs(rows[i]["xi1_0"] - rows[j]["xi1_0"]) < 1e-12
                  and abs(rows[i]["xi1_dot_0"] - rows[j]["xi1_dot_0"]) < 1e-12), [])
    twin_txt = " and ".join(rows[k]["initial_condition"] for k in twins)
    twin_thesis = " and ".join(f"{thesis_path[k]:.2f}" for k in twins)

    finals = [(r["regular"]["path_error"]["steady_state"]["final"],
               r["regular"]["path_error"]["analytic_value_at_horizon"]) for r in rows]
    max_dev_final = max(abs(f - a) for f, a in finals)
    floor_reached = max(abs(a) for _, a in finals) < 10.0 * max_dev_final

    def span(xs: list[float | None]) -> str:
        known = [x for x in xs if x is not None]
        if not known:
            return "-"
        lo, hi = min(known), max(known)
        return f"{lo:.2f}" if round(lo, 2) == round(hi, 2) else f"{lo:.2f}-{hi:.2f}"

    need = [math.log(1.0 / BAND) / r.settling_singular / -slow for r in tv.TABLE_5_1]
    need_lo, need_hi = min(need), max(need)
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
            f"same {an_reg[zero_idx[0]]:.2f} s, where the thesis reports "
            f"{_count(len({thesis_path[k] for k in zero_idx}))} different values "
            f"({min(thesis_path[k] for k in zero_idx):.2f}-"
            f"{max(thesis_path[k] for k in zero_idx):.2f} s); the remaining start, "
            f"{rows[odd]['initial_condition']}, gives {an_reg[odd]:.2f} s against the "
            f"thesis's {thesis_path[odd]:.2f} s. The orientation "
            "error xi1_dot solves the same equation, from (xi1_dot(0), -xi1(0) - xi1_dot(0)); "
            "it settles in " + ", ".join(f"{x:.2f}" for x in an_or_zero) + " s for the starts "
            f"at rest in xi1_dot and {an_or[odd]:.2f} s for {rows[odd]['initial_condition']}, "
            "against the thesis's "
            f"{tv.table_range(tv.TABLE_5_2, 'settling_regular')} s (Table 5.2), which again "
            "differ where the exact responses coincide. Nothing was tuned to match them."},
        {"topic": "what reproduces the thesis's (5.1) settling times",
         "explanation":
            "The table 'What could produce the thesis's (5.1) settling times' recomputes the "
            "five rows with an independent model of the experiment under candidate "
            "explanations, each a change of how the thesis may have simulated or measured, "
            "not of the design. (i) The thesis's on-curve tangential row (erratum 1) is not "
            "the cause: the xi row of the decoupling matrix is exact either way, so with the "
            "thesis's row the loop is as linear (xi1 within "
            f"{search['max_deviation_thesis_row']:.1e} m^2 of the linear response) and the "
            "settling times are those of the exact response ("
            + " and ".join(sorted({f"{x:.2f}" for x in cands["thesis_row"]["path"]
                                   if x is not None}, reverse=True))
            + " s). (ii) Any criterion "
            f"applied to xi1 alone gives equal times to {twin_txt}, which start with the same "
            "(xi1, xi1_dot) and so have the same xi1(t), where the thesis has "
            f"{twin_thesis} s: the thesis's times depend on something beyond the exact "
            "xi1(t), such as its numerics. (iii) A 1% band instead of 2% comes closest: the exact "
            f"response then settles in {span(one['path'])} s (path) and "
            f"{span(one['orientation'])} s (orientation), within 0.1 s of {len(near)} of the "
            f"thesis's {len(gaps)} (5.1) values and within 0.3 s of {len(near) + len(mid)}"
            + (f" (the exception: {far_txt})" if far else "") + ". The thesis's '2% "
            "settling time' may thus mean a band 2% wide, |e| within 1% of its peak. (iv) A "
            "loose variable-step solver (rtol 1e-3, steps up to "
            f"{settling_search.SOLVER_MAX_STEP:g} s) makes the {_count(len(zero_idx))} "
            "starts with equal exact responses differ "
            f"({span([loose['path'][k] for k in zero_idx])} s with a 2% band, "
            f"{span([loose1['path'][k] for k in zero_idx])} s with 1%) and leaves a "
            f"steady-state xi1 of {min(loose['final_xi1']):.2e} to "
            f"{max(loose['final_xi1']):.2e} m^2 for every start, of the thesis's size and "
            "sign "
            f"({tv.table_range(tv.TABLE_5_1, 'steady_regular', '{:.2e}')}); the bias grows "
            "with the step (" + ", ".join(f"{b['final_xi1']:.1e} m^2 at {b['max_step']:g} s"
                                          for b in by_step) + "). (v) Other signals (l and "
            "theta_tilde), a coarse output or a sampled controller do not reproduce the "
            f"numbers; sampling (5.1) every {settling_search.ZOH_PERIOD:g} s even shortens "
            f"the times ({span(zoh['path'])} s). The thesis states neither its band nor its "
            "solver, tolerances, step size or horizon, so none of this can be confirmed."},
        {"topic": "steady-state errors under (5.1)",
         "explanation":
            f"After {T:g} s the exact response has decayed like exp(-t/2) to about "
            f"{max(abs(r['regular']['path_error']['analytic_value_at_horizon']) for r in rows):.0e}"
            f"; our final values ({min(ss_reg):.1e}-{max(ss_reg):.1e} m^2) "
            + ("are the integration and rounding floor (rtol 1e-10, atol 1e-12)"
               if floor_reached else
               f"follow it (to {max_dev_final:.1e} m^2): the response has not yet decayed "
               "to the integration floor at this horizon")
            + ". The thesis's "
            f"{tv.table_range(tv.TABLE_5_1, 'steady_regular', '{:.2e}')} are almost the same "
            f"for starts whose xi1(0) differs by a factor "
            f"{max(abs(r['xi1_0']) for r in rows) / min(abs(r['xi1_0']) for r in rows):.1f} "
            "and keep their sign when xi1(0) < 0, while the exact response is proportional to "
            "its initial condition, sign included: they measure a bias of the thesis's "
            "simulation, not the design. A loose solver leaves such a bias (see above)."},
        {"topic": "settling times under (5.2)",
         "explanation":
            "Linearized along the path at the regulated speed x4 = 0.2 m/s, (5.2) gives "
            "l' = x4 theta_tilde, theta_tilde' = -a x4 l - b theta_tilde, with poles "
            f"{slow:.4f} and {fast:.4f} 1/s: the slow mode has a time constant of "
            f"{lin52['slow_time_constant']:.1f} s and needs "
            f"{lin52['settling_time_of_slow_mode']:.0f} s to decay to 2%. Our settling times "
            f"({range_txt}) follow from that; the thesis's "
            f"{tv.table_range(tv.TABLE_5_1, 'settling_singular')} s cannot be obtained with "
            "a = 1, b = sqrt(2) and v = 0.2 m/s: a slow mode settling in that time needs a "
            f"pole {need_lo:.1f} to {need_hi:.1f} times faster (e.g. a larger a or speed), "
            "and a 1% band would lengthen the times further. The conclusion of section 5.2, "
            "that "
            "(5.1) converges faster than (5.2), is reproduced, by a wider margin. For the "
            "orientation error the reference of the 2% band is the peak |theta_tilde|; for "
            "the start (0.8, 0, pi/4, 0.2) that peak is the initial pi/4 and the band is "
            "reached after the fast transient, hence the short time in that row."},
        {"topic": "steady-state errors under (5.2)",
         "explanation":
            f"At {T:g} s the slow mode still carries a residual of the initial offset's "
            f"sign ({min(ss_sing):+.1e} to {max(ss_sing):+.1e} m), decaying like "
            f"exp({slow:.4f} t): the value depends on the horizon, which the thesis does not "
            "state. The thesis's values are all negative "
            f"({max(r.steady_singular for r in tv.TABLE_5_1):.2e} to "
            f"{min(r.steady_singular for r in tv.TABLE_5_1):.2e}) although "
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
        "xi'' = -xi' - xi predicts (the thesis: "
        f"{tv.table_range(tv.TABLE_5_1, 'settling_regular')} s; a 1% band instead of 2% "
        f"gives {span(one['path'])} s, the closest of the explanations tried), and to the "
        f"integration floor; the singular-chart law (5.2) {settles_txt} (the thesis: "
        f"{tv.table_range(tv.TABLE_5_1, 'settling_singular')} s), "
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
                    "singular_linearization": lin52, "settling_search": search},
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
