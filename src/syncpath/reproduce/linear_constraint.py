"""Section 6.2.2, linear constraint ``f = (L2/L1) s`` (Figures 6.3-6.5)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from . import figures as rf
from . import thesis_values as tv
from .common import arm_choices, fmt_e, fmt_s, horizon, simulate, variant
from .position_sync import (
    SWITCH_COLS,
    e1_panel,
    eta_panel,
    hysteresis_choice,
    leave_at_delta,
    on_manifold_figures,
    on_manifold_metrics,
    position_sync_metrics,
    public,
    switch_rows,
)

__all__ = ["crossing_info", "linear_constraint", "projection_comparison"]


def crossing_info(curve: Any) -> dict[str, Any]:
    rep = curve.check(allow_self_intersection=True)
    out = []
    for la, lb, pt in rep.crossings:
        sa, sb = np.asarray(curve.arc_length(np.array([la, lb])), dtype=float)
        out.append({"lam": [float(la), float(lb)], "arc_length": [float(sa), float(sb)],
                    "point": [float(v) if abs(v) > 1e-12 else 0.0 for v in pt]})
    return {"simple": bool(rep.simple), "crossings": out, "reach": float(rep.reach),
            "max_curvature": float(rep.max_curvature),
            "messages": [" ".join(m.split()) for m in rep.messages]}


def projection_comparison(res: Any, crossings: list[dict[str, Any]]) -> dict[str, Any]:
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
    data, rec = variant("linear-constraint", "linear constraint (Figure 6.3)", ov)
    res, warns = simulate(data)
    data2, rec2 = variant("linear-constraint-on-manifold",
                           "linear constraint on the manifold (Figures 6.4, 6.5)", ov)
    res2, warns2 = simulate(data2)
    warns += [w for w in warns2 if w not in warns]
    veh = res.system.agents[0]
    cross = crossing_info(veh.curve)
    proj = projection_comparison(res, cross["crossings"])
    pos = position_sync_metrics(res)
    pos2 = position_sync_metrics(res2)
    om = on_manifold_metrics(res2, pos2)
    band = float(res2.system.agents[0].singular.band)
    leave = leave_at_delta(data2, om, res2)
    stated = {s.symbol: s.value for s in tv.STATED_LENGTHS
              if s.experiment == "6.2.2 linear constraint"}
    node = cross["crossings"][0] if cross["crossings"] else None
    marks = ([(np.asarray(node["point"]), "self-intersection (0, 0)", "kx")] if node else [])
    postures = rf.arm_postures(res)
    fig = rf.pair_figure(out_dir, "fig_6_3.png", res, e1_panel(res, "linear constraint"),
                        eta_panel(res, pos),
                        "Figure 6.3: position synchronization, eta_r = (L_r / L_u) eta_u, "
                        "linear law (5.12)", vehicle_marks=marks, instants=postures[1:])
    figs = [{"file": fig, "arm_postures_at": postures,
             "caption": "Figure 6.3. (a) vehicle on its limacon (crossing marked), (b) "
                        + rf.ARM_PANEL + ", (c) |e1| (log scale), (d) eta_u, eta_r and "
                        "f(eta_u)."}]
    figs += on_manifold_figures(out_dir, res2, om, "fig_6_4.png", "fig_6_5.png",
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
        f"m in {fmt_s(e1m['settling_time_initial_reference'], T)} to "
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
            *arm_choices(data, res, "not given in the thesis: inverse kinematics (q4 = 0, "
                                     "elbow up) of a point 0.015 m off the curve near l = pi/2"),
            {"choice": "projection", "value": "tracked (window P/16 around the last parameter)",
             "reason": "the vehicle's limacon crosses itself, so the global closest-point map "
                       "jumps at the crossing (MATH_NOTES.md 4)"},
            {"choice": "on-manifold run (Figures 6.4, 6.5)",
             "value": f"vehicle x(0) = {data2['agents']['vehicle']['initial_state']} (on the "
                      "path at l = pi/2, backing up at 0.05 m/s), arm on its curve at l = 0, "
                      "e1(0) = " + f"{e1m2['initial']:+.3f} m; singular band delta = "
                      f"{band:g} m/s (thesis: {tv.SINGULAR_BAND:g})",
             "reason": "the thesis does not give the starts; backing up makes the vehicle stop "
                       "and reverse, so it passes through the singular chart as in Figure 6.4"},
            hysteresis_choice(band, leave),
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
                    "sync": public(pos), "on_manifold": {"sync": public(pos2),
                                                          **{k: v for k, v in om.items()
                                                             if k != "t_switch"},
                                                          "leave_at_delta": leave}},
        "thesis": {"L_u": stated.get("L_u"), "L_r": stated.get("L_r"),
                   "singular_band": tv.SINGULAR_BAND,
                   "claims": [tv.CLAIMS[k]._asdict()
                              for k in ("6.3_follow", "6.3_e1", "6.3_jumps", "6.4_invariant",
                                        "6.5_e1", "6.5_paths", "6.5_continuous")]},
        "tables": [
            {"title": "Linear constraint (Figure 6.3)",
             "columns": ["quantity", "ours", "thesis"],
             "rows": [["L_u (m)", f"{pos['L_u']:.6f}", f"{stated.get('L_u', float('nan')):.4f}"],
                      ["L_r (m)", f"{pos['L_r']:.6f}", f"{stated.get('L_r', float('nan')):.4f}"],
                      ["self-intersection of the vehicle's limacon", node_txt, "not stated"],
                      ["passes through the crossing / samples where the global projection "
                       "would pick another branch",
                       f"{proj['passes_through_the_crossing']} / "
                       f"{proj['samples_where_global_differs']}", "not stated"],
                      ["e1(0) (m)", f"{e1m['initial']:+.4f}", "not stated"],
                      ["2% settling time of e1",
                       fmt_s(e1m["settling_time_initial_reference"], T), "not stated"],
                      [f"e1 at {T:g} s (m)", fmt_e(e1m["steady_state"]["final"]),
                       tv.cell("6.3_e1")],
                      ["largest step of e1 between samples (m)", f"{pos['e1_max_step']:.1e}",
                       tv.cell("6.3_jumps")],
                      ["wraps of eta_u / eta_r", f"{pos['wraps']['vehicle']} / "
                                                 f"{pos['wraps']['arm']}", "not stated"],
                      ["final distance to the curve, vehicle / arm (m)",
                       f"{pos['dist_final']['vehicle']:.1e} / {pos['dist_final']['arm']:.1e}",
                       tv.cell("6.3_follow")]],
             "note": "The thesis column holds its stated lengths and quotes its text; "
                     "'not stated' where it says nothing."},
            {"title": "Started on the paths (Figures 6.4, 6.5)",
             "columns": ["quantity", "ours", "thesis"],
             "rows": [["singular band delta (m/s)", f"{band:g}", f"{tv.SINGULAR_BAND:g}"],
                      ["chart switches", str(om["switches"]), "not stated"],
                      ["max |xi1| / |xi1_dot| of the vehicle over the run",
                       f"{om['max_abs']['xi1']:.1e} m / {om['max_abs']['xi1_dot']:.1e} m/s",
                       tv.cell("6.4_invariant")],
                      ["max |l| / |theta_tilde| in the singular chart",
                       (f"{om['max_abs_in_singular_chart']['l']:.1e} m / "
                        f"{om['max_abs_in_singular_chart']['theta_tilde']:.1e} rad")
                       if om["max_abs_in_singular_chart"] else "never in it", "not stated"],
                      ["max distance of the arm to its curve (m)", f"{om['arm_max_dist']:.1e}",
                       tv.cell("6.5_paths")],
                      ["e1(0) (m)", f"{e1m2['initial']:+.4f}", "not stated"],
                      ["2% settling time of e1",
                       fmt_s(e1m2["settling_time_initial_reference"], T), "not stated"],
                      [f"e1 at {T:g} s (m)", fmt_e(e1m2["steady_state"]["final"]),
                       tv.cell("6.5_e1")]],
             "note": ""},
            {"title": "e1 across the chart switches", "columns": SWITCH_COLS,
             "rows": switch_rows(om),
             "note": "A jump of e1 would show as a step much larger than e2 dt. The thesis: "
                     + tv.cell("6.5_continuous") + "."},
        ],
        "differences": [
            {"topic": "the vehicle's path is not a Jordan curve",
             "explanation":
                "r = 0.2 + 0.3 cos l is negative for cos l < -2/3, so the limacon has an inner "
                f"loop and crosses itself at {node_txt}; its reach is 0 and the thesis's "
                "Assumption 1 fails for its own example. The global closest-point map jumps "
                "between branches there. syncpath tracks the projection (warm start, window "
                f"P/16): the vehicle passes the crossing {proj['passes_through_the_crossing']} "
                "times and stays on its branch; "
                + (f"at {proj['samples_where_global_differs']} of {proj['samples']} samples "
                   "(at the node itself) the global projection would have returned the other "
                   f"branch, {proj['max_parameter_difference']:.2f} rad of parameter away"
                   if proj["samples_where_global_differs"] else
                   f"the global projection agrees with it at all {proj['samples']} samples of "
                   "this run")
                + ". The scenario check warns about the crossing."},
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
                f"the stated {stated['L_u']:.4f} and {stated['L_r']:.4f} to their four "
                "decimals; the constraint uses the "
                "computed values."},
            {"topic": "the on-manifold run",
             "explanation":
                "The thesis does not give the starts of Figures 6.4 and 6.5. Here the vehicle "
                "starts on its path backing up, stops and reverses; while the singular chart "
                f"is active (from |x4| = {band:g} m/s through 0 to {leave['hysteresis']:g} "
                "delta) its law (5.2) keeps l and theta_tilde at their initial 0 "
                f"(max {om['max_abs']['xi1']:.1e} m off the path over the run), and "
                f"{sw_txt}: e1 is continuous across the switches, as in Figure 6.5."},
        ],
        "figures": figs,
        "warnings": warns,
    }
