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

from ..control.sync import PositionSync, VelocitySync, evaluate_law
from ..errors import SyncpathError
from .agents import Agent, UnicycleAgent
from .integrate import integrate
from .kernels import record_row, tangential
from .loops import pair_loop, single_loop

__all__ = ["SimulationError", "SimulationResult", "System", "simulate_system"]


class SimulationError(SyncpathError):
    """The simulation could not be completed (the message says when and why)."""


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


# --------------------------------------------------------------------------- driver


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
    output_dt: float = 0.01,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    control_rate: float | None = None,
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
    widths = [len(a.state_names) + a.n_inputs + 2 * a.n_z + a.n_info + 1 for a in agents]
    recs = [np.zeros((n_out, w)) for w in widths]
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
        ai, aj = agents[i], agents[j]
        for k in (i, j):
            pars[k][1] = 0.0  # the law drives the tangential input
        sync_err = np.zeros(n_out)
        L = sync.record
        if sync_rate is not None:
            per_sync = round((1.0 / sync_rate) / dt)
            if per_sync < 1 or abs(per_sync * dt * sync_rate - 1.0) > 1e-9:
                raise ValueError(
                    f"the synchronization period 1/{sync_rate} s must be a multiple "
                    f"of the control period {dt} s"
                )
            pair_loop(
                ai.system_record,
                ai.held_record,
                aj.system_record,
                aj.held_record,
                L,
                xs[i],
                pars[i],
                parus[i],
                xs[j],
                pars[j],
                parus[j],
                n_ticks,
                dt,
                per_sync,
                per_out,
                zoh,
                rtol,
                atol,
                recs[i],
                recs[j],
                sync_err,
                stats[i],
                stats[j],
            )
        else:
            n1, m1, m2 = len(xs[i]), len(pars[i]), len(pars[j])
            S = (1, ai.record, aj.record, L, int(n1), int(m1), int(m2))
            X = np.concatenate([xs[i], xs[j]])
            P = np.concatenate([pars[i], pars[j]])
            st = np.zeros(3, dtype=np.int64)
            h = 0.0
            v = np.zeros(2)
            err = np.zeros(2)
            for k in range(n_out):
                if k > 0:
                    h = integrate(S, float(t[k - 1]), float(t[k]), X, P, rtol, atol, h, st)
                x1, x2 = X[:n1], X[n1:]
                p1, p2 = P[:m1], P[m1 : m1 + m2]
                e1, ed1 = tangential(ai.record, x1, p1)
                e2, ed2 = tangential(aj.record, x2, p2)
                evaluate_law(L, e1, ed1, e2, ed2, v, err)
                p1[0], p2[0] = v
                record_row(ai.record, x1, p1, recs[i][k])
                record_row(aj.record, x2, p2, recs[j][k])
                sync_err[k] = err[0]
            stats[i] = st
            stats[j] = st
    for k, a in enumerate(agents):
        if k in coupled:
            continue
        single_loop(
            a.system_record,
            a.held_record,
            xs[k],
            pars[k],
            parus[k],
            n_ticks,
            dt,
            per_out,
            zoh,
            rtol,
            atol,
            recs[k],
            stats[k],
        )
    for a, rec in zip(agents, recs, strict=True):
        bad = ~np.all(np.isfinite(rec), axis=1)
        if np.any(bad):
            t_bad = float(t[int(np.argmax(bad))])
            raise SimulationError(
                f"the closed loop of agent {a.name!r} broke down near t = {t_bad:.4g} s "
                "(non-finite state; e.g. a unicycle stopping with no singular chart, or an arm "
                "reaching a singular configuration)"
            )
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
    res = SimulationResult(
        t,
        public,
        summary,
        {
            a.name: {"steps": int(s[0]), "rejected": int(s[1]), "events": int(s[2])}
            for a, s in zip(agents, stats, strict=True)
        },
        system,
    )
    res.private = {k: v for k, v in signals.items() if k not in public}
    return res
