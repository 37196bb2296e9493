"""Functions sampled over one period of a curve's parameter: minima, runs, refinement.

Parameters wrapped into ``[0, P)`` and their distance modulo the period, the local minima
and the runs of True of periodic sequences, and the bounded Brent search that refines a
sampled minimum (used by :mod:`.checks`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def _wrap(lam: float, period: float) -> float:
    w = float(lam) % period
    return 0.0 if w >= period else w


def _pdist(x: float, y: float, period: float) -> float:
    """Distance of two parameters modulo the period."""
    d = (x - y) % period
    return min(d, period - d)


def _local_minima(f: np.ndarray) -> np.ndarray:
    """Indices of the local minima (<= both neighbours) of a periodic sequence."""
    return np.nonzero((f <= np.roll(f, 1)) & (f <= np.roll(f, -1)))[0]


def _refine_min(f: Callable[[float], float], lam0: float, h: float,
                f0: float | None = None) -> tuple[float, float]:
    """Bounded Brent search for a minimum of ``f`` in ``[lam0 - h, lam0 + h]``.

    The search runs in the local coordinate ``u = lam - lam0`` so that Brent's relative
    tolerance (sqrt(eps) |u|) is relative to ``h``, not to ``lam``.
    """
    from scipy.optimize import minimize_scalar  # 0.3 s to import: only when a minimum is refined

    res = minimize_scalar(lambda u: f(lam0 + u), bounds=(-h, h), method="bounded",
                          options={"xatol": 1e-12 * h, "maxiter": 200})
    f0 = f(lam0) if f0 is None else f0
    if f0 <= res.fun:
        return lam0, f0
    return lam0 + float(res.x), float(res.fun)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs ``(start, length)`` of True in a periodic boolean array."""
    n = mask.shape[0]
    if mask.all():
        return [(0, n)]
    if not mask.any():
        return []
    start = int(np.argmin(mask))  # a False entry: runs do not wrap past it
    m = np.roll(mask, -start)
    out = []
    i = 0
    while i < n:
        if m[i]:
            j = i
            while j < n and m[j]:
                j += 1
            out.append(((i + start) % n, j - i))
            i = j
        else:
            i += 1
    return out
