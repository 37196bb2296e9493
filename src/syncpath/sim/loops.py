"""Compiled sampling loops: one agent, or a pair coupled by a sampled synchronization law.

Both loops advance time in ticks of the fastest sampling period; at each tick they may
sample the synchronization law (and hold its outputs in the agents' ``v_held``), sample
the agents' own inputs (zero-order hold), and record the outputs.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..control.sync import evaluate_law
from .integrate import integrate
from .kernels import agent_control, agent_event, agent_on_event, record_row, tangential


@njit(cache=True)
def advance(S, Sh, t0, t1, x, par, paru, zoh, rtol, atol, h, stats):
    """Advance one agent over a tick: closed loop (S), or its plant under the input
    sampled now and held (Sh)."""
    if not zoh:
        return integrate(S, t0, t1, x, par, rtol, atol, h, stats)
    A = S[1]
    if agent_event(A, x, par) <= 0.0:
        agent_on_event(A, x, par)
        stats[2] += 1
    u = np.empty(paru.shape[0])
    z = np.empty(A[5])
    zd = np.empty(A[5])
    info = np.empty(A[6])
    agent_control(A, x, par, u, z, zd, info)
    for i in range(u.shape[0]):
        paru[i] = u[i]
    return integrate(Sh, t0, t1, x, paru, rtol, atol, h, stats)


@njit(cache=True)
def single_loop(S, Sh, x, par, paru, n_ticks, dt, per_out, zoh, rtol, atol, rec, stats):
    """One agent alone; rec[j] <- row at t = j per_out dt."""
    h = 0.0
    A = S[1]
    record_row(A, x, par, rec[0])
    for k in range(n_ticks):
        t0 = k * dt
        h = advance(S, Sh, t0, t0 + dt, x, par, paru, zoh, rtol, atol, h, stats)
        if (k + 1) % per_out == 0:
            record_row(A, x, par, rec[(k + 1) // per_out])


@njit(cache=True)
def pair_loop(
    S1,
    S1h,
    S2,
    S2h,
    L,
    x1,
    par1,
    paru1,
    x2,
    par2,
    paru2,
    n_ticks,
    dt,
    per_sync,
    per_out,
    zoh,
    rtol,
    atol,
    rec1,
    rec2,
    rec_err,
    stats1,
    stats2,
):
    """Two agents coupled by the law L sampled every per_sync ticks and held."""
    A1 = S1[1]
    A2 = S2[1]
    h1 = 0.0
    h2 = 0.0
    v = np.zeros(2)
    err = np.zeros(2)
    for k in range(n_ticks + 1):
        if k % per_sync == 0 or k == n_ticks:
            e1, ed1 = tangential(A1, x1, par1)
            e2, ed2 = tangential(A2, x2, par2)
            evaluate_law(L, e1, ed1, e2, ed2, v, err)
            par1[0] = v[0]
            par2[0] = v[1]
        if k % per_out == 0:
            j = k // per_out
            record_row(A1, x1, par1, rec1[j])
            record_row(A2, x2, par2, rec2[j])
            rec_err[j] = err[0]
        if k == n_ticks:
            break
        t0 = k * dt
        h1 = advance(S1, S1h, t0, t0 + dt, x1, par1, paru1, zoh, rtol, atol, h1, stats1)
        h2 = advance(S2, S2h, t0, t0 + dt, x2, par2, paru2, zoh, rtol, atol, h2, stats2)
