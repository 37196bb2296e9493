"""The ``[sync]`` table of a scenario: the synchronization graph and its laws.

Two forms (CONTRACT.md):

* the shorthand of one edge: ``agents = [a, b]`` with the law's keys (``constraint``,
  ``controller``, ``error_gains``, ``alpha``, ``pacer``, ``communication`` for position;
  ``gains`` for velocity);
* the general graph: ``topology``, ``leader`` and ``[[sync.edges]]`` tables with
  ``from``, ``to`` and per-edge law keys. Law keys at the top of ``[sync]`` are the
  defaults of every edge.

:func:`graph_spec` turns either into a :class:`~syncpath.sync.topology.GraphSpec`; the
structural checks (unknown agents, connectivity, trees, cycles) are those of
:func:`syncpath.sync.topology.check_topology`, run by the scenario's cross-checks.
"""

from __future__ import annotations

from typing import Annotated, Any, ClassVar

from pydantic import BeforeValidator, Field, model_validator

from ...control import defaults
from ...sync.topology import DEFAULT_CONSTRAINT, EdgeSpec, GraphSpec
from .fields import (
    Finite,
    NegPair,
    NonNegative,
    OpenUnit,
    OptPositive,
    Positive,
    _choice,
    _err,
    _expression,
    _name,
    _name_list,
    _Table,
    show,
)
from .network import NetworkTable

#: The finite-time law runs sampled; this is its rate when ``sync.rate`` is absent (Hz).
FINITE_TIME_DEFAULT_RATE = defaults.FINITE_TIME_RATE

_CONSTRAINT = Annotated[str | None, _expression(
    ["s", "L1", "L2"], "an expression string in s, L1 and L2, e.g. \"L2/L1*s\"", optional=True)]
_CONTROLLER = Annotated[str | None, _choice("linear", "finite-time")]
_COMM = Annotated[str | None, _choice("full", "input", "none")]
_NEG = Annotated[tuple[float, float] | None, BeforeValidator(
    lambda v: v if v is None else _neg_pair(v))]
_ALPHA = Annotated[float | None, BeforeValidator(lambda v: v if v is None else _alpha(v))]
#: Keys of an edge that are also defaults at the top of [sync].
EDGE_LAW_KEYS = ("constraint", "controller", "error_gains", "alpha", "gains", "offset",
                 "communication")


def _neg_pair(v: Any) -> tuple[float, float]:
    from .fields import _vector

    return _vector(2, "two negative numbers", lambda x: x < 0).func(v)


def _alpha(v: Any) -> float:
    from .fields import _number

    return _number("a number in (0, 1)", lambda x: 0 < x < 1).func(v)


class EdgeTable(_Table):
    """``[[sync.edges]]``: one edge of a synchronization graph."""

    table: ClassVar[str] = "a [[sync.edges]] table"
    looks_like: ClassVar[str] = 'a table with from = "agent" and to = "agent"'
    from_: Annotated[str, BeforeValidator(_name)] = Field(
        alias="from", description='an agent name (s in f(s) is its arc length)')
    to: Annotated[str, BeforeValidator(_name)] = Field(description="an agent name")
    constraint: _CONSTRAINT = Field(None, description='an expression in s, L1, L2, e.g. '
                                                      '"L2/L1*s"')
    controller: _CONTROLLER = Field(None, description='"linear" or "finite-time"')
    error_gains: _NEG = Field(None, description="two negative numbers [k_e1, k_e2]")
    alpha: _ALPHA = Field(None, description="a number in (0, 1)")
    gains: _NEG = Field(None, description="two negative numbers [K_from, K_to]")
    offset: Annotated[float | None, BeforeValidator(
        lambda v: v if v is None else _finite(v))] = Field(
        None, description="phase_to - phase_from, a finite number (cycles)")
    communication: _COMM = Field(None, description='"full", "input" or "none"')
    network: NetworkTable | None = Field(None, description="the edge's network settings, "
                                                           "the keys of [network]")


def _finite(v: Any) -> float:
    from .fields import _number

    return _number("a finite number (cycles)").func(v)


def _edges(v: Any) -> Any:
    if not isinstance(v, list | tuple):
        raise _err(f"expected a list of [[sync.edges]] tables, got {show(v)}")
    if not v:
        raise _err("expected at least one [[sync.edges]] table")
    return v


_SYNC_ONLY = {
    "velocity": ("gains",),
    "position": ("constraint", "controller", "error_gains", "alpha", "pacer", "pacer_speed",
                 "pacer_coupling", "communication"),
}


class SyncSpec(_Table):
    """``[sync]``: the synchronization graph (or the one-edge shorthand)."""

    table: ClassVar[str] = "[sync]"
    looks_like: ClassVar[str] = 'a table [sync] with type = "none", "velocity" or "position"'
    type: Annotated[str, _choice("none", "velocity", "position")] = Field(
        description='"none", "velocity" or "position"')
    agents: Annotated[tuple[str, str] | None, BeforeValidator(
        lambda v: None if v is None else _name_list(v))] = Field(
        None, description='two agent names, e.g. ["vehicle", "arm"]')
    topology: Annotated[str | None, _choice("leader", "leaderless")] = Field(
        None, description='"leader" or "leaderless"')
    leader: Annotated[str | None, BeforeValidator(_name)] = Field(
        None, description="the root of the leader tree (an agent name)")
    edges: Annotated[tuple[EdgeTable, ...] | None, BeforeValidator(
        lambda v: None if v is None else _edges(v))] = Field(
        None, description="[[sync.edges]] tables with from and to")
    gains: NegPair = Field(defaults.VELOCITY_GAINS,
                           description="two negative numbers [K_vs1, K_vs2]")
    constraint: _CONSTRAINT = Field(None, description='an expression in s, L1, L2, e.g. '
                                                      '"L2/L1*s"')
    controller: Annotated[str, _choice("linear", "finite-time")] = Field(
        "linear", description='"linear" or "finite-time"')
    error_gains: NegPair = Field(defaults.ERROR_GAINS,
                                 description="two negative numbers [k_e1, k_e2]")
    alpha: OpenUnit = Field(defaults.ALPHA, description="a number in (0, 1)")
    offset: Finite = Field(0.0, description="a finite number (cycles)")
    pacer: Annotated[str | None, BeforeValidator(_name)] = Field(
        None, description="one of the two agent names")
    pacer_speed: Finite = Field(defaults.PACER_SPEED, description="a finite number (m/s)")
    pacer_coupling: NonNegative = Field(defaults.PACER_COUPLING,
                                        description="a number >= 0 (1/s^2)")
    pacer_gain: Positive = Field(defaults.PACER_GAIN, description="a positive number (1/s)")
    communication: Annotated[str, _choice("full", "input", "none")] = Field(
        "full", description='"full", "input" or "none"')
    rate: OptPositive = Field(None, description="a positive number (Hz)")
    phase_rate: Annotated[float | None, BeforeValidator(
        lambda v: v if v is None else _finite(v))] = Field(
        None, description="a finite number (cycles/s)")

    @model_validator(mode="after")
    def _needs(self) -> SyncSpec:
        if self.type == "none":
            return self
        if self.agents is not None and self.edges is not None:
            raise _err("give either agents = [a, b] (one edge) or [[sync.edges]] tables, not "
                       "both", "edges")
        if self.agents is None and self.edges is None:
            raise _err(f'missing required key; expected the two agent names of the {self.type} '
                       'synchronization, e.g. ["vehicle", "arm"], or [[sync.edges]] tables',
                       "agents")
        if self.agents is not None:
            if self.type == "position" and self.constraint is None:
                raise _err('missing required key; expected the position constraint f(s), an '
                           'expression in s, L1 and L2 such as "L2/L1*s"', "constraint")
            for key in ("topology", "leader", "phase_rate"):
                if key in self.model_fields_set:
                    raise _err(f"{key} belongs to the graph form ([[sync.edges]] tables); with "
                               "agents = [a, b] the pacer leads", key)
        else:
            if "pacer" in self.model_fields_set:
                raise _err("pacer belongs to the one-edge form agents = [a, b]; a graph "
                           "names its root with leader", "pacer")
            topology = self.topology or "leader"
            if topology == "leader" and self.leader is None:
                raise _err("missing required key; expected the root of the leader tree (or "
                           'topology = "leaderless")', "leader")
            if topology == "leaderless" and self.leader is not None:
                raise _err('a leaderless graph has no leader (or set topology = "leader")',
                           "leader")
            for k, e in enumerate(self.edges or ()):
                self._check_edge(k, e, topology)
        return self

    def _check_edge(self, k: int, e: EdgeTable, topology: str) -> None:
        key = f"edges[{k}]"
        if topology == "leaderless" and self.type == "position" and e.constraint is not None:
            raise _err("a leaderless graph synchronizes phases ([agents.NAME] phase); give "
                       "the edge an offset (cycles) instead of a constraint",
                       f"{key}.constraint")
        if self.type == "velocity":
            for name in ("constraint", "controller", "error_gains", "alpha", "offset",
                         "communication"):
                if getattr(e, name) is not None:
                    raise _err("has no effect on a velocity edge (it takes gains)",
                               f"{key}.{name}")
        elif e.gains is not None:
            raise _err("has no effect on a position edge (velocity edges take gains)",
                       f"{key}.gains")
        if topology == "leader" and self.type == "position" and e.offset is not None:
            raise _err("has no effect in a leader tree (the constraint f(s) says where the "
                       "agents are)", f"{key}.offset")

    def ignored_keys(self) -> list[str]:
        """Keys set in the file that the chosen form and type do not use (below ``sync``:
        ``"communication"``, ``"edges[1].communication"``)."""
        if self.type == "none":
            return [k for k in self.model_fields_set if k != "type"]
        graph = self.edges is not None
        used = {"type", "agents", "rate", "topology", "leader", "edges", "pacer_speed",
                "pacer_gain"}
        leaderless = False
        if self.type == "position":
            leaderless = graph and self.topology == "leaderless"
            used |= {"phase_rate", "offset", "error_gains"} if leaderless else {
                "constraint", "controller", "error_gains", "alpha", "pacer", "pacer_coupling",
                "communication"}
        else:
            used |= {"gains"}
        out = [k for k in type(self).model_fields if k in self.model_fields_set and k not in used]
        if leaderless:  # the phase coupling has one law and needs no partner's input
            out += [f"edges[{k}].{name}" for k, e in enumerate(self.edges or ())
                    for name in ("controller", "alpha", "communication")
                    if getattr(e, name) is not None]
        return out

    @property
    def effective_rate(self) -> float | None:
        """Rate at which the laws are evaluated (Hz); None = continuous."""
        spec = graph_spec(self)
        return None if spec is None else spec.effective_rate


def graph_spec(s: SyncSpec, phases: dict[str, str] | None = None) -> GraphSpec | None:
    """The :class:`~syncpath.sync.topology.GraphSpec` of a ``[sync]`` table (None for
    ``type = "none"``); ``phases`` are the agents' phase maps."""
    if s.type == "none":
        return None
    if s.agents is not None:
        a, b = s.agents
        edge = EdgeSpec(a, b, constraint=s.constraint or DEFAULT_CONSTRAINT,
                        controller=s.controller, error_gains=tuple(s.error_gains),
                        alpha=s.alpha, gains=tuple(s.gains), communication=s.communication,
                        key="sync")
        if s.type == "velocity":
            return GraphSpec("velocity", "leaderless", (edge,), rate=s.rate,
                             pacer_speed=s.pacer_speed, pacer_gain=s.pacer_gain)
        return GraphSpec("position", "leader", (edge,), leader=s.pacer or b,
                         pacer_speed=s.pacer_speed, pacer_coupling=s.pacer_coupling,
                         pacer_gain=s.pacer_gain, rate=s.rate)
    edges = []
    for k, e in enumerate(s.edges or ()):
        edges.append(EdgeSpec(
            e.from_, e.to,
            constraint=e.constraint or s.constraint or DEFAULT_CONSTRAINT,
            controller=e.controller or s.controller,
            error_gains=tuple(e.error_gains or s.error_gains),
            alpha=s.alpha if e.alpha is None else e.alpha,
            gains=tuple(e.gains or s.gains),
            offset=s.offset if e.offset is None else e.offset,
            communication=e.communication or s.communication,
            key=f"sync.edges[{k}]",
        ))
    return GraphSpec(s.type, s.topology or "leader", tuple(edges), leader=s.leader,
                     pacer_speed=s.pacer_speed, pacer_coupling=s.pacer_coupling,
                     pacer_gain=s.pacer_gain, rate=s.rate, phases=dict(phases or {}),
                     phase_rate=s.phase_rate)
