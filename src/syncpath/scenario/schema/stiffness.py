"""Whether the closed loops a scenario asks for can be integrated within its budgets.

Every law of syncpath makes its outputs obey linear loops whose gains the scenario sets: a
PD loop ``v = K1 xi + K2 xi'`` with the poles of ``s^2 - K2 s - K1`` (transversal, error
and velocity gains; ``s^2 + K2 s + K1`` for the extra joints' positive gains), and first
order loops of rate ``speed_gain`` or ``pacer_gain`` (1/s). The simulator's integrator is
explicit (Dormand-Prince 5(4), :mod:`syncpath.sim.integrate`): whatever the tolerances, its
step h must keep ``|h lambda|`` inside the method's stability region, which reaches
:data:`DP5_STABILITY` on the negative real axis. A loop with a pole of magnitude
``|lambda|`` therefore needs at least ``t_final |lambda| / 3.3`` steps; when that exceeds
``simulation.max_steps`` the run cannot finish and the scenario is refused here, naming the
gain, instead of stopping after the whole step budget (minutes to hours).

A law sampled at a rate (``simulation.control_rate``) holds its output for a period T: the
loop of a double integrator under a zero-order hold is then the discrete system
``x+ = (A_d + B_d K) x`` with ``A_d = [[1, T], [0, 1]]``, ``B_d = [T^2/2, T]``, which is
unstable when its spectral radius reaches 1 (gains too fast for the rate); such gains are
refused with the reason too. The synchronization laws sampled at ``sync.rate`` are checked
the same way: the linear law's PD loop of each edge error and the pacer's first-order speed
loop (stable while ``T k_p < 2``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["DP5_STABILITY", "check_stiffness", "fastest_pole", "sampled_radius"]

#: Extent of the Dormand-Prince 5(4) stability region on the negative real axis
#: (|h lambda| <= 3.307; Hairer, Norsett and Wanner, *Solving ODEs I*, II.4 and Fig. 4.6).
DP5_STABILITY = 3.3


def fastest_pole(k1: float, k2: float) -> float:
    """Largest pole magnitude (1/s) of ``s^2 + |k2| s + |k1|`` (a stable PD loop's gains).

    Parameters
    ----------
    k1, k2 : float
        Gains in 1/s^2 and 1/s, either sign (the loops of syncpath are stable ones).
    """
    a, b = abs(float(k1)), abs(float(k2))
    if b >= 1e150 or a >= 1e300:  # avoid overflow of b^2 - 4 a: the fast pole is ~ b or sqrt(a)
        return max(b, math.sqrt(a))
    disc = b * b - 4.0 * a
    if disc >= 0.0:
        return 0.5 * (b + math.sqrt(disc))
    return math.sqrt(a)  # complex pair: |s|^2 = a


def sampled_radius(k1: float, k2: float, period: float) -> float:
    """Spectral radius of the double integrator's loop under a zero-order hold.

    Parameters
    ----------
    k1, k2 : float
        Gains of ``v = -|k1| e - |k2| e'`` (1/s^2, 1/s).
    period : float
        Hold period T (s).
    """
    T = float(period)
    a, b = abs(float(k1)), abs(float(k2))
    with np.errstate(all="ignore"):
        M = np.array([[1.0 - 0.5 * T * T * a, T - 0.5 * T * T * b],
                      [-T * a, 1.0 - T * b]])
        if not np.all(np.isfinite(M)):
            return math.inf
        return float(np.max(np.abs(np.linalg.eigvals(M))))


def _pair_gains(spec: Any) -> list[tuple[str, tuple[float, float]]]:
    out = []
    for name in ("transversal_gains", "wrist_gains", "extra_joint_gains", "singular_gains"):
        value = getattr(spec, name, None)
        if value is None:
            continue
        if name == "transversal_gains" and isinstance(value[0], tuple | list):
            out += [(f"{name}[{i}]", (float(v[0]), float(v[1]))) for i, v in enumerate(value)]
        else:
            out.append((name, (float(value[0]), float(value[1]))))
    return out


def _loops(scenario: Any) -> list[tuple[str, float, tuple[float, float] | None, bool]]:
    """(key, fastest pole magnitude (1/s), PD gains or None, sampled at control_rate)."""
    loops: list[tuple[str, float, tuple[float, float] | None, bool]] = []
    for name, spec in scenario.agents.items():
        for key, gains in _pair_gains(spec):
            # the singular chart's law is not a PD loop of an output: its stiffness is
            # bounded the same way, but no zero-order-hold model is claimed for it
            loops.append((f"agents.{name}.{key}", fastest_pole(*gains),
                          None if key == "singular_gains" else gains, True))
        gain = getattr(spec, "speed_gain", None)
        if gain is not None:
            loops.append((f"agents.{name}.speed_gain", abs(float(gain)), None, True))
    s = scenario.sync
    if s.type != "none":
        pairs = ([("sync.error_gains", s.error_gains)] if s.type == "position"
                 else [("sync.gains", s.gains)])
        for k, e in enumerate(s.edges or ()):
            for attr in ("error_gains", "gains"):
                value = getattr(e, attr, None)
                if value is not None:
                    pairs.append((f"sync.edges[{k}].{attr}", value))
        for key, value in pairs:
            if value is not None:
                gains = (float(value[0]), float(value[1]))
                loops.append((key, fastest_pole(*gains), None, False))
        if s.type == "position" and getattr(s, "pacer_gain", None) is not None:
            loops.append(("sync.pacer_gain", abs(float(s.pacer_gain)), None, False))
    return loops


def _sampled_sync_loops(scenario: Any) -> list[tuple[str, tuple[float, float] | float]]:
    """(key, PD gains or a first-order gain) of the laws sampled at the sync rate."""
    s = scenario.sync
    out: list[tuple[str, tuple[float, float] | float]] = []
    if s.type != "position":
        return out
    edges = s.edges or ()
    # the linear law (5.12) is a PD loop of the edge error: the top-level gains serve the
    # linear edges that do not set their own
    top_used = (s.controller == "linear" and not edges) or any(
        (e.controller or s.controller) == "linear" and e.error_gains is None for e in edges)
    if top_used:
        out.append(("sync.error_gains", (float(s.error_gains[0]), float(s.error_gains[1]))))
    for k, e in enumerate(edges):
        if e.error_gains is not None and (e.controller or s.controller) == "linear":
            out.append((f"sync.edges[{k}].error_gains",
                        (float(e.error_gains[0]), float(e.error_gains[1]))))
    # the pacer's (and every fallback's) speed regulation: eta'' = -k_p (eta' - c), held
    out.append(("sync.pacer_gain", abs(float(s.pacer_gain))))
    return out


def check_stiffness(scenario: Any) -> tuple[str, str] | None:
    """(key, message) of the first loop the scenario's budgets cannot integrate, or None.

    Parameters
    ----------
    scenario : Scenario
        A scenario whose tables are valid.
    """
    sim = scenario.simulation
    for key, pole, gains, at_control_rate in _loops(scenario):
        steps = sim.t_final * pole / DP5_STABILITY
        if steps > sim.max_steps:
            return key, (
                f"the closed loop has a pole of magnitude {pole:.3g} 1/s: the explicit "
                f"integrator (stable for |h lambda| <= {DP5_STABILITY}) needs at least "
                f"{steps:.3g} steps for t_final = {sim.t_final:g} s, more than "
                f"simulation.max_steps = {sim.max_steps} (slower gains, or a larger "
                "max_steps)")
        if gains is not None and at_control_rate and sim.control_rate is not None:
            T = 1.0 / sim.control_rate
            rho = sampled_radius(*gains, T)
            if not rho < 1.0:
                return key, (
                    f"the loop sampled at simulation.control_rate = {sim.control_rate:g} Hz is "
                    f"unstable with these gains (zero-order hold of period {T:.3g} s: spectral "
                    f"radius {rho:.3g} >= 1; the fastest pole {pole:.3g} 1/s needs a higher "
                    "rate)")
    rate = scenario.sync.effective_rate if scenario.sync.type != "none" else None
    if rate is None:
        return None
    T = 1.0 / rate
    for key, gains in _sampled_sync_loops(scenario):
        if isinstance(gains, tuple):
            rho = sampled_radius(*gains, T)
            what = f"spectral radius {rho:.3g} >= 1"
        else:
            # eta'(k + 1) - c = (1 - T k_p) (eta'(k) - c): stable while T k_p < 2
            rho = abs(1.0 - T * gains)
            what = f"|1 - T k_p| = {rho:.3g} >= 1"
        if not rho < 1.0:
            return key, (
                f"the law sampled at {rate:g} Hz is unstable with this gain (zero-order hold "
                f"of period {T:.3g} s: {what}); use a slower gain or set a higher sync.rate")
    return None
