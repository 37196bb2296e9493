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

    Attributes
    ----------
    fallback : bool
        Whether the last :meth:`step` fell back to the agent's own speed regulation
        (every neighbour it needs stale or never heard).
    """

    def __init__(self, graph: SyncGraph, name: str) -> None:
        self.graph = graph
        self.name = name
        self.i = graph.index[name]
        self.neighbours = [graph.names[j] for j in graph.neighbours(self.i)]
        n = len(graph.names)
        self._view = np.zeros((n, tb.N_M))
        self._fresh = np.zeros(n, dtype=np.int64)
        self._out = np.zeros(1)
        self.fallback = False

    def receive(self, msg: TangentialMessage) -> bool:
        """Take a neighbour's message; returns False if it is not newer than the one held.

        A message of the instant already held is taken when it completes it: its state
        came first (v NaN: the sender had not chosen its input yet) and now its input.
        """
        j = self.graph.index.get(msg.sender)
        if j is None or j == self.i or msg.sender not in self.neighbours:
            return False
        if self._fresh[j]:
            held = self._view[j, tb.M_SEQ]
            completes = msg.seq == held and math.isnan(self._view[j, tb.M_V]) and math.isfinite(
                msg.v)
            if msg.seq < held or (msg.seq == held and not completes):
                return False
        self._view[j] = msg.as_row()
        self._fresh[j] = 1
        return True

    def forget(self, sender: str) -> None:
        """Mark a neighbour's information unusable (stale or lost)."""
        self._fresh[self.graph.index[sender]] = 0

    def step(self, eta: float, eta_dot: float) -> float:
        """The agent's tangential input (m/s^2) for its own (eta (m), eta_dot (m/s))."""
        v = node_input(self.graph.record, self.i, float(eta), float(eta_dot), self._view,
                       self._fresh, self._out)
        self.fallback = bool(self._out[0])
        return float(v)
