"""Figure 5.6: the phase portrait of the rotational double integrator (5.11) under (5.13)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from . import figures as rf
from . import thesis_values as tv
from .common import SAMPLING_RATE, fmt_e, fmt_s, horizon

__all__ = ["PHASE_STARTS", "phase_portrait"]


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
                       fmt_e(r["final_e1_minus_nL"]), fmt_e(r["max_abs_e2_tail"]),
                       fmt_s(r["time_e1_within_1e-6"], T)] for r in runs],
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
