"""A compiled adaptive Runge-Kutta integrator with state events.

The closed loops are integrated over many short intervals (between output instants, or
between the samples of a synchronization law), so calling back into Python for every
right-hand side evaluation would dominate the run time. :func:`integrate` is the
Dormand-Prince 5(4) pair (the method of MATLAB's ode45 and scipy's RK45) with the usual
error control (mixed absolute/relative tolerances, RMS norm, step factor
0.9 err^(-1/5) clipped to [0.2, 5]), FSAL within a call, and location of state events
(the unicycle's chart switching) by bisection on the step. It advances a *system record*
(:mod:`.kernels`) and is compiled once for all systems.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .kernels import system_event, system_on_event, system_rhs

__all__ = ["integrate"]

# Dormand-Prince 5(4) tableau.
C2, C3, C4, C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
A21 = 1 / 5
A31, A32 = 3 / 40, 9 / 40
A41, A42, A43 = 44 / 45, -56 / 15, 32 / 9
A51, A52, A53, A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
A61, A62, A63, A64, A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
B1, B3, B4, B5, B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
E1, E3, E4, E5, E6, E7 = (71 / 57600, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40)


@njit(cache=True)
def _dp_step(S, t, x, h, par, K, xt, xn):
    """One Dormand-Prince step; K (7, n) holds the stages (K[0] given)."""
    n = x.shape[0]
    for i in range(n):
        xt[i] = x[i] + h * A21 * K[0, i]
    system_rhs(S, t + C2 * h, xt, par, K[1])
    for i in range(n):
        xt[i] = x[i] + h * (A31 * K[0, i] + A32 * K[1, i])
    system_rhs(S, t + C3 * h, xt, par, K[2])
    for i in range(n):
        xt[i] = x[i] + h * (A41 * K[0, i] + A42 * K[1, i] + A43 * K[2, i])
    system_rhs(S, t + C4 * h, xt, par, K[3])
    for i in range(n):
        xt[i] = x[i] + h * (A51 * K[0, i] + A52 * K[1, i] + A53 * K[2, i] + A54 * K[3, i])
    system_rhs(S, t + C5 * h, xt, par, K[4])
    for i in range(n):
        xt[i] = x[i] + h * (
            A61 * K[0, i] + A62 * K[1, i] + A63 * K[2, i] + A64 * K[3, i] + A65 * K[4, i]
        )
    system_rhs(S, t + h, xt, par, K[5])
    for i in range(n):
        xn[i] = x[i] + h * (
            B1 * K[0, i] + B3 * K[2, i] + B4 * K[3, i] + B5 * K[4, i] + B6 * K[5, i]
        )
    system_rhs(S, t + h, xn, par, K[6])


@njit(cache=True)
def _err_norm(x, xn, h, K, rtol, atol):
    s = 0.0
    n = x.shape[0]
    for i in range(n):
        e = h * (
            E1 * K[0, i] + E3 * K[2, i] + E4 * K[3, i] + E5 * K[4, i] + E6 * K[5, i] + E7 * K[6, i]
        )
        sc = atol + rtol * max(abs(x[i]), abs(xn[i]))
        s += (e / sc) ** 2
    return math.sqrt(s / n)


@njit(cache=True)
def integrate(S, t0, t1, x, par, rtol, atol, h, stats):
    """Advance ``x`` (in place) from t0 to exactly t1; returns the next step to try.

    ``stats`` (int64, 3) accumulates accepted steps, rejected steps and events.
    """
    n = x.shape[0]
    K = np.empty((7, n))
    xt = np.empty(n)
    xn = np.empty(n)
    t = t0
    span = t1 - t0
    if span <= 0.0:
        return h
    if h <= 0.0 or not math.isfinite(h):
        h = span
    system_rhs(S, t, x, par, K[0])
    while t < t1:
        remaining = t1 - t
        if remaining <= 1e-13 * max(1.0, abs(t1)):
            break
        final = h >= remaining
        hs = remaining if final else h
        _dp_step(S, t, x, hs, par, K, xt, xn)
        err = _err_norm(x, xn, hs, K, rtol, atol)
        if not math.isfinite(err):
            err = 1e10  # e.g. a singular feedback at a trial stage: shrink the step
            if hs < 1e-12 * max(1.0, abs(t)):
                for i in range(n):
                    x[i] = np.nan
                return h
        if err <= 1.0 or hs < 1e-14 * max(1.0, abs(t)):
            if system_event(S, xn, par) <= 0.0 and system_event(S, x, par) > 0.0:
                lo = 0.0
                hi = hs
                for _ in range(60):  # locate the event by bisection on the step length
                    mid = 0.5 * (lo + hi)
                    _dp_step(S, t, x, mid, par, K, xt, xn)
                    if system_event(S, xn, par) <= 0.0:
                        hi = mid
                    else:
                        lo = mid
                    if hi - lo <= 1e-13 * max(1.0, abs(t)):
                        break
                _dp_step(S, t, x, hi, par, K, xt, xn)
                t += hi
                for i in range(n):
                    x[i] = xn[i]
                system_on_event(S, x, par)
                stats[2] += 1
                stats[0] += 1
                system_rhs(S, t, x, par, K[0])
                continue
            t = t1 if final else t + hs
            for i in range(n):
                x[i] = xn[i]
                K[0, i] = K[6, i]
            stats[0] += 1
            fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err**-0.2))
            if hs >= h or fac < 1.0:  # a shortened final step keeps the proposal
                h = hs * fac
        else:
            stats[1] += 1
            h = hs * max(0.2, 0.9 * err**-0.2)
    return h
