"""The metrics of the report: 2% settling times (sampled and exact) and steady-state errors."""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache
from typing import Any

import numpy as np

from .common import BAND, TAIL_FRACTION

__all__ = [
    "analytic_settling_time",
    "error_metrics",
    "linear_solution",
    "settling_time",
    "settling_time_initial",
    "steady_state",
]


# --------------------------------------------------------------------------- metrics


def settling_time(t: np.ndarray, signal: np.ndarray, band: float = BAND) -> float | None:
    """2% settling time: the last time ``|signal|`` is above ``band`` times its peak.

    The reference is the largest magnitude over the run (``max |signal|``), so that the
    criterion is defined for errors that start at 0 (every orientation error of Table 5.2
    but one). When the peak is the initial value it is the contract's ``settling_time``
    (2% of the initial magnitude). The band crossing is interpolated linearly between
    samples.

    Returns
    -------
    float or None
        None if the signal is identically 0 or still outside the band at the end.
    """
    s = np.abs(np.asarray(signal, dtype=float))
    ref = float(np.max(s)) if s.size else 0.0
    if not (ref > 0.0 and math.isfinite(ref)):
        return None
    thr = band * ref
    above = s > thr
    if above[-1]:
        return None
    idx = np.flatnonzero(above)
    i = int(idx[-1])
    a, b = s[i], s[i + 1]
    frac = (a - thr) / (a - b) if a != b else 0.0
    return float(t[i] + frac * (t[i + 1] - t[i]))


def settling_time_initial(t: np.ndarray, signal: np.ndarray) -> float | None:
    from ..sim.metrics import settling_time as contract_settling_time

    return contract_settling_time(np.asarray(t), np.asarray(signal, dtype=float))


def linear_solution(K1: float, K2: float, x0: float, v0: float) -> Callable[[Any], np.ndarray]:
    """``t -> x(t)``, the exact solution of ``x'' = K2 x' + K1 x`` from ``(x0, v0)``."""
    from ..control.transversal import linear_response

    return lambda t: linear_response(K1, K2, x0, v0, t)


def analytic_settling_time(K1: float, K2: float, x0: float, v0: float, *, band: float = BAND,
                           derivative: bool = False) -> float | None:
    """Exact 2% settling time of ``x'' = K2 x' + K1 x`` from ``(x0, v0)``.

    The same criterion as :func:`settling_time` (the last time ``|x|`` is above ``band``
    times its peak over ``t >= 0``), on the exact solution
    (:func:`syncpath.control.transversal.linear_response`): a dense grid brackets the peak
    and the last band crossing, and Brent's method refines both to 1e-13 s.

    Parameters
    ----------
    K1, K2 : float
        Gains, both negative.
    x0, v0 : float
        Initial value and rate.
    derivative : bool
        Settle ``x'`` instead of ``x``: it solves the same equation from
        ``(v0, K1 x0 + K2 v0)``.

    Returns
    -------
    float or None
        None for the zero solution or an unstable system.
    """
    if derivative:
        x0, v0 = v0, K1 * x0 + K2 * v0
    if x0 == 0.0 and v0 == 0.0:
        return None
    # the criterion is invariant under scaling the solution (sign included): solve for the
    # start scaled to x0 = 1 (or v0 = 1), once per distinct ratio
    scale = x0 if x0 != 0.0 else v0
    return _analytic_settling_time(float(K1), float(K2), float(x0 / scale), float(v0 / scale),
                                   float(band))


@lru_cache(maxsize=256)
def _analytic_settling_time(K1: float, K2: float, x0: float, v0: float,
                            band: float) -> float | None:
    from scipy.optimize import brentq

    poles = np.roots([1.0, -K2, -K1])
    sigma = -float(np.max(poles.real))
    if not sigma > 0.0:
        return None
    y = linear_solution(K1, K2, x0, v0)
    dy = linear_solution(K1, K2, v0, K1 * x0 + K2 * v0)

    def f(s: float) -> float:
        return float(y(s))

    t = np.linspace(0.0, 60.0 / sigma, 600001)
    a = np.abs(y(t))
    k = int(np.argmax(a))
    if 0 < k < t.size - 1:
        tp = brentq(lambda s: float(dy(s)), t[k - 1], t[k + 1], xtol=1e-14, rtol=1e-15)
        peak = abs(f(tp))
    else:
        peak = float(a[k])
    thr = band * peak
    above = np.flatnonzero(a > thr)
    if above.size == 0:
        return 0.0
    i = int(above[-1])
    if i == t.size - 1:
        return None
    sign = math.copysign(1.0, f(t[i]))
    return float(brentq(lambda s: sign * f(s) - thr, t[i], t[i + 1], xtol=1e-14, rtol=1e-15))


def steady_state(t: np.ndarray, signal: np.ndarray) -> dict[str, float]:
    """The steady-state error: the value at the end of the horizon, and the tail maximum.

    Returns
    -------
    dict
        ``final`` (signed value at ``t[-1]``), ``max_abs_tail`` (largest magnitude over
        the last 10% of the horizon) and ``tail_start`` (s).
    """
    s = np.asarray(signal, dtype=float)
    t0 = float(t[-1] - TAIL_FRACTION * (t[-1] - t[0]))
    tail = t >= t0 - 1e-12
    return {"final": float(s[-1]), "max_abs_tail": float(np.max(np.abs(s[tail]))),
            "tail_start": t0}


def error_metrics(t: np.ndarray, s: np.ndarray) -> dict[str, Any]:
    s = np.asarray(s, dtype=float)
    return {
        "initial": float(s[0]),
        "peak_abs": float(np.max(np.abs(s))),
        "settling_time": settling_time(t, s),
        "settling_time_initial_reference": settling_time_initial(t, s),
        "steady_state": steady_state(t, s),
    }
