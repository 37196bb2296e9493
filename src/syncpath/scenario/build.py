"""From a validated scenario to simulation objects, with the semantic checks.

:func:`build` turns a :class:`~syncpath.scenario.schema.Scenario` into a
:class:`~syncpath.sim.simulator.System` after checking, for every agent and before anything
is simulated:

* the curve specification (:func:`syncpath.geometry.curve`) and its dimension (planar for a
  unicycle, R^3 for the arm);
* the curve checks (closed, regular, Frenet for the arm's curve). A self-intersecting curve
  is accepted with a warning naming the crossing point, because every agent here uses the
  tracked projection (MATH_NOTES.md 4);
* the arm's reachability with its wrist set point, suggesting set points that work;
* that the start lies in the tube around the curve: the distance of the initial output to
  the curve must be below the reach (below 1 / max curvature for a self-intersecting
  curve, whose reach is 0); the arm's initial configuration must also be kinematically
  regular;
* the synchronization law (constraint, controller, pacer, communication pattern).

Warnings (self-intersections, a constraint that is not a circle map, keys without effect)
are collected in :attr:`Build.warnings`. :func:`simulate` runs a scenario.
"""

from __future__ import annotations

import math
import warnings as _warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from ..errors import SpecError
from .schema import (
    Arm4Spec,
    Scenario,
    ScenarioError,
    UnicycleSpec,
    curve_dict,
    load_scenario,
    sampling_rates,
)

__all__ = ["AgentInfo", "Build", "build", "build_system", "simulate"]

#: Samples of an arm's curve for the reachability check.
N_REACH_SAMPLES = 2048

T = TypeVar("T")


@dataclass
class AgentInfo:
    """What the checks found about one agent.

    Attributes
    ----------
    name, model : str
    curve_length : float
        L (m).
    tube_radius : float
        Radius of the tube the start must lie in (m): the reach, or 1 / max curvature for
        a self-intersecting curve.
    tube_reason : str
        Where the radius comes from.
    start_distance : float
        Distance of the initial output to the curve (m).
    start_output : ndarray
        The initial output (m).
    self_intersecting : bool
    singular_start : bool
        A unicycle started in the singular chart (|x4| <= singular_band).
    """

    name: str
    model: str
    curve_length: float
    tube_radius: float
    tube_reason: str
    start_distance: float
    start_output: np.ndarray
    self_intersecting: bool = False
    singular_start: bool = False


@dataclass
class Build:
    """Result of :func:`build`.

    Attributes
    ----------
    scenario : Scenario
    system : System
        Agents, synchronization law and pair, ready for ``simulate_system``.
    warnings : list of str
        One line each, starting with the key concerned.
    agents : dict of str to AgentInfo
    """

    scenario: Scenario
    system: Any
    warnings: list[str] = field(default_factory=list)
    agents: dict[str, AgentInfo] = field(default_factory=dict)


def _body(exc: SpecError) -> str:
    msg = str(exc)
    if exc.key and msg.startswith(f"{exc.key}: "):
        return msg[len(exc.key) + 2:]
    return msg


@contextmanager
def _keyed(key: str, *, rekey: bool = False) -> Iterator[None]:
    """Turn errors from the layers below into ScenarioErrors naming ``key``.

    SpecErrors that already name a key below ``key`` are kept, unless ``rekey``: the
    geometry's curve cache may hand back a curve built for another key, whose checks then
    name that key.
    """
    from ..plants.arm4 import ActuatorMapError, ReachabilityError

    try:
        yield
    except ScenarioError:
        raise
    except SpecError as exc:
        if not rekey and exc.key and exc.key.startswith(key):
            raise ScenarioError(_shorten(_body(exc)), exc.key) from None
        raise ScenarioError(_shorten(_body(exc)), key) from None
    except (ReachabilityError, ActuatorMapError) as exc:
        raise ScenarioError(str(exc), key) from None
    except ArithmeticError as exc:  # compiled user expressions: division by zero, overflow
        raise ScenarioError(f"cannot be evaluated: {type(exc).__name__}: {exc} (division by "
                            "zero, or log of 0?)", key) from None


def _shorten(text: str, keep: int = 2) -> str:
    """Keep the first ``keep`` of many repeated check failures ("...; Frenet ...; ...")."""
    sep = "; Frenet condition fails: "
    parts = text.split(sep)
    if len(parts) <= keep:
        return text
    return sep.join(parts[:keep]) + f"; and at {len(parts) - keep} more points"


def _fmt_point(y: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.4g}" for v in np.asarray(y, dtype=float)) + ")"


def _ranges(values: np.ndarray, step: float) -> list[tuple[float, float]]:
    """Maximal runs of consecutive grid values (spacing ``step``)."""
    out: list[tuple[float, float]] = []
    for v in np.sort(values):
        if out and v - out[-1][1] <= 1.5 * step:
            out[-1] = (out[-1][0], float(v))
        else:
            out.append((float(v), float(v)))
    return out


def _curve(name: str, spec: UnicycleSpec | Arm4Spec, dim: int, model: str,
           warns: list[str]) -> tuple[Any, Any]:
    """Build and check an agent's curve; returns (curve, report)."""
    from ..geometry import curve as make_curve

    key = f"agents.{name}.curve"
    with _keyed(key):
        c = make_curve(curve_dict(spec.curve), where=key)
    if c.p != dim:
        what = "planar curves (2 components)" if dim == 2 else "curves in R^3 (3 components)"
        raise ScenarioError(f"{'an' if model[0] in 'aeiou' else 'a'} {model} agent follows "
                            f"{what}, got a curve in R^{c.p}", key)
    with _keyed(key, rekey=True):
        lam = np.linspace(0.0, c.period, 1024, endpoint=False)
        D = c.derivatives(lam, 2)
        bad = ~np.all(np.isfinite(D), axis=(0, 2))
        if bad.any():
            raise ScenarioError(f"the curve or its first two derivatives are not finite at t = "
                                f"{lam[bad][0]:.6g} (division by zero, log or sqrt of a "
                                "negative number?)", key)
        report = c.check(allow_self_intersection=True, require_frenet=dim >= 3)
    for msg in report.messages:
        if msg.startswith("warning: "):
            text = msg[len("warning: "):]
            if text.startswith("self-intersecting"):
                text += ("; accepted because the projection is tracked (it follows the branch "
                         "the agent is on), but the start must lie within 1/max curvature of "
                         "the curve and the agent must not start near the crossing")
            warns.append(f"{key}: {text}")
    return c, report


def _tube(c: Any, report: Any) -> tuple[float, str]:
    if report.simple:
        return float(report.reach), f"the reach of the curve ({report.reach_reason})"
    k = float(report.max_curvature)
    return (1.0 / k if k > 0 else math.inf), (
        "1/max curvature (the curve crosses itself, so its reach is 0)")


def _check_start(name: str, key: str, c: Any, report: Any, y0: np.ndarray,
                 what: str) -> tuple[float, float, str]:
    radius, reason = _tube(c, report)
    with _keyed(key):
        _, dist = c.closest_parameter(np.asarray(y0, dtype=float))
    dist = float(dist)
    if not dist < radius:
        raise ScenarioError(
            f"{what} {_fmt_point(y0)} is {dist:.4g} m from the curve, outside its tubular "
            f"neighbourhood of radius {radius:.4g} m ({reason}); start closer than "
            f"{radius:.4g} m to the curve", key)
    return dist, radius, reason


def _unicycle(name: str, spec: UnicycleSpec, warns: list[str]) -> tuple[Any, AgentInfo]:
    from ..control import SingularChartLaw, TransversalPD
    from ..plants.unicycle import Unicycle
    from ..sim.agents import UnicycleAgent

    base = f"agents.{name}"
    c, report = _curve(name, spec, 2, "unicycle", warns)
    x0 = np.asarray(spec.initial_state, dtype=float)
    dist, radius, reason = _check_start(name, f"{base}.initial_state", c, report, x0[:2],
                                        "the start position")
    with _keyed(base):
        transversal = TransversalPD.from_gains(list(spec.transversal_gains), 1,
                                               key=f"{base}.transversal_gains")
        singular = SingularChartLaw(spec.singular_gains[0], spec.singular_gains[1],
                                    spec.singular_band, spec.singular_hysteresis)
        plant = Unicycle(spec.track, spec.wheel_speed_limit)
    agent = UnicycleAgent(name, c, x0, transversal=transversal, singular=singular,
                          speed=spec.speed, speed_gain=spec.speed_gain, plant=plant, tracked=True)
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


def _arm(name: str, spec: Arm4Spec, warns: list[str]) -> tuple[Any, AgentInfo]:
    from ..control import TransversalPD
    from ..plants.arm4 import ReachabilityError
    from ..sim.agents import EulerLagrangeAgent

    base = f"agents.{name}"
    arm = _arm4()
    c, report = _curve(name, spec, 3, "arm4", warns)
    q4 = float(spec.wrist_setpoint)
    # reachability of the whole curve with the wrist held at its set point
    lam = np.linspace(0.0, c.period, N_REACH_SAMPLES, endpoint=False)
    with _keyed(f"{base}.curve", rekey=True):
        pts = c(lam)
        s = np.asarray(c.arc_length(lam), dtype=float)
    try:
        arm.require_reachable(pts, s, q4_ref=q4)
    except ReachabilityError as exc:
        grid = np.linspace(-np.pi, np.pi, 181)
        ok = arm.feasible_wrist_setpoints(pts, s, grid)
        if ok.size:
            runs = _ranges(ok, grid[1] - grid[0])
            hint = "; the curve is reachable with wrist_setpoint in " + " or ".join(
                f"[{a:.3f}, {b:.3f}]" if b > a else f"{a:.3f}" for a, b in runs) + " rad"
        else:
            hint = "; no wrist set point in [-pi, pi] makes it reachable"
        raise ScenarioError(f"{exc} (wrist_setpoint = {q4:g} rad){hint}", f"{base}.curve") from None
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
            f"the initial configuration {_fmt_point(q0)} rad is kinematically singular "
            f"(|det J| = {abs(det):.3g} m^3 < {det_tol:.3g} m^3: elbow stretched or folded, or "
            "the end effector on the base axis)", qkey)
    y0 = arm.forward_kinematics(q0)
    dist, radius, reason = _check_start(name, qkey, c, report, y0,
                                        "the initial end-effector position")
    with _keyed(base):
        transversal = TransversalPD.from_gains([list(p) for p in spec.transversal_gains], 2,
                                               key=f"{base}.transversal_gains")
    agent = EulerLagrangeAgent(name, c, np.concatenate([q0, dq0]), plant=arm,
                               transversal=transversal, extra_joints=[3], extra_setpoints=[q4],
                               extra_gains=tuple(spec.wrist_gains), speed=spec.speed,
                               speed_gain=spec.speed_gain, tracked=True)
    agent.model = "arm4"
    # relative degree {2, 2, 2, 2} along the whole curve (Lemma 3.2.2): the decoupling
    # matrix of the normal form must be invertible at every curve point
    bad = agent.nf.check_along(lambda y: arm.inverse_kinematics(y, q4, spec.elbow), n=256)
    if bad:
        s0, s1, worst = bad[0]
        raise ScenarioError(
            f"the normal form is singular along the curve for arc length in [{s0:.4g}, {s1:.4g}] "
            f"m (condition number of the decoupling matrix {worst:.3g}; Lemma 3.2.2 fails "
            f"with the wrist at {q4:g} rad)", f"{base}.curve")
    info = AgentInfo(name, "arm4", float(c.length), radius, reason, dist, y0,
                     self_intersecting=not report.simple)
    return agent, info


def _catch_warnings(fn: Callable[[], T], warns: list[str]) -> T:
    with _warnings.catch_warnings(record=True) as caught:
        _warnings.simplefilter("always")
        out = fn()
    for w in caught:
        if issubclass(w.category, UserWarning) and not issubclass(w.category, DeprecationWarning):
            msg = " ".join(str(w.message).split())
            if msg not in warns:
                warns.append(msg)
    return out


def _sync(scenario: Scenario, agents: list[Any], warns: list[str]) -> tuple[Any, Any]:
    from ..control.sync import Constraint, PositionSync, VelocitySync

    s = scenario.sync
    for k in s.ignored_keys():
        warns.append(f"sync.{k}: has no effect with type = \"{s.type}\"")
    if s.type == "none":
        return None, None
    assert s.agents is not None
    i, j = (scenario.agent_index(n) for n in s.agents)
    if s.type == "velocity":
        with _keyed("sync"):
            law = VelocitySync(gains=tuple(s.gains), rate=s.rate)
        return law, (i, j)
    assert s.constraint is not None
    L1, L2 = agents[i].length, agents[j].length
    with _keyed("sync.constraint"):
        con = _catch_warnings(lambda: Constraint(s.constraint, L1, L2, key="sync.constraint"),
                              warns)
    pacer = 1 if s.pacer is None else list(s.agents).index(s.pacer)
    with _keyed("sync"):
        law = PositionSync(con, controller=s.controller, error_gains=tuple(s.error_gains),
                           alpha=s.alpha, pacer=pacer, pacer_speed=s.pacer_speed,
                           pacer_coupling=s.pacer_coupling, communication=s.communication,
                           rate=s.rate)
    return law, (i, j)


def build(source: Any) -> Build:
    """Check a scenario and build its simulation objects (nothing is simulated).

    Parameters
    ----------
    source : Scenario, str, os.PathLike or Mapping
        Anything :func:`~syncpath.scenario.schema.load_scenario` accepts.

    Returns
    -------
    Build
        The system, the warnings and what the checks found per agent.

    Raises
    ------
    ScenarioError
        Naming the offending key (curve, reachability, start outside the tube, infeasible
        synchronization, ...); its ``warnings`` attribute holds the warnings found before.
    """
    scenario = load_scenario(source)
    warns: list[str] = []
    try:
        return _build(scenario, warns)
    except SpecError as exc:
        exc.warnings = list(warns)  # what was found before the error (printed by the CLI)
        raise


def _build(scenario: Scenario, warns: list[str]) -> Build:
    from ..sim.simulator import System

    agents: list[Any] = []
    infos: dict[str, AgentInfo] = {}
    for name, spec in scenario.agents.items():
        if isinstance(spec, UnicycleSpec):
            agent, info = _unicycle(name, spec, warns)
        else:
            agent, info = _arm(name, spec, warns)
        agents.append(agent)
        infos[name] = info
    sim = scenario.simulation
    steps = sim.t_final / sim.output_dt
    if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
        end = math.floor(steps + 1e-9) * sim.output_dt
        rates, _ = sampling_rates(scenario)
        warns.append(f"simulation.t_final: {sim.t_final:g} s is not a multiple of output_dt = "
                     f"{sim.output_dt:g} s; the run ends at about {end:g} s"
                     + (" (a multiple of the sampling period)" if rates else ""))
    law, pair = _sync(scenario, agents, warns)
    system = System(agents, law, pair=pair, name=scenario.name)
    system.warnings = warns
    return Build(scenario, system, warns, infos)


def build_system(source: Any) -> Any:
    """The :class:`~syncpath.sim.simulator.System` of a scenario, after every check.

    The warnings are in ``system.warnings`` (one line each); see :func:`build`.
    """
    return build(source).system


def _post_run(b: Build, res: Any) -> list[str]:
    """Checks of a finished run: tube left, wheel speed limit."""
    out: list[str] = []
    for name, info in b.agents.items():
        d = np.asarray(res.signals[f"{name}.dist"])
        if d.size and float(np.max(d)) >= info.tube_radius:
            k = int(np.argmax(d))
            out.append(f"agents.{name}: the output left the tube of radius "
                       f"{info.tube_radius:.4g} m (distance {float(d[k]):.4g} m at t = "
                       f"{float(res.t[k]):.4g} s); the normal form is not valid there")
        spec = b.scenario.agents[name]
        if isinstance(spec, UnicycleSpec):
            agent = b.system.agents[b.scenario.agent_index(name)]
            vl, vr = agent.plant.wheel_speeds(res.signals[f"{name}.x4"], res.signals[f"{name}.u2"])
            peak = float(max(np.max(np.abs(vl)), np.max(np.abs(vr))))
            res.summary["agents"][name]["wheel_speed_peak"] = peak
            if spec.wheel_speed_limit is not None:
                chk = agent.plant.check_wheel_speeds(res.t, res.signals[f"{name}.x4"],
                                                     res.signals[f"{name}.u2"])
                if not chk.ok:
                    out.append(f"agents.{name}.wheel_speed_limit: exceeded from t = "
                               f"{chk.first_violation_time:.4g} s ({chk.wheel} wheel; peak "
                               f"{chk.peak:.4g} m/s > {chk.limit:g} m/s)")
    return out


def run(b: Build) -> Any:
    """Simulate a :class:`Build`; returns the SimulationResult with ``.warnings``."""
    from ..sim.simulator import simulate_system

    sim = b.scenario.simulation
    res = _catch_warnings(lambda: simulate_system(
        b.system, sim.t_final, output_dt=sim.output_dt, rtol=sim.rtol, atol=sim.atol,
        control_rate=sim.control_rate), b.warnings)
    res.warnings = list(b.warnings) + _post_run(b, res)
    res.scenario = b.scenario
    res.summary["warnings"] = list(res.warnings)
    return res


def simulate(scenario: Any, t_final: float | None = None) -> Any:
    """Validate, check, build and simulate a scenario.

    Parameters
    ----------
    scenario : Scenario, str, os.PathLike or Mapping
        A scenario, a TOML file, a bundled scenario name or a dict of the file's shape.
    t_final : float, optional
        Horizon (s) instead of the scenario's ``simulation.t_final``.

    Returns
    -------
    SimulationResult
        ``.t``, ``.signals`` (the trajectory.csv columns), ``.summary`` (summary.json),
        ``.to_pandas()``; also ``.warnings`` (list of str) and ``.scenario``.

    Raises
    ------
    ScenarioError
        For invalid input of any kind, before anything is simulated.
    """
    sc = load_scenario(scenario)
    if t_final is not None:
        sc = sc.with_t_final(t_final)
    return run(build(sc))
