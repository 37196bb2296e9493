"""Compiled loops of a run: a lone agent, a team under sampled laws, a continuous team.

Time advances in *ticks* of the fastest sampling period (the laws' rate, the control rate),
or of the output period when nothing is sampled. At a tick the loops may sample the
synchronization laws (and hold each agent's input), sample the agents' own inputs
(zero-order hold, ``zoh``), and record a row. Without any sampling an agent or a
continuously coupled team is integrated in one sweep with its outputs interpolated
(``*_dense``), or, in the stepped mode, from output instant to output instant
(``*_ticks``, the behaviour of syncpath 0.1).

Every loop covers a range of ticks ``[k0, k1)``, or a dense sweep pauses after a number
of steps, so that the driver can run a long simulation in chunks (to check the wall-clock
budget, to stop on a failure and keep what was computed) without changing the result: the
integrator's step size ``h`` carries over from chunk to chunk. A failure is reported in the
status entry of the stats array.
"""

from __future__ import annotations

import numpy as np
from numba import carray, njit

from ..agent import layout
from ..agent import records as pk
from ..agent.kernels import agent_event, agent_on_event, control, record_row, tangential
from ..kernel_types import as_fptr, as_iptr
from ..scratch import local1, local2
from ..sync import tables as tb
from ..sync.laws import node_input
from ..sync.network import complete, deliver, send, view_of
from . import status as st
from .integrate import ACCEPTED, CHUNK_END, PAUSE, REJECTED, STATUS, integrate
from .recording import record_system, record_team
from .systems import HELD, SOLO, agent_of, member

#: Steps of one chunk of a dense sweep (the driver checks the wall clock and SIGINT between
#: chunks).
CHUNK_STEPS = 20_000
#: A dense sweep's first pause, after this many steps; the pauses then double the steps
#: taken (16, 32, 64, ... steps in all) up to chunks of :data:`CHUNK_STEPS`. The early,
#: short chunks let the driver hand the first output rows to other threads while it
#: integrates further (:class:`.rows.RowPipeline`). The pauses depend on the step count
#: alone, so that a run alone and in a batch pause at the same steps.
FIRST_PAUSE = 16

__all__ = [
    "BATCH_DENSE",
    "CHUNK_STEPS",
    "CONTINUOUS_DENSE",
    "CONTINUOUS_TICKS",
    "FIRST_PAUSE",
    "SAMPLED_TICKS",
    "SOLO_DENSE",
    "SOLO_TICKS",
    "advance",
    "batch_dense",
    "continuous_dense",
    "continuous_ticks",
    "engine",
    "next_pause",
    "sampled_ticks",
    "solo_dense",
    "solo_ticks",
    "tube_failure",
]



@njit(cache=True, inline="always")
def _step_to(S, t0, t1, x, par, rtol, atol, h, stats):
    """Integrate without recording (no output instants); returns the next step size."""
    h, _, _ = integrate(S, t0, t1, x, par, rtol, atol, h, stats, local1(0), local2(0, 1),
                        local2(0, 1), np.int64(0))
    return h


@njit(cache=True, inline="always")
def advance(S, Sh, t0, t1, x, par, paru, zoh, rtol, atol, h, stats):
    """Advance one agent over a tick: closed loop (S), or its plant under the input
    sampled now and held (Sh). Returns the next step size."""
    if not zoh:
        return _step_to(S, t0, t1, x, par, rtol, atol, h, stats)
    r = agent_of(S)
    if agent_event(r, x, par) <= 0.0:
        agent_on_event(r, x, par)
        stats[2] += 1
    u = local1(paru.shape[0])
    z = local1(np.int64(r[pk.N_Z]))
    zd = local1(np.int64(r[pk.N_Z]))
    info = local1(np.int64(r[pk.N_INFO]))
    control(r, x, par, u, z, zd, info)
    for i in range(u.shape[0]):
        paru[i] = u[i]
    return _step_to(Sh, t0, t1, x, paru, rtol, atol, h, stats)


@njit(cache=True)
def first_out_of_tube(rec, r0, r1, dist_cols, tubes):
    """First row in [r0, r1) where an agent's distance to its curve is not below its tube
    radius (or is NaN), or -1."""
    for r in range(r0, r1):
        for a in range(dist_cols.shape[0]):
            if not (rec[r, dist_cols[a]] < tubes[a]):
                return r
    return -1


def tube_failure(rec: np.ndarray, row: int, dist_cols: np.ndarray, tubes: np.ndarray,
                 names: list[str]) -> tuple[int, str]:
    """(status, agents) of output row ``row``, found by :func:`first_out_of_tube`: an
    agent's distance is at or beyond its tube (``LEFT_TUBE``), or not a number although
    the state was finite (the law's coordinates broke down: ``NON_FINITE``)."""
    d = rec[row, dist_cols]
    nan = [names[j] for j in range(len(names)) if np.isnan(d[j])]
    if nan:
        return st.NON_FINITE, ", ".join(nan)
    return st.LEFT_TUBE, ", ".join(names[j] for j in range(len(names)) if not d[j] < tubes[j])


# --------------------------------------------------------------------------- a lone agent


@njit(cache=True, inline="always")
def next_pause(done):
    """The step count at which a dense sweep that has taken ``done`` steps pauses next
    (:data:`FIRST_PAUSE`)."""
    return done + min(CHUNK_STEPS, max(FIRST_PAUSE, done))


@njit(cache=True, inline="always")
def _chunk_spent(stats):
    """Whether a tick loop has taken the steps of its chunk (it then ends at this tick, so
    that the driver checks the wall clock and SIGINT even when one second of simulated
    time takes millions of steps)."""
    return stats[ACCEPTED] + stats[REJECTED] >= stats[CHUNK_END]


@njit(cache=True, inline="always")
def solo_ticks(S, Sh, x, par, paru, dt, per_out, zoh, rtol, atol, h, stats, rec, cols, k0, k1):
    """One agent over ticks [k0, k1), recording every per_out ticks (row 0 at k0 = 0).

    Returns (tick reached, next step size); a failure stops at the tick it happened in.
    """
    if k0 == 0:
        record_row(agent_of(S), x, par, rec[0, cols[0]:])
    for k in range(k0, k1):
        t0 = k * dt
        h = advance(S, Sh, t0, t0 + dt, x, par, paru, zoh, rtol, atol, h, stats)
        if stats[STATUS] != st.OK:
            return k, h
        if (k + 1) % per_out == 0:
            record_row(agent_of(S), x, par, rec[(k + 1) // per_out, cols[0]:])
        if _chunk_spent(stats):
            return k + 1, h
    return k1, h


@njit(cache=True, inline="always")
def solo_dense(S, x, par, t, t_end, rtol, atol, h, stats, tout, xout, pout, rec, cols, j,
               rows):
    """One agent from t towards t_end in one sweep, outputs interpolated (row 0 recorded
    when j = 0; ``xout``, ``pout`` are work arrays, a row per output). The rows after row
    0 are recorded here when ``rows`` is true, else left to the caller (the states and
    parameter vectors are in ``xout``, ``pout``: :mod:`.rows` records them on all cores).
    Returns (time reached, next step size, next output index)."""
    if j == 0:
        record_row(agent_of(S), x, par, rec[0, cols[0]:])
        j = 1
    j0 = j
    h, j, t = integrate(S, t, t_end, x, par, rtol, atol, h, stats, tout, xout, pout, j)
    if rows:
        for r in range(j0, j):
            record_row(agent_of(S), xout[r], pout[r], rec[r, cols[0]:])
    return t, h, j


@njit(cache=True)
def batch_dense(members, n, G, goff, xs, pars, off, t_end, rtol, atol, hs, stats, tout, xout,
                pout, rec, starts, ts, js, rows):
    """One chunk (up to the pause :func:`next_pause` sets) of the dense sweep of every
    unfinished agent of a batch of independent agents.

    Each agent goes through :func:`solo_dense` exactly as it would alone, so that its rows
    equal those of its own run. ``members`` is the address of the agents' packed-record
    addresses (n,); their states and parameter vectors lie one after the other in ``xs``,
    ``pars`` at the offsets ``off`` (states, then parameters: n + 1 each); ``hs`` (n,),
    ``stats`` (n, N_STATS), ``ts`` (n,: time reached) and ``js`` (n,: next output index)
    are per agent, all zero and fresh at the start; agent a records its rows into ``rec``
    from column ``starts[a]``. ``xout``, ``pout`` are work arrays (a row per output) of the
    agents' common state and parameter sizes; ``G`` and ``goff`` are the records of no
    graph. An agent is finished when it reached ``t_end`` after its first row (``js[a] >
    0``) or its status entry is not OK (a failure, or a stop the driver set).
    """
    addrs = carray(as_iptr(members), (n,))
    # views without a reference count (the caller keeps the arrays alive): a slice of the
    # arrays themselves, one per output row, would update their counts atomically
    xout = carray(as_fptr(xout.ctypes.data), xout.shape)
    pout = carray(as_fptr(pout.ctypes.data), pout.shape)
    rec = carray(as_fptr(rec.ctypes.data), rec.shape)
    for a in range(n):
        if (js[a] > 0 and ts[a] >= t_end) or stats[a, STATUS] != st.OK:
            continue
        stats[a, PAUSE] = next_pause(stats[a, ACCEPTED] + stats[a, REJECTED])
        # np.int64: the record's type must be that of solo_record's (one compilation)
        S = (np.int64(SOLO), addrs[a], goff, np.int64(1), G, goff)
        t, h, j = solo_dense(S, xs[off[a] : off[a + 1]], pars[off[n + 1 + a] : off[n + 2 + a]],
                             ts[a], t_end, rtol, atol, hs[a], stats[a], tout, xout, pout, rec,
                             starts[a : a + 1], js[a], rows)
        ts[a] = t
        hs[a] = h
        js[a] = j


# --------------------------------------------------------------------------- a sampled team


@njit(cache=True)
def _sample(team, n, G, xs, pars, off, view, fresh, fall, ages, NET, acc, t, k):
    """Sample every member's law at tick k.

    Every member measures and sends its message (its state first: its input follows once
    chosen, so that a parent's input reaches its children of the same instant); then the
    laws run in the graph's order, each on what its agent has received (at once, or
    through the network ``NET``), and each input is held until the next sample.
    """
    for a in range(n):
        e, ed = tangential(member(team, a), xs[off[a] : off[a + 1]],
                           pars[off[n + 1 + a] : off[n + 2 + a]])
        view[a, tb.M_SEQ] = k
        view[a, tb.M_STAMP] = t
        view[a, tb.M_ETA] = e
        view[a, tb.M_ETA_DOT] = ed
        view[a, tb.M_V] = np.nan
        if NET[0] != 0:
            send(NET, a, view[a], t)
    src = as_iptr(G[7])
    out = np.zeros(1)
    if NET[0] == 0:  # ideal: every message at once
        for r in range(G[8]):
            a = src[r]
            v = node_input(G, a, view[a, tb.M_ETA], view[a, tb.M_ETA_DOT], view, fresh, out)
            view[a, tb.M_V] = v
            fall[a] = out[0]
            pars[off[n + 1 + a] + layout.V_HELD] = v
        return
    seen = np.zeros((n, tb.N_M))
    mine = np.zeros(n, dtype=np.int64)
    for r in range(G[8]):
        a = src[r]
        deliver(NET, a, t)
        for b in range(n):
            mine[b] = 0
        ages[a] = view_of(NET, a, t, seen, mine)
        v = node_input(G, a, view[a, tb.M_ETA], view[a, tb.M_ETA_DOT], seen, mine, out)
        view[a, tb.M_V] = v
        fall[a] = out[0]
        acc[a] += out[0] * NET[10]
        pars[off[n + 1 + a] + layout.V_HELD] = v
        complete(NET, a, np.float64(k), v)


@njit(cache=True, inline="always")
def sampled_ticks(team, n, G, goff, xs, pars, parus, off, uoff, dt, per_sync, per_out, zoh,
                  rtol, atol, hs, stats, rec, cols, view, fresh, fall, ages, NET, acc, n_ticks,
                  k0, k1):
    """A team whose laws are sampled every per_sync ticks and held, over ticks [k0, k1).

    ``xs``, ``pars``, ``parus`` hold the members' states, parameter vectors and held
    inputs one after the other at the offsets ``off`` (states, then parameters: n + 1
    each) and ``uoff``; ``hs`` (n,) and ``stats`` (n, N_STATS) are per member; ``NET`` is
    the network record (or the record of ideal communication), ``acc`` (n,) accumulates each
    member's time in fallback (s), ``ages`` holds each one's oldest message age. A tick
    samples (every per_sync ticks), records (every per_out ticks), then integrates to the
    next tick; at the last tick (``n_ticks``) the laws are sampled and the row recorded,
    nothing integrated. Returns the next tick to run (k1, or n_ticks + 1 at the end, or
    the failing tick).
    """
    for k in range(k0, k1):
        if k % per_sync == 0 or k == n_ticks:
            _sample(team, n, G, xs, pars, off, view, fresh, fall, ages, NET, acc, k * dt, k)
        if k % per_out == 0:
            record_team(team, n, G, xs, pars, off, rec[k // per_out], cols, ages, fall)
        if k == n_ticks:
            return k + 1
        t0 = k * dt
        addrs = carray(as_iptr(team), (n,))
        for a in range(n):
            # np.int64: literal ints would give these records a type of their own (and the
            # integrator a second compilation)
            S = (np.int64(SOLO), addrs[a], team, np.int64(1), G, goff)
            Sh = (np.int64(HELD), addrs[a], team, np.int64(1), G, goff)
            hs[a] = advance(S, Sh, t0, t0 + dt, xs[off[a] : off[a + 1]],
                            pars[off[n + 1 + a] : off[n + 2 + a]], parus[uoff[a] : uoff[a + 1]],
                            zoh, rtol, atol, hs[a], stats[a])
            if stats[a, STATUS] != st.OK:
                return k
        for a in range(n):
            if _chunk_spent(stats[a]):
                return k + 1
    return k1


# --------------------------------------------------------------------------- a continuous team


@njit(cache=True)
def _offsets(S):
    n = S[3]
    off = np.empty(2 * (n + 1), dtype=np.int64)
    src = as_iptr(S[5])
    for i in range(2 * (n + 1)):
        off[i] = src[i]
    return off


@njit(cache=True)
def _output(S, x, par, off, row, cols):
    """At an output instant between steps: evaluate the laws (updating the projection
    hints, as the integration from here on starts from them) and record the row."""
    n = S[3]
    G = S[4]
    view = np.zeros((n, tb.N_M))
    fresh = np.ones(n, dtype=np.int64)
    for a in range(n):
        e, ed = tangential(member(S[2], a), x[off[a] : off[a + 1]],
                           par[off[n + 1 + a] : off[n + 2 + a]])
        view[a, tb.M_ETA] = e
        view[a, tb.M_ETA_DOT] = ed
    src = as_iptr(G[7])
    out = np.zeros(1)
    for r in range(G[8]):
        a = src[r]
        v = node_input(G, a, view[a, tb.M_ETA], view[a, tb.M_ETA_DOT], view, fresh, out)
        view[a, tb.M_V] = v
        par[off[n + 1 + a] + layout.V_HELD] = v
    zeros = np.zeros(n)
    record_team(S[2], n, G, x, par, off, row, cols, zeros, zeros)


@njit(cache=True, inline="always")
def continuous_ticks(S, x, par, dt, per_out, rtol, atol, h, stats, rec, cols, k0, k1):
    """A continuously coupled team (system mode 1), stepped from output instant to output
    instant, over ticks [k0, k1). Returns (tick reached, next step size)."""
    off = _offsets(S)
    if k0 == 0:
        _output(S, x, par, off, rec[0], cols)
    for k in range(k0, k1):
        h = _step_to(S, k * dt, (k + 1) * dt, x, par, rtol, atol, h, stats)
        if stats[STATUS] != st.OK:
            return k, h
        if (k + 1) % per_out == 0:
            _output(S, x, par, off, rec[(k + 1) // per_out], cols)
        if _chunk_spent(stats):
            return k + 1, h
    return k1, h


@njit(cache=True, inline="always")
def continuous_dense(S, x, par, t, t_end, rtol, atol, h, stats, tout, xout, pout, rec, cols, j):
    """A continuously coupled team in one sweep, outputs interpolated (``xout``, ``pout``
    work arrays). Returns (time reached, next step size, next output index)."""
    if j == 0:
        _output(S, x, par, _offsets(S), rec[0], cols)
        j = 1
    j0 = j
    h, j, t = integrate(S, t, t_end, x, par, rtol, atol, h, stats, tout, xout, pout, j)
    for r in range(j0, j):
        record_system(S, xout[r], pout[r], rec[r], cols)
    return t, h, j


# --------------------------------------------------------------------------- the entry point

SOLO_TICKS = 0
SOLO_DENSE = 1
SAMPLED_TICKS = 2
CONTINUOUS_TICKS = 3
CONTINUOUS_DENSE = 4
BATCH_DENSE = 5


@njit(cache=True, nogil=True)
def engine(kind, S, Sh, team, n, G, goff, x, par, paru, off, uoff, dt, per_sync, per_out, zoh,
           rtol, atol, h, hs, stats, t, t_end, tout, xout, pout, rec, cols, view, fresh, fall,
           ages, NET, acc, n_ticks, k0, k1, j):
    """Run one chunk of one of the loops above (``kind``: SOLO_TICKS, ...).

    The one compiled entry point of the loops: numba optimizes the code of every function a
    compiled function calls again with it, so each entry point costs a compilation of the
    whole closed loop; one entry point keeps the first run's compile time down. Arguments a
    loop does not use are ignored (``stats`` is (members, N_STATS); a lone agent or a
    continuous team uses row 0). Returns ``(tick, t, h, j)``: the tick reached (tick
    loops), the time reached (dense sweeps), the next step size, the next output index.

    ``BATCH_DENSE`` runs a chunk of each of ``n`` independent agents (:func:`batch_dense`):
    ``team`` is then the address of their packed-record addresses, ``off`` their offsets,
    ``hs`` and ``stats`` theirs, ``cols`` the first column of each one's rows, and each
    one's time reached and next output index go to ``ages`` and ``fresh``. A lone agent's
    dense sweep (``SOLO_DENSE``) is a batch of one: the same branch, so that the dense
    sweep's loop is compiled once; it leaves the rows after row 0 to the caller
    (:mod:`.rows`), where a batch records its rows itself.

    The engine releases the GIL, so that other threads (the row pass of a lone agent's
    sweep) run while it integrates. Everything it calls is compiled code or a C callback.
    """
    if kind == SOLO_TICKS:
        tick, h = solo_ticks(S, Sh, x, par, paru, dt, per_out, zoh, rtol, atol, h, stats[0],
                             rec, cols, k0, k1)
        return tick, t, h, j
    if kind == SAMPLED_TICKS:
        tick = sampled_ticks(team, n, G, goff, x, par, paru, off, uoff, dt, per_sync, per_out,
                             zoh, rtol, atol, hs, stats, rec, cols, view, fresh, fall, ages,
                             NET, acc, n_ticks, k0, k1)
        return tick, t, h, j
    if kind == CONTINUOUS_TICKS:
        tick, h = continuous_ticks(S, x, par, dt, per_out, rtol, atol, h, stats[0], rec, cols,
                                   k0, k1)
        return tick, t, h, j
    if kind == BATCH_DENSE or kind == SOLO_DENSE:
        batch_dense(team, n, G, goff, x, par, off, t_end, rtol, atol, hs, stats, tout, xout,
                    pout, rec, cols, ages, fresh, kind == BATCH_DENSE)
        return k0, t, h, j
    t, h, j = continuous_dense(S, x, par, t, t_end, rtol, atol, h, stats[0], tout, xout, pout,
                               rec, cols, j)
    return k0, t, h, j
