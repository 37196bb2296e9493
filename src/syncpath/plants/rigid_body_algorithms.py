"""Compiled recursive algorithms over a fixed-base kinematic tree, in the world frame.

The passes the rigid-body kernels (:mod:`.rigid_body`) are built from; the tree is read
from its parameter array (:mod:`.rigid_body_layout`).

Algorithms (all quantities in the world frame, spatial vectors as (angular, linear) at the
world origin, so that no coordinate transforms are needed between bodies):

* forward pass: joint frames ``R_k, o_k`` from the parent's and the fixed placement, joint
  axis ``a_k``, motion subspace ``S_k = (a_k, o_k x a_k)`` (revolute) or ``(0, a_k)``
  (prismatic), body velocity ``V_k = V_parent + S_k dq_k`` and velocity-product
  acceleration ``A_k = A_parent + (V_k x S_k) dq_k`` (``qdd = 0``); the body's spatial
  inertia at the origin from its mass ``m``, first moment ``h = m c`` and rotational inertia
  about the origin ``I_O = R I_c R^T + m (|c|^2 1 - c c^T)``;
* recursive Newton-Euler (RNEA) for ``b = C(q, dq) dq + G(q) + D dq``: body forces
  ``f_k = I_k (A_k + a_g) + V_k x* (I_k V_k)`` with the gravity acceleration
  ``a_g = (0, -g)``, summed from the leaves, ``b_k = S_k . F_k``;
* composite rigid-body algorithm (CRBA) for ``M(q)``: composite inertias summed from the
  leaves, ``M_ij = S_j . (I^c_i S_i)`` for ``j`` an ancestor of ``i``;
* end-effector point ``e = o_b + R_b r`` of body ``b``: Jacobian columns ``a_j x (e - o_j)``
  (revolute) or ``a_j`` (prismatic) over the ancestors of ``b``, and
  ``Jdot dq = A_v + A_w x e + w x (v + w x e)`` with ``(w, v) = V_b``, ``(A_w, A_v) = A_b``;
* the Cholesky solve of ``M X = Rhs`` (NaN, never an exception, when ``M`` is not
  positive definite).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .rigid_body_layout import (
    _AXIS,
    _COM,
    _DAMP,
    _INER,
    _MASS,
    _PARENT,
    _POS,
    _QI,
    _ROT,
    _TYPE,
    BLOCK,
    HEADER,
)

# --------------------------------------------------------------------------- forward pass


@njit(cache=True)
def _forward(p, x, N, R, o, S, V, A, m, h, IO):
    """Frames, motion subspaces, velocities, qdd = 0 accelerations, world inertias."""
    tmp = np.empty(36)
    Rq = tmp[0:9].reshape((3, 3))
    E = tmp[9:18].reshape((3, 3))
    Ic = tmp[18:27].reshape((3, 3))
    T = tmp[27:36].reshape((3, 3))
    for k in range(N):
        base = HEADER + k * BLOCK
        par = int(p[base + _PARENT])
        qi = int(p[base + _QI])
        prism = p[base + _TYPE] != 0.0
        th = x[qi]
        dth = x[N + qi]
        # placement frame Rq = R_par Rpl, oq = o_par + R_par ppl
        if par < 0:
            for r in range(3):
                for c in range(3):
                    Rq[r, c] = p[base + _ROT + 3 * r + c]
            oq0 = p[base + _POS]
            oq1 = p[base + _POS + 1]
            oq2 = p[base + _POS + 2]
        else:
            for r in range(3):
                for c in range(3):
                    Rq[r, c] = (R[par, r, 0] * p[base + _ROT + c]
                                + R[par, r, 1] * p[base + _ROT + 3 + c]
                                + R[par, r, 2] * p[base + _ROT + 6 + c])
            px, py, pz = p[base + _POS], p[base + _POS + 1], p[base + _POS + 2]
            oq0 = o[par, 0] + R[par, 0, 0] * px + R[par, 0, 1] * py + R[par, 0, 2] * pz
            oq1 = o[par, 1] + R[par, 1, 0] * px + R[par, 1, 1] * py + R[par, 1, 2] * pz
            oq2 = o[par, 2] + R[par, 2, 0] * px + R[par, 2, 1] * py + R[par, 2, 2] * pz
        b0, b1, b2 = p[base + _AXIS], p[base + _AXIS + 1], p[base + _AXIS + 2]
        a0 = Rq[0, 0] * b0 + Rq[0, 1] * b1 + Rq[0, 2] * b2
        a1 = Rq[1, 0] * b0 + Rq[1, 1] * b1 + Rq[1, 2] * b2
        a2 = Rq[2, 0] * b0 + Rq[2, 1] * b1 + Rq[2, 2] * b2
        if prism:
            for r in range(3):
                for c in range(3):
                    R[k, r, c] = Rq[r, c]
            o[k, 0] = oq0 + a0 * th
            o[k, 1] = oq1 + a1 * th
            o[k, 2] = oq2 + a2 * th
            S[k, 0] = 0.0
            S[k, 1] = 0.0
            S[k, 2] = 0.0
            S[k, 3] = a0
            S[k, 4] = a1
            S[k, 5] = a2
        else:
            # R_k = Rot(a, th) Rq with Rot = cos 1 + sin [a]x + (1 - cos) a a^T (Rodrigues)
            st = math.sin(th)
            ct = math.cos(th)
            vt = 1.0 - ct
            E[0, 0] = ct + vt * a0 * a0
            E[0, 1] = vt * a0 * a1 - st * a2
            E[0, 2] = vt * a0 * a2 + st * a1
            E[1, 0] = vt * a1 * a0 + st * a2
            E[1, 1] = ct + vt * a1 * a1
            E[1, 2] = vt * a1 * a2 - st * a0
            E[2, 0] = vt * a2 * a0 - st * a1
            E[2, 1] = vt * a2 * a1 + st * a0
            E[2, 2] = ct + vt * a2 * a2
            for r in range(3):
                for c in range(3):
                    R[k, r, c] = E[r, 0] * Rq[0, c] + E[r, 1] * Rq[1, c] + E[r, 2] * Rq[2, c]
            o[k, 0] = oq0
            o[k, 1] = oq1
            o[k, 2] = oq2
            S[k, 0] = a0
            S[k, 1] = a1
            S[k, 2] = a2
            S[k, 3] = oq1 * a2 - oq2 * a1
            S[k, 4] = oq2 * a0 - oq0 * a2
            S[k, 5] = oq0 * a1 - oq1 * a0
        # velocity and velocity-product acceleration
        if par < 0:
            for r in range(6):
                V[k, r] = S[k, r] * dth
                A[k, r] = 0.0
        else:
            for r in range(6):
                V[k, r] = V[par, r] + S[k, r] * dth
                A[k, r] = A[par, r]
        w0, w1, w2 = V[k, 0], V[k, 1], V[k, 2]
        v0, v1, v2 = V[k, 3], V[k, 4], V[k, 5]
        s0, s1, s2 = S[k, 0], S[k, 1], S[k, 2]
        t0, t1, t2 = S[k, 3], S[k, 4], S[k, 5]
        # V x S = (w x s, w x t + v x s)
        A[k, 0] += (w1 * s2 - w2 * s1) * dth
        A[k, 1] += (w2 * s0 - w0 * s2) * dth
        A[k, 2] += (w0 * s1 - w1 * s0) * dth
        A[k, 3] += (w1 * t2 - w2 * t1 + v1 * s2 - v2 * s1) * dth
        A[k, 4] += (w2 * t0 - w0 * t2 + v2 * s0 - v0 * s2) * dth
        A[k, 5] += (w0 * t1 - w1 * t0 + v0 * s1 - v1 * s0) * dth
        # world inertia at the origin
        mk = p[base + _MASS]
        m[k] = mk
        r0, r1, r2 = p[base + _COM], p[base + _COM + 1], p[base + _COM + 2]
        c0 = o[k, 0] + R[k, 0, 0] * r0 + R[k, 0, 1] * r1 + R[k, 0, 2] * r2
        c1 = o[k, 1] + R[k, 1, 0] * r0 + R[k, 1, 1] * r1 + R[k, 1, 2] * r2
        c2 = o[k, 2] + R[k, 2, 0] * r0 + R[k, 2, 1] * r1 + R[k, 2, 2] * r2
        h[k, 0] = mk * c0
        h[k, 1] = mk * c1
        h[k, 2] = mk * c2
        Ic[0, 0] = p[base + _INER]
        Ic[0, 1] = p[base + _INER + 1]
        Ic[0, 2] = p[base + _INER + 2]
        Ic[1, 1] = p[base + _INER + 3]
        Ic[1, 2] = p[base + _INER + 4]
        Ic[2, 2] = p[base + _INER + 5]
        Ic[1, 0] = Ic[0, 1]
        Ic[2, 0] = Ic[0, 2]
        Ic[2, 1] = Ic[1, 2]
        # T = Ic R^T, IO = R T + m (|c|^2 1 - c c^T)
        for r in range(3):
            for c in range(3):
                T[r, c] = Ic[r, 0] * R[k, c, 0] + Ic[r, 1] * R[k, c, 1] + Ic[r, 2] * R[k, c, 2]
        cc = c0 * c0 + c1 * c1 + c2 * c2
        for r in range(3):
            cr = c0 if r == 0 else (c1 if r == 1 else c2)
            for c in range(r, 3):
                cl = c0 if c == 0 else (c1 if c == 1 else c2)
                s = R[k, r, 0] * T[0, c] + R[k, r, 1] * T[1, c] + R[k, r, 2] * T[2, c]
                s += mk * ((cc if r == c else 0.0) - cr * cl)
                IO[k, r, c] = s
                IO[k, c, r] = s


@njit(cache=True, inline="always")
def _inertia_times(m, h, IO, k, w0, w1, w2, v0, v1, v2, f):
    """f <- I_k (w, v): (I_O w + h x v, m v - h x w)."""
    h0, h1, h2 = h[k, 0], h[k, 1], h[k, 2]
    f[0] = IO[k, 0, 0] * w0 + IO[k, 0, 1] * w1 + IO[k, 0, 2] * w2 + h1 * v2 - h2 * v1
    f[1] = IO[k, 1, 0] * w0 + IO[k, 1, 1] * w1 + IO[k, 1, 2] * w2 + h2 * v0 - h0 * v2
    f[2] = IO[k, 2, 0] * w0 + IO[k, 2, 1] * w1 + IO[k, 2, 2] * w2 + h0 * v1 - h1 * v0
    f[3] = m[k] * v0 - (h1 * w2 - h2 * w1)
    f[4] = m[k] * v1 - (h2 * w0 - h0 * w2)
    f[5] = m[k] * v2 - (h0 * w1 - h1 * w0)


@njit(cache=True)
def _rnea(p, N, dqv, S, V, A, m, h, IO, gscale, vel, damp, out):
    """out[q index] <- S . F: C dq (if vel) + gscale * G + (D dq if damp)."""
    g0 = -gscale * p[3]
    g1 = -gscale * p[4]
    g2 = -gscale * p[5]
    tmp = np.zeros(6 * N + 12)
    F = tmp[: 6 * N].reshape((N, 6))
    f = tmp[6 * N : 6 * N + 6]
    fv = tmp[6 * N + 6 :]
    for k in range(N):
        if vel:
            a0, a1, a2, a3, a4, a5 = A[k, 0], A[k, 1], A[k, 2], A[k, 3] + g0, A[k, 4] + g1, \
                A[k, 5] + g2
        else:
            a0, a1, a2, a3, a4, a5 = 0.0, 0.0, 0.0, g0, g1, g2
        _inertia_times(m, h, IO, k, a0, a1, a2, a3, a4, a5, f)
        if vel:
            w0, w1, w2, v0, v1, v2 = V[k, 0], V[k, 1], V[k, 2], V[k, 3], V[k, 4], V[k, 5]
            _inertia_times(m, h, IO, k, w0, w1, w2, v0, v1, v2, fv)
            # V x* fv = (w x L + v x P, w x P)
            f[0] += w1 * fv[2] - w2 * fv[1] + v1 * fv[5] - v2 * fv[4]
            f[1] += w2 * fv[0] - w0 * fv[2] + v2 * fv[3] - v0 * fv[5]
            f[2] += w0 * fv[1] - w1 * fv[0] + v0 * fv[4] - v1 * fv[3]
            f[3] += w1 * fv[5] - w2 * fv[4]
            f[4] += w2 * fv[3] - w0 * fv[5]
            f[5] += w0 * fv[4] - w1 * fv[3]
        for r in range(6):
            F[k, r] += f[r]
    for k in range(N - 1, -1, -1):
        base = HEADER + k * BLOCK
        par = int(p[base + _PARENT])
        qi = int(p[base + _QI])
        s = 0.0
        for r in range(6):
            s += S[k, r] * F[k, r]
        if damp:
            s += p[base + _DAMP] * dqv[qi]
        out[qi] = s
        if par >= 0:
            for r in range(6):
                F[par, r] += F[k, r]


@njit(cache=True)
def _crba(p, N, S, m, h, IO, M):
    """M (N, N) by composite inertias (indexed by q index)."""
    tmp = np.empty(13 * N + 6)
    cm = tmp[:N]
    ch = tmp[N : 4 * N].reshape((N, 3))
    cI = tmp[4 * N : 13 * N].reshape((N, 3, 3))
    cm[:] = m
    ch[:, :] = h
    cI[:, :, :] = IO
    for k in range(N - 1, -1, -1):
        par = int(p[HEADER + k * BLOCK + _PARENT])
        if par >= 0:
            cm[par] += cm[k]
            for r in range(3):
                ch[par, r] += ch[k, r]
                for c in range(3):
                    cI[par, r, c] += cI[k, r, c]
    f = tmp[13 * N :]
    for i in range(N):
        base = HEADER + i * BLOCK
        qi = int(p[base + _QI])
        _inertia_times(cm, ch, cI, i, S[i, 0], S[i, 1], S[i, 2], S[i, 3], S[i, 4], S[i, 5], f)
        j = i
        while j >= 0:
            qj = int(p[HEADER + j * BLOCK + _QI])
            s = 0.0
            for r in range(6):
                s += S[j, r] * f[r]
            M[qi, qj] = s
            M[qj, qi] = s
            j = int(p[HEADER + j * BLOCK + _PARENT])


@njit(cache=True)
def _end_effector(p, N, R, o, S, V, A, y, J, Jdq):
    """y (3,), J (3, N) and Jdot dq (3,) of the end-effector point."""
    b = int(p[6])
    for r in range(3):
        y[r] = (o[b, r] + R[b, r, 0] * p[7] + R[b, r, 1] * p[8] + R[b, r, 2] * p[9])
    for r in range(3):
        for c in range(N):
            J[r, c] = 0.0
    j = b
    while j >= 0:
        base = HEADER + j * BLOCK
        qj = int(p[base + _QI])
        # column = (S_v + S_w x e)
        J[0, qj] = S[j, 3] + S[j, 1] * y[2] - S[j, 2] * y[1]
        J[1, qj] = S[j, 4] + S[j, 2] * y[0] - S[j, 0] * y[2]
        J[2, qj] = S[j, 5] + S[j, 0] * y[1] - S[j, 1] * y[0]
        j = int(p[base + _PARENT])
    w0, w1, w2, v0, v1, v2 = V[b, 0], V[b, 1], V[b, 2], V[b, 3], V[b, 4], V[b, 5]
    # point velocity ed = v + w x e
    e0 = v0 + w1 * y[2] - w2 * y[1]
    e1 = v1 + w2 * y[0] - w0 * y[2]
    e2 = v2 + w0 * y[1] - w1 * y[0]
    Jdq[0] = A[b, 3] + A[b, 1] * y[2] - A[b, 2] * y[1] + w1 * e2 - w2 * e1
    Jdq[1] = A[b, 4] + A[b, 2] * y[0] - A[b, 0] * y[2] + w2 * e0 - w0 * e2
    Jdq[2] = A[b, 5] + A[b, 0] * y[1] - A[b, 1] * y[0] + w0 * e1 - w1 * e0


@njit(cache=True)
def _alloc(N):
    """Work arrays of the forward pass, carved from one allocation."""
    w = np.empty(43 * N)
    return (w[: 9 * N].reshape((N, 3, 3)), w[9 * N : 12 * N].reshape((N, 3)),
            w[12 * N : 18 * N].reshape((N, 6)), w[18 * N : 24 * N].reshape((N, 6)),
            w[24 * N : 30 * N].reshape((N, 6)), w[30 * N : 31 * N],
            w[31 * N : 34 * N].reshape((N, 3)), w[34 * N : 43 * N].reshape((N, 3, 3)))


@njit(cache=True)
def _chol_solve(A, Rhs):
    """Solve A X = Rhs in place for SPD A (n, n); A <- its Cholesky factor, Rhs <- X.

    A matrix that is not positive definite (or not finite) gives X = NaN, as the generated
    models' ``chol_solve`` does: these kernels run inside compiled callbacks, which must
    never raise (the integrator rejects a non-finite step and the run stops with a reason).
    """
    n = A.shape[0]
    k = Rhs.shape[1]
    for j in range(n):
        s = A[j, j]
        for l in range(j):
            s -= A[j, l] * A[j, l]
        if not s > 0.0:
            for i in range(n):
                for c in range(k):
                    Rhs[i, c] = math.nan
            return
        d = math.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for l in range(j):
                s -= A[i, l] * A[j, l]
            A[i, j] = s / d
    for c in range(k):
        for i in range(n):
            s = Rhs[i, c]
            for l in range(i):
                s -= A[i, l] * Rhs[l, c]
            Rhs[i, c] = s / A[i, i]
        for i in range(n - 1, -1, -1):
            s = Rhs[i, c]
            for l in range(i + 1, n):
                s -= A[l, i] * Rhs[l, c]
            Rhs[i, c] = s / A[i, i]
