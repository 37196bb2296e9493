"""Section 6.2.1 (Figure 6.2): velocity synchronization (5.4) of the vehicle and the arm."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from . import figures as rf
from . import thesis_values as tv
from .common import (
    BAND,
    REACH_SAMPLES,
    TAIL_FRACTION,
    arm_choices,
    fmt_e,
    fmt_s,
    horizon,
    simulate,
    variant,
)
from .metrics import error_metrics, settling_time_initial

__all__ = ["velocity_sync"]


# --------------------------------------------------------------------------- 6.2.1


def velocity_sync(out_dir: Path, *, quick: bool = False) -> dict[str, Any]:
    """Section 6.2.1 (Figure 6.2): velocity synchronization (5.4) of the vehicle and the arm.

    Runs the bundled ``velocity-sync`` scenario and reports why it holds the wrist at 1.4
    rad: the arm curve is not reachable with the wrist at 0 (MATH_NOTES.md 5).
    """
    from ..errors import SpecError

    out_dir = Path(out_dir)
    T = horizon("6.2.1", quick)
    data, rec = variant("velocity-sync", "velocity synchronization",
                         {"simulation.t_final": T} if quick else {})
    res, warns = simulate(data)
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
    feasible = [[lo, hi] for lo, hi in arm.feasible_wrist_intervals(pts)]
    bad, _ = variant("velocity-sync", "rejected", {"agents.arm.wrist_setpoint": 0.0})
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
    ev_metrics = error_metrics(t, ev)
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
        "xi1_settling_time": {k: settling_time_initial(t, sig[f"{k}.xi1"])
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

    postures = rf.arm_postures(res)
    fig = rf.pair_figure(out_dir, "fig_6_2.png", res, panel_c, panel_d,
                        "Figure 6.2: velocity synchronized path following (5.4), (5.1)",
                        instants=postures[1:])
    iv_txt = ", ".join(f"[{iv['start']:.3f}, {iv['end']:.3f}] m" for iv in at0_nomargin)
    iv_txt_m = ", ".join(f"[{iv['start']:.3f}, {iv['end']:.3f}] m" for iv in at0)
    feas_txt = " and ".join(f"[{a:.6f}, {b:.6f}] rad" for a, b in feasible)
    summary = (
        "The bundled velocity-sync scenario runs (5.4) with K_vs1 = K_vs2 = -1 between the "
        "vehicle on (0.6 cos l, 0.3 sin l) and the arm on (0.6 cos l, 0.3 sin l, 0.3 cos l + "
        f"0.07), for {T:g} s. The velocity error follows e_v(0) exp(-2 t) to {dev:.1e} m/s and "
        f"settles in {fmt_s(ev_metrics['settling_time_initial_reference'], T)} (analytic "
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
            *arm_choices(data, res, "not given in the thesis: inverse kinematics (q4 = 1.4, "
                                     "elbow up) of a point 0.02 m from the curve at l = 0, "
                                     "at rest",
                          wrist_reason=f"the curve is unreachable at q4 = 0 ({iv_txt_m} with "
                                       "the checker's 0.01 m margin; MATH_NOTES.md 5); "
                                       "feasible set points (their exact ends, root-found by "
                                       f"Arm4.feasible_wrist_intervals): {feas_txt}; "
                                       f"{q4_ref:g} is near the middle of the positive range"),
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
        "thesis": {"claims": [tv.CLAIMS[k]._asdict()
                              for k in ("6.2_follow", "6.2_ev", "6.2_speeds")],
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
             "rows": [["e_v(0) (m/s)", f"{ev[0]:.4f}", "-", "not stated"],
                      ["2% settling time of e_v",
                       fmt_s(ev_metrics["settling_time_initial_reference"], T),
                       f"{analytic_settle:.2f} s", "not stated"],
                      ["max |e_v - e_v(0) exp((K1+K2) t)| (m/s)", f"{dev:.1e}", "0",
                       "not stated"],
                      [f"e_v at {T:g} s (m/s)", fmt_e(ev[-1]), fmt_e(model[-1]),
                       tv.cell("6.2_ev")],
                      ["final speeds, vehicle / arm (m/s)",
                       f"{sig['vehicle.eta_dot'][-1]:.6f} / {sig['arm.eta_dot'][-1]:.6f}",
                       f"{0.5 * total[0]:.6f} each (mean conserved)", tv.cell("6.2_speeds")],
                      ["variation of eta_dot_u + eta_dot_r (m/s)", f"{np.ptp(total):.1e}", "0",
                       "not stated"],
                      ["final distance to the curve, vehicle / arm (m)",
                       f"{sig['vehicle.dist'][-1]:.1e} / {sig['arm.dist'][-1]:.1e}", "0",
                       tv.cell("6.2_follow")]],
             "note": "The thesis states no number for this experiment; its column quotes the "
                     "text (where nothing is said, 'not stated')."},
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
            {"topic": "speeds that \"approach to same but varying\"",
             "explanation":
                "The thesis attributes varying synchronized speeds to the curves not being "
                "unit-speed parametrized. In syncpath eta is the arc length (eta = p(lam*)), so "
                "eta'' = v_par holds exactly, (5.4) conserves eta_dot_u + eta_dot_r when K_vs1 = "
                f"K_vs2 (it varies by {np.ptp(total):.1e} m/s over the run) and both speeds "
                f"settle at the constant {0.5 * total[0]:.4f} m/s. Speeds that keep varying "
                "would come from synchronizing the parameter rates lam*' (then the arc-length "
                "speeds |sigma'(lam*)| lam*' vary along the curves), and, only while the robots "
                "are off their paths, from the on-curve projection derivative (erratum 1)."},
            {"topic": "initial conditions and gains",
             "explanation":
                "The thesis gives no initial states, no K_vs and no inertias for this "
                "experiment, so its figure cannot be compared number by number; the choices "
                "are listed above. e_v(t) = e_v(0) exp((K_vs1 + K_vs2) t) of Lemma 5.3.2 holds "
                f"to {dev:.1e} m/s, from any start in the tubes (Remark 5.3.1)."},
        ],
        "figures": [{"file": fig, "arm_postures_at": postures, "caption":
                     "Figure 6.2. (a) the vehicle with its curve and start; (b) "
                     + rf.ARM_PANEL + "; (c) arc-length rates; (d) |e_v| against the closed "
                     "form of Lemma 5.3.2 (log scale)."}],
        "warnings": warns,
    }
