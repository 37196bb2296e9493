"""Compiled frames of a curve and the path-coordinate jet.

Frame vectors and their lam-derivatives by Gram-Schmidt in truncated Taylor arithmetic
(:func:`frame_gs_jet`), and the jet of the path coordinates ``(eta, xi)`` of a point
(:func:`path_jet`): their values, rates and ``z_dd = A @ y_dd + c``.

Conventions (``docs/conventions.md``): ``lam`` increases along the curve; arc length
``s = p(lam)`` is 0 at ``lam = 0`` and wraps into ``[0, L)``; frames are orthonormal and
positively oriented with ``v1`` the unit tangent; in the plane ``v2 = R(pi/2) v1`` (to the
left of travel), so ``xi1`` is the signed offset, positive to the left.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..kernel_types import call_implicit
from ..scratch import local1, local2, local3
from .arc_length import arc_length
from .derivatives import _dot, derivs


@njit(cache=True)
def frame_gs_jet(D, p, V):
    """Frame vectors and their first two lam-derivatives by Gram-Schmidt in truncated
    Taylor arithmetic.

    D : (K+1, p) derivatives of sigma, K >= p + 1.
    V : (3, p, p) output; V[j, k] is the j-th lam-derivative of frame vector v_{k+1}.
    Returns the smallest Gram-Schmidt residual norm (a Frenet-condition indicator).
    """
    wmin = np.inf
    w = local2(3, p)
    for k in range(p - 1):
        # w = sigma^(k+1) - sum_i <sigma^(k+1), v_i> v_i, as a jet (value, ', '')
        for j in range(3):
            for c in range(p):
                w[j, c] = D[k + 1 + j, c]
        for i in range(k):
            f0 = _dot(D[k + 1], V[0, i])
            f1 = _dot(D[k + 2], V[0, i]) + _dot(D[k + 1], V[1, i])
            f2 = _dot(D[k + 3], V[0, i]) + 2.0 * _dot(D[k + 2], V[1, i]) + _dot(D[k + 1], V[2, i])
            for c in range(p):
                w[0, c] -= f0 * V[0, i, c]
                w[1, c] -= f1 * V[0, i, c] + f0 * V[1, i, c]
                w[2, c] -= f2 * V[0, i, c] + 2.0 * f1 * V[1, i, c] + f0 * V[2, i, c]
        n0 = math.sqrt(_dot(w[0], w[0]))
        if n0 < wmin:
            wmin = n0
        if n0 == 0.0:
            n0 = 1e-300
        n1 = _dot(w[0], w[1]) / n0
        n2 = (_dot(w[1], w[1]) + _dot(w[0], w[2]) - n1 * n1) / n0
        for c in range(p):
            v0 = w[0, c] / n0
            v1 = (w[1, c] - v0 * n1) / n0
            v2 = (w[2, c] - 2.0 * v1 * n1 - v0 * n2) / n0
            V[0, k, c] = v0
            V[1, k, c] = v1
            V[2, k, c] = v2
    last = p - 1
    if p == 2:
        for j in range(3):
            V[j, 1, 0] = -V[j, 0, 1]
            V[j, 1, 1] = V[j, 0, 0]
    elif p == 3:
        # v3 = v1 x v2, differentiated by the product rule
        for j in range(3):
            for c in range(3):
                V[j, 2, c] = 0.0
        for j1 in range(3):
            for j2 in range(3 - j1):
                coef = 2.0 if (j1 == 1 and j2 == 1) else 1.0
                a = V[j1, 0]
                b = V[j2, 1]
                jj = j1 + j2
                V[jj, 2, 0] += coef * (a[1] * b[2] - a[2] * b[1])
                V[jj, 2, 1] += coef * (a[2] * b[0] - a[0] * b[2])
                V[jj, 2, 2] += coef * (a[0] * b[1] - a[1] * b[0])
    else:
        # value: orthogonal complement of v1..v_{p-1}, sign fixed by orientation
        best = -1.0
        cand = local1(p)
        for e in range(p):
            for c in range(p):
                cand[c] = 0.0
            cand[e] = 1.0
            for i in range(last):
                f = V[0, i, e]
                for c in range(p):
                    cand[c] -= f * V[0, i, c]
            nrm = math.sqrt(_dot(cand, cand))
            if nrm > best:
                best = nrm
                for c in range(p):
                    V[0, last, c] = cand[c] / nrm
        F = local2(p, p)
        for i in range(p):
            for c in range(p):
                F[c, i] = V[0, i, c]
        if np.linalg.det(F) < 0.0:
            for c in range(p):
                V[0, last, c] = -V[0, last, c]
        # derivatives from orthonormality: F' = F Omega with Omega skew
        for c in range(p):
            V[1, last, c] = 0.0
            V[2, last, c] = 0.0
        for i in range(last):
            g1 = _dot(V[0, last], V[1, i])
            for c in range(p):
                V[1, last, c] -= g1 * V[0, i, c]
        for i in range(last):
            g1 = _dot(V[0, last], V[1, i])
            g2 = _dot(V[1, last], V[1, i]) + _dot(V[0, last], V[2, i])
            for c in range(p):
                V[2, last, c] -= g2 * V[0, i, c] + g1 * V[1, i, c]
    return wmin


@njit(cache=True)
def frame_jet(C, lam, D, V):
    """Fill D (K+1, p) with sigma's derivatives and V (3, p, p) with the frame jets."""
    derivs(C, lam, D)
    return frame_gs_jet(D, C[2], V)


@njit(cache=True)
def path_jet(C, y, ydot, lam, z, zd, A, c):
    """The path-coordinate jet at (y, ydot) with closest parameter lam.

    Writes z = (eta, xi_1..xi_{p-1}), zd, and A (p, p), c (p,) such that
    z_dd = A @ y_dd + c exactly in the tube (MATH_NOTES.md 1). eta is not wrapped.
    With the lam-derivatives of sigma and of the frame, r = y - sigma and
    m = |sigma'|^2 - <sigma'', r>:

    * lam' = <sigma', y'> / m, lam'' = (<sigma', y''> + <sigma'', y'> lam' - lam' m') / m;
    * eta = p(lam), eta' = |sigma'| lam', eta'' = |sigma'|' lam'^2 + |sigma'| lam'';
    * xi_k = <v_{k+1}, r>, xi_k' = lam' <v', r> + <v, y'>,
      xi_k'' = lam'' <v', r> + lam'^2 (<v'', r> - <v', sigma'>) + 2 lam' <v', y'> + <v, y''>.

    A planar implicit function F replaces xi_1 by F(y) (imp_kind = 1).
    Returns lam'.
    """
    p = C[2]
    D = local2(max(3, p + 1) + 1, p)
    derivs(C, lam, D)
    return path_jet_from(C, D, y, ydot, lam, z, zd, A, c)


@njit(cache=True, inline="always")
def _eta_row(C, lam, D, s11, s12, s1y, s2y, s2r, s3r, z, zd, A, c):
    """The tangential row of the jet from the inner products of sigma's derivatives D
    with r = y - sigma and with y' (``s2r = <sigma'', r>``, ...): fills z[0], zd[0],
    A[0] and c[0]; returns (m, lam', the lam'' term without y'', |sigma'|, |sigma'|')."""
    m = s11 - s2r
    ld = s1y / m
    mdot = 3.0 * s12 * ld - s3r * ld - s2y
    c_lam = (s2y * ld - ld * mdot) / m
    n = math.sqrt(s11)
    n1 = s12 / n
    z[0] = arc_length(C, lam)
    zd[0] = n * ld
    for k in range(D.shape[1]):
        A[0, k] = n * D[1, k] / m
    c[0] = n1 * ld * ld + n * c_lam
    return m, ld, c_lam, n, n1


@njit(cache=True)
def path_jet_from(C, D, y, ydot, lam, z, zd, A, c):
    """:func:`path_jet` from the derivatives ``D`` (K + 1, p) of sigma at lam, K =
    max(3, p + 1) (a caller that needs them too evaluates them once)."""
    p = C[2]
    if p == 2:
        return _planar_path_jet(C, D, y, ydot, lam, z, zd, A, c)
    V = local3(3, p, p)
    frame_gs_jet(D, p, V)
    r = local1(p)
    for k in range(p):
        r[k] = y[k] - D[0, k]
    s1y = _dot(D[1], ydot)
    s2r = _dot(D[2], r)
    s3r = _dot(D[3], r)
    s2y = _dot(D[2], ydot)
    s11 = _dot(D[1], D[1])
    s12 = _dot(D[1], D[2])
    m, ld, c_lam, _, _ = _eta_row(C, lam, D, s11, s12, s1y, s2y, s2r, s3r, z, zd, A, c)
    for k in range(1, p):
        v0 = V[0, k]
        v1 = V[1, k]
        v2 = V[2, k]
        v1r = _dot(v1, r)
        z[k] = _dot(v0, r)
        zd[k] = ld * v1r + _dot(v0, ydot)
        for j in range(p):
            A[k, j] = v0[j] + v1r * D[1, j] / m
        c[k] = v1r * c_lam + ld * ld * (_dot(v2, r) - _dot(v1, D[1])) + 2.0 * ld * _dot(v1, ydot)
    return ld


@njit(cache=True, inline="always")
def _planar_path_jet(C, D, y, ydot, lam, z, zd, A, c):
    """:func:`path_jet_from` for p = 2, in scalars: the same formulas, with the frame's
    Gram-Schmidt jet written out (v1 = sigma' / |sigma'| and its lam-derivatives, v2 =
    R(pi/2) v1), and the offset row skipped when the implicit function replaces it."""
    d1x = D[1, 0]
    d1y = D[1, 1]
    d2x = D[2, 0]
    d2y = D[2, 1]
    rx = y[0] - D[0, 0]
    ry = y[1] - D[0, 1]
    yx = ydot[0]
    yy = ydot[1]
    s1y = d1x * yx + d1y * yy
    s2r = d2x * rx + d2y * ry
    s3r = D[3, 0] * rx + D[3, 1] * ry
    s2y = d2x * yx + d2y * yy
    s11 = d1x * d1x + d1y * d1y
    s12 = d1x * d2x + d1y * d2y
    m, ld, c_lam, n, n1 = _eta_row(C, lam, D, s11, s12, s1y, s2y, s2r, s3r, z, zd, A, c)
    if C[18] == 1:
        f = local1(6)
        call_implicit(C[19], y[0], y[1], f.ctypes)
        z[1] = f[0]
        zd[1] = f[1] * yx + f[2] * yy
        A[1, 0] = f[1]
        A[1, 1] = f[2]
        c[1] = f[3] * yx * yx + 2.0 * f[4] * yx * yy + f[5] * yy * yy
        return ld
    # frame_gs_jet for p = 2: t = sigma'/n and its first two lam-derivatives
    n2 = (d2x * d2x + d2y * d2y + d1x * D[3, 0] + d1y * D[3, 1] - n1 * n1) / n
    t0x = d1x / n
    t0y = d1y / n
    t1x = (d2x - t0x * n1) / n
    t1y = (d2y - t0y * n1) / n
    t2x = (D[3, 0] - 2.0 * t1x * n1 - t0x * n2) / n
    t2y = (D[3, 1] - 2.0 * t1y * n1 - t0y * n2) / n
    # the normal jet: v2 = (-t_y, t_x), differentiated
    v1r = -t1y * rx + t1x * ry
    z[1] = -t0y * rx + t0x * ry
    zd[1] = ld * v1r + (-t0y * yx + t0x * yy)
    A[1, 0] = -t0y + v1r * d1x / m
    A[1, 1] = t0x + v1r * d1y / m
    c[1] = (v1r * c_lam + ld * ld * ((-t2y * rx + t2x * ry) - (-t1y * d1x + t1x * d1y))
            + 2.0 * ld * (-t1y * yx + t1x * yy))
    return ld


@njit(cache=True)
def frames_many(C, lams, out):
    """out (n, 3, p, p) <- frame jets at every lam."""
    p = C[2]
    K = max(3, p + 1)
    D = np.empty((K + 1, p))
    for i in range(lams.shape[0]):
        frame_jet(C, lams[i], D, out[i])
