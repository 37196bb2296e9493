"""Compiled arc length of a curve: the quintic Hermite table p(lam) and its inverse.

The table (arc length, speed and its derivative at ``lam_j = j P / M``) is built in Python
by ``Curve._arc_table`` from Gauss-Legendre quadrature (:data:`GL_X`, :data:`GL_W`) and
enters the kernels through the curve record (:mod:`.curve_record`). Arc length
``s = p(lam)`` is 0 at ``lam = 0``; :func:`arc_length` does not wrap it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .curve_record import _cum, _dspd, _prm, _spd
from .derivatives import _dot, derivs

# Gauss-Legendre nodes/weights on [0, 1] used to build the arc-length table.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
GL_X = 0.5 * (_GL_X + 1.0)
GL_W = 0.5 * _GL_W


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
    """Arc length p(lam) (m), unwrapped (a circle's, R lam, in closed form)."""
    if C[0] == 0:
        prm = _prm(C)
        if prm[0] == prm[1]:
            return prm[0] * lam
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
