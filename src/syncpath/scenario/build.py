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
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import SpecError
from .agents import BUILDERS
from .checks import AgentInfo, catch_warnings, warn_if_leaving_tube
from .reuse import memoized
from .schema import (
    Scenario,
    ScenarioError,
    UnicycleSpec,
    load_scenario,
    sampling_rates,
)

__all__ = ["AgentInfo", "Build", "build", "build_system", "post_run_checks", "run", "run_many",
           "simulate"]


#: Most messages a simulated network link may hold in flight ((delay + jitter) x rate):
#: each is a slot of the link's buffers, allocated before the run.
MAX_IN_FLIGHT = 10**6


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



def _graph(scenario: Scenario, agents: list[Any], warns: list[str]) -> Any:
    """The synchronization graph of the scenario (None for ``type = "none"``)."""
    from ..control.constraints import Constraint
    from ..sync.graph import SyncGraph

    s = scenario.sync
    for k in s.ignored_keys():
        warns.append(f"sync.{k}: has no effect with type = \"{s.type}\""
                     + ("" if s.edges is None else f" and topology = \"{s.topology or 'leader'}\""))
    spec = scenario.graph_spec()
    if spec is None:
        return None
    lengths = {a.name: a.length for a in agents}

    def constraint(text: str, L1: float, L2: float, key: str, w: list[str]) -> Any:
        # compiled once per structure in a sweep (scenario.reuse)
        def make(ww: list[str]) -> Any:
            return catch_warnings(lambda: Constraint(text, L1, L2, key=key), ww)

        return memoized(("constraint", text, L1, L2, key), make, w)

    try:
        return SyncGraph(spec, [a.name for a in agents], lengths, warnings=warns,
                         make_constraint=constraint)
    except SpecError as exc:  # the graph's errors name their key (an edge, an agent's phase)
        body = str(exc)
        if exc.key and body.startswith(f"{exc.key}: "):
            body = body[len(exc.key) + 2:]
        raise ScenarioError(body, exc.key or "sync") from None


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
        agent, info = BUILDERS[spec.model](name, spec, warns)
        _check_law_at_start(agent, name, spec)
        sampled = (scenario.simulation.control_rate is not None
                   or getattr(agent, "external_plant", None) is not None)
        warn_if_leaving_tube(agent, info.tube_radius, scenario.simulation.t_final,
                             f"agents.{name}", warns, sampled=sampled)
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
    graph = _graph(scenario, agents, warns)
    _check_engine_steps(scenario, agents)
    network = scenario.network_spec()
    if network is not None and any(getattr(a, "external_plant", None) is not None
                                   for a in agents):
        raise SpecError("is not simulated with an external plant (engine = \"mujoco\") "
                        "yet: remove [network] or the external plant", "network")
    if network is not None:
        _, rate = sampling_rates(scenario)
        for sub in [network, *network.edges.values()]:
            in_flight = (sub.delay + sub.jitter) * (rate or 0.0)
            if not in_flight <= MAX_IN_FLIGHT:  # the simulated links hold them all
                raise ScenarioError(
                    f"delay + jitter = {sub.delay + sub.jitter:g} s keeps {in_flight:.3g} "
                    f"messages in flight on a link at {rate:g} Hz; at most "
                    f"{MAX_IN_FLIGHT:.0e} (a shorter delay or a lower sync.rate)",
                    f"{sub.key}.delay")
            if sub.timeout <= sub.delay:
                warns.append(f"{sub.key}.timeout: {sub.timeout:g} s is not above the delay "
                             f"{sub.delay:g} s: every message arrives stale and the agents "
                             "only fall back")
    system = System(agents, graph, name=scenario.name,
                    tubes=[infos[a.name].tube_radius for a in agents], warnings=warns,
                    network=network)
    return Build(scenario, system, warns, infos)


def _check_law_at_start(agent: Any, name: str, spec: Any) -> None:
    """The law must give a finite input at the start (else the run stops at t = 0 with a
    non-finite closed loop): a unicycle in its singular chart heading across the curve
    divides by cos(theta_tilde) = 0."""
    u, _, _, info = agent.control(agent.x0, agent.initial_par(agent.x0))
    if np.all(np.isfinite(u)):
        return
    key = f"agents.{name}." + ("initial_state" if isinstance(spec, UnicycleSpec)
                               else "initial_joints")
    why = "the control law gives a non-finite input at the start"
    if agent.has_chart and agent._start_chart(agent.x0) == 1:
        why += (f": the start is in the singular chart (|x4| = {abs(agent.x0[3]):g} m/s <= "
                f"singular_band = {agent.singular.band:g} m/s) heading across the curve "
                f"(heading error theta_tilde = {info[2]:.6g} rad), where the chart's law "
                "divides by cos(theta_tilde) = 0; start heading along the curve, or faster "
                "than the band")
    raise ScenarioError(why, key)


def _check_engine_steps(scenario: Scenario, agents: list[Any]) -> None:
    """Without ``control_rate``, a run with an external plant (MuJoCo) ticks at the
    shortest engine step (the law at every RK4 stage of it): the output step and the
    synchronization period must then be multiples of that step (the run refused them with
    an internal error, or ran the law at the wrong rate)."""
    sim = scenario.simulation
    steps = [(a.name, float(a.external_plant.dt)) for a in agents
             if getattr(a, "external_plant", None) is not None]
    if not steps or sim.control_rate is not None:
        return
    name, step = min(steps, key=lambda e: e[1])
    engine = (f"the MuJoCo step {step:g} s of agents.{name} (agents.{name}.plant.timestep; "
              "without simulation.control_rate the law runs at every step of the engine)")
    _, rate = sampling_rates(scenario)
    periods = [("simulation.output_dt", "", sim.output_dt)]
    if rate is not None:
        periods.append(("sync.rate", "the synchronization period 1/sync.rate = ", 1.0 / rate))
    for key, what, period in periods:
        n = round(period / step)
        if n < 1 or abs(n * step - period) > 1e-9 * period:
            raise ScenarioError(f"{what}{period:g} s must be a multiple of {engine}; "
                                "set simulation.control_rate to hold the torques instead",
                                key)


def build_system(source: Any) -> Any:
    """The :class:`~syncpath.sim.simulator.System` of a scenario, after every check.

    The warnings are in ``system.warnings`` (one line each); see :func:`build`.
    """
    return build(source).system


def post_run_checks(b: Build, res: Any) -> list[str]:
    """Checks of a finished run: wheel speed limit (leaving the tube stops the run)."""
    out: list[str] = []
    for name in b.agents:
        spec = b.scenario.agents[name]
        if isinstance(spec, UnicycleSpec):
            agent = b.system.agents[b.scenario.agent_index(name)]
            plant = agent.true_plant or agent.plant  # the wheels of the integrated plant
            res.summary["agents"][name]["wheel_speed_peak"] = plant.wheel_speed_peak(
                res.signals[f"{name}.x4"], res.signals[f"{name}.u2"])
            if plant.wheel_speed_limit is not None:
                chk = plant.check_wheel_speeds(res.t, res.signals[f"{name}.x4"],
                                               res.signals[f"{name}.u2"])
                key = "plant.wheel_speed_limit" if "wheel_speed_limit" in spec.plant else \
                    "wheel_speed_limit"
                if not chk.ok:
                    out.append(f"agents.{name}.{key}: exceeded from t = "
                               f"{chk.first_violation_time:.4g} s ({chk.wheel} wheel; peak "
                               f"{chk.peak:.4g} m/s > {chk.limit:g} m/s)")
    return out


def run(b: Build) -> Any:
    """Simulate a :class:`Build`; returns the SimulationResult with ``.warnings``.

    Raises
    ------
    SimulationError
        When the run stops before its horizon (its ``result`` holds the trajectory up to
        the stop, with the warnings; the message says when and why).
    """
    from ..sim.simulator import simulate_system

    return _finish(b, lambda: simulate_system(b.system, b.scenario.simulation.t_final,
                                              **_settings(b.scenario.simulation)))


def _settings(sim: Any) -> dict[str, Any]:
    """The keyword arguments of the simulator for a scenario's ``[simulation]``."""
    return {"output_dt": sim.output_dt, "rtol": sim.rtol, "atol": sim.atol,
            "control_rate": sim.control_rate, "interpolate": sim.interpolate,
            "max_steps": sim.max_steps, "max_wall_time": sim.max_wall_time}


def _finish(b: Build, simulate: Any) -> Any:
    """The result of ``simulate()`` for build ``b``, with the warnings and the post-run
    checks (see :func:`run`)."""
    from ..sim.simulator import SimulationError

    res = catch_warnings(simulate, b.warnings)
    res.warnings = list(b.warnings) + post_run_checks(b, res)
    res.scenario = b.scenario
    res.summary["warnings"] = list(res.warnings)
    if not res.ok:
        raise SimulationError(res.message, res)
    return res


def run_many(builds: list[Build]) -> list[Any]:
    """Simulate many builds, those of one agent alone in batched compiled calls
    (:func:`syncpath.sim.batch.simulate_many`).

    Returns
    -------
    list
        In the order of ``builds``: what :func:`run` returns for each (its SimulationResult)
        or, for a run that stops before its horizon or fails, the exception :func:`run`
        would raise (SimulationError, with the partial result).
    """
    from ..sim.batch import simulate_many

    out: list[Any] = [None] * len(builds)
    groups: dict[tuple[Any, ...], list[int]] = {}
    for i, b in enumerate(builds):
        sim = b.scenario.simulation
        groups.setdefault((sim.t_final, *_settings(sim).values()), []).append(i)
    for members in groups.values():
        sim = builds[members[0]].scenario.simulation
        finished = simulate_many([builds[i].system for i in members], sim.t_final,
                                 **_settings(sim))
        for i, fin in zip(members, finished, strict=True):
            try:
                out[i] = _finish(builds[i], fin.result)
            except Exception as exc:
                out[i] = exc
    return out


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
