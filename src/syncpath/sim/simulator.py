"""Simulation of N agents, alone or coupled by a synchronization graph.

A :class:`System` holds the agents (their definitions), the graph that couples some of
them (:class:`~syncpath.sync.graph.SyncGraph`) and the tube radius of each agent.
:func:`simulate_system` runs it:

* agents in no edge regulate their own speed; each is integrated alone, in one sweep with
  its outputs interpolated (the default), or from output instant to output instant
  (``interpolate=False``, the stepping of syncpath 0.1);
* a graph with sampled laws (``rate``; always for the finite-time law): at every
  sampling instant each member measures, the laws are evaluated in the graph's order
  (a parent before its children), each input is held until the next sample (what
  crosses a network), and between samples the members are integrated separately and
  exactly (MATH_NOTES.md 7);
* a graph with continuous laws (no rate; linear laws only) is one joint right-hand side.

With ``control_rate`` the agents' own inputs are also sampled and held (zero-order hold);
the laws then run at most at the control rate.

The run proceeds in chunks. When an integration cannot make progress (step-size
underflow, a non-finite closed loop), when an output leaves the tube around its curve, when
the step budget or the wall-clock budget is spent, or on SIGINT, the run stops: the result
keeps the trajectory up to then, with ``status`` and ``message`` saying when and why.
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..agent.definitions import Agent
from ..agent.layout import ControllerState
from ..kernel_types import address
from ..sync.graph import SyncGraph
from ..sync.network import NO_NETWORK, NetworkTables
from ..sync.tables import N_M
from . import defaults
from . import status as st
from .integrate import CHUNK_END, PAUSE, STATUS, new_stats
from .loops import (
    CHUNK_STEPS,
    CONTINUOUS_DENSE,
    CONTINUOUS_TICKS,
    SAMPLED_TICKS,
    SOLO_DENSE,
    SOLO_TICKS,
    engine,
    first_out_of_tube,
    tube_failure,
)
from .recording import EXTRAS
from .result import SimulationError, SimulationResult
from .rows import RowPipeline
from .systems import NO_GRAPH, held_record, solo_record, team_record

__all__ = ["SimulationError", "SimulationResult", "System", "execute", "new_run",
           "prepare_stepped_run", "result_of_run", "simulate_system"]

#: Chunks: simulated seconds of a tick loop (a dense sweep: ``loops.CHUNK_STEPS`` steps).
_CHUNK_SECONDS = 1.0


@dataclass
class System:
    """Agents and the synchronization graph coupling some of them.

    Parameters
    ----------
    agents : list of Agent
    graph : SyncGraph, optional
    name : str
    tubes : list of float, optional
        Radius of the tube around each agent's curve (m): a run stops when an output
        leaves it (default: no limit).
    warnings : list of str
    network : NetworkSpec, optional
        The simulated network between the graph's agents (default: ideal communication).
    """

    agents: list[Agent]
    graph: SyncGraph | None = None
    name: str = ""
    tubes: list[float] | None = None
    warnings: list[str] = field(default_factory=list)
    network: Any = None

    @property
    def sync_kind(self) -> str:
        """``"none"``, ``"position"`` or ``"velocity"``."""
        return "none" if self.graph is None else self.graph.spec.kind


def _ticks(t_final: float, output_dt: float, rates: list[float]) -> tuple[float, int, int]:
    """Base tick, number of ticks and ticks per output for the given sampling rates."""
    if rates:
        dt = 1.0 / max(rates)
        per_out = round(output_dt / dt)
        if per_out < 1 or abs(per_out * dt - output_dt) > 1e-9 * output_dt:
            raise ValueError(
                f"output_dt = {output_dt} s must be a multiple of the sampling period {dt} s"
            )
    else:
        dt = float(output_dt)  # a float: the engine's one signature
        per_out = 1
    n_ticks = round(t_final / dt)
    n_ticks -= n_ticks % per_out
    return dt, n_ticks, per_out


def _width(a: Agent) -> int:
    return len(a.state_names) + a.n_inputs + 2 * a.n_z + a.n_info + 1


@dataclass
class _Layout:
    """Where each part of an output row is: agents' blocks, edges, extras."""

    starts: list[int]
    edges: int
    extras: int
    width: int

    def cols(self, members: list[int]) -> np.ndarray:
        """The ``cols`` array of :mod:`.recording` for these agents."""
        return np.array([self.starts[k] for k in members] + [self.edges, self.extras,
                                                             self.width], dtype=np.int64)


def _layout(agents: list[Agent], graph: SyncGraph | None) -> _Layout:
    starts = []
    k = 0
    for a in agents:
        starts.append(k)
        k += _width(a)
    edges = k
    k += 2 * (len(graph.spec.edges) if graph is not None else 0)
    extras = k
    k += EXTRAS * len(agents)
    return _Layout(starts, edges, extras, k)


class _Group:
    """One integrated unit of a run: a lone agent or a team, stepped chunk by chunk through
    the compiled :func:`~syncpath.sim.loops.engine`."""

    done: bool = False
    rows: int = 0  # rows recorded so far
    checked: int = 0  # rows [0, checked) already checked against the tube ...
    first_out: int = -1  # ... and the first of them outside it (-1: none)
    kind: int = 0
    # what a group does not use still needs an argument of the engine's one signature
    S: tuple
    Sh: tuple
    team: int = 0  # address of the members' packed-record addresses
    n: int = 1
    G: tuple = NO_GRAPH
    NET: tuple = NO_NETWORK
    goff: int = 0
    per_sync: int = 1
    h: float = 0.0
    t: float = 0.0
    tick: int = 0
    j: int = 0
    pipe: RowPipeline | None = None  # a lone agent's dense sweep: its rows being recorded
    fed: int = 0  # ... the next row to hand to it
    j_first: int = 0  # ... and the output index its sweep started from

    def _setup_work(self, sim, n_state: int, n_par: int, n_members: int) -> None:
        self.hs = np.zeros(n_members)
        self.stats = np.stack([new_stats(sim.max_steps) for _ in range(n_members)])
        self.view = np.zeros((n_members, N_M))
        self.fresh = np.ones(n_members, dtype=np.int64)
        self.fall = np.zeros(n_members)
        self.ages = np.zeros(n_members)
        self.acc = np.zeros(n_members)
        dense = self.kind in (SOLO_DENSE, CONTINUOUS_DENSE)
        rows = sim.n_out if dense else 0
        self.xout = np.empty((rows, n_state))
        self.pout = np.empty((rows, n_par))

    def run_chunk(self, sim) -> None:
        if self.kind == SOLO_DENSE:
            self._run_solo_dense(sim)
            return
        if self.kind == CONTINUOUS_DENSE:
            self.stats[0, PAUSE] = self.stats[0, 0] + self.stats[0, 1] + CHUNK_STEPS
            k1 = self.tick
        elif self.kind == SAMPLED_TICKS:
            k1 = min(self.tick + sim.chunk_ticks, sim.n_ticks + 1)
        else:
            k1 = min(self.tick + sim.chunk_ticks, sim.n_ticks)
        if self.kind not in (SOLO_DENSE, CONTINUOUS_DENSE):
            # a chunk ends after about 1 s of simulated time or CHUNK_STEPS steps
            self.stats[:, CHUNK_END] = self.stats[:, 0] + self.stats[:, 1] + CHUNK_STEPS
        tick, self.t, self.h, self.j = engine(
            self.kind, self.S, self.Sh, self.team, self.n, self.G, self.goff, self.x,
            self.par, self.paru, self.off, self.uoff, sim.dt, self.per_sync, sim.per_out,
            sim.zoh, sim.rtol, sim.atol, self.h, self.hs, self.stats, self.t, sim.t_end,
            sim.tout, self.xout, self.pout, sim.rec, self.cols, self.view, self.fresh,
            self.fall, self.ages, self.NET, self.acc, sim.n_ticks, self.tick, k1, self.j)
        self.after_chunk(sim, tick)

    def _run_solo_dense(self, sim) -> None:
        """A chunk of a lone agent's dense sweep: one call of the batch loop for a batch of
        one (so that a run alone and in a batch take the same compiled code and pause at
        the same steps). The engine records row 0; the rows after it are the law at the
        interpolated states, which a :class:`~.rows.RowPipeline` records (and checks
        against the tube) on other threads while the next chunks are integrated;
        :meth:`flush` records the rest when the sweep ends or the run stops."""
        if self.pipe is None:
            self.j_first = self.j
            self.fed = max(self.j, 1)
            self.ts[0], self.js[0], self.hs[0] = self.t, self.j, self.h
            self.pipe = RowPipeline(int(self.members_addr[0]), self.xout, self.pout,
                                    sim.rec, int(self.cols[0]), int(sim.dist_cols[self.k]),
                                    float(sim.tubes[self.k]), sim.n_out - self.fed)
        engine(SOLO_DENSE, self.S, self.Sh, self.team, 1, self.G, int(self.S[2]), self.x,
               self.par, self.paru, self.off, self.uoff, sim.dt, self.per_sync, sim.per_out,
               sim.zoh, sim.rtol, sim.atol, self.h, self.hs, self.stats, self.t, sim.t_end,
               sim.tout, self.xout, self.pout, sim.rec, self.cols[:1], self.view, self.js,
               self.fall, self.ts, self.NET, self.acc, sim.n_ticks, self.tick, self.tick,
               self.j)
        try:
            self.pipe.feed(self.fed, int(self.js[0]))
        except BaseException:  # e.g. SIGINT while this thread recorded a block
            self.fed = max(self.j_first, 1)  # the flush records every row again
            raise
        self.fed = int(self.js[0])
        self.t, self.h, self.j = float(self.ts[0]), float(self.hs[0]), int(self.js[0])
        self.after_chunk(sim, self.tick)
        if self.done:
            self.flush(sim)

    def flush(self, sim) -> None:
        """Record the rows of a lone agent's sweep that its pipeline has not recorded yet,
        and check them against the tube (the driver calls it before it concludes, also
        after SIGINT: the group's time, rows and checks then agree with its state)."""
        if self.pipe is None:
            return
        try:
            self.pipe.feed(self.fed, int(self.js[0]))
            bad = self.pipe.close()
        except BaseException:
            # a block this thread was recording when a second SIGINT came is lost: the
            # next flush records every row of the sweep again (a row written twice is
            # written alike)
            self.fed = max(self.j_first, 1)
            raise
        self.pipe = None
        dcol, tube = int(sim.dist_cols[self.k]), float(sim.tubes[self.k])
        if self.j_first == 0 and not sim.rec[0, dcol] < tube:
            self.first_out = 0
        if self.first_out < 0:
            self.first_out = bad
        self.t, self.h, self.j = float(self.ts[0]), float(self.hs[0]), int(self.js[0])
        self.checked = self.j
        self.after_chunk(sim, self.tick)

    def after_chunk(self, sim, tick: int) -> None:
        """Rows recorded and whether the group is done, after a chunk reached ``tick``
        (tick loops) or ``self.t`` with output index ``self.j`` (dense sweeps)."""
        failed = self.failure() != st.OK
        if self.kind in (SOLO_DENSE, CONTINUOUS_DENSE):
            self.rows = self.j
            self.done = self.t >= sim.t_end or failed
            if self.done and not failed:
                self.rows = sim.n_out
        elif self.kind == SAMPLED_TICKS:
            self.tick = tick
            last = tick if failed else tick - 1
            self.rows = min(sim.n_out, last // sim.per_out + 1)
            self.done = tick > sim.n_ticks or failed
        else:
            self.tick = tick
            self.rows = tick // sim.per_out + 1
            self.done = tick >= sim.n_ticks or failed

    def failure(self) -> int:
        bad = self.stats[:, STATUS][self.stats[:, STATUS] != st.OK]
        return int(bad[0]) if bad.size else st.OK


class _Solo(_Group):
    def __init__(self, sim, k: int) -> None:
        a = sim.agents[k]
        self.k = k
        self.agent = a
        self.S = solo_record(a.packed)
        self.Sh = held_record(a.packed)
        self.members_addr = np.array([address(a.packed)], dtype=np.int64)
        self.team = address(self.members_addr)
        self.x = np.array(a.x0, dtype=float)
        self.par = a.initial_par(self.x)
        self.paru = np.zeros(a.n_inputs)
        # offsets of the state and the parameters (a batch of one, see _run_solo_dense)
        self.off = np.array([0, len(self.x), 0, len(self.par)], dtype=np.int64)
        self.uoff = np.zeros(2, dtype=np.int64)
        self.cols = sim.layout.cols([k])
        self.kind = SOLO_DENSE if sim.interpolate and not sim.zoh else SOLO_TICKS
        self._setup_work(sim, len(self.x), len(self.par), 1)
        self.ts = np.zeros(1)  # time reached and next output index of the batch of one
        self.js = np.zeros(1, dtype=np.int64)

    @property
    def names(self) -> list[int]:
        return [self.k]


class _Team(_Group):
    def __init__(self, sim, graph: SyncGraph) -> None:
        members = [sim.index[n] for n in graph.names]
        self.members = members
        agents = [sim.agents[k] for k in members]
        n = len(agents)
        self.graph = graph
        self.n = n
        self.G = graph.record
        xs = [np.array(a.x0, dtype=float) for a in agents]
        pars = [a.initial_par(x) for a, x in zip(agents, xs, strict=True)]
        for p in pars:
            ControllerState(p).drive_by_sync()  # the graph's laws choose the tangential input
        self.x = np.concatenate(xs)
        self.par = np.concatenate(pars)
        sx = np.cumsum([0] + [len(x) for x in xs])
        sp = np.cumsum([0] + [len(p) for p in pars])
        self.off = np.concatenate([sx, sp]).astype(np.int64)
        self.uoff = np.cumsum([0] + [a.n_inputs for a in agents]).astype(np.int64)
        self.paru = np.zeros(int(self.uoff[-1]))
        self.cols = sim.layout.cols(members)
        self.members_addr = np.array([address(a.packed) for a in agents], dtype=np.int64)
        self.S = team_record(self.members_addr, graph.record, self.off)
        self.Sh = self.S
        self.team = address(self.members_addr)
        self.goff = int(self.off.ctypes.data)
        network = sim.system.network
        if network is not None and sim.sync_rate is None:
            raise ValueError("a network needs sampled laws (sync.rate)")
        if sim.sync_rate is not None:
            self.kind = SAMPLED_TICKS
            if network is not None:
                self.net = NetworkTables(network, graph, 1.0 / sim.sync_rate)
                self.NET = self.net.record
            self.per_sync = round((1.0 / sim.sync_rate) / sim.dt)
            if self.per_sync < 1 or abs(self.per_sync * sim.dt * sim.sync_rate - 1.0) > 1e-9:
                raise ValueError(f"the synchronization period 1/{sim.sync_rate} s must be a "
                                 f"multiple of the control period {sim.dt} s")
            self._setup_work(sim, len(self.x), len(self.par), n)
        else:
            self.kind = CONTINUOUS_DENSE if sim.interpolate else CONTINUOUS_TICKS
            self._setup_work(sim, len(self.x), len(self.par), 1)

    def agent_stats(self, i: int) -> np.ndarray:
        return self.stats[i] if self.kind == SAMPLED_TICKS else self.stats[0]

    @property
    def names(self) -> list[int]:
        return self.members


class _Run:
    """The state of one simulation (see :func:`simulate_system`)."""

    def __init__(self, system: System, t_final: float, output_dt: float, rtol: float,
                 atol: float, control_rate: float | None, interpolate: bool, max_steps: int,
                 max_wall_time: float, stepped: bool = False) -> None:
        self.system = system
        self.stepped = bool(stepped)
        self.agents = system.agents
        self.index = {a.name: k for k, a in enumerate(self.agents)}
        self.rtol, self.atol = float(rtol), float(atol)
        self.zoh = control_rate is not None
        self.interpolate = bool(interpolate)
        self.max_steps = int(max_steps)
        self.max_wall_time = float(max_wall_time)
        graph = system.graph
        rates = [control_rate] if self.zoh else []
        if stepped and not self.zoh:
            # the stepped driver ticks at the external plants' steps (continuous control)
            steps = [a.external_plant.dt for a in self.agents
                     if getattr(a, "external_plant", None) is not None]
            if steps:
                rates.append(1.0 / min(steps))
        self.sync_rate = None
        if graph is not None:
            self.sync_rate = graph.rate
            if self.zoh and (self.sync_rate is None or self.sync_rate > control_rate):
                self.sync_rate = control_rate
            if self.sync_rate is not None:
                rates.append(self.sync_rate)
        self.dt, self.n_ticks, self.per_out = _ticks(t_final, output_dt, rates)
        self.n_out = self.n_ticks // self.per_out + 1
        self.tout = np.arange(self.n_out) * (self.per_out * self.dt)
        self.t_end = float(self.tout[-1])
        self.chunk_ticks = max(1, round(_CHUNK_SECONDS / self.dt))
        self.layout = _layout(self.agents, graph)
        self.rec = np.full((self.n_out, self.layout.width), np.nan)
        tubes = system.tubes or [math.inf] * len(self.agents)
        self.tubes = np.array(tubes, dtype=float)
        self.dist_cols = np.array([s + _width(a) - 2 for a, s in
                                   zip(self.agents, self.layout.starts, strict=True)],
                                  dtype=np.int64)
        members = set(graph.names) if graph is not None else set()
        self.groups: list[Any] = []
        self.step_stats = [new_stats(self.max_steps) for _ in self.agents]
        if stepped:
            return
        if graph is not None:
            self.groups.append(_Team(self, graph))
        for k, a in enumerate(self.agents):
            if a.name not in members:
                self.groups.append(_Solo(self, k))

    def run(self) -> tuple[int, str, float]:
        start = time.perf_counter()
        status, who = st.OK, ""
        try:
            while not all(g.done for g in self.groups):
                for g in self.groups:
                    if not g.done:
                        g.run_chunk(self)
                        if g.failure() != st.OK:
                            status = g.failure()
                            who = self._who(g)
                            break
                if status != st.OK:
                    break
                if time.perf_counter() - start > self.max_wall_time:
                    status = st.WALL_TIME
                    break
        except KeyboardInterrupt:
            status = st.INTERRUPTED
        except Exception:
            for g in self.groups:  # the helpers' rows are finished before the error goes on
                if g.pipe is not None:
                    with contextlib.suppress(Exception):
                        g.pipe.close()
            raise
        try:
            self.flush()
        except KeyboardInterrupt:  # a second Ctrl-C while the last rows are recorded
            status = st.INTERRUPTED
            self.flush()
        status, who = self.conclude(status, who)
        return status, who, time.perf_counter() - start

    def flush(self) -> None:
        """Every group's rows recorded (:meth:`_Group.flush`)."""
        for g in self.groups:
            g.flush(self)

    def conclude(self, status: int, who: str) -> tuple[int, str]:
        """Set the rows of the result after the groups stopped with ``status`` (the
        groups' own rows, cut at the first row outside a tube); returns the final status
        and the agents it concerns."""
        rows = min(g.rows for g in self.groups)
        if all(g.checked >= rows for g in self.groups):  # checked as they were recorded
            outs = [g.first_out for g in self.groups if 0 <= g.first_out < rows]
            bad = min(outs) if outs else -1
        else:
            bad = first_out_of_tube(self.rec, 0, rows, self.dist_cols, self.tubes)
        if bad >= 0:
            status, who = tube_failure(self.rec, bad, self.dist_cols, self.tubes,
                                       [a.name for a in self.agents])
            rows = bad + 1
        self.rows = rows
        return status, who

    def _who(self, g) -> str:
        if isinstance(g, _Solo):
            return g.agent.name
        if g.kind == SAMPLED_TICKS:
            bad = [self.agents[k].name for i, k in enumerate(g.members)
                   if g.stats[i, STATUS] != st.OK]
            return ", ".join(bad)
        return ", ".join(self.agents[k].name for k in g.members)

    def agent_stats(self) -> dict[str, dict[str, int]]:
        out: dict[str, dict[str, int]] = {}
        if not self.groups:  # the stepped driver
            return {a.name: {"steps": int(s[0]), "rejected": int(s[1]), "events": int(s[2])}
                    for a, s in zip(self.agents, self.step_stats, strict=True)}
        for g in self.groups:
            for i, k in enumerate(g.names):
                s = g.stats[0] if isinstance(g, _Solo) else g.agent_stats(i)
                out[self.agents[k].name] = {"steps": int(s[0]), "rejected": int(s[1]),
                                            "events": int(s[2])}
        return out


def _columns(agent: Agent, rec: np.ndarray) -> dict[str, np.ndarray]:
    n_x = len(agent.state_names)
    n_in, n_z = agent.n_inputs, agent.n_z
    cols: dict[str, np.ndarray] = {}
    for i, name in enumerate(agent.state_names):
        cols[name] = rec[:, i]
    z0 = n_x + n_in
    zd0 = z0 + n_z
    info0 = zd0 + n_z
    L = agent.length
    eta = rec[:, z0]
    wrapped = np.mod(eta, L)
    wrapped[wrapped >= L] = 0.0  # -tiny mod L rounds to L
    cols["eta"] = wrapped
    cols["eta_dot"] = rec[:, zd0]
    for k in range(1, agent.n_channels + 1):
        cols[f"xi{k}"] = rec[:, z0 + k]
        cols[f"xi{k}_dot"] = rec[:, zd0 + k]
    cols["dist"] = rec[:, info0 + agent.n_info - 1]
    if agent.has_chart:
        cols["chart"] = rec[:, -1]
        # the singular chart's coordinates (thesis (2.9)): signed offset and heading error
        cols["l"] = rec[:, info0 + 1]
        cols["theta_tilde"] = rec[:, info0 + 2]
    for i, name in enumerate(agent.input_names):
        cols[name] = rec[:, n_x + i]
    cols["_eta_unwrapped"] = eta
    cols["_lam"] = rec[:, info0]
    return cols


def simulate_system(
    system: System,
    t_final: float,
    *,
    output_dt: float = defaults.OUTPUT_DT,
    rtol: float = defaults.RTOL,
    atol: float = defaults.ATOL,
    control_rate: float | None = None,
    interpolate: bool = True,
    max_steps: int = defaults.MAX_STEPS,
    max_wall_time: float = math.inf,
    stepped: bool | None = None,
) -> SimulationResult:
    """Simulate the agents of ``system`` for ``t_final`` seconds.

    Parameters
    ----------
    system : System
    t_final : float
        Horizon (s).
    output_dt : float
        Output sampling (s); a multiple of every sampling period.
    rtol, atol : float
        Integrator tolerances.
    control_rate : float, optional
        Sample-and-hold rate of the agents' own inputs (Hz).
    interpolate : bool
        Interpolate the outputs of unsampled integrations inside the integrator's steps
        (default); False steps from output instant to output instant.
    max_steps : int
        Step budget of each agent or continuously coupled team.
    max_wall_time : float
        Wall-clock budget of the run (s).
    stepped : bool, optional
        Run the per-robot objects tick by tick in Python (:mod:`.stepped`) instead of the
        compiled loops; the default does so only when an agent has an external plant.

    Returns
    -------
    SimulationResult
        With ``status`` 0 when the horizon was reached; otherwise the trajectory up to the
        stop and ``message`` saying when and why.
    """
    run = new_run(system, t_final, output_dt=output_dt, rtol=rtol, atol=atol,
                  control_rate=control_rate, interpolate=interpolate, max_steps=max_steps,
                  max_wall_time=max_wall_time, stepped=stepped)
    status, who, wall = execute(run)
    return result_of_run(run, status, who, wall, t_final)


def new_run(system: System, t_final: float, *, output_dt: float = defaults.OUTPUT_DT,
            rtol: float = defaults.RTOL, atol: float = defaults.ATOL,
            control_rate: float | None = None, interpolate: bool = True,
            max_steps: int = defaults.MAX_STEPS, max_wall_time: float = math.inf,
            stepped: bool | None = None) -> _Run:
    """The plan of a run of :func:`simulate_system` (same arguments), not yet started."""
    external = any(getattr(a, "external_plant", None) is not None for a in system.agents)
    if stepped is None:
        stepped = external
    if external and not stepped:
        raise ValueError("an agent with an external plant runs only in the stepped driver")
    if stepped and system.network is not None:
        raise ValueError("the stepped driver (external plants) does not simulate a network: "
                         "messages arrive at once there")
    return _Run(system, t_final, output_dt, rtol, atol, control_rate, interpolate, max_steps,
                max_wall_time, stepped=stepped)


def execute(run: _Run) -> tuple[int, str, float]:
    """Run a planned run to its end or its stop: ``(status, agents concerned, wall s)``."""
    if run.stepped:
        from .stepped import simulate_stepped

        return simulate_stepped(run)
    return run.run()


def prepare_stepped_run(system: System, t_final: float, *, output_dt: float,
                        rtol: float, atol: float, control_rate: float,
                        max_steps: int = defaults.MAX_STEPS) -> _Run:
    """The tick plan and empty record of a sampled run whose robots are stepped elsewhere.

    For drivers outside this package (the nodes of :mod:`syncpath.launch`): they fill
    ``run.rec`` (rows in ``run.layout``), ``run.rows`` and ``run.step_stats`` as
    :mod:`.stepped` does, then call :func:`result_of_run`.
    """
    return _Run(system, t_final, output_dt, rtol, atol, control_rate, True, max_steps,
                math.inf, stepped=True)


def result_of_run(run: _Run, status: int, who: str, wall: float,
                  t_final: float) -> SimulationResult:
    """The :class:`SimulationResult` of a finished (or stopped) run: signals and summary."""
    system = run.system
    rows = run.rows
    rec = run.rec[:rows]
    t = run.tout[:rows]
    signals: dict[str, np.ndarray] = {}
    lay = run.layout
    for k, a in enumerate(run.agents):
        block = rec[:, lay.starts[k] : lay.starts[k] + _width(a)]
        for name, col in _columns(a, block).items():
            signals[f"{a.name}.{name}"] = col
    graph = system.graph
    if graph is not None:
        for e, name in enumerate(graph.edge_names):
            signals[f"sync.{name}.e1"] = rec[:, lay.edges + 2 * e]
            signals[f"sync.{name}.e2"] = rec[:, lay.edges + 2 * e + 1]
        if len(graph.edge_names) == 1:
            signals["sync.error"] = signals[f"sync.{graph.edge_names[0]}.e1"]
        for k in graph.names:
            i = run.index[k]
            signals[f"{k}._v"] = rec[:, lay.extras + EXTRAS * i]
            if system.network is not None:
                signals[f"{k}.msg_age"] = rec[:, lay.extras + EXTRAS * i + 1]
                signals[f"{k}.fallback"] = rec[:, lay.extras + EXTRAS * i + 2]
    message = ""
    if status != st.OK:
        t_stop = float(t[-1]) if t.size else 0.0
        message = (f"the run stopped at t = {t_stop:.6g} s (of {t_final:g} s): "
                   f"{st.MESSAGES[status]}" + (f" [agent {who}]" if who else ""))
    from .metrics import summarize

    if t.size == 0:
        raise SimulationError(message or "nothing was simulated")
    summary = summarize(system, t, signals, t_final=float(t[-1]), wall_time=wall)
    if status != st.OK:
        summary["status"] = "failed"
        summary["error"] = message
        summary["t_horizon"] = float(t_final)  # t_final is where the trajectory ends
    for g in run.groups:
        net = getattr(g, "net", None)
        if net is None:
            continue
        counts = net.counts(g.graph.names)
        for i, name in enumerate(g.graph.names):
            entry = summary["agents"][name]
            entry["messages_sent"], entry["messages_lost"] = counts[name]
            entry["fallback_time"] = float(g.acc[i])
    public = {k: v for k, v in signals.items() if not k.split(".")[-1].startswith("_")}
    private = {k: v for k, v in signals.items() if k not in public}
    return SimulationResult(t, public, summary, run.agent_stats(), system, status=status,
                            message=message, private=private)

