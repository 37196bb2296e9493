"""Compiled geometry kernels shared by every curve: derivatives, arc length, projection,
frames and the path-coordinate jet.

All functions here are compiled once and cached on disk. A curve enters them as a tuple
of data, the *curve record* ``C`` built by :meth:`syncpath.geometry.Curve.record`:

====  ============  ==========================================================
 idx  name          content
====  ============  ==========================================================
  0   kind          0 ellipse (closed form), 1 piecewise polynomial, 2 compiled
  1   fn            address of a ``derivs`` callback (:data:`~syncpath.kernel_types.DERIVS_SIG`)
  2   p             dimension
  3   period        parameter period P
  4   length        curve length L (m)
  5   prm           address of the ellipse's (a, b, cx, cy)
  6-7 breaks, nb    address and length of the breakpoints of the piecewise polynomial
  8   coefs         address of its coefficients, (deg + 1, nseg, p), highest power first
  9   deg + 1
 10   nseg
 11   coarse_lam    address of the parameters of the coarse samples, (n,)
 12   coarse_pts    address of the coarse samples, (n, p)
 13   n             number of coarse samples
 14   cum           address of the arc length at lam_j = j P / M, (M + 1,)
 15   spd           address of |sigma'| there
 16   dspd          address of d|sigma'|/dlam there
 17   M + 1
 18   imp_kind      0 signed offset, 1 implicit function F(x, y) (planar)
 19   imp_fn        address of the implicit callback (:data:`~syncpath.kernel_types.IMPLICIT_SIG`)
====  ============  ==========================================================

The record holds only numbers: arrays enter by address and are viewed with
``numba.carray`` (no reference counting), which keeps passing a record cheap. The
:class:`~syncpath.geometry.Curve` that built the record keeps the arrays alive.

Conventions (``docs/conventions.md``): ``lam`` increases along the curve; arc length
``s = p(lam)`` is 0 at ``lam = 0`` and wraps into ``[0, L)``; frames are orthonormal and
positively oriented with ``v1`` the unit tangent; in the plane ``v2 = R(pi/2) v1`` (to the
left of travel), so ``xi1`` is the signed offset, positive to the left.
"""

from __future__ import annotations

import math

import numpy as np
from numba import carray, cfunc, njit, prange

from ..kernel_types import DERIVS_SIG, IMPLICIT_SIG, as_fptr, call_derivs, call_implicit
from ..scratch import local1, local2, local3

# Gauss-Legendre nodes/weights on [0, 1] used to build the arc-length table.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
GL_X = 0.5 * (_GL_X + 1.0)
GL_W = 0.5 * _GL_W

NEWTON_MAXITER = 60


@cfunc(DERIVS_SIG, cache=True)
def no_derivs(lam, out, nrows, p):  # pragma: no cover - placeholder callback, never called
    return


@cfunc(IMPLICIT_SIG, cache=True)
def no_implicit(x, y, out):  # pragma: no cover - placeholder callback, never called
    return


# --------------------------------------------------------------------------- record fields


@njit(cache=True, inline="always")
def _prm(C):
    return carray(as_fptr(C[5]), (4,))


@njit(cache=True, inline="always")
def _breaks(C):
    return carray(as_fptr(C[6]), (C[7],))


@njit(cache=True, inline="always")
def _coefs(C):
    return carray(as_fptr(C[8]), (C[9], C[10], C[2]))


@njit(cache=True, inline="always")
def _coarse_lam(C):
    return carray(as_fptr(C[11]), (C[13],))


@njit(cache=True, inline="always")
def _coarse_pts(C):
    return carray(as_fptr(C[12]), (C[13], C[2]))


@njit(cache=True, inline="always")
def _cum(C):
    return carray(as_fptr(C[14]), (C[17],))


@njit(cache=True, inline="always")
def _spd(C):
    return carray(as_fptr(C[15]), (C[17],))


@njit(cache=True, inline="always")
def _dspd(C):
    return carray(as_fptr(C[16]), (C[17],))


# --------------------------------------------------------------------------- evaluation


@njit(cache=True, inline="always")
def _wrap(lam, period):
    w = lam - period * math.floor(lam / period)
    if w >= period:  # rounding at the top of the interval
        w -= period
    return w


@njit(cache=True, inline="always")
def _dot(a, b):
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * b[i]
    return s


@njit(cache=True, inline="always")
def _ellipse_derivs(prm, lam, out):
    a = prm[0]
    b = prm[1]
    c = math.cos(lam)
    s = math.sin(lam)
    n = out.shape[0]
    if n <= 3:  # the projection's case, unrolled
        out[0, 0] = a * c + prm[2]
        out[0, 1] = b * s + prm[3]
        if n > 1:
            out[1, 0] = -a * s
            out[1, 1] = b * c
        if n > 2:
            out[2, 0] = -a * c
            out[2, 1] = -b * s
        return
    # d^k/dlam^k (cos, sin) cycles through (c, s), (-s, c), (-c, -s), (s, -c)
    for k in range(n):
        r = k % 4
        if r == 0:
            out[k, 0] = a * c
            out[k, 1] = b * s
        elif r == 1:
            out[k, 0] = -a * s
            out[k, 1] = b * c
        elif r == 2:
            out[k, 0] = -a * c
            out[k, 1] = -b * s
        else:
            out[k, 0] = a * s
            out[k, 1] = -b * c
    out[0, 0] += prm[2]
    out[0, 1] += prm[3]


@njit(cache=True, inline="always")
def _ppoly_derivs(breaks, coefs, period, lam, out):
    deg = coefs.shape[0] - 1
    nseg = coefs.shape[1]
    p = coefs.shape[2]
    w = lam - period * math.floor(lam / period)
    j = np.searchsorted(breaks, w, side="right") - 1
    if j < 0:
        j = 0
    if j >= nseg:
        j = nseg - 1
    t = w - breaks[j]
    for k in range(out.shape[0]):
        for c in range(p):
            acc = 0.0
            # the coefficient of t^(deg - i) is coefs[i]; k-th derivative by Horner
            for i in range(deg - k + 1):
                pw = deg - i
                f = 1.0
                for q in range(k):
                    f *= pw - q
                acc = acc * t + f * coefs[i, j, c]
            out[k, c] = acc


@njit(cache=True, inline="always")
def derivs_raw(kind, fn, prm, breaks, coefs, period, lam, out):
    """:func:`derivs` on the unpacked fields of a curve record (for hot loops)."""
    if kind == 0:
        _ellipse_derivs(prm, lam, out)
    elif kind == 1:
        _ppoly_derivs(breaks, coefs, period, lam, out)
    else:
        call_derivs(fn, lam, out.ctypes, out.shape[0], out.shape[1])


@njit(cache=True, inline="always")
def derivs(C, lam, out):
    """Rows 0..k of ``out`` (k+1, p) <- sigma(lam), ..., sigma^(k)(lam)."""
    derivs_raw(C[0], C[1], _prm(C), _breaks(C), _coefs(C), C[3], lam, out)


@njit(cache=True)
def eval_many(C, lams, k, out):
    """out (k+1, n, p) <- derivatives up to order k at every lam."""
    p = C[2]
    tmp = np.empty((k + 1, p))
    for i in range(lams.shape[0]):
        derivs(C, lams[i], tmp)
        for j in range(k + 1):
            for c in range(p):
                out[j, i, c] = tmp[j, c]


@njit(cache=True)
def speeds(C, lams, out):
    """out (n,) <- |sigma'(lam)|."""
    p = C[2]
    tmp = np.empty((2, p))
    for i in range(lams.shape[0]):
        derivs(C, lams[i], tmp)
        out[i] = math.sqrt(_dot(tmp[1], tmp[1]))


# --------------------------------------------------------------------------- arc length


@njit(cache=True, inline="always")
def hermite5(h, t, p0, d0, dd0, p1, d1, dd1):
    """Quintic Hermite interpolant on [0, h] at local coordinate t."""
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
    return h00 * p0 + h10 * h * d0 + h20 * h * h * dd0 + h01 * p1 + h11 * h * d1 + h21 * h * h * dd1


@njit(cache=True, inline="always")
def arc_length_table(period, length, cum, spd, dspd, lam):
    """p(lam) from the quintic Hermite table, for any real (unwrapped) lam."""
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


@njit(cache=True, inline="always")
def arc_length(C, lam):
    """Arc length p(lam) (m), unwrapped."""
    return arc_length_table(C[3], C[4], _cum(C), _spd(C), _dspd(C), lam)


@njit(cache=True)
def arc_length_many(C, lams, out):
    for i in range(lams.shape[0]):
        out[i] = arc_length(C, lams[i])


@njit(cache=True)
def arc_inverse_many(C, ss, out):
    """out <- lam with p(lam) = s (Newton on the table, any real s)."""
    period = C[3]
    length = C[4]
    cum = _cum(C)
    spd = _spd(C)
    m = cum.shape[0] - 1
    h = period / m
    tmp = np.empty((2, C[2]))
    for i in range(ss.shape[0]):
        s = ss[i]
        turns = math.floor(s / length)
        w = s - turns * length
        j = np.searchsorted(cum, w, side="right") - 1
        j = min(max(j, 0), m - 1)
        lam = j * h + (w - cum[j]) / spd[j]
        lam = min(max(lam, j * h), (j + 1) * h)
        for _ in range(8):
            f = arc_length(C, lam) - w
            derivs(C, lam, tmp)
            step = f / math.sqrt(_dot(tmp[1], tmp[1]))
            lam -= step
            if abs(step) < 1e-16 * period:
                break
        out[i] = lam + turns * period


# --------------------------------------------------------------------------- projection


@njit(cache=True, inline="always")
def refine(C, y, lo, hi, lam0):
    """:func:`refine_into` with its own scratch buffer."""
    return refine_into(C, y, lo, hi, lam0, local2(3, C[2]))


@njit(cache=True)
def refine_into(C, y, lo, hi, lam0, D):
    """Safeguarded Newton for the stationary point of |y - sigma|^2 in [lo, hi].

    ``hi <= lo`` means no bracket (plain Newton from lam0). Newton's iteration converges
    quadratically, so once a step is below ``1e-8 P`` the next would be below ~1e-16 P:
    the iteration stops after that step, and the squared distance is updated to the new
    point by its Taylor expansion (otherwise the square root would turn the O(s^2) error
    of d^2 into an O(s) error of d on the curve).

    D (3, p) is scratch. Returns (lam, dist^2, m) with m = |sigma'|^2 - <sigma'', y - sigma>
    (> 0 at a strict local minimum).
    """
    p = C[2]
    period = C[3]
    kind = C[0]
    fn = C[1]
    prm = _prm(C)
    br = _breaks(C)
    co = _coefs(C)
    lam = lam0
    bracketed = False
    if hi > lo:
        glo = 0.0
        ghi = 0.0
        derivs_raw(kind, fn, prm, br, co, period, lo, D)
        for c in range(p):
            glo += D[1, c] * (y[c] - D[0, c])
        derivs_raw(kind, fn, prm, br, co, period, hi, D)
        for c in range(p):
            ghi += D[1, c] * (y[c] - D[0, c])
        bracketed = glo > 0.0 and ghi < 0.0  # g = -dphi/dlam decreases through the root
    d2 = 0.0
    m = 0.0
    for _ in range(NEWTON_MAXITER):
        derivs_raw(kind, fn, prm, br, co, period, lam, D)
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
        elif bracketed:
            new = 0.5 * (lo + hi)
        else:
            new = lam + 0.01 * period * (1.0 if g > 0 else -1.0)
        if bracketed and (new < lo or new > hi):
            new = 0.5 * (lo + hi)
            newton = False
        step = new - lam
        lam = new
        if newton and abs(step) <= 1e-8 * period:
            d2 = max(d2 - m * step * step, 0.0)  # d2(lam + s) = d2 - 2 g s + m s^2, g = m s
            break
    return lam, d2, m


@njit(cache=True)
def ellipse_guess(prm, y):
    """Parameter of the closest point on an axis-aligned ellipse (global, exact).

    In the first quadrant with a >= b the closest point is (a^2 u/(t + a^2),
    b^2 v/(t + b^2)) for the root t > -b^2 of the convex decreasing
    F(t) = (a u/(t + a^2))^2 + (b v/(t + b^2))^2 - 1 (Eberly, "Distance from a point to an
    ellipse"); Newton from -b^2 + b v (where F >= 0) increases monotonically to it.
    """
    ea = prm[0]
    eb = prm[1]
    u = abs(y[0] - prm[2])
    v = abs(y[1] - prm[3])
    a = ea
    b = eb
    swapped = a < b
    if swapped:
        a, b = b, a
        u, v = v, u
    # on (or numerically on) the major axis: -b^2 + b v would round to -b^2 below
    if v <= 1e-12 * b:
        if u < (a * a - b * b) / a:
            x0 = a * a * u / (a * a - b * b)
            x1 = b * math.sqrt(max(0.0, 1.0 - (x0 / a) ** 2))
        else:
            x0 = a
            x1 = 0.0
    else:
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
            if step <= 1e-8 * (abs(t) + b * b):
                break
        x0 = a * a * u / (t + a * a)
        x1 = b * b * v / (t + b * b)
    if swapped:
        x0, x1 = x1, x0
    if y[0] - prm[2] < 0.0:
        x0 = -x0
    if y[1] - prm[3] < 0.0:
        x1 = -x1
    lam = math.atan2(x1 / eb, x0 / ea)
    if lam < 0.0:
        lam += 2.0 * math.pi
    return lam


@njit(cache=True)
def closest(C, y):
    """Global closest point: (lam in [0, P), distance)."""
    return closest_into(C, y, np.empty((3, C[2])), np.empty(C[13]))


@njit(cache=True)
def closest_into(C, y, D, dist):
    """:func:`closest` with scratch buffers D (3, p) and dist (n_coarse,)."""
    period = C[3]
    if C[0] == 0:
        lam0 = ellipse_guess(_prm(C), y)  # global; the Newton polish takes 1-2 steps
        lam, d2, _m = refine_into(C, y, lam0, lam0, lam0, D)
        return _wrap(lam, period), math.sqrt(d2)
    coarse_lam = _coarse_lam(C)
    pts = _coarse_pts(C)
    p = C[2]
    n = pts.shape[0]
    h = period / n
    for i in range(n):
        s = 0.0
        for c in range(p):
            r = y[c] - pts[i, c]
            s += r * r
        dist[i] = s
    # refine the three best discrete local minima of the sampled distance
    b0 = -1
    b1 = -1
    b2 = -1
    d0 = np.inf
    d1 = np.inf
    dd2 = np.inf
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
        li = coarse_lam[i]
        lam, d2, _m = refine_into(C, y, li - h, li + h, li, D)
        if d2 < best_d2:
            best_d2 = d2
            best_lam = lam
    return _wrap(best_lam, period), math.sqrt(best_d2)


@njit(cache=True, parallel=True)
def closest_many(C, Y, lam_out, dist_out):
    n = Y.shape[0]
    nchunk = min(n, 64)
    for k in prange(nchunk):
        D = np.empty((3, C[2]))
        dist = np.empty(C[13])
        for i in range(k * n // nchunk, (k + 1) * n // nchunk):
            lam, d = closest_into(C, Y[i], D, dist)
            lam_out[i] = lam
            dist_out[i] = d


@njit(cache=True)
def closest_arc(C, y):
    """Global closest point as (arc length in [0, L), distance)."""
    lam, d = closest(C, y)
    s = arc_length(C, lam)
    if s >= C[4]:
        s -= C[4]
    return s, d


@njit(cache=True, parallel=True)
def closest_arc_many(C, Y, s_out, dist_out):
    n = Y.shape[0]
    nchunk = min(n, 64)
    L = C[4]
    for k in prange(nchunk):
        D = np.empty((3, C[2]))
        dist = np.empty(C[13])
        for i in range(k * n // nchunk, (k + 1) * n // nchunk):
            lam, d = closest_into(C, Y[i], D, dist)
            s = arc_length(C, lam)
            s_out[i] = s - L if s >= L else s
            dist_out[i] = d


@njit(cache=True)
def track(C, y, lam_prev, window):
    """Closest point continued from lam_prev (unwrapped), searched in lam_prev +- window.

    Returns (lam, distance, ok); ok is False when no strict local minimum of the distance
    was found in the window.
    """
    lam, d2, m = refine(C, y, lam_prev, lam_prev, lam_prev)
    ok = m > 0.0 and abs(lam - lam_prev) <= window
    if not ok:
        lam, d2, m = refine(C, y, lam_prev - window, lam_prev + window, lam_prev)
        ok = m > 0.0 and abs(lam - lam_prev) <= window
    if not ok:
        # scan the window, then refine around the best sample
        p = C[2]
        nscan = 64
        best = lam_prev
        bestd = np.inf
        D = local2(1, p)
        for i in range(nscan + 1):
            li = lam_prev - window + 2.0 * window * i / nscan
            derivs(C, li, D)
            s = 0.0
            for c in range(p):
                r = y[c] - D[0, c]
                s += r * r
            if s < bestd:
                bestd = s
                best = li
        hh = 2.0 * window / nscan
        lam, d2, m = refine(C, y, best - hh, best + hh, best)
        ok = m > 0.0 and abs(lam - lam_prev) <= window + hh
    return lam, math.sqrt(d2), ok


@njit(cache=True, inline="always")
def project(C, y, lam_hint, window):
    """Tracked projection from lam_hint when it is finite and window > 0; else (or if
    tracking is lost) the global projection."""
    if window > 0.0 and not math.isnan(lam_hint):
        lam, d, ok = track(C, y, lam_hint, window)
        if ok:
            return lam, d
    return closest(C, y)


# --------------------------------------------------------------------------- frames and jet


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
    K = max(3, p + 1)
    D = local2(K + 1, p)
    V = local3(3, p, p)
    derivs(C, lam, D)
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
    m = s11 - s2r
    ld = s1y / m
    mdot = 3.0 * s12 * ld - s3r * ld - s2y
    c_lam = (s2y * ld - ld * mdot) / m
    n = math.sqrt(s11)
    n1 = s12 / n
    z[0] = arc_length(C, lam)
    zd[0] = n * ld
    for k in range(p):
        A[0, k] = n * D[1, k] / m
    c[0] = n1 * ld * ld + n * c_lam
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
    if C[18] == 1:
        f = local1(6)
        call_implicit(C[19], y[0], y[1], f.ctypes)
        z[1] = f[0]
        zd[1] = f[1] * ydot[0] + f[2] * ydot[1]
        A[1, 0] = f[1]
        A[1, 1] = f[2]
        c[1] = f[3] * ydot[0] * ydot[0] + 2.0 * f[4] * ydot[0] * ydot[1] + f[5] * ydot[1] * ydot[1]
    return ld


@njit(cache=True)
def frames_many(C, lams, out):
    """out (n, 3, p, p) <- frame jets at every lam."""
    p = C[2]
    K = max(3, p + 1)
    D = np.empty((K + 1, p))
    for i in range(lams.shape[0]):
        frame_jet(C, lams[i], D, out[i])
