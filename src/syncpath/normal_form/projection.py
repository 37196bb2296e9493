"""The projection used inside compiled controllers: global, or tracked with a fallback.

A running controller knows the parameter of the closest point at its previous
evaluation; continuing from it (:meth:`Curve.track`) is cheaper than a global search and
is the only correct choice on a self-intersecting curve (MATH_NOTES.md 4), where the
global closest-point map jumps near the crossing. On a simple curve the tracked result
equals the global one wherever the closest point is unique; if tracking fails (no local
minimum in the window, e.g. after a jump of the state) the global search is used.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..geometry.curves import Curve

__all__ = ["make_projector"]


def make_projector(curve: Curve, *, tracked: bool = True, window: float | None = None):
    """Compile ``project(y, lam_hint) -> (lam, dist)`` for ``curve``.

    Parameters
    ----------
    curve : Curve
        The assigned curve.
    tracked : bool
        Continue from ``lam_hint`` when it is finite (always globally when False).
    window : float, optional
        Half width of the tracking window in the curve parameter (default P/16).

    Returns
    -------
    numba dispatcher
        ``project(y, lam_hint)``; pass ``lam_hint = nan`` for a global search. The result
        ``lam`` is continuous with the hint (unwrapped) when tracked, in ``[0, P)`` else.
    """
    k = curve.kernels
    closest = k.closest
    track = k.track
    period = float(curve.period)
    cl, cp = curve._coarse
    cl = np.ascontiguousarray(cl)
    cp = np.ascontiguousarray(cp)
    w = period / 16.0 if window is None else float(window)
    use_track = bool(tracked)

    @njit
    def project(y, lam_hint):
        if use_track and not math.isnan(lam_hint):
            lam, d, ok = track(y, lam_hint, w, period)
            if ok:
                return lam, d
        return closest(y, period, cl, cp)

    return project
