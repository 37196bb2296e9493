"""The ``[network]`` table of a scenario: the simulated communication between the agents.

``[network]`` (and, per edge, ``[[sync.edges]] network = {...}``) sets delay, jitter, loss,
seed, timeout, estimator and outages (CONTRACT.md part 2). Absent, communication is ideal:
every message arrives at once. :func:`network_spec` turns the tables into a
:class:`~syncpath.sync.network.NetworkSpec`.
"""

from __future__ import annotations

from typing import Annotated, Any, ClassVar

from pydantic import BeforeValidator, Field

from .fields import NonNegative, Positive, _choice, _err, _number, _Table, show

__all__ = ["NetworkTable", "OutageTable", "network_spec"]


def _probability(v: Any) -> float:
    return _number("a probability in [0, 1]", lambda x: 0.0 <= x <= 1.0).func(v)


def _seed(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < 0 or v >= 2**63:
        raise _err(f"expected a whole number in [0, 2^63 - 1], got {show(v)}")
    return int(v)


class OutageTable(_Table):
    """``{agent = "arm", from = 20.0, to = 22.0}``: nothing from or to the agent in
    [from, to)."""

    table: ClassVar[str] = "an outage"
    looks_like: ClassVar[str] = '{agent = "NAME", from = T0, to = T1}'
    agent: Annotated[str, BeforeValidator(lambda v: v if isinstance(v, str) else _err(
        f"expected an agent name, got {show(v)}"))] = Field(description="an agent name")
    from_: Annotated[float, _number("a number >= 0 (s)", lambda x: x >= 0)] = Field(
        alias="from", description="the start of the outage, a number >= 0 (s)")
    to: Annotated[float, _number("a number >= 0 (s)", lambda x: x >= 0)] = Field(
        description="its end, a number >= 0 (s)")


def _outages(v: Any) -> Any:
    if not isinstance(v, list | tuple):
        raise _err(f'expected a list of outages [{{agent = "NAME", from = T0, to = T1}}, ...], '
                   f"got {show(v)}")
    return v


class NetworkTable(_Table):
    """``[network]`` or an edge's ``network = {...}``."""

    table: ClassVar[str] = "[network]"
    looks_like: ClassVar[str] = "a table [network] with delay, jitter, loss, ... keys"
    delay: NonNegative = Field(0.0, description="a number >= 0 (s)")
    jitter: NonNegative = Field(0.0, description="a number >= 0 (s)")
    loss: Annotated[float, BeforeValidator(_probability)] = Field(
        0.0, description="a probability in [0, 1]")
    seed: Annotated[int, BeforeValidator(_seed)] = Field(
        0, description="a whole number in [0, 2^63 - 1]")
    timeout: Positive = Field(0.2, description="a positive number (s)")
    estimator: Annotated[str, _choice("hold", "extrapolate")] = Field(
        "hold", description='"hold" or "extrapolate"')
    outages: Annotated[tuple[OutageTable, ...], BeforeValidator(_outages)] = Field(
        (), description='a list of {agent = "NAME", from = T0, to = T1}')


def _check_outages(table: NetworkTable, key: str, agents: list[str]) -> None:
    for i, o in enumerate(table.outages):
        k = f"{key}.outages[{i}]"
        if o.agent not in agents:
            from .fields import did_you_mean

            raise _err(f"unknown agent {show(o.agent)}{did_you_mean(o.agent, agents)} (agents "
                       f"of the graph: {', '.join(agents)})", f"{k}.agent")
        if not o.from_ < o.to:
            raise _err(f"expected from < to, got from = {o.from_:g} s, to = {o.to:g} s",
                       f"{k}.to")


def network_spec(scenario: Any):
    """The scenario's :class:`~syncpath.sync.network.NetworkSpec` (None: ideal), after the
    checks that need the graph (outages of known agents, from < to)."""
    from ...sync.network import NetworkSpec, Outage

    net = scenario.network
    edges = scenario.sync.edges or ()
    per_edge = {k: e.network for k, e in enumerate(edges) if e.network is not None}
    if net is None and not per_edge:
        return None
    spec = scenario.graph_spec()
    members = spec.members if spec is not None else []
    base = net or NetworkTable()

    def convert(t: NetworkTable, key: str, sub: dict | None = None):
        _check_outages(t, key, members)
        outs = tuple(Outage(o.agent, o.from_, o.to, key=f"{key}.outages[{i}]")
                     for i, o in enumerate(t.outages))
        return NetworkSpec(t.delay, t.jitter, t.loss, t.seed, t.timeout, t.estimator, outs,
                           sub or {}, key=key)

    subs = {}
    for k, t in per_edge.items():
        # an edge's table overrides the keys it sets; the rest come from [network]
        update = {f: getattr(t, f) for f in t.model_fields_set}
        update.setdefault("outages", ())  # [network]'s outages already cut every edge
        merged = base.model_copy(update=update)
        subs[k] = convert(merged, f"sync.edges[{k}].network")
    return convert(base, "network", subs)
