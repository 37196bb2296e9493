"""Helpers shared by the two position-synchronization experiments of section 6.2.2.

Metrics of ``e1`` and ``e2`` from the recorded signals, the on-manifold runs' chart
switches, and the panels and figures both experiments draw (Figures 6.3-6.8).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import figures as rf
from . import thesis_values as tv
from .common import constraint_terms, t_switches, wraps
from .metrics import error_metrics, steady_state

__all__ = [
    "NEAR_SINGLE_THRESHOLD",
    "SWITCH_COLS",
    "e1_panel",
    "eta_panel",
    "hysteresis_choice",
    "leave_at_delta",
    "on_manifold_figures",
    "on_manifold_metrics",
    "position_sync_metrics",
    "public",
    "switch_rows",
]


# --------------------------------------------------------------------------- 6.2.2


def position_sync_metrics(res: Any) -> dict[str, Any]:
    """Metrics of ``e1`` and ``e2`` of a position-synchronized run, from its signals.

    Keys starting with ``_`` hold per-sample arrays (``e2``, ``f``, ``f'``) for the
    figures; :func:`public` drops them for the JSON.
    """
    t = res.t
    sig = res.signals
    veh, arm = res.system.agents
    L1, L2 = veh.length, arm.length
    e1 = np.asarray(sig["sync.error"], dtype=float)
    f, fp = constraint_terms(res, sig["vehicle.eta"])
    e2 = sig["arm.eta_dot"] - fp * sig["vehicle.eta_dot"]
    de1 = np.abs(np.diff(e1))
    dt = float(t[1] - t[0])
    return {
        "L_u": float(L1), "L_r": float(L2),
        "e1": error_metrics(t, e1),
        "e1_max_step": float(np.max(de1)),
        "e1_step_bound": float(np.max(np.abs(e2)) * dt),
        "wraps": {"vehicle": int(wraps(sig["vehicle.eta"], L1).size),
                  "arm": int(wraps(sig["arm.eta"], L2).size)},
        "dist_final": {k: float(sig[f"{k}.dist"][-1]) for k in ("vehicle", "arm")},
        "dist_max_tail": {k: steady_state(t, sig[f"{k}.dist"])["max_abs_tail"]
                          for k in ("vehicle", "arm")},
        "_e2": e2, "_f": f, "_fp": fp,
    }


def public(m: dict[str, Any]) -> dict[str, Any]:
    """``m`` without its private (``_``-prefixed) per-sample arrays."""
    return {k: v for k, v in m.items() if not k.startswith("_")}


#: The return factor closest to the thesis's single threshold that the schema accepts
#: (``singular_hysteresis`` must be > 1).
NEAR_SINGLE_THRESHOLD = 1.0001


def leave_at_delta(settings: dict[str, Any], om: dict[str, Any],
                   res: Any) -> dict[str, Any]:
    """The on-manifold run again with the singular chart left at (nearly) delta.

    syncpath leaves the singular chart when ``|x4|`` rises to ``singular_hysteresis *
    delta`` (2 delta by default), the thesis at delta. The run is repeated with
    ``singular_hysteresis`` = :data:`NEAR_SINGLE_THRESHOLD` up to one second after the last
    switch of the default run, and the switch times are compared.

    Returns
    -------
    dict
        ``hysteresis`` (the default run's factor), ``near_single`` (the factor used),
        ``switch_times`` and ``switch_times_near_single`` (s, first samples after the
        switches), ``t_final`` (s) of the repeated run.
    """
    from .common import simulate

    hysteresis = float(res.system.agents[0].singular.hysteresis)
    t_sw = list(om["switch_times"])
    t_final = min(float(res.t[-1]), (max(t_sw) if t_sw else 0.0) + 1.0)
    data = copy.deepcopy(settings)
    data["name"] = f"{settings['name']}-leave-at-delta"
    data["simulation"]["t_final"] = t_final
    data["agents"]["vehicle"]["singular_hysteresis"] = NEAR_SINGLE_THRESHOLD
    res2, _ = simulate(data)
    _, t_sw2 = t_switches(res2.t, np.asarray(res2.signals["vehicle.chart"]))
    return {"hysteresis": hysteresis, "near_single": NEAR_SINGLE_THRESHOLD,
            "switch_times": t_sw, "switch_times_near_single": t_sw2, "t_final": t_final,
            "max_abs_xi1_near_single": float(np.max(np.abs(res2.signals["vehicle.xi1"])))}


def hysteresis_choice(band: float, cmp: dict[str, Any]) -> dict[str, str]:
    """The design choice 'leaving the singular chart', with the comparison of
    :func:`leave_at_delta`."""
    h = cmp["hysteresis"]
    a = ", ".join(f"{x:.2f}" for x in cmp["switch_times"]) or "none"
    b = ", ".join(f"{x:.2f}" for x in cmp["switch_times_near_single"]) or "none"
    same = len(cmp["switch_times"]) == len(cmp["switch_times_near_single"])
    return {
        "choice": "leaving the singular chart",
        "value": f"when |x4| rises to {h:g} delta = {h * band:g} m/s (singular_hysteresis = "
                 f"{h:g}, the default); it is entered when |x4| falls to delta = {band:g} m/s",
        "reason": "the thesis switches at delta both ways: "
                  + tv.cell("switching_rule") + ". With one threshold, a switch located as an "
                  "event of the integrator leaves the state on the threshold, so the return "
                  "event can fire at once and the chart can chatter without end (Zeno); a "
                  "return threshold above delta separates the two events. Here the speed "
                  "crosses the band without turning back: with singular_hysteresis = "
                  f"{cmp['near_single']:g} (the schema requires > 1) the run switches at t = "
                  f"{b} s instead of {a} s (first samples after the switches), "
                  + ("as often" if same else "a different number of times")
                  + f", with |xi1| <= {cmp['max_abs_xi1_near_single']:.1e} m",
    }


def on_manifold_metrics(res: Any, pos: dict[str, Any]) -> dict[str, Any]:
    """Chart switches of an on-manifold run and the step of ``e1`` across each."""
    t = res.t
    sig = res.signals
    chart = np.asarray(sig["vehicle.chart"])
    idx, t_sw = t_switches(t, chart)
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


def eta_panel(res: Any, pos: dict[str, Any]) -> Callable[[Any], None]:
    t = res.t
    sig = res.signals
    L1, L2 = pos["L_u"], pos["L_r"]

    def panel(ax: Any) -> None:
        def broken(y: np.ndarray, L: float) -> np.ndarray:
            y = np.asarray(y, dtype=float).copy()
            y[wraps(y, L) + 1] = np.nan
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


def e1_panel(res: Any, label: str, wraps_at: Sequence[float] = ()) -> Callable[[Any], None]:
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


def on_manifold_figures(out_dir: Path, res: Any, om: dict[str, Any], n1: str, n2: str,
                        what: str) -> list[dict[str, str]]:
    """Figures 6.4/6.5 or 6.7/6.8 of an on-manifold run (files ``n1``, ``n2``), captioned."""
    band = float(res.system.agents[0].singular.band)
    hysteresis = float(res.system.agents[0].singular.hysteresis)
    lo, hi = rf.switch_window(res.t, om["t_switch"])
    f1 = rf.on_manifold_transversal_figure(
        out_dir, n1, res, om["t_switch"], band, hysteresis,
        f"Figure {n1[4:7].replace('_', '.')}: {what}, started on the paths: chart switches",
        window=(lo, hi))
    f2 = rf.on_manifold_error_figure(
        out_dir, n2, res, om["t_switch"],
        f"Figure {n2[4:7].replace('_', '.')}: {what}: e1 is continuous across the switches")
    return [
        {"file": f1, "zoom": [lo, hi],
         "caption": "The vehicle's transversal state |xi1|, |xi1_dot| (log scale; "
                                "xi1 is its signed distance to the path) and its speed x4, "
                                "over the whole run ((a), (b)) and zoomed on the chart switches, "
                                f"{lo:.2f}-{hi:.2f} s ((c), (d)). Shaded green: the singular "
                                "chart (2.9) with (5.2) is active; it is entered when |x4| falls "
                                f"to delta = {band:g} m/s and left when |x4| rises to "
                                f"{hysteresis:g} delta = {hysteresis * band:g} m/s "
                                "(singular_hysteresis; the thesis leaves it at delta)."},
        {"file": f2, "caption": "(a) |e1| over the run (log scale); (b) e1 at every output "
                                "sample around the switches (linear scale)."},
    ]


def switch_rows(om: dict[str, Any]) -> list[list[str]]:
    return [[f"{j['after_sample_time']:.2f} s", str(j["to_chart"]), f"{j['x4']:+.4f}",
             f"{j['e1_step']:+.2e}", f"{j['e2_dt']:+.2e}"] for j in om["e1_across_switches"]]


SWITCH_COLS = ["first sample after the switch", "to chart", "x4 there (m/s)",
                "e1 step over that sample (m)", "e2 dt over that sample (m)"]
