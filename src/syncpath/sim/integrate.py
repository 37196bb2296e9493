"""A compiled adaptive Runge-Kutta integrator with state events and dense output.

The closed loops are integrated over many short intervals (between the samples of a
synchronization law) or over a whole run, so calling back into Python for every
right-hand side evaluation would dominate the run time. :func:`integrate` is the
Dormand-Prince 5(4) pair (the method of MATLAB's ode45 and scipy's RK45) with the usual
error control (mixed absolute/relative tolerances, RMS norm, step factor
0.9 err^(-1/5) clipped to [0.2, 5]), FSAL within a call, location of state events (the
unicycle's chart switching) by bisection on the step, and the pair's continuous extension
(the 4th-order interpolant of Shampine's dense output, as in ode45 and RK45): output
instants inside a step are interpolated, so the step size is set by accuracy alone and not
by the output sampling. It advances a *system record* (:mod:`.systems`) and is compiled
once for all systems.

``stats`` (int64, :data:`N_STATS`) holds accepted steps, rejected steps, events, the
status (:mod:`.status`), the step budget and the pause count: a call returns early, at the
end of a step and with status OK, once accepted + rejected steps reach the pause count, so
that a driver can run a long sweep in chunks without changing the step sequence. On a
failure the state is left at the last accepted step and the status says why.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..scratch import local1, local2
from . import status as st
from .systems import system_event, system_on_event, system_rhs

__all__ = ["NEVER", "N_STATS", "integrate", "new_stats"]

#: stats entries: accepted, rejected, events, status, step budget, pause count, and the
#: step count at which a tick loop ends its chunk at the next tick (the integrator itself
#: ignores it; a tick must not be cut in the middle).
ACCEPTED, REJECTED, EVENTS, STATUS, BUDGET, PAUSE, CHUNK_END = 0, 1, 2, 3, 4, 5, 6
N_STATS = 7
#: A pause count that never pauses.
NEVER = 2**62

# Dormand-Prince 5(4) tableau.
C2, C3, C4, C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
A21 = 1 / 5
A31, A32 = 3 / 40, 9 / 40
A41, A42, A43 = 44 / 45, -56 / 15, 32 / 9
A51, A52, A53, A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
A61, A62, A63, A64, A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
B1, B3, B4, B5, B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
E1, E3, E4, E5, E6, E7 = (71 / 57600, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40)
# Shampine's continuous extension: y(t + theta h) = y + h sum_i k_i sum_r P[i, r] theta^(r+1)
P = np.array([
    [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933,
     87487479700 / 32700410799],
    [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408,
     701980252875 / 199316789632],
    [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])


def new_stats(max_steps: int) -> np.ndarray:
    """A fresh stats array with a budget of ``max_steps`` integrator steps (no pause)."""
    s = np.zeros(N_STATS, dtype=np.int64)
    s[BUDGET] = int(max_steps)
    s[PAUSE] = NEVER
    s[CHUNK_END] = NEVER
    return s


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
def _interpolate(x, K, h, theta, out):
    """out <- the continuous extension at t + theta h of the step of length h from x."""
    n = x.shape[0]
    th2 = theta * theta
    th3 = th2 * theta
    th4 = th3 * theta
    for i in range(n):
        s = 0.0
        for r in range(7):
            s += K[r, i] * (P[r, 0] * theta + P[r, 1] * th2 + P[r, 2] * th3 + P[r, 3] * th4)
        out[i] = x[i] + h * s


@njit(cache=True)
def _outputs_inside(t, h, x, xn, K, par, tout, xout, pout, j):
    """States (and parameter vectors) at every output instant in (t, t + h]: the
    continuous extension inside the step, the step's end exactly. Returns the next output
    index."""
    tn = t + h
    n = x.shape[0]
    while j < tout.shape[0] and tout[j] <= tn * (1.0 + 1e-15) + 1e-300:
        if abs(tout[j] - tn) <= 1e-13 * max(1.0, abs(tn)):
            for i in range(n):
                xout[j, i] = xn[i]
        else:
            _interpolate(x, K, h, (tout[j] - t) / h, xout[j])
        for i in range(par.shape[0]):
            pout[j, i] = par[i]
        j += 1
    return j


@njit(cache=True)
def integrate(S, t0, t1, x, par, rtol, atol, h, stats, tout, xout, pout, j):
    """Advance ``x`` (in place) from t0 to exactly t1.

    For the output instants ``tout[j:]`` that fall in (t0, t1], the state (by the
    continuous extension inside a step) goes to ``xout[j]`` and the parameter vector of
    that moment (the chart, say) to ``pout[j]``; pass an empty ``tout`` to record nothing.

    Returns
    -------
    h : float
        The step size to try next (consecutive calls continue smoothly).
    j : int
        The next output index.
    t : float
        The time reached: t1; earlier at a pause (status OK) or on a failure (the status
        says why).
    """
    n = x.shape[0]
    K = local2(7, n)
    xt = local1(n)
    xn = local1(n)
    t = t0
    span = t1 - t0
    if span <= 0.0:
        return h, j, t
    if h <= 0.0 or not math.isfinite(h):
        h = span
    system_rhs(S, t, x, par, K[0])
    while t < t1:
        remaining = t1 - t
        if remaining <= 1e-13 * max(1.0, abs(t1)):
            break
        done = stats[ACCEPTED] + stats[REJECTED]
        if done >= stats[BUDGET]:
            stats[STATUS] = st.MAX_STEPS
            return h, j, t
        if done >= stats[PAUSE]:
            return h, j, t
        final = h >= remaining
        hs = remaining if final else h
        _dp_step(S, t, x, hs, par, K, xt, xn)
        err = _err_norm(x, xn, hs, K, rtol, atol)
        if not math.isfinite(err):
            err = 1e10  # e.g. a singular feedback at a trial stage: shrink the step
            if hs < 1e-12 * max(1.0, abs(t)):
                stats[STATUS] = st.NON_FINITE
                return h, j, t
        if err > 1.0 and hs < 1e-14 * max(1.0, abs(t)):
            stats[STATUS] = st.STEP_UNDERFLOW
            return h, j, t
        if err <= 1.0:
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
                j = _outputs_inside(t, hi, x, xn, K, par, tout, xout, pout, j)
                t += hi
                for i in range(n):
                    x[i] = xn[i]
                system_on_event(S, x, par)
                stats[EVENTS] += 1
                stats[ACCEPTED] += 1
                system_rhs(S, t, x, par, K[0])
                continue
            j = _outputs_inside(t, hs, x, xn, K, par, tout, xout, pout, j)
            t = t1 if final else t + hs
            for i in range(n):
                x[i] = xn[i]
                K[0, i] = K[6, i]
            stats[ACCEPTED] += 1
            fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err**-0.2))
            if hs >= h or fac < 1.0:  # a shortened final step keeps the proposal
                h = hs * fac
        else:
            stats[REJECTED] += 1
            h = hs * max(0.2, 0.9 * err**-0.2)
    return h, j, t
