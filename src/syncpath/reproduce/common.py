"""Shared helpers of the ``syncpath reproduce`` experiments: horizons, scenarios, formats.

Every experiment derives its runs from a bundled scenario (:func:`variant`), simulates them
(:func:`simulate`, which also collects the warnings of the scenario checks) and formats its
numbers with the same helpers, so that the report's tables look alike.
"""

from __future__ import annotations

import copy
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = [
    "BAND",
    "HORIZONS",
    "QUICK_FACTOR",
    "REACH_SAMPLES",
    "SAMPLING_RATE",
    "TAIL_FRACTION",
    "arm_choices",
    "constraint_terms",
    "fmt_e",
    "fmt_s",
    "fmt_signed",
    "horizon",
    "simulate",
    "t_switches",
    "variant",
    "wraps",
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


# --------------------------------------------------------------------------- scenarios


def _set(data: dict[str, Any], dotted: str, value: Any) -> None:
    *head, last = dotted.split(".")
    node = data
    for k in head:
        node = node[k]
    node[last] = value


def variant(based_on: str, label: str, overrides: Mapping[str, Any],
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


def simulate(settings: Mapping[str, Any]) -> tuple[Any, list[str]]:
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


def arm_choices(settings: Mapping[str, Any], res: Any, reason_joints: str,
                wrist_reason: str | None = None) -> list[dict]:
    """Design choices of an arm agent: joints, wrist set point, rigid-body model."""
    from ..plants.arm4_model import ARM4_PARAM_NAMES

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


def fmt_s(x: float | None, horizon_s: float | None = None) -> str:
    """A time (s) with two decimals; ``None`` as "not settled by T s" (or "-")."""
    if x is None:
        return f"not settled by {horizon_s:g} s" if horizon_s is not None else "-"
    return f"{x:.2f} s"


def fmt_signed(x: float) -> str:
    """A signed value with four decimals, or "0" below 1e-12 in magnitude."""
    return "0" if abs(x) < 1e-12 else f"{x:+.4f}"


def fmt_e(x: float | None) -> str:
    """A value in scientific notation with three digits, ``None`` as "-"."""
    return "-" if x is None else f"{x:.2e}"


def t_switches(t: np.ndarray, chart: np.ndarray) -> tuple[list[int], list[float]]:
    """Chart switches between output samples: indices ``k`` (the switch lies between
    samples ``k`` and ``k + 1``) and the times of the first samples after them (s)."""
    idx = np.flatnonzero(np.diff(np.asarray(chart)) != 0)
    return [int(i) for i in idx], [float(t[i + 1]) for i in idx]


def wraps(eta: np.ndarray, L: float) -> np.ndarray:
    """Indices k where eta jumps between samples k and k+1 by more than L/2 (a wrap)."""
    return np.flatnonzero(np.abs(np.diff(np.asarray(eta))) > 0.5 * L)


def constraint_terms(res: Any, eta_u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``f(eta_u)`` (m) and ``f'(eta_u)`` of a run's position constraint, per sample."""
    con = res.system.graph.constraints[0]
    vals = np.array([con(float(s)) for s in eta_u])
    return vals[:, 0], vals[:, 1]
