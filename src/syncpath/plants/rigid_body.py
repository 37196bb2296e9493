"""Compiled rigid-body kernels for fixed-base kinematic trees (URDF arms).

One set of numba kernels (``cache=True``) serves every robot: the tree is data, a flat
float64 array ``params`` laid out as :mod:`.rigid_body_layout` says, passed as the plant's
``params_array``. The kernels follow the calling convention of
:mod:`syncpath.plants.euler_lagrange` and the cfuncs have the signatures of
:mod:`syncpath.kernel_types`, so an arm read from a URDF plugs into the Euler-Lagrange
normal form like the symbolic models do.

The kernels (configuration and output jets, dynamics, all terms, energy, C callbacks)
combine the passes of :mod:`.rigid_body_algorithms` (forward pass, RNEA, CRBA, the
end-effector point, the Cholesky solve) and add

* the Coriolis matrix in the Christoffel form by polarization of the quadratic form
  ``c(v) = C(q, v) v`` (RNEA without gravity): ``C[:, j] = (c(dq + s e_j) - c(dq - s e_j)) /
  (4 s)``, exact for a quadratic form; ``dM/dt = C + C^T``.
"""

from __future__ import annotations

import numpy as np
from numba import carray, cfunc, njit

from ..kernel_types import PLANT_CFGJET_SIG, PLANT_DYN_SIG, PLANT_OUTJET_SIG
from .rigid_body_algorithms import _alloc, _chol_solve, _crba, _end_effector, _forward, _rnea
from .rigid_body_layout import _PARENT, _QI, _TYPE, BLOCK, HEADER

__all__ = [
    "config_jet",
    "dynamics",
    "energy",
    "fill_mdot",
    "fill_terms",
    "output",
    "output_jet",
    "position_jacobian",
]


# --------------------------------------------------------------------------- kernels


@njit(cache=True)
def config_jet(x, p, aq, bq):
    """qdd = aq + bq @ tau with aq = -M^-1 (C dq + G + D dq), bq = M^-1 (B = I)."""
    N = int(p[1])
    R, o, S, V, A, m, h, IO = _alloc(N)
    _forward(p, x, N, R, o, S, V, A, m, h, IO)
    w = np.zeros(N * N + N + N * (N + 1))
    M = w[: N * N].reshape((N, N))
    _crba(p, N, S, m, h, IO, M)
    bias = w[N * N : N * N + N]
    _rnea(p, N, x[N:], S, V, A, m, h, IO, 1.0, True, True, bias)
    Rhs = w[N * N + N :].reshape((N, N + 1))
    for i in range(N):
        Rhs[i, 0] = -bias[i]
        Rhs[i, i + 1] = 1.0
    _chol_solve(M, Rhs)
    for i in range(N):
        aq[i] = Rhs[i, 0]
        for j in range(N):
            bq[i, j] = Rhs[i, j + 1]


@njit(cache=True)
def output_jet(x, p, y, ydot, a, b):
    """y = e(q), ydot = J dq, yddot = a + b @ tau."""
    N = int(p[1])
    R, o, S, V, A, m, h, IO = _alloc(N)
    _forward(p, x, N, R, o, S, V, A, m, h, IO)
    w = np.empty(N * N + N + 3 * N + 3 + 4 * N)
    M = w[: N * N].reshape((N, N))
    _crba(p, N, S, m, h, IO, M)
    bias = w[N * N : N * N + N]
    _rnea(p, N, x[N:], S, V, A, m, h, IO, 1.0, True, True, bias)
    J = w[N * N + N : N * N + 4 * N].reshape((3, N))
    Jdq = w[N * N + 4 * N : N * N + 4 * N + 3]
    _end_effector(p, N, R, o, S, V, A, y, J, Jdq)
    # solve M X = [-bias, J^T]: then a = J X0 + Jdq, b = J M^-1 = X1^T (M symmetric)
    Rhs = w[N * N + 4 * N + 3 :].reshape((N, 4))
    for i in range(N):
        Rhs[i, 0] = -bias[i]
        for r in range(3):
            Rhs[i, r + 1] = J[r, i]
    _chol_solve(M, Rhs)
    for r in range(3):
        s = Jdq[r]
        sd = 0.0
        for i in range(N):
            s += J[r, i] * Rhs[i, 0]
            sd += J[r, i] * x[N + i]
            b[r, i] = Rhs[i, r + 1]
        a[r] = s
        ydot[r] = sd


@njit(cache=True)
def dynamics(x, u, p, xdot):
    """xdot = (dq, M^-1 (u - C dq - G - D dq))."""
    N = int(p[1])
    R, o, S, V, A, m, h, IO = _alloc(N)
    _forward(p, x, N, R, o, S, V, A, m, h, IO)
    M = np.empty((N, N))
    _crba(p, N, S, m, h, IO, M)
    bias = np.empty(N)
    _rnea(p, N, x[N:], S, V, A, m, h, IO, 1.0, True, True, bias)
    Rhs = np.empty((N, 1))
    for i in range(N):
        Rhs[i, 0] = u[i] - bias[i]
    _chol_solve(M, Rhs)
    for i in range(N):
        xdot[i] = x[N + i]
        xdot[N + i] = Rhs[i, 0]


@njit(cache=True)
def output(x, p, y):
    """y = e(q), the end-effector position (m)."""
    N = int(p[1])
    R, o, S, V, A, m, h, IO = _alloc(N)
    _forward(p, x, N, R, o, S, V, A, m, h, IO)
    J = np.empty((3, N))
    Jdq = np.empty(3)
    _end_effector(p, N, R, o, S, V, A, y, J, Jdq)


@njit(cache=True)
def _coriolis(p, x, N, out):
    """C(q, dq) (N, N), Christoffel form, by polarization of RNEA's quadratic form."""
    s = 1.0
    for i in range(N):
        s = max(s, abs(x[N + i]))
    R, o, S, V, A, m, h, IO = _alloc(N)
    xp = x.copy()
    cp = np.empty(N)
    cn = np.empty(N)
    for j in range(N):
        for sign in (1.0, -1.0):
            for i in range(N):
                xp[N + i] = x[N + i]
            xp[N + j] += sign * s
            _forward(p, xp, N, R, o, S, V, A, m, h, IO)
            _rnea(p, N, xp[N:], S, V, A, m, h, IO, 0.0, True, False, cp if sign > 0 else cn)
        for i in range(N):
            out[i, j] = (cp[i] - cn[i]) / (4.0 * s)


@njit(cache=True)
def fill_terms(x, p, M, C, G, B, h_out, J, Jd):
    """All terms at x = (q, dq): M, C (Christoffel), G, B = I, e(q), J, Jdot.

    The viscous damping ``D dq`` is not part of ``C``; see :func:`config_jet`.
    """
    N = int(p[1])
    R, o, S, V, A, m, h, IO = _alloc(N)
    _forward(p, x, N, R, o, S, V, A, m, h, IO)
    _crba(p, N, S, m, h, IO, M)
    _rnea(p, N, x[N:], S, V, A, m, h, IO, 1.0, False, False, G)
    Jdq = np.empty(3)
    _end_effector(p, N, R, o, S, V, A, h_out, J, Jdq)
    for i in range(N):
        for j in range(N):
            B[i, j] = 1.0 if i == j else 0.0
    # Jdot columns: revolute d/dt (a_j x (e - o_j)) = (w_j x a_j) x (e - o_j)
    #   + a_j x (ed - od_j); prismatic d/dt a_j = w_j x a_j
    b = int(p[6])
    w0, w1, w2 = V[b, 0], V[b, 1], V[b, 2]
    ed = np.empty(3)
    ed[0] = V[b, 3] + w1 * h_out[2] - w2 * h_out[1]
    ed[1] = V[b, 4] + w2 * h_out[0] - w0 * h_out[2]
    ed[2] = V[b, 5] + w0 * h_out[1] - w1 * h_out[0]
    for r in range(3):
        for c in range(N):
            Jd[r, c] = 0.0
    j = b
    while j >= 0:
        base = HEADER + j * BLOCK
        qj = int(p[base + _QI])
        wj0, wj1, wj2 = V[j, 0], V[j, 1], V[j, 2]
        if p[base + _TYPE] != 0.0:
            a0, a1, a2 = S[j, 3], S[j, 4], S[j, 5]
            Jd[0, qj] = wj1 * a2 - wj2 * a1
            Jd[1, qj] = wj2 * a0 - wj0 * a2
            Jd[2, qj] = wj0 * a1 - wj1 * a0
        else:
            a0, a1, a2 = S[j, 0], S[j, 1], S[j, 2]
            ad0 = wj1 * a2 - wj2 * a1
            ad1 = wj2 * a0 - wj0 * a2
            ad2 = wj0 * a1 - wj1 * a0
            r0 = h_out[0] - o[j, 0]
            r1 = h_out[1] - o[j, 1]
            r2 = h_out[2] - o[j, 2]
            # velocity of o_j as a point of body j
            od0 = V[j, 3] + wj1 * o[j, 2] - wj2 * o[j, 1]
            od1 = V[j, 4] + wj2 * o[j, 0] - wj0 * o[j, 2]
            od2 = V[j, 5] + wj0 * o[j, 1] - wj1 * o[j, 0]
            d0 = ed[0] - od0
            d1 = ed[1] - od1
            d2 = ed[2] - od2
            Jd[0, qj] = ad1 * r2 - ad2 * r1 + a1 * d2 - a2 * d1
            Jd[1, qj] = ad2 * r0 - ad0 * r2 + a2 * d0 - a0 * d2
            Jd[2, qj] = ad0 * r1 - ad1 * r0 + a0 * d1 - a1 * d0
        j = int(p[base + _PARENT])
    _coriolis(p, x, N, C)


@njit(cache=True)
def fill_mdot(x, p, Md):
    """dM/dt = C + C^T (N, N) at x = (q, dq)."""
    N = int(p[1])
    C = np.empty((N, N))
    _coriolis(p, x, N, C)
    for i in range(N):
        for j in range(N):
            Md[i, j] = C[i, j] + C[j, i]


@njit(cache=True)
def energy(x, p, e):
    """e <- (T, V): kinetic 1/2 dq^T M dq and potential -sum m_k g . c_k (J)."""
    N = int(p[1])
    R, o, S, V, A, m, h, IO = _alloc(N)
    _forward(p, x, N, R, o, S, V, A, m, h, IO)
    M = np.empty((N, N))
    _crba(p, N, S, m, h, IO, M)
    T = 0.0
    for i in range(N):
        for j in range(N):
            T += 0.5 * x[N + i] * M[i, j] * x[N + j]
    Vp = 0.0
    for k in range(N):
        Vp -= h[k, 0] * p[3] + h[k, 1] * p[4] + h[k, 2] * p[5]
    e[0] = T
    e[1] = Vp


# --------------------------------------------------------------------------- C callbacks


@njit(cache=True, inline="always")
def _sizes(pp):
    head = carray(pp, (HEADER,))
    return int(head[1]), int(head[2])


@cfunc(PLANT_OUTJET_SIG, cache=True)
def output_jet_cb(xp, pp, yp, ydp, ap, bp):
    N, n = _sizes(pp)
    output_jet(carray(xp, (2 * N,)), carray(pp, (n,)), carray(yp, (3,)), carray(ydp, (3,)),
               carray(ap, (3,)), carray(bp, (3, N)))


@cfunc(PLANT_CFGJET_SIG, cache=True)
def config_jet_cb(xp, pp, ap, bp):
    N, n = _sizes(pp)
    config_jet(carray(xp, (2 * N,)), carray(pp, (n,)), carray(ap, (N,)), carray(bp, (N, N)))


@cfunc(PLANT_DYN_SIG, cache=True)
def dynamics_cb(xp, up, pp, xdp):
    N, n = _sizes(pp)
    dynamics(carray(xp, (2 * N,)), carray(up, (N,)), carray(pp, (n,)), carray(xdp, (2 * N,)))


@njit(cache=True)
def position_jacobian(x, p, y, J):
    """y <- end-effector position (3,), J <- its Jacobian (3, N) at q = x[:N]."""
    N = int(p[1])
    R, o, S, V, A, m, h, IO = _alloc(N)
    _forward(p, x, N, R, o, S, V, A, m, h, IO)
    Jdq = np.empty(3)
    _end_effector(p, N, R, o, S, V, A, y, J, Jdq)
