"""What one integrator call advances: system records and their compiled right-hand sides.

A *system record* ``S = (mode, agent, team, n, G, offsets)`` is a tuple of integers (and
the graph record ``G``, also integers) that says what :func:`.integrate.integrate`
advances:

* mode 0 (:data:`SOLO`): one agent's closed loop; ``agent`` is the address of its packed
  record (:mod:`syncpath.agent.records`), ``x`` its state, ``par`` its parameter vector;
* mode 1 (:data:`TEAM`): ``n`` agents coupled by the graph ``G`` with continuous
  (unsampled) laws; ``team`` is the address of an int64 array of the agents' packed-record
  addresses, ``x`` and ``par`` are the agents' states and parameter vectors one after the
  other, at the offsets of the int64 array at address ``offsets`` (``2 (n + 1)`` entries:
  state offsets, then parameter offsets);
* mode 2 (:data:`HELD`): one agent's plant under a held input (``par`` is the input).

Every record has the same numba type, whatever the mode and the team's size, so the
integrator and the loops are compiled once for all systems. The caller keeps the arrays
the addresses point to alive.
"""

from __future__ import annotations

import numpy as np
from numba import carray, njit

from ..agent import layout
from ..agent import records as pk
from ..agent.kernels import agent_event, agent_on_event, agent_rhs, plant_rhs, tangential
from ..kernel_types import address, as_fptr, as_iptr
from ..scratch import local1, local2
from ..sync import tables as tb
from ..sync.laws import node_input

__all__ = ["HELD", "NO_GRAPH", "SOLO", "TEAM", "agent_of", "held_record", "member",
           "solo_record", "team_record"]

SOLO = 0
TEAM = 1
HELD = 2

_NO_OFFSETS = np.zeros(2, dtype=np.int64)
_NO_GRAPH_I = np.zeros(max(tb.N_AI, tb.N_EI), dtype=np.int64)
_NO_GRAPH_F = np.zeros(max(tb.N_AF, tb.N_EF))
#: The graph record of "no graph" (never read: modes 0 and 2 do not use it).
NO_GRAPH = (1, 0, address(_NO_GRAPH_I), address(_NO_GRAPH_F), address(_NO_GRAPH_I),
            address(_NO_GRAPH_F), address(_NO_GRAPH_I), address(_NO_GRAPH_I), 0)


def solo_record(packed: np.ndarray) -> tuple:
    """System record advancing one agent's closed loop (``packed`` kept alive by the
    caller)."""
    return (SOLO, address(packed), address(_NO_OFFSETS), 1, NO_GRAPH, address(_NO_OFFSETS))


def held_record(packed: np.ndarray) -> tuple:
    """System record advancing one agent's plant under a held input."""
    return (HELD, address(packed), address(_NO_OFFSETS), 1, NO_GRAPH, address(_NO_OFFSETS))


def team_record(team: np.ndarray, G: tuple, offsets: np.ndarray) -> tuple:
    """System record of a team coupled continuously by graph G; ``team`` (int64) holds the
    members' packed-record addresses, ``offsets`` the state then parameter offsets (n + 1
    each); the caller keeps both alive."""
    return (TEAM, int(team[0]), address(team), int(team.shape[0]), G, address(offsets))


@njit(cache=True, inline="always")
def member(team_addr, k):
    """The packed record of team member k."""
    return carray(as_fptr(carray(as_iptr(team_addr), (k + 1,))[k]), (pk.SIZE,))


@njit(cache=True, inline="always")
def agent_of(S):
    """The packed record of a solo or held system's agent."""
    return carray(as_fptr(S[1]), (pk.SIZE,))


@njit(cache=True)
def _team_inputs(S, x, par):
    """Measure every agent, then evaluate each law in the graph's order; writes the
    inputs into the agents' held tangential input."""
    n = S[3]
    G = S[4]
    off = carray(as_iptr(S[5]), (2 * (n + 1),))
    view = local2(n, tb.N_M)
    view[:] = 0.0
    fresh = np.ones(n, dtype=np.int64)
    for k in range(n):
        e, ed = tangential(member(S[2], k), x[off[k] : off[k + 1]],
                           par[off[n + 1 + k] : off[n + 2 + k]])
        view[k, tb.M_ETA] = e
        view[k, tb.M_ETA_DOT] = ed
    order = carray(as_iptr(G[7]), (G[8],))
    out = local1(1)
    out[0] = 0.0
    for r in range(G[8]):
        k = order[r]
        v = node_input(G, k, view[k, tb.M_ETA], view[k, tb.M_ETA_DOT], view, fresh, out)
        view[k, tb.M_V] = v
        par[off[n + 1 + k] + layout.V_HELD] = v


@njit(cache=True)
def system_rhs(S, t, x, par, xdot):
    """State derivative of system S."""
    mode = S[0]
    if mode == SOLO:
        agent_rhs(agent_of(S), t, x, par, xdot)
    elif mode == HELD:
        plant_rhs(agent_of(S), x, par, xdot)
    else:
        n = S[3]
        off = carray(as_iptr(S[5]), (2 * (n + 1),))
        _team_inputs(S, x, par)
        for k in range(n):
            agent_rhs(member(S[2], k), t, x[off[k] : off[k + 1]],
                      par[off[n + 1 + k] : off[n + 2 + k]], xdot[off[k] : off[k + 1]])


@njit(cache=True)
def system_event(S, x, par):
    """Smallest chart-switching guard of the system (<= 0: a switch is due)."""
    mode = S[0]
    if mode == SOLO:
        return agent_event(agent_of(S), x, par)
    if mode == HELD:
        return 1.0
    n = S[3]
    off = carray(as_iptr(S[5]), (2 * (n + 1),))
    g = agent_event(member(S[2], 0), x[off[0] : off[1]], par[off[n + 1] : off[n + 2]])
    for k in range(1, n):
        g = min(g, agent_event(member(S[2], k), x[off[k] : off[k + 1]],
                               par[off[n + 1 + k] : off[n + 2 + k]]))
    return g


@njit(cache=True)
def system_on_event(S, x, par):
    """Switch the charts whose guard is due."""
    mode = S[0]
    if mode == SOLO:
        agent_on_event(agent_of(S), x, par)
    elif mode == TEAM:
        n = S[3]
        off = carray(as_iptr(S[5]), (2 * (n + 1),))
        for k in range(n):
            xs = x[off[k] : off[k + 1]]
            ps = par[off[n + 1 + k] : off[n + 2 + k]]
            r = member(S[2], k)
            if agent_event(r, xs, ps) <= 0.0:
                agent_on_event(r, xs, ps)
