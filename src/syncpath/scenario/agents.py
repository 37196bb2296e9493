"""Agent builders: from an ``[agents.NAME]`` table to a simulation agent, after its checks.

One builder per model (:data:`BUILDERS`); each returns the agent and an
:class:`~syncpath.scenario.checks.AgentInfo` with what its checks found.
"""

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .checks import AgentInfo, agent_curve, check_start, fmt_point, keyed
from .reuse import memoized
from .schema import (
    Arm4Spec,
    ScenarioError,
    UnicycleSpec,
)
from .urdf_builder import build_urdf

__all__ = ["BUILDERS", "build_arm4", "build_unicycle"]


#: Samples of an arm's curve for the reachability check.
N_REACH_SAMPLES = 2048


def build_unicycle(name: str, spec: UnicycleSpec, warns: list[str]) -> tuple[Any, AgentInfo]:
    from ..agent.definitions import UnicycleAgent
    from ..control import SingularChartLaw, TransversalPD
    from ..plants.unicycle import Unicycle

    base = f"agents.{name}"
    c, report = agent_curve(name, spec, 2, "unicycle", warns)
    x0 = np.asarray(spec.initial_state, dtype=float)
    dist, radius, reason = check_start(name, f"{base}.initial_state", c, report, x0[:2],
                                        "the start position", warns)
    with keyed(base):
        transversal = TransversalPD.from_gains(list(spec.transversal_gains), 1,
                                               key=f"{base}.transversal_gains")
        singular = SingularChartLaw(spec.singular_gains[0], spec.singular_gains[1],
                                    spec.singular_band, spec.singular_hysteresis)
        plant = Unicycle(spec.track, spec.wheel_speed_limit)
    with keyed(f"{base}.plant"):
        # (2.1) has no physical parameter: the true track and wheel limit only change the
        # wheel speeds derived after the run
        true_plant = Unicycle(spec.plant.get("track", spec.track),
                              spec.plant.get("wheel_speed_limit", spec.wheel_speed_limit)
                              ) if spec.plant else None
    agent = UnicycleAgent(name, c, x0, transversal=transversal, singular=singular,
                          speed=spec.speed, speed_gain=spec.speed_gain, plant=plant, tracked=True,
                          true_plant=true_plant)
    agent.model = "unicycle"
    info = AgentInfo(name, "unicycle", float(c.length), radius, reason, dist, x0[:2].copy(),
                     self_intersecting=not report.simple,
                     singular_start=abs(x0[3]) <= spec.singular_band)
    return agent, info


_ARM: list[Any] = []


def _arm4() -> Any:
    """The thesis's arm (one per process: its model is derived and compiled once)."""
    from ..plants.arm4 import Arm4

    if not _ARM:
        _ARM.append(Arm4())
    return _ARM[0]


def build_arm4(name: str, spec: Arm4Spec, warns: list[str]) -> tuple[Any, AgentInfo]:
    from ..agent.definitions import EulerLagrangeAgent
    from ..control import TransversalPD
    from ..plants.arm4_reach import ReachabilityError

    base = f"agents.{name}"
    arm = _arm4()
    c, report = agent_curve(name, spec, 3, "arm4", warns)
    q4 = float(spec.wrist_setpoint)
    curve_key = spec.curve.model_dump_json()

    def reachable(_: list[str]) -> None:
        # reachability of the whole curve with the wrist held at its set point
        lam = np.linspace(0.0, c.period, N_REACH_SAMPLES, endpoint=False)
        with keyed(f"{base}.curve", rekey=True):
            pts = c(lam)
            s = np.asarray(c.arc_length(lam), dtype=float)
        try:
            arm.require_reachable(pts, s, q4_ref=q4)
        except ReachabilityError as exc:
            # the exact feasible set, its ends rounded inwards to 1e-3 rad so that every
            # value shown works
            runs = [(math.ceil(a * 1e3) / 1e3, math.floor(b * 1e3) / 1e3)
                    for a, b in arm.feasible_wrist_intervals(pts)]
            runs = [(a, b) for a, b in runs if b >= a]
            if runs:
                hint = "; the curve is reachable with wrist_setpoint in " + " or ".join(
                    f"[{a:.3f}, {b:.3f}]" if b > a else f"{a:.3f}" for a, b in runs) + " rad"
            else:
                hint = "; no wrist set point in [-pi, pi] makes it reachable"
            raise ScenarioError(f"{exc} (wrist_setpoint = {q4:g} rad){hint}",
                                f"{base}.curve") from None

    memoized(("arm4-reachable", name, curve_key, q4), reachable, warns)
    # initial configuration
    if spec.initial_joints is not None:
        q0 = np.asarray(spec.initial_joints, dtype=float)
        qkey = f"{base}.initial_joints"
    else:
        qkey = f"{base}.initial_position"
        try:
            q0 = arm.inverse_kinematics(np.asarray(spec.initial_position), q4, spec.elbow)
        except ReachabilityError as exc:
            raise ScenarioError(str(exc), qkey) from None
    dq0 = np.asarray(spec.initial_joint_rates, dtype=float)
    l2 = arm.lengths[0]
    l34, _ = arm.wrist_link(float(q0[3]))
    det_tol = 1e-3 * l2 * l34 * (l2 + l34)
    det = float(arm.task_jacobian_det(q0))
    if abs(det) < det_tol:
        raise ScenarioError(
            f"the initial configuration {fmt_point(q0)} rad is kinematically singular "
            f"(|det J| = {abs(det):.3g} m^3 < {det_tol:.3g} m^3: elbow stretched or folded, or "
            "the end effector on the base axis)", qkey)
    y0 = arm.forward_kinematics(q0)
    dist, radius, reason = check_start(name, qkey, c, report, y0,
                                        "the initial end-effector position", warns)
    with keyed(base):
        transversal = TransversalPD.from_gains([list(p) for p in spec.transversal_gains], 2,
                                               key=f"{base}.transversal_gains")
    # the controller keeps the nominal model; the integrated plant may differ (model error)
    true_plant = arm.with_params(**spec.plant) if spec.plant else None
    agent = EulerLagrangeAgent(name, c, np.concatenate([q0, dq0]), plant=arm,
                               transversal=transversal, extra_joints=[3], extra_setpoints=[q4],
                               extra_gains=tuple(spec.wrist_gains), speed=spec.speed,
                               speed_gain=spec.speed_gain, tracked=True, true_plant=true_plant)
    agent.model = "arm4"
    # relative degree {2, 2, 2, 2} along the whole curve (Lemma 3.2.2): the decoupling
    # matrix of the normal form must be invertible at every curve point
    bad = memoized(("arm4-normal-form", name, curve_key, q4, spec.elbow),
                   lambda _: agent.nf.check_along(
                       lambda y: arm.inverse_kinematics(y, q4, spec.elbow), n=256), warns)
    if bad:
        s0, s1, worst = bad[0]
        raise ScenarioError(
            f"the normal form is singular along the curve for arc length in [{s0:.4g}, {s1:.4g}] "
            f"m (condition number of the decoupling matrix {worst:.3g}; Lemma 3.2.2 fails "
            f"with the wrist at {q4:g} rad)", f"{base}.curve")
    info = AgentInfo(name, "arm4", float(c.length), radius, reason, dist, y0,
                     self_intersecting=not report.simple)
    return agent, info




#: The builder of each agent model: ``builder(name, spec, warnings) -> (agent, AgentInfo)``.
BUILDERS: dict[str, Callable[[str, Any, list[str]], tuple[Any, AgentInfo]]] = {
    "unicycle": build_unicycle,
    "arm4": build_arm4,
    "urdf": build_urdf,
}
