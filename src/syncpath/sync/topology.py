"""Synchronization graphs: their description and the checks of their structure.

A graph couples N agents by edges. Every edge names two agents ``from`` and ``to``; what
it asks depends on the graph's kind and topology:

* ``position``, ``leader``: the edges form a tree rooted at the leader; the edge asks
  ``eta_to = f(eta_from)`` (a circle map, default ``L2/L1*s``) and the agent farther from
  the root (the *follower*) enforces it with the linear (5.12) or finite-time (5.13) law,
  using its parent's messages; the root regulates its speed (the thesis's pacer);
* ``position``, ``leaderless``: every agent has a phase (a circle map of its curve onto
  R mod 1, default ``s/L``); the edge asks ``phase_to - phase_from = offset`` (cycles);
* ``velocity``: the path speeds agree, by consensus (leaderless) or by each follower
  tracking its parent's speed (leader).

This module is plain Python (no numerical stack), so that the scenario schema can check a
graph's structure quickly; :mod:`.graph` builds the compiled tables.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

from ..control import defaults
from ..errors import SpecError

__all__ = [
    "KINDS",
    "TOPOLOGIES",
    "EdgeSpec",
    "GraphSpec",
    "check_topology",
    "edge_label",
    "spanning_order",
]

KINDS = ("position", "velocity")
TOPOLOGIES = ("leader", "leaderless")
#: Default position constraint of a leader-tree edge and default phase of an agent.
DEFAULT_CONSTRAINT = "L2/L1*s"
DEFAULT_PHASE = "s/L"


@dataclass(frozen=True)
class EdgeSpec:
    """One edge of a synchronization graph.

    Parameters
    ----------
    frm, to : str
        Agent names; in a position edge of a leader tree, ``s`` in ``f(s)`` is ``frm``'s
        arc length and ``L1``, ``L2`` are the lengths of ``frm``'s and ``to``'s curves.
    constraint : str
        ``f(s)`` (leader trees, position).
    controller : {"linear", "finite-time"}
        The follower's error law (leader trees, position).
    error_gains : (k_e1, k_e2)
        Negative gains of the linear law (5.12); for leaderless phases, the gains of the
        phase coupling on the phase error (cycles) and its rate.
    alpha : float
        Exponent of the finite-time law, in (0, 1).
    gains : (K_from, K_to)
        Velocity gains (5.4), both negative: in a consensus ``from`` applies
        ``K_from (eta_from' - eta_to')`` and ``to`` applies ``K_to (eta_to' - eta_from')``;
        in a leader tree the follower applies its side's gain.
    offset : float
        Desired ``phase_to - phase_from`` (cycles; leaderless position).
    communication : {"full", "input", "none"}
        What the follower uses of its parent's messages (Prop. 5.3.6 (iii), (ii), (i)).
    key : str
        The edge's key in the scenario (``sync.edges[1]``) for error messages.
    network : object, optional
        Per-edge network settings (see :mod:`syncpath.sync.network`).
    """

    frm: str
    to: str
    constraint: str = DEFAULT_CONSTRAINT
    controller: str = "linear"
    error_gains: tuple[float, float] = defaults.ERROR_GAINS
    alpha: float = defaults.ALPHA
    gains: tuple[float, float] = defaults.VELOCITY_GAINS
    offset: float = 0.0
    communication: str = "full"
    key: str = "sync.edges[0]"
    network: object | None = None

    @property
    def name(self) -> str:
        """``FROM-TO``: the edge's name in outputs."""
        return f"{self.frm}-{self.to}"


@dataclass(frozen=True)
class GraphSpec:
    """A synchronization graph over some of a scenario's agents.

    Parameters
    ----------
    kind : {"position", "velocity"}
    topology : {"leader", "leaderless"}
    edges : tuple of EdgeSpec
    leader : str, optional
        Root of a leader tree (required for ``topology = "leader"``).
    pacer_speed : float
        Speed (m/s) the root regulates; also the fallback speed of an agent whose
        neighbours are stale.
    pacer_coupling : float
        ``k_c >= 0``: the root's input ``-(eta' - pacer_speed) - k_c sum(e1)`` over its
        position edges that use full communication.
    pacer_gain : float
        Gain (1/s) of the root's speed regulation and of the phase-rate regulation.
    rate : float, optional
        Sampling rate of the laws (Hz); None runs them continuously (linear laws only).
    phases : dict of str to str
        Phase maps of leaderless position graphs, expressions in ``s`` and ``L``.
    phase_rate : float, optional
        Common phase rate (cycles/s) of a leaderless position graph; None lets the rates
        reach consensus.
    """

    kind: str
    topology: str
    edges: tuple[EdgeSpec, ...]
    leader: str | None = None
    pacer_speed: float = defaults.PACER_SPEED
    pacer_coupling: float = defaults.PACER_COUPLING
    pacer_gain: float = defaults.PACER_GAIN
    rate: float | None = None
    phases: dict[str, str] = field(default_factory=dict)
    phase_rate: float | None = None

    @property
    def members(self) -> list[str]:
        """Agents named by an edge, in order of first appearance."""
        out: list[str] = []
        for e in self.edges:
            for n in (e.frm, e.to):
                if n not in out:
                    out.append(n)
        return out

    @property
    def effective_rate(self) -> float | None:
        """The laws' rate (Hz): ``rate``, or the finite-time default if an edge needs one."""
        if self.rate is not None:
            return self.rate
        if self.kind == "position" and self.topology == "leader" and any(
                e.controller == "finite-time" for e in self.edges):
            return defaults.FINITE_TIME_RATE
        return None


def edge_label(e: EdgeSpec) -> str:
    """``sync.edges[1] (vehicle-arm)``: how messages name an edge."""
    return f"{e.key} ({e.name})"


def _pair(e: EdgeSpec) -> str:
    """``vehicle -> arm``: the agents of an edge, for messages whose key is the edge's."""
    return f"{e.frm} -> {e.to}"


def spanning_order(root: str, edges: Sequence[EdgeSpec]) -> list[tuple[str, EdgeSpec | None]]:
    """Breadth-first order of a tree from ``root``: ``(agent, edge to its parent)``."""
    adj: dict[str, list[EdgeSpec]] = {}
    for e in edges:
        adj.setdefault(e.frm, []).append(e)
        adj.setdefault(e.to, []).append(e)
    out: list[tuple[str, EdgeSpec | None]] = [(root, None)]
    seen = {root}
    queue = deque([root])
    while queue:
        a = queue.popleft()
        for e in adj.get(a, []):
            b = e.to if e.frm == a else e.frm
            if b not in seen:
                seen.add(b)
                out.append((b, e))
                queue.append(b)
    return out


def check_topology(spec: GraphSpec, agents: Sequence[str]) -> None:
    """Check the structure of a graph; the error names the edge.

    Parameters
    ----------
    spec : GraphSpec
    agents : sequence of str
        The scenario's agent names.

    Raises
    ------
    SpecError
        Unknown agent, an edge from an agent to itself, the same pair twice, two edges of
        the same output name (``a-b -> c`` and ``a -> b-c``), a graph that
        is not connected, a leader tree that is not a tree or misses its leader, leaderless
        offsets that disagree around a cycle.
    """
    if spec.kind not in KINDS:
        raise SpecError(f"expected one of {', '.join(KINDS)}, got {spec.kind!r}", "sync.type")
    if spec.topology not in TOPOLOGIES:
        raise SpecError(f"expected \"leader\" or \"leaderless\", got {spec.topology!r}",
                        "sync.topology")
    if not spec.edges:
        raise SpecError("expected at least one edge", "sync.edges")
    _check_values(spec)
    known = list(agents)
    pairs: dict[frozenset[str], EdgeSpec] = {}
    for e in spec.edges:
        for end, name in (("from", e.frm), ("to", e.to)):
            if name not in known:
                raise SpecError(f"unknown agent {name!r} as {end} of the edge {_pair(e)} "
                                f"(agents: {', '.join(known)})", f"{e.key}.{end}")
        if e.frm == e.to:
            raise SpecError(f"the edge {_pair(e)} joins {e.frm!r} to itself; expected two "
                            f"different agents as from and to, got {e.frm!r} twice", e.key)
        pair = frozenset((e.frm, e.to))
        if pair in pairs:
            raise SpecError(f"the edge {_pair(e)}: {e.frm!r} and {e.to!r} are already joined "
                            f"by {edge_label(pairs[pair])}; expected one edge per pair of "
                            "agents", e.key)
        pairs[pair] = e
    names: dict[str, EdgeSpec] = {}
    for e in spec.edges:  # "a-b" -> "c" and "a" -> "b-c" would share their output columns
        if e.name in names:
            other = names[e.name]
            raise SpecError(f"the edge {e.frm} -> {e.to} and {other.key}, {other.frm} -> "
                            f"{other.to}, would both be named {e.name!r} in the outputs "
                            "(agent names with '-'); rename an agent", e.key)
        names[e.name] = e
    members = spec.members
    start = spec.leader if spec.leader in members else members[0]
    reached = {a for a, _ in spanning_order(start, spec.edges)}
    if len(reached) != len(members):
        lone = [e for e in spec.edges if e.frm not in reached]
        side_a = ", ".join(sorted(reached))
        side_b = ", ".join(sorted(set(members) - reached))
        raise SpecError(f"the edge {_pair(lone[0])}: the graph is not connected ({side_a} "
                        f"and {side_b} are not joined); expected the edges to join all their "
                        "agents", lone[0].key)
    if spec.topology == "leader":
        if spec.leader is None:
            raise SpecError("missing required key; expected the root of the leader tree (an "
                            "agent of the edges)", "sync.leader")
        if spec.leader not in members:
            raise SpecError(f"expected an agent of the edges ({', '.join(members)}), got "
                            f"{spec.leader!r}", "sync.leader")
        if len(spec.edges) != len(members) - 1:
            extra = _cycle_edge(spec.edges)
            raise SpecError(f"the edge {_pair(extra)} closes a cycle; a leader topology needs "
                            "a tree (each follower has one parent)", extra.key)
    elif spec.kind == "position":
        _check_offsets(spec)


def _finite(x: object) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def _check_values(spec: GraphSpec) -> None:
    """The laws' parameters (the schema checks them for files; this is the check for
    graphs built in Python)."""
    for name, ok, expect in (
        ("pacer_speed", _finite(spec.pacer_speed), "a finite number (m/s)"),
        ("pacer_coupling", _finite(spec.pacer_coupling) and spec.pacer_coupling >= 0,
         "a number >= 0 (1/s^2)"),
        ("pacer_gain", _finite(spec.pacer_gain) and spec.pacer_gain > 0,
         "a positive number (1/s)"),
        ("rate", spec.rate is None or (_finite(spec.rate) and spec.rate > 0),
         "a positive number (Hz)"),
        ("phase_rate", spec.phase_rate is None or _finite(spec.phase_rate),
         "a finite number (cycles/s)"),
    ):
        if not ok:
            raise SpecError(f"expected {expect}, got {getattr(spec, name)!r}", f"sync.{name}")
    for e in spec.edges:
        checks = [
            ("controller", e.controller in ("linear", "finite-time"),
             '"linear" or "finite-time"'),
            ("communication", e.communication in ("full", "input", "none"),
             '"full", "input" or "none"'),
            ("alpha", _finite(e.alpha) and 0.0 < e.alpha < 1.0, "a number in (0, 1)"),
            ("error_gains", len(e.error_gains) == 2 and all(
                _finite(g) and g < 0 for g in e.error_gains), "two negative numbers"),
            ("gains", len(e.gains) == 2 and all(_finite(g) and g < 0 for g in e.gains),
             "two negative numbers"),
            ("offset", _finite(e.offset), "a finite number (cycles)"),
        ]
        for name, ok, expect in checks:
            if not ok:
                raise SpecError(f"expected {expect}, got {getattr(e, name)!r}", f"{e.key}.{name}")


def _cycle_edge(edges: Sequence[EdgeSpec]) -> EdgeSpec:
    """The first edge that closes a cycle (union-find in edge order)."""
    parent: dict[str, str] = {}

    def find(a: str) -> str:
        while parent.setdefault(a, a) != a:
            a = parent[a]
        return a

    for e in edges:
        ra, rb = find(e.frm), find(e.to)
        if ra == rb:
            return e
        parent[ra] = rb
    raise AssertionError("no cycle")  # pragma: no cover - called only when one exists


def _check_offsets(spec: GraphSpec) -> None:
    """Leaderless phases: the offsets must add up to whole cycles around every cycle.

    A weighted union-find in the order of the edges (the potential of an agent is its
    phase relative to its component's root); the first edge that closes a cycle whose
    offsets disagree is named.
    """
    parent: dict[str, str] = {}
    above: dict[str, float] = {}  # potential(a) - potential(parent(a))

    def find(a: str) -> tuple[str, float]:
        pot = 0.0
        while parent.setdefault(a, a) != a:
            pot += above[a]
            a = parent[a]
        return a, pot

    for e in spec.edges:
        (rf, pf), (rt, pt) = find(e.frm), find(e.to)
        if rf == rt:
            gap = pt - pf - e.offset
            if abs(gap - round(gap)) > 1e-9:
                raise SpecError(f"the edge {_pair(e)}: the phase offsets disagree around a cycle "
                                f"(around it they leave {math.remainder(gap, 1.0):.6g} cycles "
                                "instead of a whole number); no configuration satisfies every "
                                "edge", f"{e.key}.offset")
        else:  # hang the to-side's root under the from-side's root
            parent[rt] = rf
            above[rt] = pf + e.offset - pt
