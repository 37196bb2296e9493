"""One agent's synchronization node: its own tangential input from its neighbours' messages.

A :class:`SyncNode` is what a robot runs next to its
:class:`~syncpath.agent.controller.PathFollowingController`: at each sampling instant it
takes the agent's own tangential measurement and the newest messages it has received, and
returns the tangential input for the controller, by the compiled law
:func:`~syncpath.sync.laws.node_input` that the simulator's compiled loops call too.
"""

from __future__ import annotations

import math

import numpy as np

from . import tables as tb
from .estimate import ESTIMATORS, estimate, take
from .graph import SyncGraph
from .laws import node_input
from .messages import TangentialMessage

__all__ = ["SyncNode"]


class SyncNode:
    """The synchronization law of one agent of a graph.

    Parameters
    ----------
    graph : SyncGraph
    name : str
        The agent.
    timeout : float, optional
        Age (s) beyond which a neighbour's newest message is stale (default: never, as
        under ideal communication).
    estimator : {"hold", "extrapolate"}
        What the node makes of a message of age ``a`` (:mod:`.estimate`).
    period : float, optional
        The laws' period T (s); needed by ``extrapolate`` (default: 1 / the graph's rate,
        or 0.0 for continuous laws).
    baseline : float, optional
        Shortest interval (s) of the mean acceleration of ``extrapolate`` (default: ten
        periods, :func:`~syncpath.sync.network.baseline` with no delay).

    Attributes
    ----------
    fallback : bool
        Whether the last :meth:`step` ran without a neighbour whose message the law uses
        (stale or never heard); with all of them missing the agent regulates its own speed.
    msg_age : float
        The age (s) of the oldest of the neighbours' newest messages at the last
        :meth:`step` (NaN while one has sent nothing).

    Notes
    -----
    The node keeps, per neighbour, exactly what the simulated network's receivers keep
    (:func:`~syncpath.sync.estimate.take`) and estimates by the same compiled functions,
    so a node fed with the messages a link delivers computes the same inputs as the
    simulator's network.
    """

    def __init__(self, graph: SyncGraph, name: str, *, timeout: float = math.inf,
                 estimator: str = "hold", period: float | None = None,
                 baseline: float | None = None) -> None:
        if estimator not in ESTIMATORS:
            raise ValueError(f'estimator: expected "hold" or "extrapolate", got {estimator!r}')
        if not timeout > 0:
            raise ValueError(f"timeout: expected a positive number (s), got {timeout!r}")
        self.graph = graph
        self.name = name
        self.i = graph.index[name]
        self.neighbours = [graph.names[j] for j in graph.neighbours(self.i)]
        n = len(graph.names)
        if period is None:
            rate = getattr(graph, "rate", None)
            period = 1.0 / rate if rate else 0.0
        self.timeout = float(timeout)
        self.estimator = estimator
        self.period = float(period)
        self.baseline = float(baseline) if baseline is not None else 10.0 * self.period
        self._kind = ESTIMATORS[estimator]
        self._newest = np.zeros((n, tb.N_M))
        self._base = np.zeros((n, tb.N_M))
        self._cand = np.zeros((n, tb.N_M))
        self._flags = np.zeros((n, 2), dtype=np.int64)
        self._view = np.zeros((n, tb.N_M))
        self._fresh = np.zeros(n, dtype=np.int64)
        self._row = np.zeros(tb.N_M)
        self._out = np.zeros(1)
        self.fallback = False
        self.msg_age = math.nan

    def receive(self, msg: TangentialMessage) -> bool:
        """Take a neighbour's message; returns False if it is not newer than the one held.

        A message of the instant already held is taken when it completes it: its state
        came first (v NaN: the sender had not chosen its input yet) and now its input.
        Messages from agents that are not neighbours are ignored.
        """
        j = self.graph.index.get(msg.sender)
        if j is None or j == self.i or msg.sender not in self.neighbours:
            return False
        row = msg.as_row()
        if self._flags[j, 0]:
            held = self._newest[j]
            if (msg.seq == held[tb.M_SEQ] and math.isnan(held[tb.M_V])
                    and math.isfinite(msg.v)):
                held[tb.M_V] = msg.v  # the input of the instant held
                if self._cand[j, tb.M_SEQ] == msg.seq:
                    self._cand[j, tb.M_V] = msg.v
                return True
        return bool(take(row, self._newest[j], self._base[j], self._cand[j], self._flags[j],
                         self.baseline))

    def forget(self, sender: str) -> None:
        """Drop what the node holds of a neighbour (e.g. after its restart with a new run)."""
        j = self.graph.index[sender]
        self._flags[j] = 0
        self._fresh[j] = 0

    def step(self, eta: float, eta_dot: float, t: float | None = None) -> float:
        """The agent's tangential input (m/s^2) for its own (eta (m), eta_dot (m/s)) at t (s).

        Without ``t`` the messages are used as they are (ideal communication: they are of
        the current instant); with it they are aged, the stale ones dropped and the others
        estimated at t.
        """
        worst = 0.0
        for name in self.neighbours:
            j = self.graph.index[name]
            if not self._flags[j, 0]:
                self._fresh[j] = 0
                worst = math.nan
                continue
            if t is None:
                self._view[j] = self._newest[j]
                self._fresh[j] = 1
                continue
            age = estimate(self._kind, self._newest[j], self._base[j], self._flags[j, 1] == 1,
                           float(t), self.period, self._row)
            worst = max(worst, age)
            if age > self.timeout:
                self._fresh[j] = 0
                continue
            self._view[j] = self._row
            self._fresh[j] = 1
        self.msg_age = worst
        v = node_input(self.graph.record, self.i, float(eta), float(eta_dot), self._view,
                       self._fresh, self._out)
        self.fallback = bool(self._out[0])
        return float(v)
