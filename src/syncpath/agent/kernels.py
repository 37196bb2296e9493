"""Compiled kernels of an agent's own closed loop: its control law, dynamics and events.

An agent is described by its *agent record* ``A = (kind, C, P, extra_joints address,
window, n_z, n_info, n_extra, Q)``: kind 0 unicycle, 1 Euler-Lagrange; C the curve record
(:mod:`syncpath.geometry.curve_record`); P the record of the plant model the controller uses;
Q the record of the plant that is integrated (usually P; another model for model-error
studies); ``window`` the tracking window of the projection (0: global projection). Its
parameter vector ``par`` is laid out as :mod:`.layout` says; these kernels read it only
through the offsets defined there.

The control law :func:`agent_control` takes the tuple; it is compiled once, behind the C
callback :func:`control_callback`. Everything else here (and every loop of the simulator) takes
the agent's *packed* record ``r`` (:mod:`.records`, a float64 array) and calls the law
through that callback, so that no loop links the law's code into its own (see
:mod:`.records` for why).

Per evaluation (:func:`agent_control`)::

    x --(plant output jet)--> y, ydot, a, b
    y --(projection, tracked from the hint)--> lam*, dist
    (y, ydot, lam*) --(path jet)--> z = (eta, xi), z', A, c
    D = A b, drift = A a + c            (+ rows of the extra joints)
    v_par = V_HELD - K_SPEED (eta' - SPEED)
    v_perp = K1 xi + K2 xi'   |  singular chart: u0 = -a x4 l - b theta_tilde
    v_extra = -Kw1 (q_j - ref) - Kw2 q_j'
    u = D^-1 (v - drift)
"""

from __future__ import annotations

import functools

import numpy as np
from numba import carray, cfunc, njit

from ..kernel_types import CONTROL_SIG, as_fptr, as_iptr, call_p4, call_p7
from ..normal_form import euler_lagrange as nf_el
from ..normal_form import unicycle as nf_uni
from ..scratch import local1, local2
from . import records as pk
from .layout import (
    BAND,
    CHART,
    EL_TRANSVERSAL,
    HYSTERESIS,
    K1,
    K2,
    K_SPEED,
    LAM_HINT,
    SING_A,
    SING_B,
    SPEED,
    V_HELD,
)

__all__ = [
    "agent_control",
    "agent_event",
    "agent_on_event",
    "agent_rhs",
    "control",
    "control_callback",
    "par_size",
    "plant_rhs",
    "record_row",
    "solve_into",
    "tangential",
]


@njit(cache=True)
def solve_into(D, r, out):
    """out <- D^-1 r by Gaussian elimination with partial pivoting (small systems)."""
    n = D.shape[0]
    M = local2(n, n)
    b = local1(n)
    for i in range(n):
        b[i] = r[i]
        for j in range(n):
            M[i, j] = D[i, j]
    for k in range(n):
        piv = k
        big = abs(M[k, k])
        for i in range(k + 1, n):
            if abs(M[i, k]) > big:
                big = abs(M[i, k])
                piv = i
        if piv != k:
            for j in range(n):
                M[k, j], M[piv, j] = M[piv, j], M[k, j]
            b[k], b[piv] = b[piv], b[k]
        for i in range(k + 1, n):
            f = M[i, k] / M[k, k]
            for j in range(k, n):
                M[i, j] -= f * M[k, j]
            b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= M[i, j] * out[j]
        out[i] = s / M[i, i]


@njit(cache=True)
def agent_control(A, x, par, u, z, zd, info):
    """Input u and normal-form coordinates of agent A at state x (updates the hint)."""
    C = A[1]
    P = A[2]
    if A[0] == 0:
        D = local2(2, 2)
        drift = local1(2)
        nf_uni.linearize(C, P, x, par[LAM_HINT], A[4], z, zd, D, drift, info)
        par[LAM_HINT] = info[0]
        v_par = par[V_HELD] - par[K_SPEED] * (zd[0] - par[SPEED])
        chart = int(par[CHART])
        if chart == 0:
            v2 = par[K1] * z[1] + par[K2] * zd[1]
        else:
            v2 = -par[SING_A] * x[3] * info[1] - par[SING_B] * info[2]
        nf_uni.feedback(chart, v_par, v2, zd, D, drift, info, u)
    else:
        N = P[0] // 2
        p = P[2]
        ex = carray(as_iptr(A[3]), (A[7],))
        nw = A[7]
        D = local2(N, N)
        drift = local1(N)
        nf_el.linearize(C, P, ex, x, par[LAM_HINT], A[4], z, zd, D, drift, info)
        par[LAM_HINT] = info[0]
        v = local1(N)
        v[0] = par[V_HELD] - par[K_SPEED] * (zd[0] - par[SPEED])
        for k in range(1, p):
            g = EL_TRANSVERSAL + 2 * (k - 1)
            v[k] = par[g] * z[k] + par[g + 1] * zd[k]
        base = EL_TRANSVERSAL + 2 * (p - 1)
        for r in range(nw):
            ref = par[base + 3 * r]
            v[p + r] = -par[base + 3 * r + 1] * (z[p + r] - ref) - par[base + 3 * r + 2] * zd[p + r]
        for i in range(N):
            v[i] -= drift[i]
        solve_into(D, v, u)


@njit(cache=True, inline="always")
def par_size(kind, p, n_extra):
    """Length of the parameter vector of an agent (:mod:`.layout`)."""
    if kind == 0:
        return HYSTERESIS + 1
    return EL_TRANSVERSAL + 2 * (p - 1) + 3 * n_extra


def _control_entry(rp, xp, pp, up, zp, zdp, ip):  # pragma: no cover - called from compiled code
    """The control law on raw pointers: the body of :func:`control_callback`."""
    r = carray(rp, (pk.SIZE,))
    A = pk.unpack(r)
    n_x = np.int64(r[pk.N_X])
    n_z = np.int64(r[pk.N_Z])
    npar = par_size(A[0], A[2][2], A[7])
    agent_control(A, carray(xp, (n_x,)), carray(pp, (npar,)), carray(up, (np.int64(r[pk.N_U]),)),
                  carray(zp, (n_z,)), carray(zdp, (n_z,)), carray(ip, (np.int64(r[pk.N_INFO]),)))


@functools.cache
def control_callback():
    """The control law behind a C callback: its ``address`` goes into every packed record.

    numba compiles a ``cfunc`` when it is made, so the callback is made on first use rather
    than at import: a process that imports the simulator's loops without building an agent
    (:mod:`syncpath.sim.compile_ahead` compiling the engine while the main process compiles
    this law) does not compile it. Loaded from numba's disk cache once compiled.
    """
    return cfunc(CONTROL_SIG, cache=True)(_control_entry)


# --------------------------------------------------------------------------- packed records


@njit(cache=True, inline="always")
def control(r, x, par, u, z, zd, info):
    """Input u and normal-form coordinates at state x of the agent with packed record r
    (updates the projection hint)."""
    call_p7(np.int64(r[pk.CONTROL_CB]), r.ctypes, x.ctypes, par.ctypes, u.ctypes, z.ctypes,
            zd.ctypes, info.ctypes)


@njit(cache=True, inline="always")
def plant_rhs(r, x, u, xdot):
    """State derivative of the plant that the agent integrates (Q), under the input u."""
    call_p4(np.int64(r[pk.DYN_CB]), x.ctypes, u.ctypes, as_fptr(np.int64(r[pk.DYN_PARAMS])),
            xdot.ctypes)


@njit(cache=True, inline="always")
def agent_rhs(r, t, x, par, xdot):
    """Closed-loop state derivative of the agent with packed record r."""
    u = local1(np.int64(r[pk.N_U]))
    z = local1(np.int64(r[pk.N_Z]))
    zd = local1(np.int64(r[pk.N_Z]))
    info = local1(np.int64(r[pk.N_INFO]))
    control(r, x, par, u, z, zd, info)
    plant_rhs(r, x, u, xdot)


@njit(cache=True, inline="always")
def agent_event(r, x, par):
    """Chart-switching guard (<= 0 means switch); 1 for agents without charts."""
    if r[pk.KIND] != 0.0:
        return 1.0
    if par[CHART] == 0.0:
        return abs(x[3]) - par[BAND]
    return par[BAND] * par[HYSTERESIS] - abs(x[3])


@njit(cache=True, inline="always")
def agent_on_event(r, x, par):
    """Switch the unicycle's chart."""
    if r[pk.KIND] == 0.0:
        par[CHART] = 1.0 - par[CHART]


@njit(cache=True)
def tangential(r, x, par):
    """(eta unwrapped, eta_dot) at x (updates the hint)."""
    u = local1(np.int64(r[pk.N_U]))
    z = local1(np.int64(r[pk.N_Z]))
    zd = local1(np.int64(r[pk.N_Z]))
    info = local1(np.int64(r[pk.N_INFO]))
    control(r, x, par, u, z, zd, info)
    return z[0], zd[0]


@njit(cache=True)
def record_row(r, x, par, row):
    """row <- (state, input, z, zd, info, chart) at x (the hint is kept).

    The law writes its outputs straight into their places in the row.
    """
    nx = np.int64(r[pk.N_X])
    nu = np.int64(r[pk.N_U])
    nz = np.int64(r[pk.N_Z])
    ni = np.int64(r[pk.N_INFO])
    for i in range(nx):
        row[i] = x[i]
    k = nx
    u = row[k : k + nu]
    k += nu
    z = row[k : k + nz]
    k += nz
    zd = row[k : k + nz]
    k += nz
    info = row[k : k + ni]
    k += ni
    hint = par[LAM_HINT]
    control(r, x, par, u, z, zd, info)
    par[LAM_HINT] = hint
    row[k] = par[CHART] if r[pk.KIND] == 0.0 else 0.0
