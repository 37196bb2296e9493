"""The scenario as a whole: ``[simulation]``, the agents, ``[sync]``, and their cross-checks."""

from __future__ import annotations

import re
import sys
from collections.abc import Mapping
from typing import Annotated, Any, ClassVar

from pydantic import (
    BeforeValidator,
    Field,
    model_validator,
)

from ...sim import defaults as sim_defaults
from .agents import AgentSpec
from .fields import (
    OptPositive,
    Positive,
    _err,
    _number,
    _one_line,
    _Table,
    did_you_mean,
    show,
)
from .network import NetworkTable
from .sync import FINITE_TIME_DEFAULT_RATE, SyncSpec  # noqa: F401 (re-exported)

#: Names that cannot be agent names (``sync.error`` is a column of trajectory.csv).
RESERVED_NAMES: tuple[str, ...] = ("sync", "t")
#: Agent names: identifiers, as TOML bare keys allow them.
NAME_PATTERN = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*")
#: Smallest relative tolerance: 100 machine epsilons. A step's local error cannot be
#: estimated below the rounding of the state it is added to, so a tighter rtol makes the
#: step size shrink until it underflows (scipy's solve_ivp raises it to this bound too).
MIN_RTOL = 100 * sys.float_info.epsilon
_RTOL_DOC = (f"a number in [{MIN_RTOL:.3g}, 1) (100 machine epsilons: double precision "
             "cannot meet a tighter relative tolerance)")
Rtol = Annotated[float, _number(_RTOL_DOC, lambda x: MIN_RTOL <= x < 1)]
#: Largest number of output rows of a run (t_final / output_dt + 1).
MAX_OUTPUT_ROWS = 10_000_000
#: Largest number of sampling instants of a run (t_final times the fastest rate); at about
#: 10 us per instant and agent pair, 5e7 is about ten minutes.
MAX_SAMPLES = 50_000_000



def _bool(v: Any) -> bool:
    if isinstance(v, bool):
        return v
    raise _err(f"expected true or false, got {show(v)}")


#: Largest step budget (the integrator counts steps in int64; 10^15 steps would take years).
MAX_STEP_BUDGET = 10**15


def _count(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= MAX_STEP_BUDGET:
        raise _err(f"expected a whole number in [1, {MAX_STEP_BUDGET:.0e}], got {show(v)}")
    return int(v)


# --------------------------------------------------------------------------- sections


class SimulationSpec(_Table):
    """``[simulation]``: horizon, output sampling, tolerances, control rate."""

    table: ClassVar[str] = "[simulation]"
    looks_like: ClassVar[str] = "a table [simulation] with t_final = ... (s)"
    t_final: Positive = Field(description="the horizon, a positive number (s)")
    output_dt: Positive = Field(sim_defaults.OUTPUT_DT, description="a positive number (s)")
    rtol: Rtol = Field(sim_defaults.RTOL, description=_RTOL_DOC)
    atol: Positive = Field(sim_defaults.ATOL, description="a positive number")
    control_rate: OptPositive = Field(None, description="a positive number (Hz)")
    interpolate: Annotated[bool, BeforeValidator(_bool)] = Field(
        True, description="true or false")
    max_steps: Annotated[int, BeforeValidator(_count)] = Field(
        sim_defaults.MAX_STEPS, description="a whole number in [1, 1e15]")
    max_wall_time: Positive = Field(sim_defaults.MAX_WALL_TIME, description="a positive number (s)")



def _agent_names(v: Any) -> Any:
    if not isinstance(v, Mapping):
        raise _err(f"expected a table of agent tables ([agents.NAME] with model = \"unicycle\" "
                   f"or \"arm4\"), got {show(v)}")
    if not v:
        raise _err("expected at least one agent table [agents.NAME]")
    for name in v:
        if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
            raise _err(f"invalid agent name {show(name)}: expected an identifier (letters, "
                       "digits, _ and -, not starting with a digit or -)")
        if name in RESERVED_NAMES:
            raise _err(f"invalid agent name {show(name)}: reserved (trajectory.csv has the "
                       f"columns t and sync.error)")
    return v


class Scenario(_Table):
    """A validated scenario (CONTRACT.md "Scenario file").

    Build one with :func:`load_scenario`. Agents keep the order of the file.
    """

    table: ClassVar[str] = "a scenario"
    looks_like: ClassVar[str] = "a scenario table with name, [simulation] and [agents.NAME]"
    name: Annotated[str, _one_line("a name", required=True)] = Field(
        description="a one-line name (a string)")
    description: Annotated[str, _one_line("a description")] = Field(
        "", description="a one-line description (a string)")
    simulation: SimulationSpec = Field(description="a table [simulation] with t_final (s)")
    agents: Annotated[dict[str, AgentSpec], BeforeValidator(_agent_names)] = Field(
        description="agent tables [agents.NAME] with model = \"unicycle\" or \"arm4\"")
    sync: SyncSpec = Field(default_factory=lambda: SyncSpec(type="none"),
                           description='a table [sync] with type = "none", "velocity" or '
                                       '"position"')
    network: NetworkTable | None = Field(None, description="a table [network] (delay, "
                                                           "jitter, loss, ...)")

    @model_validator(mode="after")
    def _cross(self) -> Scenario:
        s = self.sync
        names = list(self.agents)
        if s.type != "none" and s.edges is not None:
            self._check_graph()
        elif s.type != "none":
            assert s.agents is not None
            for i, n in enumerate(s.agents):
                if n not in self.agents:
                    raise _err(f"unknown agent {show(n)}{did_you_mean(n, names)} (agents: "
                               f"{', '.join(names)})", f"sync.agents[{i}]")
            if s.agents[0] == s.agents[1]:
                raise _err(f"expected two different agents, got {show(list(s.agents))}",
                           "sync.agents")
            if s.type == "position" and s.pacer is not None and s.pacer not in s.agents:
                raise _err(f"expected one of the synchronized agents "
                           f"{' or '.join(show(a) for a in s.agents)}, got {show(s.pacer)}"
                           f"{did_you_mean(s.pacer, s.agents)}", "sync.pacer")
        self._check_network()
        self._check_timing()
        from .stiffness import check_stiffness

        stiff = check_stiffness(self)
        if stiff is not None:
            raise _err(stiff[1], stiff[0])
        return self

    def _check_network(self) -> None:
        """[network] needs a graph whose laws are sampled (messages cross it at the rate)."""
        per_edge = [k for k, e in enumerate(self.sync.edges or ()) if e.network is not None]
        if self.network is None and not per_edge:
            return
        key = "network" if self.network is not None else f"sync.edges[{per_edge[0]}].network"
        if self.sync.type == "none":
            raise _err('has no effect without synchronization ([sync] type = "none"): no '
                       "message is sent", key)
        if self.sync.effective_rate is None:
            raise _err("messages cross the network at the laws' rate, but these laws run "
                       "continuously: set sync.rate (Hz), e.g. 1000.0", key)
        from .network import network_spec

        network_spec(self)

    def network_spec(self):
        """The simulated network (:class:`~syncpath.sync.network.NetworkSpec`) or None."""
        from .network import network_spec

        return network_spec(self)

    def _check_graph(self) -> None:
        """The graph form of [sync]: agents known, then the structure (naming the edge)."""
        from ...errors import SpecError
        from ...sync.topology import check_topology

        s = self.sync
        names = list(self.agents)
        for k, e in enumerate(s.edges or ()):
            for end, n in (("from", e.from_), ("to", e.to)):
                if n not in self.agents:
                    raise _err(f"the edge {e.from_} -> {e.to} names the unknown agent {show(n)}"
                               f"{did_you_mean(n, names)} (agents: {', '.join(names)})",
                               f"sync.edges[{k}].{end}")
        spec = self.graph_spec()
        assert spec is not None
        if spec.leader is not None and spec.leader not in spec.members:
            raise _err(f"expected an agent of the edges ({', '.join(spec.members)}), got "
                       f"{show(spec.leader)}{did_you_mean(spec.leader, spec.members)}",
                       "sync.leader")
        for name in self.sync_phases():
            if name not in spec.members:
                raise _err(f"has no effect: {name!r} is in no edge of the leaderless graph",
                           f"agents.{name}.phase")
        try:
            check_topology(spec, names)
        except SpecError as exc:
            body = str(exc)
            if exc.key and body.startswith(f"{exc.key}: "):
                body = body[len(exc.key) + 2:]
            raise _err(body, exc.key or "sync") from None

    def sync_phases(self) -> dict[str, str]:
        """Phase maps given in the agents' tables (leaderless position graphs)."""
        return {n: a.phase for n, a in self.agents.items() if getattr(a, "phase", None)}

    def graph_spec(self):
        """The synchronization graph (:class:`~syncpath.sync.topology.GraphSpec`) or None."""
        from .sync import graph_spec

        return graph_spec(self.sync, self.sync_phases())

    def _check_timing(self) -> None:
        sim = self.simulation
        if sim.output_dt > sim.t_final:
            raise _err(f"expected output_dt <= t_final = {sim.t_final:g} s, got "
                       f"{sim.output_dt:g} s", "simulation.output_dt")
        rows = sim.t_final / sim.output_dt + 1
        if rows > MAX_OUTPUT_ROWS:
            raise _err(f"t_final / output_dt + 1 = {rows:.3g} output rows; at most "
                       f"{MAX_OUTPUT_ROWS:.0e} (a larger output_dt or a shorter t_final = "
                       f"{sim.t_final:g} s)", "simulation.output_dt")
        rates, sync_rate = sampling_rates(self)
        if rates:
            dt = 1.0 / max(rates)
            ticks = sim.t_final / dt
            if ticks > MAX_SAMPLES:
                key = ("simulation.control_rate" if sim.control_rate is not None
                       and sim.control_rate >= max(rates) else "sync.rate")
                raise _err(f"t_final x rate = {ticks:.3g} sampling instants; at most "
                           f"{MAX_SAMPLES:.0e} (a lower rate or a shorter t_final)", key)
            per_out = round(sim.output_dt / dt)
            if per_out < 1 or abs(per_out * dt - sim.output_dt) > 1e-9 * sim.output_dt:
                src = []
                if sim.control_rate is not None:
                    src.append(f"simulation.control_rate = {sim.control_rate:g} Hz")
                if sync_rate is not None and (sim.control_rate is None
                                              or sync_rate > sim.control_rate):
                    src.append(f"sync.rate = {sync_rate:g} Hz" if self.sync.rate is not None
                               else f"the finite-time law's default rate {sync_rate:g} Hz")
                raise _err(f"expected a multiple of the sampling period {dt:.6g} s (from "
                           f"{' and '.join(src)}), got {sim.output_dt:g} s",
                           "simulation.output_dt")
            if sync_rate is not None:
                per_sync = round((1.0 / sync_rate) / dt)
                if per_sync < 1 or abs(per_sync * dt * sync_rate - 1.0) > 1e-9:
                    raise _err(f"the synchronization period 1/{sync_rate:g} s must be a "
                               f"multiple of the control period 1/simulation.control_rate = "
                               f"{dt:.6g} s", "sync.rate")

    # ---- conveniences ------------------------------------------------------------------

    def output_rows(self) -> int:
        """Rows of trajectory.csv a complete run writes (the header aside).

        The output instants are ``k output_dt`` up to t_final, on the grid of the fastest
        sampling rate when the run is sampled (as :mod:`syncpath.sim.simulator` lays them
        out): ``round(t_final / dt)`` ticks of dt, cut to whole outputs, plus the start.
        Bounded by :data:`MAX_OUTPUT_ROWS` (larger ones are refused).
        """
        sim = self.simulation
        rates, _ = sampling_rates(self)
        if rates:
            dt = 1.0 / max(rates)
            per_out = round(sim.output_dt / dt)
        else:
            dt, per_out = sim.output_dt, 1
        ticks = round(sim.t_final / dt)
        return (ticks - ticks % per_out) // per_out + 1


    def with_t_final(self, t_final: float) -> Scenario:
        """A copy with another horizon, validated again (s)."""
        data = self.model_dump(exclude_unset=True, by_alias=True)  # ("from", not "from_")
        data.setdefault("simulation", {})["t_final"] = t_final
        from .loading import validate_scenario

        return validate_scenario(data)

    def agent_index(self, name: str) -> int:
        """Position of an agent in the file."""
        return list(self.agents).index(name)


def sampling_rates(scenario: Scenario) -> tuple[list[float], float | None]:
    """Sampling rates of a run (Hz) as the simulator derives them.

    Returns
    -------
    rates : list of float
        ``control_rate`` (when set) and the synchronization rate (when sampled).
    sync_rate : float or None
        Rate of the synchronization law, capped at the control rate; None = continuous.
    """
    sim = scenario.simulation
    rates = [sim.control_rate] if sim.control_rate is not None else []
    sync_rate = None
    if scenario.sync.type != "none":
        sync_rate = scenario.sync.effective_rate
        if sim.control_rate is not None and (sync_rate is None or sync_rate > sim.control_rate):
            sync_rate = sim.control_rate
        if sync_rate is not None:
            rates.append(sync_rate)
    return rates, sync_rate

