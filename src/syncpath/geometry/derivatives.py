"""Compiled evaluation of a curve's derivatives sigma, sigma', ... from its curve record.

Three kinds of curve (field ``kind`` of the record, :mod:`.curve_record`): the ellipse in
closed form, the piecewise polynomial (periodic splines) by Horner's rule, and a compiled
``derivs`` callback (expression curves).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..kernel_types import call_derivs
from .curve_record import _breaks, _coefs, _prm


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
def circle_derivs_at_closest(C, y, out):
    """Rows 0..3 of ``out`` (4, 2) <- sigma and its first three derivatives at the closest
    point of y on a circle (an ellipse record with a = b), from the radial unit vector
    (y - c) / |y - c| instead of the cosine and sine of its parameter (equal to rounding).
    Returns False, leaving ``out`` alone, at the centre (no closest point)."""
    prm = _prm(C)
    dx = y[0] - prm[2]
    dy = y[1] - prm[3]
    rho = math.sqrt(dx * dx + dy * dy)
    if not rho > 0.0:
        return False
    R = prm[0]
    c = dx / rho
    s = dy / rho
    out[0, 0] = R * c + prm[2]
    out[0, 1] = R * s + prm[3]
    out[1, 0] = -R * s
    out[1, 1] = R * c
    out[2, 0] = -R * c
    out[2, 1] = -R * s
    out[3, 0] = R * s
    out[3, 1] = -R * c
    return True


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
