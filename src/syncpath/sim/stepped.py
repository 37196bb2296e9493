"""A run stepped in Python: the controller and synchronization objects, tick by tick.

The compiled loops of :mod:`.loops` are the fast path. This driver runs the same laws
through the per-robot objects a deployed system runs: a
:class:`~syncpath.agent.controller.PathFollowingController` and, in a graph, a
:class:`~syncpath.sync.node.SyncNode` per agent, exchanging
:class:`~syncpath.sync.messages.TangentialMessage` s (delivered at once). It is what runs
when an agent's plant lives outside the compiled kernels (an *external plant*, e.g. the
MuJoCo engine of :mod:`syncpath.plants.mujoco_plant`):

* with ``control_rate``: every input is computed at the control instants and held (a
  digital controller); a compiled plant is integrated by the compiled integrator, an
  external one by its engine (``plant.advance(u, t0, t1)``); on compiled plants this gives
  the compiled loops' numbers (the tests check it);
* without: the law is evaluated at every stage of a classical 4th-order Runge-Kutta step
  of the external plant's step size on the engine's forward dynamics
  (``plant.acceleration(x, u)``): the continuous closed loop with the engine's model; the
  other agents are integrated continuously between the ticks.

An external plant offers ``reset(x0)``, ``advance(u, t0, t1)``, ``state()``, ``dt`` and,
for the continuous mode, ``acceleration(x, u)``.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..agent.kernels import record_row
from ..sync.laws import edge_errors
from ..sync.messages import TangentialMessage
from ..sync.node import SyncNode
from . import status as st
from .integrate import STATUS, integrate, new_stats
from .loops import first_out_of_tube, tube_failure
from .recording import EXTRAS
from .systems import held_record, solo_record

__all__ = ["simulate_stepped"]

_NONE_T = np.zeros(0)
_NONE_OUT = np.zeros((0, 1))
#: Ticks between two checks of the wall-clock budget.
_CHECK_EVERY = 200


class _Robot:
    """One agent: its controller, its plant (compiled or external), its state."""

    def __init__(self, agent: Any, sim: Any, driven: bool) -> None:
        self.agent = agent
        self.ctl = agent.controller(agent.x0)
        if driven:
            self.ctl.drive_by_sync()
        self.external = getattr(agent, "external_plant", None)
        self.x = np.array(agent.x0, dtype=float)
        if self.external is not None:
            self.external.reset(self.x)
        self.S = solo_record(agent.packed)
        self.Sh = held_record(agent.packed)
        self.stats = new_stats(sim.max_steps)
        self.h = 0.0
        self.u = np.zeros(agent.n_inputs)

    def advance(self, t0: float, t1: float, zoh: bool, rtol: float, atol: float) -> None:
        """Move the plant from t0 to t1 (s)."""
        if zoh:
            self.u = self.ctl.step(t0, self.x)
            if self.external is not None:
                self.external.advance(self.u, t0, t1)
                x = np.array(self.external.state(), dtype=float)
                if not np.all(np.isfinite(x)):  # the engine diverged (it says why)
                    self.stats[STATUS] = st.NON_FINITE
                    return
                self.x = x
            else:
                self.h, _, _ = integrate(self.Sh, t0, t1, self.x, self.u.copy(), rtol, atol,
                                         self.h, self.stats, _NONE_T, _NONE_OUT, _NONE_OUT, 0)
            return
        if self.external is None:
            self.h, _, _ = integrate(self.S, t0, t1, self.x, self.ctl.par, rtol, atol, self.h,
                                     self.stats, _NONE_T, _NONE_OUT, _NONE_OUT, 0)
            return
        # RK4 on the engine's forward dynamics, the law at every stage
        n = len(self.x) // 2
        plant = self.external
        steps = max(1, round((t1 - t0) / plant.dt))
        dt = (t1 - t0) / steps

        def f(x: np.ndarray) -> np.ndarray:
            u = self.ctl.step(t0, x)
            return np.concatenate([x[n:], plant.acceleration(x, u)])

        x = self.x
        for _ in range(steps):
            k1 = f(x)
            k2 = f(x + 0.5 * dt * k1)
            k3 = f(x + 0.5 * dt * k2)
            k4 = f(x + dt * k3)
            x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if not np.all(np.isfinite(x)):
            self.stats[STATUS] = st.NON_FINITE
            return
        self.x = x
        self.stats[0] += steps


def simulate_stepped(run: Any) -> tuple[int, str, float]:
    """Run a prepared :class:`~syncpath.sim.simulator._Run` tick by tick in Python.

    Fills ``run.rec`` and ``run.rows``; returns (status, agent(s) concerned, wall time).
    """
    start = time.perf_counter()
    system = run.system
    graph = system.graph
    members = set(graph.names) if graph is not None else set()
    robots = [_Robot(a, run, a.name in members) for a in run.agents]
    nodes = {n: SyncNode(graph, n) for n in graph.names} if graph is not None else {}
    order = [graph.names[k] for k in graph.order] if graph is not None else []
    index = run.index
    if run.zoh or run.sync_rate is not None:
        per_sync = 1 if run.sync_rate is None else round((1.0 / run.sync_rate) / run.dt)
    else:
        per_sync = 0
    status, who = st.OK, ""
    fallback = dict.fromkeys(members, 0.0)
    k = 0
    try:
        for k in range(run.n_ticks + 1):
            t = k * run.dt
            if graph is not None and per_sync and (k % per_sync == 0 or k == run.n_ticks):
                _sample(graph, nodes, order, robots, index, k, t, fallback)
            if k % run.per_out == 0:
                r_out = k // run.per_out
                _record(run, robots, r_out, fallback)
                if first_out_of_tube(run.rec, r_out, r_out + 1, run.dist_cols, run.tubes) >= 0:
                    # as the compiled loops: the row is the last one
                    status, who = tube_failure(run.rec, r_out, run.dist_cols, run.tubes,
                                               [a.name for a in run.agents])
                    break
            if k == run.n_ticks:
                break
            for r in robots:
                r.advance(t, t + run.dt, run.zoh, run.rtol, run.atol)
                if r.stats[STATUS] != st.OK:
                    status, who = int(r.stats[STATUS]), r.agent.name
                    break
            if status != st.OK:
                break
            if k % _CHECK_EVERY == 0 and time.perf_counter() - start > run.max_wall_time:
                status = st.WALL_TIME
                break
    except KeyboardInterrupt:
        status = st.INTERRUPTED
    run.rows = min(run.n_out, k // run.per_out + 1)
    for i, r in enumerate(robots):
        run.step_stats[i] = r.stats
    return status, who, time.perf_counter() - start


def _sample(graph, nodes, order, robots, index, k: int, t: float, fallback) -> None:
    """Every member measures and publishes; the laws run parent before child, each node
    receiving its neighbours' messages of this instant (delivered at once)."""
    meas = {n: robots[index[n]].ctl.measure(robots[index[n]].x) for n in graph.names}
    msgs = {n: TangentialMessage(n, k, t, m.eta, m.eta_dot, math.nan, m.length)
            for n, m in meas.items()}
    for name in order:
        node = nodes[name]
        for other in node.neighbours:
            node.receive(msgs[other])
        v = node.step(meas[name].eta, meas[name].eta_dot)
        fallback[name] = float(node.fallback)
        robots[index[name]].ctl.state.v_held = v
        m = msgs[name]
        # the message completed with the input: nodes later in the order receive it
        msgs[name] = TangentialMessage(name, k, t, m.eta, m.eta_dot, v, m.length)


def _record(run, robots, r: int, fallback) -> None:
    lay = run.layout
    row = run.rec[r]
    for i, rb in enumerate(robots):
        record_row(rb.agent.packed, rb.x, rb.ctl.par, row[lay.starts[i]:])
    graph = run.system.graph
    if graph is None:
        return
    names = graph.names
    meas = np.empty((len(names), 2))
    vs = np.empty(len(names))
    for j, n in enumerate(names):
        rb = robots[run.index[n]]
        hint = rb.ctl.state.lam_hint
        m = rb.ctl.measure(rb.x)
        rb.ctl.state.lam_hint = hint
        meas[j] = (m.eta, m.eta_dot)
        vs[j] = rb.ctl.state.v_held
    err = np.empty(2)
    for e in range(len(graph.edge_names)):
        edge_errors(graph.record, e, meas, vs, err)
        row[lay.edges + 2 * e : lay.edges + 2 * e + 2] = err
    for j, n in enumerate(names):
        i = run.index[n]
        row[lay.extras + EXTRAS * i] = vs[j]
        row[lay.extras + EXTRAS * i + 1] = 0.0
        row[lay.extras + EXTRAS * i + 2] = fallback[n]

