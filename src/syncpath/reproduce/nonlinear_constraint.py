"""Section 6.2.2, nonlinear constraint ``f = L2 s^2 / L1^2`` (Figures 6.6-6.8)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from . import figures as rf
from . import thesis_values as tv
from .common import arm_choices, fmt_e, horizon, simulate, variant, wraps
from .lengths import curve_length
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

__all__ = ["nonlinear_constraint"]


def nonlinear_constraint(out_dir: Path, *, quick: bool = False) -> dict[str, Any]:
    """Section 6.2.2, nonlinear constraint ``f = L2 s^2 / L1^2`` (Figures 6.6-6.8).

    ``f`` is not a circle map (MATH_NOTES.md 6): ``e2`` jumps by ``(2 L2 / L1) eta_u'``
    whenever ``eta_u`` wraps; the jumps are measured and compared with that value.
    """
    out_dir = Path(out_dir)
    T = horizon("6.2.2", quick)
    ov = {"simulation.t_final": T} if quick else {}
    data, rec = variant("nonlinear-constraint", "nonlinear constraint (Figure 6.6)", ov)
    res, warns = simulate(data)
    data2, rec2 = variant("nonlinear-constraint-on-manifold",
                           "nonlinear constraint on the manifold (Figures 6.7, 6.8)", ov)
    res2, warns2 = simulate(data2)
    warns += [w for w in warns2 if w not in warns]
    pos = position_sync_metrics(res)
    pos2 = position_sync_metrics(res2)
    om = on_manifold_metrics(res2, pos2)
    band = float(res2.system.agents[0].singular.band)
    leave = leave_at_delta(data2, om, res2)
    con = res.system.graph.constraints[0]
    L1, L2 = pos["L_u"], pos["L_r"]
    f0, fp0, _ = con(0.0)
    fL, fpL, fppL = con(L1)

    def e2_jumps(r: Any, p: dict[str, Any]) -> list[dict[str, float]]:
        eta, etad = r.signals["vehicle.eta"], r.signals["vehicle.eta_dot"]
        out = []
        for i in wraps(eta, p["L_u"]):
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
    arm_621 = float(curve_length({"type": "expression", "components": [
        "0.6*cos(t)", "0.3*sin(t)", "0.3*cos(t)+0.07"]}))

    postures = rf.arm_postures(res)
    fig = rf.pair_figure(out_dir, "fig_6_6.png", res, e1_panel(res, "nonlinear constraint",
                                                             wrap_times),
                        eta_panel(res, pos),
                        "Figure 6.6: position synchronization, eta_r = L_r eta_u^2 / L_u^2, "
                        "linear law (5.12)", instants=postures[1:])
    e2fig = _e2_figure(out_dir, "fig_6_6_e2.png", res, pos, jumps)
    figs = [{"file": fig, "arm_postures_at": postures,
             "caption": "Figure 6.6. (a) vehicle, (b) " + rf.ARM_PANEL + ", (c) |e1| (log "
                        "scale; dotted: wraps of eta_u), (d) eta_u, eta_r and f(eta_u)."},
            {"file": e2fig, "caption": "The velocity error e2 = eta_r' - f'(eta_u) eta_u' "
                                       "jumps at every wrap of eta_u (not a thesis figure)."}]
    figs += on_manifold_figures(out_dir, res2, om, "fig_6_7.png", "fig_6_8.png",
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
        f"with the computed L_u = {L1:.6f} m and L_r = {L2:.6f} m (not the stated "
        f"{stated['L_r']:.4f}) "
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
            *arm_choices(data, res, "not given in the thesis: inverse kinematics (q4 = 0, "
                                     "elbow up) of a point 0.02 m off the curve at l = 0.4"),
            {"choice": "on-manifold run (Figures 6.7, 6.8)",
             "value": f"vehicle x(0) = {data2['agents']['vehicle']['initial_state']}, arm on its "
                      f"curve at l = pi/2, e1(0) = {e1m2['initial']:+.3f} m; singular band "
                      f"delta = {band:g} m/s (thesis: {tv.SINGULAR_BAND:g})",
             "reason": "the thesis does not give the starts; the pacer's coupling to e1 makes "
                       "the vehicle brake and reverse, through the singular chart"},
            hysteresis_choice(band, leave),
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
                    "e2_jumps": jumps, "sync": public(pos),
                    "on_manifold": {"sync": public(pos2), "e2_jumps": jumps2,
                                    **{k: v for k, v in om.items() if k != "t_switch"},
                                    "leave_at_delta": leave}},
        "thesis": {"L_u": stated.get("L_u"), "L_r": stated.get("L_r"),
                   "printed_v_r": "u_e + 2 (L_r/L_u^2) eta_u'^2 + (L_r/L_u^2) eta_u v_u",
                   "singular_band": tv.SINGULAR_BAND,
                   "claims": [tv.CLAIMS[k]._asdict()
                              for k in ("6.6_f", "6.6_e1", "6.6_jumps", "6.7_paths",
                                        "6.5_continuous")]},
        "tables": [
            {"title": "Nonlinear constraint (Figure 6.6)",
             "columns": ["quantity", "ours", "thesis"],
             "rows": [["L_u (m)", f"{L1:.6f}", f"{stated.get('L_u', float('nan')):.4f}"],
                      ["L_r (m)", f"{L2:.6f}", f"{stated.get('L_r', float('nan')):.4f}"],
                      ["f(L_u) - f(0) (m)", f"{fL - f0:.6f}", "not stated"],
                      ["f'(0), f'(L_u)", f"{fp0:g}, {fpL:.4f}", "not stated"],
                      ["circle map", str(bool(con.is_circle_map)), tv.cell("6.6_f")],
                      ["e1(0) (m)", f"{e1m['initial']:+.4f}", "not stated"],
                      [f"max |e1| over the last 10% of {T:g} s (m)",
                       fmt_e(e1m["steady_state"]["max_abs_tail"]), tv.cell("6.6_e1")],
                      ["largest step of e1 between samples (m)", f"{pos['e1_max_step']:.1e}",
                       tv.cell("6.6_jumps")],
                      ["wraps of eta_u / eta_r", f"{pos['wraps']['vehicle']} / "
                                                 f"{pos['wraps']['arm']}", "not stated"],
                      ["final distance to the curve, vehicle / arm (m)",
                       f"{pos['dist_final']['vehicle']:.1e} / {pos['dist_final']['arm']:.1e}",
                       "not stated"]],
             "note": "The thesis column holds its stated lengths and quotes its text; "
                     "'not stated' where it says nothing."},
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
             "rows": [["singular band delta (m/s)", f"{band:g}", f"{tv.SINGULAR_BAND:g}"],
                      ["chart switches", str(om["switches"]), "not stated"],
                      ["max |xi1| / |xi1_dot| of the vehicle over the run",
                       f"{om['max_abs']['xi1']:.1e} m / {om['max_abs']['xi1_dot']:.1e} m/s",
                       tv.cell("6.7_paths")],
                      ["max distance of the arm to its curve (m)", f"{om['arm_max_dist']:.1e}",
                       tv.cell("6.7_paths")],
                      ["e1(0) (m)", f"{e1m2['initial']:+.4f}", "not stated"],
                      [f"max |e1| over the last 10% of {T:g} s (m)",
                       fmt_e(e1m2["steady_state"]["max_abs_tail"]), "not stated"],
                      ["largest step of e1 at a switch / over the run (m)",
                       (f"{max(sw_steps):.1e}" if sw_steps else "no switch") +
                       f" / {pos2['e1_max_step']:.1e}", tv.cell("6.5_continuous")]],
             "note": ""},
            {"title": "e1 across the chart switches (on the manifold)", "columns": SWITCH_COLS,
             "rows": switch_rows(om), "note": ""},
        ],
        "differences": [
            {"topic": "the constraint is not a circle map",
             "explanation":
                "A constraint between the circles R mod L_u and R mod L_r is smooth only if "
                "f(s + L_u) = f(s) + k L_r with L_u-periodic f' and f''. Here f(L_u) - f(0) = "
                f"L_r (k = 1) and f'' = {fppL:.4f} 1/m is constant, but f'(0) = 0 while "
                f"f'(L_u) = 2 L_r / L_u = {fpL:.4f}. Each forward wrap of eta_u therefore "
                f"changes e2 = eta_r' - f'(eta_u) eta_u' by +(2 L_r / L_u) eta_u': {jump_txt}. "
                "The law then pulls e1 back, so e1 does not converge to 0, where the thesis "
                "writes " + tv.cell("6.6_e1") + ": it settles between wraps and is kicked "
                "again at the next one. "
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
                f"the stated {stated['L_r']:.4f} is the length of the 6.2.1 arm curve "
                f"({arm_621:.6f} m). With {stated['L_r']:.4f} the constraint would map one lap "
                f"of the vehicle onto {stated['L_r'] / L2:.3f} laps of the arm and would not "
                "even be continuous on the "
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
                   "(no switch within the horizon)") + ". "
                + ("The e2 jumps at the wraps occur here too, so e1 does not converge to 0 "
                   "either." if jumps2 else
                   f"eta_u does not wrap within the {T:g} s horizon of this run.")},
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
