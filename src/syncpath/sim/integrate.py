"""A compiled adaptive Runge-Kutta integrator with state events.

The closed loops are integrated over many short intervals (between output instants, or
between the samples of a synchronization law), so calling back into Python for every
right-hand-side evaluation would dominate the run time. :func:`make_integrator` compiles
the Dormand-Prince 5(4) pair (the method of MATLAB's ode45 and scipy's RK45) closed over a
compiled right-hand side, with the usual error control (mixed absolute/relative
tolerances, RMS norm, step factor 0.9 err^(-1/5) clipped to [0.2, 5]) and with location of
state events by bisection on the step, used for the unicycle's chart switching.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["make_integrator"]

# Dormand-Prince 5(4) tableau.
C2, C3, C4, C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
A21 = 1 / 5
A31, A32 = 3 / 40, 9 / 40
A41, A42, A43 = 44 / 45, -56 / 15, 32 / 9
A51, A52, A53, A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
A61, A62, A63, A64, A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
B1, B3, B4, B5, B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
E1, E3, E4, E5, E6, E7 = (71 / 57600, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525,
                          -1 / 40)


def make_integrator(rhs, event=None, on_event=None):
    """Compile ``integrate(t0, t1, x, par, rtol, atol, h, stats) -> h_next``.

    Parameters
    ----------
    rhs : numba dispatcher
        ``rhs(t, x, par, xdot)``: writes dx/dt into ``xdot``; may update ``par`` in place
        (controllers keep their projection hint there).
    event : numba dispatcher, optional
        ``event(x, par) -> float``; an event occurs when it becomes <= 0.
    on_event : numba dispatcher, optional
        ``on_event(x, par)``, called at the located event time (e.g. switch the chart).

    Returns
    -------
    numba dispatcher
        ``integrate`` advances ``x`` (modified in place) from t0 to exactly t1 and returns
        the step size to try next. ``stats`` (int64 array of 3) accumulates accepted steps,
        rejected steps and events.
    """
    has_event = event is not None
    if event is None:
        @njit
        def event(x, par):
            return 1.0

        @njit
        def on_event(x, par):
            return None

    @njit
    def dp_step(t, x, h, par, k1, k2, k3, k4, k5, k6, k7, xt, xn):
        n = x.shape[0]
        for i in range(n):
            xt[i] = x[i] + h * A21 * k1[i]
        rhs(t + C2 * h, xt, par, k2)
        for i in range(n):
            xt[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i])
        rhs(t + C3 * h, xt, par, k3)
        for i in range(n):
            xt[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
        rhs(t + C4 * h, xt, par, k4)
        for i in range(n):
            xt[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
        rhs(t + C5 * h, xt, par, k5)
        for i in range(n):
            xt[i] = x[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i]
                                + A65 * k5[i])
        rhs(t + h, xt, par, k6)
        for i in range(n):
            xn[i] = x[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
        rhs(t + h, xn, par, k7)

    @njit
    def err_norm(x, xn, h, k1, k3, k4, k5, k6, k7, rtol, atol):
        s = 0.0
        n = x.shape[0]
        for i in range(n):
            e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i]
                     + E7 * k7[i])
            sc = atol + rtol * max(abs(x[i]), abs(xn[i]))
            s += (e / sc) ** 2
        return math.sqrt(s / n)

    @njit
    def integrate(t0, t1, x, par, rtol, atol, h, stats):
        n = x.shape[0]
        k1 = np.empty(n)
        k2 = np.empty(n)
        k3 = np.empty(n)
        k4 = np.empty(n)
        k5 = np.empty(n)
        k6 = np.empty(n)
        k7 = np.empty(n)
        xt = np.empty(n)
        xn = np.empty(n)
        t = t0
        span = t1 - t0
        if span <= 0.0:
            return h
        if h <= 0.0 or not math.isfinite(h):
            h = span
        rhs(t, x, par, k1)
        while t < t1:
            remaining = t1 - t
            if remaining <= 1e-13 * max(1.0, abs(t1)):
                break
            final = h >= remaining
            hs = remaining if final else h
            dp_step(t, x, hs, par, k1, k2, k3, k4, k5, k6, k7, xt, xn)
            err = err_norm(x, xn, hs, k1, k3, k4, k5, k6, k7, rtol, atol)
            if err <= 1.0 or hs < 1e-14 * max(1.0, abs(t)):
                if has_event and event(xn, par) <= 0.0 and event(x, par) > 0.0:
                    # locate the event by bisection on the step length
                    lo = 0.0
                    hi = hs
                    for _ in range(60):
                        mid = 0.5 * (lo + hi)
                        dp_step(t, x, mid, par, k1, k2, k3, k4, k5, k6, k7, xt, xn)
                        if event(xn, par) <= 0.0:
                            hi = mid
                        else:
                            lo = mid
                        if hi - lo <= 1e-13 * max(1.0, abs(t)):
                            break
                    dp_step(t, x, hi, par, k1, k2, k3, k4, k5, k6, k7, xt, xn)
                    t += hi
                    for i in range(n):
                        x[i] = xn[i]
                    on_event(x, par)
                    stats[2] += 1
                    rhs(t, x, par, k1)
                    stats[0] += 1
                    continue
                t = t1 if final else t + hs
                for i in range(n):
                    x[i] = xn[i]
                    k1[i] = k7[i]
                stats[0] += 1
                fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err ** -0.2))
                if hs >= h or fac < 1.0:  # a shortened final step keeps the proposal
                    h = hs * fac
            else:
                stats[1] += 1
                h = hs * max(0.2, 0.9 * err ** -0.2)
        return h

    return integrate
