"""The plan of a launch: ticks, topics, and who waits for whose message at each instant.

Under ``--clock lockstep`` simulated time advances tick by tick and every computation
depends only on data of definite instants, so a launch repeats exactly. The order of one
sampling instant k of the synchronization laws, for every agent i:

1. its plant publishes the state of instant k; its controller measures (eta, eta_dot);
2. an **early** agent (one whose input no neighbour reads: every agent but the parents of a
   leader tree) sends its message of instant k now, with the input it holds;
3. it waits, for each neighbour j, for j's message of instant k if j is early or comes
   before i in the graph's order (parent before child), else for j's message of instant
   k - 1 (which bounds how far neighbours drift apart and keeps every reader's queue short);
4. its law computes its tangential input from the newest accepted messages;
5. a **late** agent (a parent) sends its message of instant k now, with that input;
6. the controller computes the plant input and sends the command; the plant holds it
   over the tick.

This is what :func:`syncpath.sim.stepped` computes in one process, where a node later in
the order receives the completed message (with its input) of the nodes before it, and every
node the state of all of them: a follower reads its parent's input of the same instant, a
leaderless law only its neighbours' (eta, eta_dot). One case cannot be reproduced: a parent
that reads the state of a neighbour that is itself a parent and comes later in the order (a
root with ``pacer_coupling`` and a child with children of its own) uses that neighbour's
message one instant old. :attr:`LaunchPlan.delayed_reads` lists such pairs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..runtime.topics import DEFAULT_NAMESPACE, topic_name

__all__ = ["AgentPlan", "LaunchPlan", "make_plan"]


@dataclass(frozen=True)
class AgentPlan:
    """What one agent's two nodes do.

    Attributes
    ----------
    name : str
    index : int
        Its index in the system (the order of ``[agents]``).
    model : {"unicycle", "arm"}
        Which topics its plant and controller use.
    state_topic, command_topic, tangential_topic : str
        Its ROS 2 topic names.
    neighbours : tuple of str
        The agents whose messages it reads (empty outside a graph).
    early : bool
        Whether it sends its message before its law's step (see the module docstring).
    wait_lag : dict of str to int
        Per neighbour: 0 to wait for its message of the same instant, 1 for the one before.
    readers_of_tangential : int
        How many nodes read its tangential topic (its neighbours).
    reads : tuple of str
        The neighbours whose messages its law uses: a follower its parent, a root with
        pacer coupling its followers, a leaderless agent all its neighbours. Under the wall
        clock a node waits (until its deadline) only for these.
    """

    name: str
    index: int
    model: str
    state_topic: str
    command_topic: str
    tangential_topic: str
    neighbours: tuple[str, ...] = ()
    early: bool = True
    wait_lag: dict[str, int] = field(default_factory=dict)
    readers_of_tangential: int = 0
    reads: tuple[str, ...] = ()


@dataclass(frozen=True)
class LaunchPlan:
    """The ticks and the per-agent plans of a launch.

    Attributes
    ----------
    dt : float
        Tick (s): the control period 1 / control_rate.
    control_rate : float
        Rate of the controllers (Hz).
    n_ticks : int
        Ticks to the horizon.
    per_sync : int
        Ticks per sampling instant of the synchronization laws (0: no graph).
    per_out : int
        Ticks per output row.
    n_out : int
        Output rows.
    agents : dict of str to AgentPlan
    order : tuple of str
        The graph's order (parents before children); empty without a graph.
    delayed_reads : tuple of (str, str)
        (reader, sender) pairs that read a message one instant old (module docstring).
    namespace : str
    """

    dt: float
    control_rate: float
    n_ticks: int
    per_sync: int
    per_out: int
    n_out: int
    agents: dict[str, AgentPlan]
    order: tuple[str, ...]
    delayed_reads: tuple[tuple[str, str], ...]
    namespace: str = DEFAULT_NAMESPACE

    def is_sync_tick(self, k: int) -> bool:
        """Whether the laws sample at tick k (as :mod:`syncpath.sim.stepped` does)."""
        return bool(self.per_sync) and (k % self.per_sync == 0 or k == self.n_ticks)

    def instant(self, k: int) -> int:
        """The index of the sampling instant of sync tick k (the messages' ``seq``)."""
        return -(-k // self.per_sync)


def _model(agent: Any) -> str:
    return "unicycle" if agent.has_chart else "arm"


def make_plan(run: Any, namespace: str = DEFAULT_NAMESPACE) -> LaunchPlan:
    """The plan of a prepared stepped run (:func:`syncpath.sim.simulator.prepare_stepped_run`).

    Parameters
    ----------
    run : _Run
        The tick plan of the system (``dt``, ``n_ticks``, ``per_out``, ``sync_rate``).
    namespace : str
        ROS 2 namespace of the topics.
    """
    system = run.system
    graph = system.graph
    names = [a.name for a in system.agents]
    order: list[str] = []
    parents: set[str] = set()
    nbrs: dict[str, tuple[str, ...]] = {n: () for n in names}
    if graph is not None:
        order = [graph.names[k] for k in graph.order]
        for i, n in enumerate(graph.names):
            nbrs[n] = tuple(graph.names[j] for j in graph.neighbours(i))
            p = graph.parent(i)
            if p >= 0:
                parents.add(graph.names[p])
    pos = {n: k for k, n in enumerate(order)}
    plans: dict[str, AgentPlan] = {}
    delayed: list[tuple[str, str]] = []
    for k, a in enumerate(system.agents):
        n = a.name
        lag: dict[str, int] = {}
        for j in nbrs[n]:
            same = j not in parents or pos[j] < pos[n]
            lag[j] = 0 if same else 1
            # a root with pacer coupling reads its children's state (laws.node_input)
            if not same and graph is not None and graph.pacer_coupling(graph.index[n]) > 0:
                delayed.append((n, j))
        reads = nbrs[n]
        if graph is not None and n in graph.names:
            i = graph.index[n]
            p = graph.parent(i)
            if p >= 0:
                reads = (graph.names[p],)
            elif n in parents and graph.pacer_coupling(i) == 0.0:
                reads = ()  # a root without coupling regulates its own speed
        model = _model(a)
        state_kind, cmd_kind = (("odom", "cmd_vel") if model == "unicycle"
                                else ("joint_states", "joint_effort"))
        plans[n] = AgentPlan(
            name=n, index=k, model=model,
            state_topic=topic_name(n, state_kind, namespace),
            command_topic=topic_name(n, cmd_kind, namespace),
            tangential_topic=topic_name(n, "tangential", namespace),
            neighbours=nbrs[n], early=n not in parents, wait_lag=lag,
            readers_of_tangential=len(nbrs[n]), reads=reads)
    if run.zoh or run.sync_rate is not None:
        per_sync = 1 if run.sync_rate is None else round((1.0 / run.sync_rate) / run.dt)
    else:  # pragma: no cover - a launch always samples its controllers
        per_sync = 0
    if graph is None:
        per_sync = 0
    return LaunchPlan(dt=run.dt, control_rate=1.0 / run.dt, n_ticks=run.n_ticks,
                      per_sync=per_sync, per_out=run.per_out, n_out=run.n_out, agents=plans,
                      order=tuple(order), delayed_reads=tuple(delayed), namespace=namespace)
