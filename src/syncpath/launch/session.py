"""One launch's shared set-up and its outcome: what every node and the launcher agree on.

Every process of a launch (the launcher, each controller node, each plant node) prepares the
same :class:`Prepared` from the scenario: the checked build, the tick plan of a sampled run
(:func:`~syncpath.sim.simulator.prepare_stepped_run`) and the :class:`~.plan.LaunchPlan`.
The launcher then joins the nodes' results into the
:class:`~syncpath.sim.result.SimulationResult` that ``syncpath run`` would give
(:func:`assemble`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import SpecError
from ..runtime.topics import DEFAULT_NAMESPACE
from ..sim import status as st
from ..sim.loops import first_out_of_tube
from ..sim.recording import EXTRAS
from ..sim.simulator import prepare_stepped_run, result_of_run
from ..sync.laws import edge_errors
from .node_result import NodeResult
from .plan import LaunchPlan, make_plan
from .schedule import latency_figures

__all__ = ["Prepared", "assemble", "control_rate_of", "load_kernels", "prepare", "row_width"]


@dataclass
class Prepared:
    """A scenario made ready for a launch.

    Attributes
    ----------
    build : Build
        The checked scenario and its system (:func:`syncpath.scenario.build.build`).
    run : _Run
        The tick plan and the empty record of the run.
    plan : LaunchPlan
    control_rate : float
        Rate of the controllers (Hz).
    rate_source : str
        The scenario key it comes from (``simulation.control_rate`` or ``sync.rate``).
    notes : list of str
        What the user should know about this launch (printed as warnings).
    """

    build: Any
    run: Any
    plan: LaunchPlan
    control_rate: float
    rate_source: str
    notes: list[str] = field(default_factory=list)


def control_rate_of(scenario: Any) -> tuple[float, str]:
    """The controllers' rate (Hz) of a launch and the key it comes from.

    A node computes its input once per tick and its plant holds it: a launch needs a
    rate. It is ``simulation.control_rate``, else the sampling rate of the synchronization
    laws.

    Raises
    ------
    SpecError
        Naming ``simulation.control_rate`` when neither is set.
    """
    from ..scenario.schema import sampling_rates

    sim = scenario.simulation
    if sim.control_rate is not None:
        return float(sim.control_rate), "simulation.control_rate"
    _, sync_rate = sampling_rates(scenario)
    if sync_rate is not None:
        return float(sync_rate), "sync.rate"
    raise SpecError("is not set: a launch runs sampled controllers (each node computes its "
                    "input once per tick and the plant holds it); set their rate in Hz, e.g. "
                    "control_rate = 1000.0 under [simulation]", "simulation.control_rate")


def prepare(source: Any, t_final: float | None = None,
            namespace: str = DEFAULT_NAMESPACE) -> Prepared:
    """Check and build a scenario and plan its launch (nothing is started).

    Raises
    ------
    ScenarioError, SpecError
        For invalid input (the same checks as ``syncpath run``), naming the key.
    """
    from ..scenario.build import build
    from ..scenario.schema import load_scenario

    sc = load_scenario(source)
    if t_final is not None:
        sc = sc.with_t_final(t_final)
    rate, key = control_rate_of(sc)
    b = build(sc)
    sim = sc.simulation
    run = prepare_stepped_run(b.system, sim.t_final, output_dt=sim.output_dt, rtol=sim.rtol,
                              atol=sim.atol, control_rate=rate, max_steps=sim.max_steps)
    plan = make_plan(run, namespace)
    notes = []
    if key != "simulation.control_rate":
        notes.append(f"simulation.control_rate is not set: the controllers run at the laws' "
                     f"{rate:g} Hz ({key}); syncpath run of this scenario integrates them "
                     "continuously, so its figures differ by the sampling (set "
                     "simulation.control_rate to compare)")
    if b.system.network is not None:
        notes.append("[network]: a launch does not simulate the network model; its messages "
                     "go over the transport as they are")
    for reader, sender in plan.delayed_reads:
        notes.append(f"sync.pacer_coupling: {reader} reads the message of {sender} one "
                     "sampling instant old (both send after their laws' step)")
    return Prepared(b, run, plan, rate, key, notes)


def row_width(p: Prepared, name: str) -> int:
    """Columns of an agent's block of a trajectory row."""
    lay = p.run.layout
    i = p.plan.agents[name].index
    end = lay.starts[i + 1] if i + 1 < len(lay.starts) else lay.edges
    return int(end - lay.starts[i])


def load_kernels(p: Prepared) -> None:
    """Run once, in this process, every compiled kernel the nodes of the launch run (each
    agent's law, its row, its synchronization node under either clock, its plant's
    integrator over one tick), so that they are compiled on first use, into the cache on
    disk, before the node processes start: the processes then only load them, instead of
    each compiling the same code at once for a minute while its peers wait."""
    from ..agent.kernels import record_row
    from ..sim.integrate import integrate, new_stats
    from ..sim.systems import held_record
    from ..sync.node import SyncNode

    graph = p.run.system.graph
    for name, ap in p.plan.agents.items():
        agent = p.run.agents[ap.index]
        x = np.array(agent.x0, dtype=float)
        ctl = agent.controller(x)
        m = ctl.measure(x)
        u = ctl.step(0.0, x)
        record_row(agent.packed, x, ctl.par, np.empty(row_width(p, name)))
        if graph is not None and name in graph.names:
            for node in (SyncNode(graph, name),
                         SyncNode(graph, name, timeout=0.2, estimator="hold")):
                warm_sync_node(node, m.eta, m.eta_dot)
        if getattr(agent, "external_plant", None) is None:
            integrate(held_record(agent.packed), 0.0, p.plan.dt, x.copy(),
                      np.array(u, dtype=float), p.run.rtol, p.run.atol, 0.0,
                      new_stats(p.run.max_steps), np.zeros(0), np.zeros((0, 1)),
                      np.zeros((0, 1)), 0)


def warm_sync_node(node: Any, eta: float, eta_dot: float) -> None:
    """Take a message from each neighbour and step, once, on a throw-away node (the code
    paths of a real instant: receiving and the law)."""
    from ..sync.messages import TangentialMessage

    for j in node.neighbours:
        node.receive(TangentialMessage(j, 0, 0.0, eta, eta_dot, 0.0, 1.0))
    if math.isfinite(node.timeout):
        node.step(eta, eta_dot, 0.0)
    else:
        node.step(eta, eta_dot)


def _first_failure(results: list[NodeResult]) -> NodeResult | None:
    """The failure that explains the others: a plant's or a law's own, before a node that
    only stopped because a peer did."""
    bad = [r for r in results if r.status != st.OK]
    if not bad:
        return None
    own = [r for r in bad if r.status not in (st.NODE_STOPPED, st.INTERRUPTED)]
    pool = own or bad
    return min(pool, key=lambda r: r.ticks)


def _node_name(r: NodeResult) -> str:
    n = int(r.counts.get("incarnation", 1))
    return f"{r.agent}.{r.role}" + (f".{n}" if n > 1 else "")


def _node_figures(r: NodeResult) -> dict[str, Any]:
    out: dict[str, Any] = {"ticks": int(r.ticks), "status": "ok" if r.status == st.OK
                           else "stopped"}
    for key in ("loop_wall_s", "loop_cpu_s"):
        if key in r.counts:
            out[key] = float(r.counts[key])
    if "rt_priority" in r.counts:  # a wall-clock node: its scheduling (schedule.realtime_counts)
        out["rt_priority"] = int(r.counts["rt_priority"])
    if r.status != st.OK:
        out["error"] = r.message
    return out


_CONTROLLER_ARRAYS = (("rows", None), ("meas", 2), ("v", 0), ("fallback", 0), ("msg_age", 0))


def _merge_incarnations(p: Prepared, agent: Any, width: int,
                        parts: list[NodeResult], plant: NodeResult) -> NodeResult:
    """One controller result of an agent from the results of its incarnations (a node
    killed and restarted by a fault), with the rows no incarnation recorded (while no
    controller ran) made from the plant's own record of its state and applied input."""
    n_out = p.plan.n_out
    full = {k: np.full((n_out, width) if m is None else (n_out, m) if m else n_out, np.nan)
            for k, m in _CONTROLLER_ARRAYS}
    have = np.zeros(n_out, dtype=bool)
    for part in parts:
        rows = part.arrays.get("rows", np.zeros((0, width)))
        r0 = int(part.arrays.get("first_row", [0])[0])
        for k, _ in _CONTROLLER_ARRAYS:
            if k in part.arrays:  # a node stopped before its first row left none
                full[k][r0:r0 + len(rows)] = part.arrays[k]
        # a row the controller never recorded (its state skipped, lost from a full reader)
        have[r0:r0 + len(rows)] = np.isfinite(rows[:, 0])
    out_x, out_u = plant.arrays.get("out_x"), plant.arrays.get("out_u")
    n = plant.ticks // p.plan.per_out + 1 if out_x is not None else 0
    gap = np.flatnonzero(~have[:n])
    if gap.size:  # where the robot was with no controller: its geometry, the input applied
        from ..agent.kernels import record_row

        ctl = agent.controller(out_x[gap[0]])
        nx, nu = len(agent.x0), agent.n_inputs
        for r in gap:
            x = np.ascontiguousarray(out_x[r])
            if not np.all(np.isfinite(x)):
                break
            record_row(agent.packed, x, ctl.par, full["rows"][r])
            full["rows"][r, nx:nx + nu] = out_u[r]
            m = ctl.measure(x)
            full["meas"][r] = (m.eta, m.eta_dot)
            full["fallback"][r] = 1.0  # no law ran
            full["msg_age"][r] = np.nan
            have[r] = True
    last = parts[-1]
    done = int(np.argmin(have)) if not have.all() else n_out
    counts: dict[str, Any] = {}
    for part in parts:
        for k, v in part.counts.items():
            if isinstance(v, int | float) and not isinstance(v, bool) and k in counts and \
                    isinstance(counts[k], int | float):
                counts[k] = counts[k] + v if k not in ("incarnation",) else max(counts[k], v)
            elif isinstance(v, list) and isinstance(counts.get(k), list):
                counts[k] = counts[k] + v
            else:
                counts.setdefault(k, v)
    arrays = {k: full[k][:done] for k, _ in _CONTROLLER_ARRAYS}
    arrays["first_row"] = np.array([0])
    for name, key in (("state_at", "state_latency"), ("sent_at", "command_sent")):
        times = [part.arrays[name] for part in parts if name in part.arrays]
        if times:  # the incarnations' ticks do not overlap: their percentiles together
            merged = np.fmin.reduce(times)
            for q in ("p50", "p99", "max"):
                counts.pop(f"{key}_{q}_ms", None)
            counts.update(latency_figures(key, merged))
            arrays[name] = merged
    return NodeResult("controller", agent.name, last.status, last.message, last.ticks, arrays,
                      counts)


def _fault_report(p: Prepared, faults: list[Any], results: list[NodeResult],
                  output_dt: float) -> list[dict[str, Any]]:
    """``summary["launch"]["faults"]``: per kill, which nodes saw the node lost and when
    (the first liveliness loss, or departure, of its writers after the kill; a plant's
    start of braking), and per restart when the controller recorded its first row again."""
    out = []
    for f in faults:
        entry: dict[str, Any] = {"action": f.action, "node": f.node, "t": f.t}
        ap = p.plan.agents[f.agent]
        written = {ap.state_topic} if f.role == "plant" else {ap.command_topic,
                                                               ap.tangential_topic}
        if f.action == "kill":
            seen: dict[str, float] = {}
            for r in results:
                if f"{r.agent}.{r.role}" == f.node:
                    continue
                times = [ev[2] for ev in r.counts.get("peer_events", ())
                         if ev[2] >= f.t and ev[0] in written]
                times += [lost for lost, _ in r.counts.get("controller_losses", ())
                          if lost >= f.t and r.agent == f.agent and f.role == "controller"]
                if times:
                    seen[_node_name(r)] = min(times)
            entry["detected"] = seen
        else:
            entry["rejoined_t"] = None
            for r in results:
                if f"{r.agent}.{r.role}" == f.node and r.counts.get("incarnation", 1) > 1 \
                        and len(r.arrays.get("rows", ())):
                    entry["rejoined_t"] = int(r.arrays["first_row"][0]) * output_dt
        out.append(entry)
    return out


def assemble(p: Prepared, results: list[NodeResult], wall: float, *,
             transport: str, clock: str, faults: Any = (), stopped: int | None = None) -> Any:
    """The SimulationResult of a launch from its nodes' results.

    Parameters
    ----------
    p : Prepared
    results : list of NodeResult
        One per node, or per incarnation of a node restarted by a fault; a node that left
        none is given as a failed result with its message.
    wall : float
        Wall time of the launch (s).
    transport, clock : str
        Recorded in ``summary["launch"]``.
    faults : sequence of Fault
        The faults injected (:mod:`.faults`), reported in ``summary["launch"]["faults"]``.
    stopped : int, optional
        Why the launcher stopped the nodes itself, when it did: ``status.INTERRUPTED``
        (Ctrl-C, SIGTERM) or ``status.WALL_TIME`` (``simulation.max_wall_time`` spent). It
        replaces the nodes' own statuses, which then only say that they were stopped (unless
        every node reached the horizon all the same).
    """
    run = p.run
    system = run.system
    lay = run.layout
    plant = {r.agent: r for r in results if r.role == "plant"}
    ctl = {}
    for i, a in enumerate(system.agents):
        parts = [r for r in results if r.role == "controller" and r.agent == a.name]
        if not parts or a.name not in plant:
            raise SpecError(f"the launch has no result of every node of agent {a.name}")
        end = lay.starts[i + 1] if i + 1 < len(lay.starts) else lay.edges
        # always through the merge: it puts each part's rows at their own instants (a
        # controller that began after tick 0, or was restarted) and fills the rest
        ctl[a.name] = _merge_incarnations(p, a, end - lay.starts[i], parts, plant[a.name])
    rows = min(len(ctl[a.name].arrays.get("rows", ())) for a in system.agents)
    for i, a in enumerate(system.agents):
        block = ctl[a.name].arrays["rows"][:rows]
        run.rec[:rows, lay.starts[i]:lay.starts[i] + block.shape[1]] = block
        stats = plant[a.name].arrays.get("stats")
        if stats is not None:
            run.step_stats[i] = stats
    graph = system.graph
    if graph is not None and rows:
        names = graph.names
        err = np.empty(2)
        for r in range(rows):
            meas = np.array([ctl[n].arrays["meas"][r] for n in names])
            vs = np.array([ctl[n].arrays["v"][r] for n in names])
            row = run.rec[r]
            for e in range(len(graph.edge_names)):
                edge_errors(graph.record, e, meas, vs, err)
                row[lay.edges + 2 * e: lay.edges + 2 * e + 2] = err
            for j, n in enumerate(names):
                i = run.index[n]
                row[lay.extras + EXTRAS * i] = vs[j]
                row[lay.extras + EXTRAS * i + 1] = ctl[n].arrays["msg_age"][r]
                row[lay.extras + EXTRAS * i + 2] = ctl[n].arrays["fallback"][r]
    status, who = st.OK, ""
    failed = _first_failure(results)
    own = failed is not None and failed.status not in (st.NODE_STOPPED, st.INTERRUPTED)
    if stopped is not None and not own and (failed is not None or rows < run.n_out):
        # the launcher's reason, unless a node failed on its own first (that explains the
        # stop); a launch that reached its horizon meanwhile is whole
        status, who = stopped, ""
    elif failed is not None:
        status, who = failed.status, f"{failed.agent}, {failed.role} node: {failed.message}"
    elif rows < run.n_out:
        status, who = st.NODE_STOPPED, "a node ended before the horizon"
    bad = first_out_of_tube(run.rec, 0, rows, run.dist_cols, run.tubes)
    if bad >= 0:
        status = st.LEFT_TUBE
        who = ", ".join(system.agents[k].name for k in range(len(system.agents))
                        if not run.rec[bad, run.dist_cols[k]] < run.tubes[k])
        rows = bad + 1
    run.rows = rows
    if rows == 0:
        if stopped == st.INTERRUPTED:  # before the first row: nothing to write
            raise KeyboardInterrupt
        msg = (st.MESSAGES[stopped] if stopped is not None else
               failed.message if failed is not None else "no node recorded a row")
        raise SpecError(f"the launch recorded nothing: {msg}")
    res = result_of_run(run, status, who, wall, float(run.tout[run.n_out - 1]))
    for a in system.agents:
        entry = res.summary["agents"][a.name]
        c, pc = ctl[a.name].counts, plant[a.name].counts
        entry["messages_sent"] = int(c.get("messages_sent", 0))
        entry["messages_rejected"] = int(c.get("messages_rejected", 0))
        if c.get("rejected_by_reason"):
            entry["rejected_by_reason"] = dict(c["rejected_by_reason"])
        # ticks at which the plant had no new command by its deadline (held the last one)
        entry["deadline_misses"] = int(pc.get("deadline_misses", 0))
        entry["peer_losses"] = int(c.get("peer_losses", 0)) + int(pc.get("peer_losses", 0))
        if clock == "wall":
            for key in ("late_cycles", "states_skipped", "neighbour_misses", "stops"):
                entry[key] = int(c.get(key, 0))
            entry["late_wakeups"] = int(pc.get("late_wakeups", 0))
            if "fallback_time" in c:
                entry["fallback_time"] = float(c["fallback_time"])
            for src, keys in ((c, ("msg_age", "state_latency", "command_sent")),
                              (pc, ("state_published", "command_latency"))):
                for key in (f"{k}_{q}_ms" for k in keys for q in ("p50", "p99", "max")):
                    if key in src:
                        entry[key] = float(src[key])
    res.summary["launch"] = {"transport": transport, "clock": clock,
                             "control_rate": p.control_rate, "control_rate_key": p.rate_source,
                             "nodes": {_node_name(r): _node_figures(r) for r in results}}
    if faults:
        res.summary["launch"]["faults"] = _fault_report(p, list(faults), results,
                                                        float(p.plan.per_out * p.plan.dt))
    from ..scenario.build import post_run_checks

    res.warnings = list(p.build.warnings) + list(p.notes) + post_run_checks(p.build, res)
    res.warnings += [f"--rt-priority: {_node_name(r)} ran with normal scheduling: "
                     f"{r.counts['realtime_error']}" for r in results
                     if r.counts.get("realtime_error")]
    res.summary["warnings"] = list(res.warnings)
    res.scenario = p.build.scenario
    return res
