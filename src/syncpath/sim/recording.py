"""Compiled recording of output rows: agents' blocks, edges' errors, per-agent extras.

A run writes one row per output instant into one float64 array. ``cols`` (int64) says
where each part starts: ``cols[k]`` the block of agent k (state, input, z, z', info, chart:
:func:`~syncpath.agent.kernels.record_row`), ``cols[n]`` the edges' ``(e1, e2)`` pairs,
``cols[n + 1]`` the agents' extras ``(v, msg_age, fallback)`` (tangential input (m/s^2),
age of the newest message used (s), 1 while falling back), ``cols[n + 2]`` the row width.
For a lone agent (system mode 0) only ``cols[0]`` is read.
"""

from __future__ import annotations

import numpy as np
from numba import carray, njit

from ..agent import layout
from ..agent import records as pk
from ..agent.kernels import record_row, tangential
from ..kernel_types import as_iptr
from ..scratch import local1, local2
from ..sync import tables as tb
from ..sync.laws import edge_errors, node_input
from .systems import SOLO, TEAM, agent_of, member

__all__ = ["EXTRAS", "record_system", "record_team"]

#: Per-agent extra columns after the edges: v, msg_age, fallback.
EXTRAS = 3


@njit(cache=True)
def record_team(team, n, G, xs, pars, off, row, cols, ages, fallbacks):
    """Write a team's row: agents' blocks, edge errors from the true states, extras.

    ``team`` is the address of the members' packed-record addresses; ``xs`` and ``pars``
    the agents' states and parameter vectors one after the other;
    ``off`` (int64, 2 (n + 1)) their offsets (state offsets, then parameter offsets).
    ``ages`` and ``fallbacks`` (n,) are the per-agent extras. The hints are kept.
    """
    meas = local2(n, 2)
    vs = local1(n)
    for k in range(n):
        x = xs[off[k] : off[k + 1]]
        p = pars[off[n + 1 + k] : off[n + 2 + k]]
        r = member(team, k)
        record_row(r, x, p, row[cols[k] :])
        # (eta, eta') as the row holds them: after the state and the inputs
        z0 = cols[k] + np.int64(r[pk.N_X]) + np.int64(r[pk.N_U])
        meas[k, 0] = row[z0]
        meas[k, 1] = row[z0 + np.int64(r[pk.N_Z])]
        vs[k] = p[layout.V_HELD]
    err = local1(2)
    for e in range(G[1]):
        edge_errors(G, e, meas, vs, err)
        row[cols[n] + 2 * e] = err[0]
        row[cols[n] + 2 * e + 1] = err[1]
    base = cols[n + 1]
    for k in range(n):
        row[base + 3 * k] = vs[k]
        row[base + 3 * k + 1] = ages[k]
        row[base + 3 * k + 2] = fallbacks[k]


@njit(cache=True)
def record_system(S, x, par, row, cols):
    """Write the row of system S at state x (used inside integrator steps)."""
    if S[0] == SOLO:
        record_row(agent_of(S), x, par, row[cols[0] :])
    elif S[0] == TEAM:
        n = S[3]
        off = carray(as_iptr(S[5]), (2 * (n + 1),))
        # the laws at x (they are part of the state's derivative, not of the state)
        view = np.zeros((n, tb.N_M))
        fresh = np.ones(n, dtype=np.int64)
        hints = np.empty(n)
        for k in range(n):
            p = par[off[n + 1 + k] : off[n + 2 + k]]
            hints[k] = p[layout.LAM_HINT]
            e, ed = tangential(member(S[2], k), x[off[k] : off[k + 1]], p)
            view[k, tb.M_ETA] = e
            view[k, tb.M_ETA_DOT] = ed
        order = carray(as_iptr(S[4][7]), (S[4][8],))
        out = np.zeros(1)
        for r in range(S[4][8]):
            k = order[r]
            p = par[off[n + 1 + k] : off[n + 2 + k]]
            v = node_input(S[4], k, view[k, tb.M_ETA], view[k, tb.M_ETA_DOT], view, fresh, out)
            view[k, tb.M_V] = v
            p[layout.V_HELD] = v
        for k in range(n):
            par[off[n + 1 + k] + layout.LAM_HINT] = hints[k]
        zeros = np.zeros(n)
        record_team(S[2], n, S[4], x, par, off, row, cols, zeros, zeros)
