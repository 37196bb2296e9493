"""Compiled kernels shared by every curve: arc length, projection, frames, path jet.

Every curve supplies one compiled function, ``derivs(lam, out)``, that writes
``sigma(lam), sigma'(lam), ..., sigma^(k)(lam)`` into the rows ``0..k`` of ``out``
(``k = out.shape[0] - 1``). :func:`build_kernels` closes the generic algorithms below
over that function and compiles them once per curve. Tables (coarse samples for the
global projection, the arc-length table) are passed as arguments, so they are not frozen
into the compiled code.

Conventions (see ``docs/conventions.md``): ``lam`` is the curve's own parameter with
period ``P``; arc length ``s = p(lam)`` is measured from ``lam = 0`` in the direction of
increasing ``lam`` and wrapped into ``[0, L)``; frames are orthonormal and positively
oriented, with ``v1`` the unit tangent; in the plane ``v2 = R(pi/2) v1`` (to the left of
the direction of travel).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
from numba import njit

# Gauss-Legendre nodes/weights on [0, 1] used by the arc-length table.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
GL_X = 0.5 * (_GL_X + 1.0)
GL_W = 0.5 * _GL_W

NEWTON_MAXITER = 60


@njit(cache=True)
def _wrap(lam, period):
    w = lam - period * math.floor(lam / period)
    if w >= period:  # rounding at the top of the interval
        w -= period
    return w


@njit(cache=True)
def _dot(a, b):
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * b[i]
    return s


@njit(cache=True)
def hermite5(h, t, p0, d0, dd0, p1, d1, dd1):
    """Quintic Hermite interpolant on [0, h] at local coordinate t, with first derivative."""
    u = t / h
    u2 = u * u
    u3 = u2 * u
    u4 = u3 * u
    u5 = u4 * u
    h00 = 1 - 10 * u3 + 15 * u4 - 6 * u5
    h10 = u - 6 * u3 + 8 * u4 - 3 * u5
    h20 = 0.5 * (u2 - 3 * u3 + 3 * u4 - u5)
    h01 = 10 * u3 - 15 * u4 + 6 * u5
    h11 = -4 * u3 + 7 * u4 - 3 * u5
    h21 = 0.5 * (u3 - 2 * u4 + u5)
    return (h00 * p0 + h10 * h * d0 + h20 * h * h * dd0
            + h01 * p1 + h11 * h * d1 + h21 * h * h * dd1)


@njit(cache=True)
def arc_length_eval(lam, period, length, cum, spd, dspd):
    """Arc length p(lam) from the quintic Hermite table (any real lam, unwrapped).

    ``cum[j]``, ``spd[j]``, ``dspd[j]`` are p, p' = |sigma'| and p'' at lam_j = j h,
    j = 0..M (``cum[M] = length``).
    """
    m = cum.shape[0] - 1
    h = period / m
    turns = math.floor(lam / period)
    w = lam - turns * period
    j = int(w / h)
    if j >= m:
        j = m - 1
    t = w - j * h
    s = hermite5(h, t, cum[j], spd[j], dspd[j], cum[j + 1], spd[j + 1], dspd[j + 1])
    return turns * length + s


@njit(cache=True)
def _frame_gs_jet(D, p, V):
    """Frame jets by Gram-Schmidt in truncated Taylor arithmetic.

    D : (K+1, p) derivatives of sigma, K >= p + 1.
    V : (3, p, p) output; V[j, k] is the j-th lam-derivative of frame vector v_{k+1}.
    Returns the smallest Gram-Schmidt residual norm (a Frenet-condition indicator).
    """
    wmin = np.inf
    w = np.empty((3, p))
    for k in range(p - 1):
        # w = sigma^(k+1) - sum_i <sigma^(k+1), v_i> v_i, as a jet (value, ', '').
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
    # The last vector completes a positively oriented orthonormal frame.
    last = p - 1
    if p == 2:
        for j in range(3):
            V[j, 1, 0] = -V[j, 0, 1]
            V[j, 1, 1] = V[j, 0, 0]
    elif p == 3:
        for j in range(3):
            for c in range(3):
                V[j, 2, c] = 0.0
        for j1 in range(3):
            for j2 in range(3 - j1):
                coef = 1.0
                if j1 + j2 == 2 and j1 == 1:
                    coef = 2.0
                a = V[j1, 0]
                b = V[j2, 1]
                jj = j1 + j2
                V[jj, 2, 0] += coef * (a[1] * b[2] - a[2] * b[1])
                V[jj, 2, 1] += coef * (a[2] * b[0] - a[0] * b[2])
                V[jj, 2, 2] += coef * (a[0] * b[1] - a[1] * b[0])
    else:
        # value: orthogonal complement of v1..v_{p-1}, sign fixed by orientation
        best = -1.0
        for e in range(p):
            cand = np.zeros(p)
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
        F = np.empty((p, p))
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


def build_kernels(derivs, p: int, kmax: int, ellipse: tuple[float, float, float, float] | None = None):
    """Compile the generic geometric algorithms for one curve.

    Parameters
    ----------
    derivs : numba dispatcher
        ``derivs(lam, out)`` writing sigma and its derivatives into ``out`` (rows 0..k).
    p : int
        Dimension of the ambient space.
    kmax : int
        Highest derivative order ``derivs`` supports (at least ``max(3, p + 1)``).
    ellipse : tuple, optional
        ``(a, b, cx, cy)`` to use the exact global projection onto an ellipse (a root of
        a monotone rational function) instead of the coarse-search initialisation.

    Returns
    -------
    types.SimpleNamespace
        Compiled functions ``refine``, ``closest``, ``closest_many``, ``track``,
        ``frame_jet``, ``path_jet`` (signatures in their docstrings).
    """
    K = max(3, p + 1)
    if kmax < K:
        raise ValueError(f"curve derivatives up to order {K} are needed, got {kmax}")
    is_ellipse = ellipse is not None
    ea, eb, ecx, ecy = ellipse if is_ellipse else (1.0, 1.0, 0.0, 0.0)

    @njit
    def refine(y, lo, hi, lam0, period):
        """Safeguarded Newton for the stationary point of |y - sigma|^2 in [lo, hi].

        Newton's iteration converges quadratically, so once a step is below
        ``1e-8 P`` the next one would be below ~1e-16 P: the iteration then stops after
        that step, and the distance (stationary at the root, so its error is second
        order in the step) is updated to the new point by its Taylor expansion (without
        it the square root would turn an O(s^2) error of d^2 into an O(s) error of d on
        the curve).

        Returns (lam, dist^2, m) with m = |sigma'|^2 - <sigma'', y - sigma> (> 0 at a
        strict local minimum).
        """
        D = np.empty((3, p))
        lam = lam0
        bracketed = False
        if hi > lo:
            glo = 0.0
            ghi = 0.0
            derivs(lo, D)
            for c in range(p):
                glo += D[1, c] * (y[c] - D[0, c])
            derivs(hi, D)
            for c in range(p):
                ghi += D[1, c] * (y[c] - D[0, c])
            bracketed = glo > 0.0 and ghi < 0.0  # g = -dphi/dlam decreases through the root
        d2 = 0.0
        m = 0.0
        for _ in range(NEWTON_MAXITER):
            derivs(lam, D)
            g = 0.0
            m = 0.0
            d2 = 0.0
            for c in range(p):
                r = y[c] - D[0, c]
                g += D[1, c] * r
                m += D[1, c] * D[1, c] - D[2, c] * r
                d2 += r * r
            if bracketed:
                if g > 0.0:
                    lo = lam
                else:
                    hi = lam
            newton = m > 0.0
            if newton:
                new = lam + g / m
            else:
                new = 0.5 * (lo + hi) if bracketed else lam + 0.01 * period * (1.0 if g > 0 else -1.0)
            if bracketed and (new < lo or new > hi):
                new = 0.5 * (lo + hi)
                newton = False
            step = new - lam
            lam = new
            if newton and abs(step) <= 1e-8 * period:
                # second-order update of the squared distance to the new point:
                # d2(lam + s) = d2 - 2 g s + m s^2 + O(s^3) with g = m s
                d2 = max(d2 - m * step * step, 0.0)
                break
        return lam, d2, m

    @njit
    def ellipse_guess(y):
        # Closest point on an axis-aligned ellipse: root t > -b^2 of
        # F(t) = (a u / (t + a^2))^2 + (b v / (t + b^2))^2 - 1 in the first quadrant.
        u = abs(y[0] - ecx)
        v = abs(y[1] - ecy)
        a = ea
        b = eb
        if a < b:  # work with a >= b by swapping the axes
            a, b = b, a
            u, v = v, u
            swapped = True
        else:
            swapped = False
        if v < 1e-300:
            # on the major axis
            if u < (a * a - b * b) / a:
                x0 = a * a * u / (a * a - b * b)
                x1 = b * math.sqrt(max(0.0, 1.0 - (x0 / a) ** 2))
            else:
                x0 = a
                x1 = 0.0
        else:
            # F is convex and decreasing on (-b^2, inf) with F(-b^2 + b v) >= 0: Newton from
            # there increases monotonically to the root (Eberly, "Distance from a point
            # to an ellipse, an ellipsoid, or a hyperellipsoid").
            t = -b * b + b * v
            for _ in range(100):
                ta = t + a * a
                tb = t + b * b
                ra = a * u / ta
                rb = b * v / tb
                F = ra * ra + rb * rb - 1.0
                if F <= 0.0:
                    break
                dF = -2.0 * (ra * ra / ta + rb * rb / tb)
                step = -F / dF
                t += step
                if step <= 1e-12 * (abs(t) + b * b):
                    break
            x0 = a * a * u / (t + a * a)
            x1 = b * b * v / (t + b * b)
        if swapped:
            x0, x1 = x1, x0
            a, b = b, a
        if y[0] - ecx < 0.0:
            x0 = -x0
        if y[1] - ecy < 0.0:
            x1 = -x1
        lam = math.atan2(x1 / eb, x0 / ea)
        if lam < 0.0:
            lam += 2.0 * math.pi
        return lam

    @njit
    def closest(y, period, coarse_lam, coarse_pts):
        """Global closest point: (lam in [0, P), distance)."""
        if is_ellipse:
            lam0 = ellipse_guess(y)  # global; the Newton polish below takes 1-2 steps
            lam, d2, m = refine(y, lam0, lam0, lam0, period)
            return _wrap(lam, period), math.sqrt(d2)
        n = coarse_pts.shape[0]
        h = period / n
        # three best discrete local minima of the sampled distance
        b0 = -1
        b1 = -1
        b2 = -1
        d0 = np.inf
        d1 = np.inf
        dd2 = np.inf
        dist = np.empty(n)
        for i in range(n):
            s = 0.0
            for c in range(p):
                r = y[c] - coarse_pts[i, c]
                s += r * r
            dist[i] = s
        for i in range(n):
            di = dist[i]
            if di <= dist[i - 1] and di <= dist[(i + 1) % n]:
                if di < d0:
                    b2, dd2 = b1, d1
                    b1, d1 = b0, d0
                    b0, d0 = i, di
                elif di < d1:
                    b2, dd2 = b1, d1
                    b1, d1 = i, di
                elif di < dd2:
                    b2, dd2 = i, di
        best_lam = 0.0
        best_d2 = np.inf
        for k in range(3):
            i = b0 if k == 0 else (b1 if k == 1 else b2)
            if i < 0:
                continue
            if k > 0 and ((k == 1 and d1 > 4.0 * d0) or (k == 2 and dd2 > 4.0 * d0)):
                continue
            lam_i = coarse_lam[i]
            lam, d2, m = refine(y, lam_i - h, lam_i + h, lam_i, period)
            if d2 < best_d2:
                best_d2 = d2
                best_lam = lam
        return _wrap(best_lam, period), math.sqrt(best_d2)

    @njit
    def closest_many(Y, period, coarse_lam, coarse_pts, lam_out, dist_out):
        for i in range(Y.shape[0]):
            lam, d = closest(Y[i], period, coarse_lam, coarse_pts)
            lam_out[i] = lam
            dist_out[i] = d

    @njit
    def closest_arc(y, period, coarse_lam, coarse_pts, length, cum, spd, dspd):
        """Global closest point as (arc length in [0, L), distance)."""
        lam, d = closest(y, period, coarse_lam, coarse_pts)
        s = arc_length_eval(lam, period, length, cum, spd, dspd)
        if s >= length:
            s -= length
        return s, d

    @njit
    def closest_arc_many(Y, period, coarse_lam, coarse_pts, length, cum, spd, dspd, s_out,
                         dist_out):
        for i in range(Y.shape[0]):
            s, d = closest_arc(Y[i], period, coarse_lam, coarse_pts, length, cum, spd, dspd)
            s_out[i] = s
            dist_out[i] = d

    @njit
    def track(y, lam_prev, window, period):
        """Closest point continued from lam_prev (unwrapped), searched in lam_prev +- window.

        Returns (lam, distance, ok); ok is False when no strict local minimum of the
        distance was found in the window.
        """
        lam, d2, m = refine(y, lam_prev - window, lam_prev + window, lam_prev, period)
        ok = m > 0.0 and abs(lam - lam_prev) <= window
        if not ok:
            # local scan of the window, then refine the best sample
            nscan = 64
            best = lam_prev
            bestd = np.inf
            D = np.empty((3, p))
            for i in range(nscan + 1):
                li = lam_prev - window + 2.0 * window * i / nscan
                derivs(li, D)
                s = 0.0
                for c in range(p):
                    r = y[c] - D[0, c]
                    s += r * r
                if s < bestd:
                    bestd = s
                    best = li
            hh = 2.0 * window / nscan
            lam, d2, m = refine(y, best - hh, best + hh, best, period)
            ok = m > 0.0 and abs(lam - lam_prev) <= window + hh
        return lam, math.sqrt(d2), ok

    @njit
    def frame_jet(lam, D, V):
        """Fill D (K+1, p) with sigma derivatives and V (3, p, p) with the frame jets."""
        derivs(lam, D)
        return _frame_gs_jet(D, p, V)

    @njit
    def path_jet(y, ydot, lam, period, length, cum, spd, dspd, out_z, out_zd, out_A, out_c):
        """The path-coordinate jet at (y, ydot) with closest parameter lam.

        Writes z = (eta, xi_1..xi_{p-1}), zdot, and A (p, p), c (p,) such that
        zddot = A @ yddot + c exactly in the tube. eta is NOT wrapped here.
        Returns lam_dot.
        """
        D = np.empty((K + 1, p))
        V = np.empty((3, p, p))
        derivs(lam, D)
        _frame_gs_jet(D, p, V)
        r = np.empty(p)
        for c in range(p):
            r[c] = y[c] - D[0, c]
        s1y = _dot(D[1], ydot)
        s2r = _dot(D[2], r)
        s3r = _dot(D[3], r)
        s2y = _dot(D[2], ydot)
        s11 = _dot(D[1], D[1])
        s12 = _dot(D[1], D[2])
        m = s11 - s2r
        ld = s1y / m
        mdot = 3.0 * s12 * ld - s3r * ld - s2y
        c_lam = (s2y * ld - ld * mdot) / m
        # tangential: eta = p(lam), p' = |sigma'| = n, p'' = <sigma', sigma''>/n
        n = math.sqrt(s11)
        n1 = s12 / n
        out_z[0] = arc_length_eval(lam, period, length, cum, spd, dspd)
        out_zd[0] = n * ld
        for c in range(p):
            out_A[0, c] = n * D[1, c] / m
        out_c[0] = n1 * ld * ld + n * c_lam
        # transversal: xi_k = <v_{k+1}, r>
        for k in range(1, p):
            v0 = V[0, k]
            v1 = V[1, k]
            v2 = V[2, k]
            v1r = _dot(v1, r)
            out_z[k] = _dot(v0, r)
            out_zd[k] = ld * v1r + _dot(v0, ydot)
            for c in range(p):
                out_A[k, c] = v0[c] + v1r * D[1, c] / m
            out_c[k] = (v1r * c_lam + ld * ld * (_dot(v2, r) - _dot(v1, D[1]))
                        + 2.0 * ld * _dot(v1, ydot))
        return ld

    return SimpleNamespace(
        refine=refine,
        ellipse_guess=ellipse_guess,
        closest=closest,
        closest_many=closest_many,
        closest_arc=closest_arc,
        closest_arc_many=closest_arc_many,
        track=track,
        frame_jet=frame_jet,
        path_jet=path_jet,
        K=K,
    )
