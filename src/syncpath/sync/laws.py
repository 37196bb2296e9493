"""Compiled per-agent synchronization laws: each agent computes only its own input.

:func:`node_input` is the law of one agent: from its own tangential measurement and what it
knows of its neighbours (one message row per agent, :mod:`.tables` ``M_*``; ``fresh``
marks the rows it may use), it returns its tangential input ``v``. The roles:

* root of a leader tree: ``v = -k_p (eta' - c) - k_c sum_e e1_e`` (its position edges with
  full communication whose child is fresh; ``k_p`` is ``pacer_gain``, ``c`` the pacer
  speed). ``e1`` is the edge's error whichever side the root is on (CONTRACT.md), so with
  the root on the ``from`` side a root ahead of its child (``e1 < 0``) speeds up for
  ``k_c > 0``: set ``k_c <= 0`` there for a root that waits;
* follower of a position edge ``eta_to = f(eta_from)`` with errors
  ``e1 = wrap(eta_to - f(s_from))``, ``e2 = eta_to' - f'(s_from) eta_from'`` and
  ``u_e`` of (5.12) or (5.13):
  as ``to``: ``v = u_e + f'' eta_from'^2 + f' v_from``;
  as ``from``: ``v = (v_to - f'' eta_from'^2 - u_e) / f'``;
  with communication ``input`` the error terms are dropped (``u_e = 0``, no curvature
  term), with ``none`` the follower holds its speed (``v = 0``);
* follower of a velocity edge: ``v = v_parent + K (eta' - eta_parent')``;
* leaderless velocity: ``v = sum_e K_e (eta' - eta_j')`` (consensus);
* leaderless phases: with ``phi = g(s)`` (a circle map onto R mod 1), the phase obeys
  ``phi'' = g'' eta'^2 + g' v =: w``; the agent picks
  ``w = -k_p (phi' - omega) + sum_e sigma_e (k1 sin(2 pi e1) / (2 pi) + k2 e2)`` with the
  edge errors ``e1 = wrap_1(phi_to - phi_from - offset)``, ``e2 = phi_to' - phi_from'``,
  ``sigma_e = +1`` as ``to`` and ``-1`` as ``from`` (the rate term only with a common
  rate ``omega``), and ``v = (w - g'' eta'^2) / g'``.

An agent whose needed neighbours are all stale falls back to ``v = -k_p (eta' - c)``, its own
speed regulation at the pacer speed, and reports it. :func:`edge_errors` gives an edge's
``(e1, e2)`` from the true states (what trajectory.csv records).
"""

from __future__ import annotations

import math

from numba import carray, njit

from ..control.sync import error_input, wrap_centered
from ..kernel_types import as_fptr, as_iptr, call_constraint
from ..scratch import local1
from .tables import (
    A_INC_COUNT,
    A_INC_START,
    A_PARENT,
    A_PARENT_EDGE,
    A_PHASE_ADDR,
    A_ROLE,
    A_SIDE,
    AF_LENGTH,
    AF_PACER_COUPLING,
    AF_PACER_GAIN,
    AF_PACER_SPEED,
    AF_PHASE_RATE,
    COMM_FULL,
    COMM_INPUT,
    E_COMM,
    E_CONSTRAINT_ADDR,
    E_FROM,
    E_KIND,
    E_LAW,
    E_TO,
    EF_ALPHA,
    EF_GAIN_FROM,
    EF_GAIN_TO,
    EF_K1,
    EF_K2,
    EF_L_FROM,
    EF_L_TO,
    EF_OFFSET,
    KIND_PHASE,
    KIND_POSITION,
    KIND_VELOCITY,
    M_ETA,
    M_ETA_DOT,
    M_V,
    N_AF,
    N_AI,
    N_EF,
    N_EI,
    ROLE_CONSENSUS,
    ROLE_FOLLOWER,
    ROLE_PHASE,
    ROLE_ROOT,
    SIDE_TO,
)

__all__ = ["edge_errors", "node_input"]

TWO_PI = 2.0 * math.pi


@njit(cache=True, inline="always")
def _tables(G):
    n = G[0]
    m = G[1]
    ai = carray(as_iptr(G[2]), (n, N_AI))
    af = carray(as_fptr(G[3]), (n, N_AF))
    ei = carray(as_iptr(G[4]), (max(m, 1), N_EI))
    ef = carray(as_fptr(G[5]), (max(m, 1), N_EF))
    inc = carray(as_iptr(G[6]), (max(2 * m, 1),))
    return ai, af, ei, ef, inc


@njit(cache=True, inline="always")
def _wrap_arc(eta, L):
    """Arc length eta wrapped into [0, L)."""
    return eta - L * math.floor(eta / L)


@njit(cache=True, inline="always")
def _phase(addr, eta, etad, L, out):
    """out <- (phi, phi', g'') of the phase map at arc length eta, speed etad."""
    f = local1(3)
    call_constraint(addr, _wrap_arc(eta, L), f.ctypes)
    out[0] = f[0]
    out[1] = f[1] * etad
    out[2] = f[2]
    return f[1]


@njit(cache=True, inline="always")
def _position_errors(ei, ef, e, eta_f, etad_f, eta_t, etad_t, f):
    """(e1, e2) of position edge e; f <- (f, f', f'') at s_from."""
    call_constraint(ei[e, E_CONSTRAINT_ADDR], _wrap_arc(eta_f, ef[e, EF_L_FROM]), f.ctypes)
    e1 = wrap_centered(eta_t - f[0], ef[e, EF_L_TO])
    e2 = etad_t - f[1] * etad_f
    return e1, e2


@njit(cache=True)
def node_input(G, i, eta, etad, view, fresh, out):
    """Tangential input of agent i (m/s^2).

    Parameters
    ----------
    G : tuple
        The graph record (:mod:`.tables`).
    i : int
        The agent.
    eta, etad : float
        Its own measurement (m, m/s).
    view : ndarray (n_agents, N_M)
        What it knows of every agent (its own row is not read).
    fresh : ndarray (n_agents,) of int64
        1 where the row may be used (received and not stale).
    out : ndarray (1,)
        out[0] <- 1.0 while a neighbour whose message the law uses is stale, else 0.0. The
        terms of stale neighbours are dropped; a follower whose parent is stale, or an
        agent whose neighbours are all stale, regulates its own speed at pacer_speed.
    """
    ai, af, ei, ef, inc = _tables(G)
    role = ai[i, A_ROLE]
    pg = af[i, AF_PACER_GAIN]
    ps = af[i, AF_PACER_SPEED]
    out[0] = 0.0
    f = local1(3)
    if role == ROLE_ROOT:
        v = -pg * (etad - ps)
        coupling = 0.0
        kc = af[i, AF_PACER_COUPLING]
        start = ai[i, A_INC_START]
        for r in range(ai[i, A_INC_COUNT]):
            e = inc[start + r]
            if ei[e, E_KIND] != KIND_POSITION or ei[e, E_COMM] != COMM_FULL:
                continue
            j = ei[e, E_TO] if ei[e, E_FROM] == i else ei[e, E_FROM]
            if fresh[j] == 0:
                out[0] = 1.0 if kc > 0.0 else 0.0  # its coupling to j is dropped
                continue
            eta_j = view[j, M_ETA]
            etad_j = view[j, M_ETA_DOT]
            if ei[e, E_FROM] == i:
                e1, _ = _position_errors(ei, ef, e, eta, etad, eta_j, etad_j, f)
            else:
                e1, _ = _position_errors(ei, ef, e, eta_j, etad_j, eta, etad, f)
            coupling += kc * e1
        return v - coupling
    if role == ROLE_FOLLOWER:
        p = ai[i, A_PARENT]
        e = ai[i, A_PARENT_EDGE]
        if fresh[p] == 0:
            out[0] = 1.0
            return -pg * (etad - ps)
        eta_p = view[p, M_ETA]
        etad_p = view[p, M_ETA_DOT]
        v_p = view[p, M_V]
        kind = ei[e, E_KIND]
        if kind == KIND_VELOCITY:
            k = ef[e, EF_GAIN_TO] if ai[i, A_SIDE] == SIDE_TO else ef[e, EF_GAIN_FROM]
            return v_p + k * (etad - etad_p)
        comm = ei[e, E_COMM]
        if ai[i, A_SIDE] == SIDE_TO:
            e1, e2 = _position_errors(ei, ef, e, eta_p, etad_p, eta, etad, f)
            etad_from = etad_p
        else:
            e1, e2 = _position_errors(ei, ef, e, eta, etad, eta_p, etad_p, f)
            etad_from = etad
        if comm == COMM_FULL:
            ue = error_input(ei[e, E_LAW], ef[e, EF_K1], ef[e, EF_K2], ef[e, EF_ALPHA], e1, e2,
                             ef[e, EF_L_TO])
            curv = f[2] * etad_from * etad_from
        else:
            # without the partner's tangential state the error is not observed: the
            # constraint is only maintained (Prop. 5.3.6 (i), (ii))
            ue = 0.0
            curv = 0.0
        if ai[i, A_SIDE] == SIDE_TO:
            if comm != COMM_FULL and comm != COMM_INPUT:
                return 0.0
            return ue + curv + f[1] * v_p
        return (v_p - curv - ue) / f[1]
    if role == ROLE_CONSENSUS:
        v = 0.0
        used = 0
        start = ai[i, A_INC_START]
        for r in range(ai[i, A_INC_COUNT]):
            e = inc[start + r]
            if ei[e, E_FROM] == i:
                j = ei[e, E_TO]
                k = ef[e, EF_GAIN_FROM]
            else:
                j = ei[e, E_FROM]
                k = ef[e, EF_GAIN_TO]
            if fresh[j] == 0:
                out[0] = 1.0  # j's term is dropped
                continue
            used += 1
            v += k * (etad - view[j, M_ETA_DOT])
        if used == 0:
            out[0] = 1.0
            return -pg * (etad - ps)
        return v
    if role == ROLE_PHASE:
        me = local1(3)
        other = local1(3)
        g1 = _phase(ai[i, A_PHASE_ADDR], eta, etad, af[i, AF_LENGTH], me)
        omega = af[i, AF_PHASE_RATE]
        w = 0.0
        if not math.isnan(omega):
            w = -pg * (me[1] - omega)
        used = 0
        start = ai[i, A_INC_START]
        for r in range(ai[i, A_INC_COUNT]):
            e = inc[start + r]
            to_side = ei[e, E_TO] == i
            j = ei[e, E_FROM] if to_side else ei[e, E_TO]
            if fresh[j] == 0:
                out[0] = 1.0  # j's term is dropped
                continue
            used += 1
            _phase(ai[j, A_PHASE_ADDR], view[j, M_ETA], view[j, M_ETA_DOT], af[j, AF_LENGTH],
                   other)
            if to_side:
                e1 = wrap_centered(me[0] - other[0] - ef[e, EF_OFFSET], 1.0)
                e2 = me[1] - other[1]
                w += ef[e, EF_K1] * math.sin(TWO_PI * e1) / TWO_PI + ef[e, EF_K2] * e2
            else:
                e1 = wrap_centered(other[0] - me[0] - ef[e, EF_OFFSET], 1.0)
                e2 = other[1] - me[1]
                w -= ef[e, EF_K1] * math.sin(TWO_PI * e1) / TWO_PI + ef[e, EF_K2] * e2
        if used == 0:
            out[0] = 1.0
            return -pg * (etad - ps)
        return (w - me[2] * etad * etad) / g1
    # a free agent: not driven by the graph
    return 0.0


@njit(cache=True)
def edge_errors(G, e, meas, vs, err):
    """err <- (e1, e2) of edge e from the agents' true measurements.

    ``meas`` (n_agents, 2) holds (eta unwrapped, eta') and ``vs`` (n_agents,) the held
    tangential inputs. Position: ``e1`` wrapped into (-L_to/2, L_to/2] (m), ``e2`` (m/s);
    velocity: ``e1 = eta_from' - eta_to'``, ``e2 = v_from - v_to``; phases: ``e1`` in
    cycles wrapped into (-1/2, 1/2], ``e2`` in cycles/s.
    """
    ai, af, ei, ef, _ = _tables(G)
    a = ei[e, E_FROM]
    b = ei[e, E_TO]
    kind = ei[e, E_KIND]
    if kind == KIND_POSITION:
        f = local1(3)
        e1, e2 = _position_errors(ei, ef, e, meas[a, 0], meas[a, 1], meas[b, 0], meas[b, 1], f)
        err[0] = e1
        err[1] = e2
    elif kind == KIND_VELOCITY:
        err[0] = meas[a, 1] - meas[b, 1]
        err[1] = vs[a] - vs[b]
    elif kind == KIND_PHASE:
        pa = local1(3)
        pb = local1(3)
        _phase(ai[a, A_PHASE_ADDR], meas[a, 0], meas[a, 1], af[a, AF_LENGTH], pa)
        _phase(ai[b, A_PHASE_ADDR], meas[b, 0], meas[b, 1], af[b, AF_LENGTH], pb)
        err[0] = wrap_centered(pb[0] - pa[0] - ef[e, EF_OFFSET], 1.0)
        err[1] = pb[1] - pa[1]
