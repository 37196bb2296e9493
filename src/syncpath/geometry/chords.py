"""Self-intersections and bottlenecks of a curve: candidate chords and their refinement.

Local minima of the sampled squared distance between points of the curve, away from the
diagonal band (:func:`_pair_candidates`, one compiled pass over the pairs), and Newton's
method that refines one of them to a doubly normal chord or a crossing
(:func:`_refine_pair`); :mod:`.checks` tells them apart and gives the reach.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:
    from .curve_base import Curve


def _pair_candidates(X: np.ndarray, s: np.ndarray, L: float, sep_min: float,
                     d2_max: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local minima of the sampled squared distance away from the diagonal band.

    Parameters
    ----------
    X : ndarray, shape (n, p)
        Sample points.
    s : ndarray, shape (n,)
        Their arc lengths in [0, L) (m).
    L : float
        Length (m).
    sep_min : float
        Pairs closer than this along the curve are excluded (m).
    d2_max : float
        Only minima with squared distance below this are returned (m^2).

    Returns
    -------
    i, j, d2 : ndarray, shape (m,)
        Index pairs with ``i < j`` whose 8 neighbours on the (periodic) sample grid are all
        outside the band and not smaller, in increasing order of (i, j).
    """
    X = np.ascontiguousarray(X, dtype=np.float64)
    s = np.ascontiguousarray(s, dtype=np.float64)
    ii, jj, dd = _pair_kernel(X, s, float(L), float(sep_min), float(d2_max))
    return np.asarray(ii, dtype=int), np.asarray(jj, dtype=int), np.asarray(dd, dtype=float)


@njit(cache=True, inline="always")
def _banded_d2(X, s, L, sep_min, i, j):
    """|X_i - X_j|^2, or inf when i and j are closer than sep_min along the curve."""
    ds = abs(s[i] - s[j])
    if min(ds, L - ds) < sep_min:
        return np.inf
    acc = 0.0
    for k in range(X.shape[1]):
        e = X[i, k] - X[j, k]
        acc += e * e
    return acc


@njit(cache=True)
def _pair_kernel(X, s, L, sep_min, d2_max):  # pragma: no cover - compiled
    """The pairs of :func:`_pair_candidates`, one pass over the upper triangle (O(n^2)
    distances, no n x n matrix)."""
    n = X.shape[0]
    out_i = [0]
    out_j = [0]
    out_d = [0.0]
    for i in range(n):
        for j in range(i + 1, n):
            c = _banded_d2(X, s, L, sep_min, i, j)
            if not c < d2_max:
                continue
            ok = True
            for r in range(-1, 2):
                a = (i + r) % n
                for sh in range(-1, 2):
                    if r == 0 and sh == 0:
                        continue
                    v = _banded_d2(X, s, L, sep_min, a, (j + sh) % n)
                    if not (c <= v and v < np.inf):
                        ok = False
                        break
                if not ok:
                    break
            if ok:
                out_i.append(i)
                out_j.append(j)
                out_d.append(c)
    return np.array(out_i[1:]), np.array(out_j[1:]), np.array(out_d[1:])


def _refine_pair(c: Curve, a: float, b: float, hmax: float) -> tuple[float, float]:
    """Newton's method on the gradient of |sigma(a) - sigma(b)|^2 / 2 (steps <= hmax)."""
    period = float(c.period)
    for _ in range(60):
        D = c.derivatives(np.array([a, b]), 2)
        r = D[0, 0] - D[0, 1]
        A, B = D[1, 0], D[1, 1]
        g = np.array([A @ r, -(B @ r)])
        ab = -(A @ B)
        H = np.array([[A @ A + D[2, 0] @ r, ab], [ab, B @ B - D[2, 1] @ r]])
        try:
            step = np.linalg.solve(H, g)
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(H, g, rcond=None)[0]
        big = float(np.max(np.abs(step)))
        if not math.isfinite(big):
            break
        if big > hmax:
            step *= hmax / big
        a -= float(step[0])
        b -= float(step[1])
        if big < 1e-13 * period:
            break
    return a, b
