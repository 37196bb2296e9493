"""Multi-agent closed-loop simulation with sampled or continuous synchronization.

Three ways to run, chosen from the configuration:

* **independent**: agents not coupled by a synchronization law regulate their own speed;
  each is integrated on its own.
* **sampled**: the synchronization law is evaluated at ``rate`` Hz and its outputs are
  held between samples (what crosses a network); each agent's own path-following law
  stays continuous, so between samples the agents are integrated separately and exactly
  (MATH_NOTES.md 7). The whole loop over samples is compiled.
* **continuous**: a linear synchronization law without a rate is part of one joint
  right-hand side of the pair.

With ``control_rate`` the agents' own inputs are also sampled and held (zero-order hold);
the synchronization law then runs at most at the control rate. Chart switching of a
unicycle is a state event of the integrator (continuous control) or is decided at the
control samples (zero-order hold).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..control.sync import PositionSync, VelocitySync
from .agents import Agent, UnicycleAgent
from .integrate import make_integrator

__all__ = ["SimulationResult", "System", "simulate_system"]


@dataclass
class System:
    """Agents and the synchronization law coupling two of them.

    Parameters
    ----------
    agents : list of Agent
    sync : VelocitySync or PositionSync or None
    pair : (int, int), optional
        Indices into ``agents`` of the synchronized pair, in the law's order (the first is
        the agent whose arc length is ``s`` in ``f(s)``).
    name : str
    """

    agents: list[Agent]
    sync: VelocitySync | PositionSync | None = None
    pair: tuple[int, int] | None = None
    name: str = ""


class SimulationResult:
    """Signals of a run, indexed (signal, time).

    Attributes
    ----------
    t : ndarray, shape (n,)
    signals : dict of str to ndarray
        ``"<agent>.<name>"`` columns of CONTRACT.md's trajectory.csv, and ``sync.error``.
    summary : dict
        The summary.json content.
    stats : dict
        Integrator statistics per agent.
    """

    def __init__(self, t, signals, summary, stats, system):
        self.t = t
        self.signals = signals
        self.summary = summary
        self.stats = stats
        self.system = system

    def __getitem__(self, name: str) -> np.ndarray:
        return self.t if name == "t" else self.signals[name]

    @property
    def names(self) -> list[str]:
        return ["t", *self.signals]

    def to_pandas(self):
        """A DataFrame with a column per signal (the trajectory.csv table)."""
        import pandas as pd

        return pd.DataFrame({"t": self.t, **self.signals})

    def to_array(self) -> np.ndarray:
        """Array of shape (n_signals, n_times), in the order of :attr:`names`."""
        return np.vstack([self.t, *self.signals.values()])

    def plot(self, ax=None, signals: list[str] | None = None):
        """Plot signals against time; returns the line handles."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        names = signals or [n for n in self.signals if n.endswith(".xi1")]
        lines = [ax.plot(self.t, self.signals[n], label=n)[0] for n in names]
        ax.set_xlabel("t (s)")
        ax.legend()
        return lines


# --------------------------------------------------------------------------- compiled parts


class _Compiled:
    """Per-agent compiled helpers: advance over an interval and record a row."""

    def __init__(self, agent: Agent) -> None:
        self.agent = agent
        control = agent.control
        n_in, n_z, n_info = agent.n_inputs, agent.n_z, agent.n_info
        n_x = len(agent.state_names)
        dyn = agent.plant.dynamics_kernel
        pp = agent.plant.params_array.copy()
        integ = agent.integrate
        event = agent.event
        on_event = agent.on_event
        has_event = event is not None
        if not has_event:
            @njit
            def event(x, par):  # noqa: ARG001
                return 1.0

            @njit
            def on_event(x, par):  # noqa: ARG001
                return None

        @njit
        def held_rhs(t, x, paru, xdot):
            dyn(x, paru, pp, xdot)

        held_integ = make_integrator(held_rhs)
        self.width = n_x + n_in + 2 * n_z + n_info + 1
        chart_index = 4 if isinstance(agent, UnicycleAgent) else -1

        @njit
        def advance(t0, t1, x, par, paru, zoh, rtol, atol, h, stats):
            if zoh:
                u = np.empty(n_in)
                z = np.empty(n_z)
                zd = np.empty(n_z)
                info = np.empty(n_info)
                if has_event and event(x, par) <= 0.0:
                    on_event(x, par)
                    stats[2] += 1
                control(x, par, u, z, zd, info)
                for i in range(n_in):
                    paru[i] = u[i]
                return held_integ(t0, t1, x, paru, rtol, atol, h, stats)
            return integ(t0, t1, x, par, rtol, atol, h, stats)

        @njit
        def record(x, par, row):
            u = np.empty(n_in)
            z = np.empty(n_z)
            zd = np.empty(n_z)
            info = np.empty(n_info)
            hint = par[3]
            control(x, par, u, z, zd, info)
            par[3] = hint  # recording must not move the projection hint
            k = 0
            for i in range(n_x):
                row[k] = x[i]
                k += 1
            for i in range(n_in):
                row[k] = u[i]
                k += 1
            for i in range(n_z):
                row[k] = z[i]
                k += 1
            for i in range(n_z):
                row[k] = zd[i]
                k += 1
            for i in range(n_info):
                row[k] = info[i]
                k += 1
            row[k] = par[chart_index] if chart_index >= 0 else 0.0

        @njit
        def tangential(x, par):
            u = np.empty(n_in)
            z = np.empty(n_z)
            zd = np.empty(n_z)
            info = np.empty(n_info)
            control(x, par, u, z, zd, info)
            return z[0], zd[0]

        self.advance = advance
        self.record = record
        self.tangential = tangential


def _single_loop(c: _Compiled):
    advance, record = c.advance, c.record

    @njit
    def loop(x, par, paru, n_ticks, dt, per_out, zoh, rtol, atol, rec, stats):
        h = 0.0
        record(x, par, rec[0])
        for k in range(n_ticks):
            t0 = k * dt
            h = advance(t0, t0 + dt, x, par, paru, zoh, rtol, atol, h, stats)
            if (k + 1) % per_out == 0:
                record(x, par, rec[(k + 1) // per_out])

    return loop


def _pair_loop(c1: _Compiled, c2: _Compiled, law):
    adv1, adv2, rec1f, rec2f = c1.advance, c2.advance, c1.record, c2.record
    tan1, tan2 = c1.tangential, c2.tangential

    @njit
    def loop(x1, par1, paru1, x2, par2, paru2, prm, n_ticks, dt, per_sync, per_out, zoh, rtol,
             atol, rec1, rec2, rec_err, stats1, stats2):
        h1 = 0.0
        h2 = 0.0
        v = np.zeros(2)
        err = np.zeros(2)
        for k in range(n_ticks):
            if k % per_sync == 0:
                e1, ed1 = tan1(x1, par1)
                e2, ed2 = tan2(x2, par2)
                law(e1, ed1, e2, ed2, prm, v, err)
                par1[0] = v[0]
                par2[0] = v[1]
            if k % per_out == 0:
                j = k // per_out
                rec1f(x1, par1, rec1[j])
                rec2f(x2, par2, rec2[j])
                rec_err[j] = err[0]
            t0 = k * dt
            h1 = adv1(t0, t0 + dt, x1, par1, paru1, zoh, rtol, atol, h1, stats1)
            h2 = adv2(t0, t0 + dt, x2, par2, paru2, zoh, rtol, atol, h2, stats2)
        # final sample
        e1, ed1 = tan1(x1, par1)
        e2, ed2 = tan2(x2, par2)
        law(e1, ed1, e2, ed2, prm, v, err)
        j = n_ticks // per_out
        rec1f(x1, par1, rec1[j])
        rec2f(x2, par2, rec2[j])
        rec_err[j] = err[0]

    return loop


def _joint_integrator(c1: _Compiled, c2: _Compiled, law):
    a1, a2 = c1.agent, c2.agent
    rhs1, rhs2 = a1.rhs, a2.rhs
    tan1, tan2 = c1.tangential, c2.tangential
    n1 = len(a1.state_names)
    m1 = len(a1.par0)
    m2 = len(a2.par0)
    ev1 = a1.event
    ev2 = a2.event
    has1 = ev1 is not None
    has2 = ev2 is not None
    on1 = a1.on_event
    on2 = a2.on_event
    if not has1:
        ev1 = njit(lambda x, p: 1.0)
        on1 = njit(lambda x, p: None)
    if not has2:
        ev2 = njit(lambda x, p: 1.0)
        on2 = njit(lambda x, p: None)

    @njit
    def rhs(t, X, P, Xdot):
        x1 = X[:n1]
        x2 = X[n1:]
        par1 = P[:m1]
        par2 = P[m1:m1 + m2]
        prm = P[m1 + m2:]
        e1, ed1 = tan1(x1, par1)
        e2, ed2 = tan2(x2, par2)
        v = np.empty(2)
        err = np.empty(2)
        law(e1, ed1, e2, ed2, prm, v, err)
        par1[0] = v[0]
        par2[0] = v[1]
        rhs1(t, x1, par1, Xdot[:n1])
        rhs2(t, x2, par2, Xdot[n1:])

    @njit
    def event(X, P):
        return min(ev1(X[:n1], P[:m1]), ev2(X[n1:], P[m1:m1 + m2]))

    @njit
    def on_event(X, P):
        if ev1(X[:n1], P[:m1]) <= 0.0:
            on1(X[:n1], P[:m1])
        if ev2(X[n1:], P[m1:m1 + m2]) <= 0.0:
            on2(X[n1:], P[m1:m1 + m2])

    return make_integrator(rhs, event if (has1 or has2) else None,
                           on_event if (has1 or has2) else None)


# --------------------------------------------------------------------------- driver


def _ticks(t_final: float, output_dt: float, rates: list[float]) -> tuple[float, int, int]:
    """Base tick, number of ticks and ticks per output for the given sampling rates."""
    if rates:
        dt = 1.0 / max(rates)
        per_out = round(output_dt / dt)
        if per_out < 1 or abs(per_out * dt - output_dt) > 1e-9 * output_dt:
            raise ValueError(f"output_dt = {output_dt} s must be a multiple of the sampling "
                             f"period {dt} s")
    else:
        dt = output_dt
        per_out = 1
    n_ticks = round(t_final / dt)
    n_ticks -= n_ticks % per_out
    return dt, n_ticks, per_out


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
    cols["eta"] = np.where(np.mod(eta, L) >= L, 0.0, np.mod(eta, L))
    cols["eta_dot"] = rec[:, zd0]
    for k in range(1, agent.n_channels + 1):
        cols[f"xi{k}"] = rec[:, z0 + k]
        cols[f"xi{k}_dot"] = rec[:, zd0 + k]
    cols["dist"] = rec[:, info0 + agent.n_info - 1]
    if isinstance(agent, UnicycleAgent):
        cols["chart"] = rec[:, -1]
    for i, name in enumerate(agent.input_names):
        cols[name] = rec[:, n_x + i]
    cols["_eta_unwrapped"] = eta
    cols["_lam"] = rec[:, info0]
    return cols


def simulate_system(system: System, t_final: float, *, output_dt: float = 0.01,
                    rtol: float = 1e-10, atol: float = 1e-12,
                    control_rate: float | None = None) -> SimulationResult:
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

    Returns
    -------
    SimulationResult
    """
    start = time.perf_counter()
    agents = system.agents
    sync = system.sync
    pair = system.pair if sync is not None else None
    zoh = control_rate is not None
    rates = [control_rate] if zoh else []
    sync_rate = None
    if sync is not None:
        sync_rate = sync.rate
        if zoh and (sync_rate is None or sync_rate > control_rate):
            sync_rate = control_rate
        if sync_rate is not None:
            rates.append(sync_rate)
    dt, n_ticks, per_out = _ticks(t_final, output_dt, rates)
    n_out = n_ticks // per_out + 1
    t = np.arange(n_out) * (per_out * dt)
    compiled = [_Compiled(a) for a in agents]
    recs = [np.zeros((n_out, c.width)) for c in compiled]
    pars = [a.initial_par() for a in agents]
    xs = [np.array(a.x0, dtype=float) for a in agents]
    parus = [np.zeros(a.n_inputs) for a in agents]
    stats = [np.zeros(3, dtype=np.int64) for _ in agents]
    for a, par, x in zip(agents, pars, xs, strict=True):
        if isinstance(a, UnicycleAgent):
            par[a.CHART] = 1.0 if abs(x[3]) <= par[a.DELTA] else 0.0
    sync_err = None
    coupled = set(pair) if pair is not None else set()
    if pair is not None:
        i, j = pair
        for k in (i, j):
            pars[k][1] = 0.0  # the law drives the tangential input
        sync_err = np.zeros(n_out)
        if sync_rate is not None:
            per_sync = round((1.0 / sync_rate) / dt)
            if per_sync < 1 or abs(per_sync * dt * sync_rate - 1.0) > 1e-9:
                raise ValueError(f"the synchronization period 1/{sync_rate} s must be a multiple "
                                 f"of the control period {dt} s")
            loop = _pair_loop(compiled[i], compiled[j], sync.evaluate)
            loop(xs[i], pars[i], parus[i], xs[j], pars[j], parus[j], sync.params, n_ticks, dt,
                 per_sync, per_out, zoh, rtol, atol, recs[i], recs[j], sync_err, stats[i],
                 stats[j])
        else:
            integ = _joint_integrator(compiled[i], compiled[j], sync.evaluate)
            X = np.concatenate([xs[i], xs[j]])
            P = np.concatenate([pars[i], pars[j], sync.params])
            n1, m1, m2 = len(xs[i]), len(pars[i]), len(pars[j])
            st = np.zeros(3, dtype=np.int64)
            h = 0.0
            v = np.zeros(2)
            err = np.zeros(2)
            for k in range(n_out):
                if k > 0:
                    h = integ(t[k - 1], t[k], X, P, rtol, atol, h, st)
                x1, x2 = X[:n1], X[n1:]
                p1, p2 = P[:m1], P[m1:m1 + m2]
                e1, ed1 = compiled[i].tangential(x1, p1)
                e2, ed2 = compiled[j].tangential(x2, p2)
                sync.evaluate(e1, ed1, e2, ed2, sync.params, v, err)
                p1[0], p2[0] = v
                compiled[i].record(x1, p1, recs[i][k])
                compiled[j].record(x2, p2, recs[j][k])
                sync_err[k] = err[0]
            stats[i] = st
            stats[j] = st
    for k, c in enumerate(compiled):
        if k in coupled:
            continue
        loop = _single_loop(c)
        loop(xs[k], pars[k], parus[k], n_ticks, dt, per_out, zoh, rtol, atol, recs[k], stats[k])
    signals: dict[str, np.ndarray] = {}
    for a, rec in zip(agents, recs, strict=True):
        for name, col in _columns(a, rec).items():
            signals[f"{a.name}.{name}"] = col
    if sync_err is not None:
        signals["sync.error"] = sync_err
    wall = time.perf_counter() - start
    from .metrics import summarize

    summary = summarize(system, t, signals, t_final=float(t[-1]), wall_time=wall)
    public = {k: v for k, v in signals.items() if not k.split(".")[-1].startswith("_")}
    res = SimulationResult(t, public, summary, {a.name: {"steps": int(s[0]), "rejected": int(s[1]),
                                                         "events": int(s[2])}
                                                for a, s in zip(agents, stats, strict=True)},
                           system)
    res.private = {k: v for k, v in signals.items() if k not in public}
    return res

