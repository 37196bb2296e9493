"""Compiled closed-loop kernels: agents, coupled systems, recording, sampled loops.

An agent enters as its *agent record*
``A = (kind, C, P, extra_joints address, window, n_z, n_info, n_extra, Q)`` (kind 0
unicycle, 1 Euler-Lagrange; C the curve record, P the record of the plant model the
controller uses, Q the record of the plant that is integrated, usually P) and its parameter
vector ``par`` (layouts in
:mod:`.agents`). A *system record* ``S = (mode, A1, A2, L, n1, m1, m2)`` says what one
integrator call advances: mode 0 one agent's closed loop, 1 the pair A1, A2 coupled by a
continuous synchronization law L (joint state and parameters concatenated), 2 A1's plant
under a held input (``par`` is the input then).
"""

from __future__ import annotations

import numpy as np
from numba import carray, njit

from ..control.sync import evaluate_law
from ..kernel_types import as_fptr, as_iptr, call_p4
from ..normal_form import euler_lagrange as nf_el
from ..normal_form import unicycle as nf_uni

# unicycle par layout: v_held, k_speed, speed, lam_hint, chart, K1, K2, a, b, delta, hysteresis
# Euler-Lagrange par layout: v_held, k_speed, speed, lam_hint, (K1, K2) per channel,
#   (setpoint, Kw1, Kw2) per extra joint


@njit(cache=True)
def solve_into(D, r, out):
    """out <- D^-1 r by Gaussian elimination with partial pivoting (small systems)."""
    n = D.shape[0]
    M = D.copy()
    b = r.copy()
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
        D = np.empty((2, 2))
        drift = np.empty(2)
        nf_uni.linearize(C, P, x, par[3], A[4], z, zd, D, drift, info)
        par[3] = info[0]
        v_par = par[0] - par[1] * (zd[0] - par[2])
        chart = int(par[4])
        if chart == 0:
            v2 = par[5] * z[1] + par[6] * zd[1]
        else:
            v2 = -par[7] * x[3] * info[1] - par[8] * info[2]
        nf_uni.feedback(chart, v_par, v2, zd, D, drift, info, u)
    else:
        N = P[0] // 2
        p = P[2]
        ex = carray(as_iptr(A[3]), (A[7],))
        nw = A[7]
        D = np.empty((N, N))
        drift = np.empty(N)
        nf_el.linearize(C, P, ex, x, par[3], A[4], z, zd, D, drift, info)
        par[3] = info[0]
        v = np.empty(N)
        v[0] = par[0] - par[1] * (zd[0] - par[2])
        for k in range(1, p):
            v[k] = par[4 + 2 * (k - 1)] * z[k] + par[5 + 2 * (k - 1)] * zd[k]
        base = 4 + 2 * (p - 1)
        for r in range(nw):
            ref = par[base + 3 * r]
            v[p + r] = -par[base + 3 * r + 1] * (z[p + r] - ref) - par[base + 3 * r + 2] * zd[p + r]
        for i in range(N):
            v[i] -= drift[i]
        solve_into(D, v, u)


@njit(cache=True, inline="always")
def agent_rhs(A, t, x, par, xdot):
    """Closed-loop state derivative of agent A."""
    P = A[2]
    u = np.empty(P[1])
    z = np.empty(A[5])
    zd = np.empty(A[5])
    info = np.empty(A[6])
    agent_control(A, x, par, u, z, zd, info)
    Q = A[8]  # the plant that moves (its model may differ from the controller's, P)
    call_p4(Q[7], x.ctypes, u.ctypes, as_fptr(Q[3]), xdot.ctypes)


@njit(cache=True, inline="always")
def agent_event(A, x, par):
    """Chart-switching guard (<= 0 means switch); 1 for agents without charts."""
    if A[0] != 0:
        return 1.0
    if par[4] == 0.0:
        return abs(x[3]) - par[9]
    return par[9] * par[10] - abs(x[3])


@njit(cache=True, inline="always")
def agent_on_event(A, x, par):
    if A[0] == 0:
        par[4] = 1.0 - par[4]


@njit(cache=True)
def tangential(A, x, par):
    """(eta unwrapped, eta_dot) of agent A at x."""
    P = A[2]
    u = np.empty(P[1])
    z = np.empty(A[5])
    zd = np.empty(A[5])
    info = np.empty(A[6])
    agent_control(A, x, par, u, z, zd, info)
    return z[0], zd[0]


@njit(cache=True)
def record_row(A, x, par, row):
    """row <- (state, input, z, zd, info, chart) of agent A at x (the hint is kept)."""
    P = A[2]
    nx = P[0]
    nu = P[1]
    nz = A[5]
    ni = A[6]
    u = np.empty(nu)
    z = np.empty(nz)
    zd = np.empty(nz)
    info = np.empty(ni)
    hint = par[3]
    agent_control(A, x, par, u, z, zd, info)
    par[3] = hint
    k = 0
    for i in range(nx):
        row[k] = x[i]
        k += 1
    for i in range(nu):
        row[k] = u[i]
        k += 1
    for i in range(nz):
        row[k] = z[i]
        k += 1
    for i in range(nz):
        row[k] = zd[i]
        k += 1
    for i in range(ni):
        row[k] = info[i]
        k += 1
    row[k] = par[4] if A[0] == 0 else 0.0


# --------------------------------------------------------------------------- systems


@njit(cache=True, inline="always")
def system_rhs(S, t, x, par, xdot):
    mode = S[0]
    if mode == 0:
        agent_rhs(S[1], t, x, par, xdot)
    elif mode == 2:
        Q = S[1][8]
        call_p4(Q[7], x.ctypes, par.ctypes, as_fptr(Q[3]), xdot.ctypes)
    else:
        n1 = S[4]
        m1 = S[5]
        m2 = S[6]
        x1 = x[:n1]
        x2 = x[n1:]
        p1 = par[:m1]
        p2 = par[m1 : m1 + m2]
        e1, ed1 = tangential(S[1], x1, p1)
        e2, ed2 = tangential(S[2], x2, p2)
        v = np.empty(2)
        err = np.empty(2)
        evaluate_law(S[3], e1, ed1, e2, ed2, v, err)
        p1[0] = v[0]
        p2[0] = v[1]
        agent_rhs(S[1], t, x1, p1, xdot[:n1])
        agent_rhs(S[2], t, x2, p2, xdot[n1:])


@njit(cache=True, inline="always")
def system_event(S, x, par):
    mode = S[0]
    if mode == 0:
        return agent_event(S[1], x, par)
    if mode == 2:
        return 1.0
    n1 = S[4]
    m1 = S[5]
    m2 = S[6]
    return min(agent_event(S[1], x[:n1], par[:m1]), agent_event(S[2], x[n1:], par[m1 : m1 + m2]))


@njit(cache=True, inline="always")
def system_on_event(S, x, par):
    mode = S[0]
    if mode == 0:
        agent_on_event(S[1], x, par)
    elif mode == 1:
        n1 = S[4]
        m1 = S[5]
        m2 = S[6]
        if agent_event(S[1], x[:n1], par[:m1]) <= 0.0:
            agent_on_event(S[1], x[:n1], par[:m1])
        if agent_event(S[2], x[n1:], par[m1 : m1 + m2]) <= 0.0:
            agent_on_event(S[2], x[n1:], par[m1 : m1 + m2])
