"""Compiled closest-point projection onto a curve: global, tracked, and the two combined.

The global projection (:func:`closest`) refines the best coarse samples of the curve
record (the ellipse: Eberly's closed-form start) by safeguarded Newton; the tracked one
(:func:`track`) continues the closest point from a previous parameter, so that a
self-intersecting curve is followed branch by branch; :func:`project` tracks and falls
back to the global projection. A circle needs neither: its closest point is the radial
one, in closed form (:func:`circle_closest`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..scratch import local2
from .arc_length import arc_length
from .curve_record import _breaks, _coarse_lam, _coarse_pts, _coefs, _prm
from .derivatives import derivs, derivs_raw

NEWTON_MAXITER = 60


@njit(cache=True, inline="always")
def _wrap(lam, period):
    w = lam - period * math.floor(lam / period)
    if w >= period:  # rounding at the top of the interval
        w -= period
    return w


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


@njit(cache=True, inline="always")
def _is_circle(C):
    return C[0] == 0 and _prm(C)[0] == _prm(C)[1]


@njit(cache=True, inline="always")
def circle_closest(C, y, lam_ref):
    """Closest point of a circle (an ellipse record with a = b) in closed form.

    sigma(lam) = c + a (cos lam, sin lam): the closest point of y is the radial one,
    lam = atan2(y - c), taken within pi of ``lam_ref`` (unwrapped: the tracked branch)
    or in [0, 2 pi) when ``lam_ref`` is NaN. Returns (lam, distance, rho) with rho = |y - c|;
    at the centre (rho = 0, every point equally close) the parameter is that of the
    global projection's convention, 0, and the caller sees rho = 0.
    """
    prm = _prm(C)
    dx = y[0] - prm[2]
    dy = y[1] - prm[3]
    rho = math.sqrt(dx * dx + dy * dy)  # no overflow below |y - c| ~ 1e154 m
    lam = math.atan2(dy, dx)  # (-pi, pi]
    if math.isnan(lam_ref):
        if lam < 0.0:
            lam += 2.0 * math.pi
        if lam >= 2.0 * math.pi:  # -tiny + 2 pi rounds up
            lam = 0.0
    else:
        lam += 2.0 * math.pi * math.floor((lam_ref - lam) / (2.0 * math.pi) + 0.5)
    return lam, abs(rho - prm[0]), rho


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
        if _is_circle(C):
            lam, d, rho = circle_closest(C, y, math.nan)
            if rho > 0.0:
                return lam, d
        lam0 = ellipse_guess(_prm(C), y)  # global; the Newton polish takes 1-2 steps
        lam, d2, _m = refine_into(C, y, lam0, lam0, lam0, D)
        return _wrap(lam, period), math.sqrt(d2)
    coarse_lam = _coarse_lam(C)
    pts = _coarse_pts(C)
    p = C[2]
    n = pts.shape[0]
    h = period / n
    dmin = np.inf
    chord2 = 0.0
    for i in range(n):
        s = 0.0
        c2 = 0.0
        for c in range(p):
            r = y[c] - pts[i, c]
            s += r * r
            e = pts[i, c] - pts[i - 1, c]
            c2 += e * e
        dist[i] = s
        dmin = min(dmin, s)
        chord2 = max(chord2, c2)
    # The sample nearest (in arc length) to the true closest point lies at most half an arc
    # between samples farther than the true distance, which is at most the smallest sampled
    # one; so the discrete local minimum of its valley lies below that bound, and every
    # discrete local minimum below it is refined (the coarse table resolves the curve's
    # turning, Curve._coarse, so an arc between samples is within 0.1 % of its chord).
    bound = math.sqrt(dmin) + 0.5005 * math.sqrt(chord2)
    bound *= bound
    best_lam = 0.0
    best_d2 = np.inf
    for i in range(n):
        di = dist[i]
        if di <= bound and di <= dist[i - 1] and di <= dist[(i + 1) % n]:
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
    if _is_circle(C):
        lam, d, rho = circle_closest(C, y, lam_prev)
        return lam, d, rho > 0.0 and abs(lam - lam_prev) <= window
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
