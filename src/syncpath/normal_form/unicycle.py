"""Transverse feedback linearization of the dynamic unicycle (thesis chapter 2).

Regular chart (|x4| > delta): with the path-coordinate jet of the curve,
``[eta_dd; xi_dd] = A y_dd + c`` and the unicycle's ``y_dd = b(x) u`` (``a = 0``), the
decoupling matrix is ``D = A b`` and ``u = D^-1 (v - c)`` gives ``eta_dd = v_par``,
``xi_dd = v_perp`` exactly in the whole tube (thesis (2.6)-(2.8), made exact off the
path, MATH_NOTES.md 1). With the signed-offset implicit form ``det D = x4 / (1 - kappa l)``.

Singular chart (|x4| <= delta): coordinates ``(eta, eta_dot, l, theta_tilde)`` with ``l``
the signed offset and ``theta_tilde = x3 - theta_r(lam*)`` the heading error (thesis
(2.9)-(2.10)); ``u2 = u0 + kappa eta_dot`` (so that ``theta_tilde_dot = u0``) and ``u1``
from the eta row, which keeps ``eta_dd = v_par``. On the path following manifold both
charts give the same input, so switching there is continuous.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..geometry.curve_base import Curve
from ..geometry.curve_record import _prm
from ..geometry.derivatives import circle_derivs_at_closest, derivs
from ..geometry.path_jet import path_jet_from
from ..geometry.projection import project
from ..kernel_types import as_fptr, call_p6
from ..plants.unicycle import Unicycle
from ..scratch import local1, local2

__all__ = ["INFO_FIELDS", "UnicycleNormalForm", "UnicycleState"]

#: Layout of the ``info`` array filled by the compiled ``linearize`` kernel.
INFO_FIELDS = ("lam", "l", "theta_tilde", "kappa", "dist")


@dataclass(frozen=True)
class UnicycleState:
    """Path coordinates of a unicycle state (both charts' variables)."""

    lam: float
    eta: float
    eta_dot: float
    xi1: float
    xi1_dot: float
    l: float
    theta_tilde: float
    det_D: float  # noqa: N815 (the thesis's D)
    dist: float


@njit(cache=True, inline="always")
def linearize(C, P, x, lam_hint, window, z, zd, D, drift, info):
    """Regular-chart normal form and singular-chart variables of unicycle state x.

    C is the curve record, P the plant record. Fills z = (eta, xi1), zd, D (2, 2) and
    drift (2,) with [eta_dd; xi1_dd] = D u + drift, and info = (lam, l, theta_tilde,
    kappa, dist).
    """
    y = local1(2)
    ydot = local1(2)
    a = local1(2)
    b = local2(2, 2)
    call_p6(P[5], x.ctypes, as_fptr(P[3]), y.ctypes, ydot.ctypes, a.ctypes, b.ctypes)
    lam, dist = project(C, y, lam_hint, window)
    A = local2(2, 2)
    c = local1(2)
    S = local2(4, 2)  # sigma and its first three lam-derivatives, for the jet and info
    if not (C[0] == 0 and _prm(C)[0] == _prm(C)[1] and circle_derivs_at_closest(C, y, S)):
        derivs(C, lam, S)
    path_jet_from(C, S, y, ydot, lam, z, zd, A, c)
    for i in range(2):
        drift[i] = c[i] + A[i, 0] * a[0] + A[i, 1] * a[1]
        for j in range(2):
            D[i, j] = A[i, 0] * b[0, j] + A[i, 1] * b[1, j]
    n = math.sqrt(S[1, 0] * S[1, 0] + S[1, 1] * S[1, 1])
    tx = S[1, 0] / n
    ty = S[1, 1] / n
    # theta_tilde = x3 - theta_r wrapped to (-pi, pi]: the angle from the tangent to the
    # heading e = (cos x3, sin x3), which is the plant jet's b[:, 0]
    info[0] = lam
    info[1] = -ty * (y[0] - S[0, 0]) + tx * (y[1] - S[0, 1])
    info[2] = math.atan2(tx * b[1, 0] - ty * b[0, 0], tx * b[0, 0] + ty * b[1, 0])
    info[3] = (S[1, 0] * S[2, 1] - S[1, 1] * S[2, 0]) / (n * n * n)
    info[4] = dist


@njit(cache=True, error_model="numpy")
def feedback(chart, v_par, v2, zd, D, drift, info, u):
    """u for chart 0 (v2 = v_perp) or chart 1 (v2 = u0, so that theta_tilde_dot = u0).

    A singular decoupling matrix (chart 1 with the heading perpendicular to the curve:
    D[0, 0] = 0) gives inf or NaN, never an exception: this runs inside compiled
    callbacks, and the integrator stops on non-finite values with its reason.
    """
    if chart == 0:
        r0 = v_par - drift[0]
        r1 = v2 - drift[1]
        det = D[0, 0] * D[1, 1] - D[0, 1] * D[1, 0]
        u[0] = (D[1, 1] * r0 - D[0, 1] * r1) / det
        u[1] = (-D[1, 0] * r0 + D[0, 0] * r1) / det
    else:
        u[1] = v2 + info[3] * zd[0]
        u[0] = (v_par - drift[0] - D[0, 1] * u[1]) / D[0, 0]


class UnicycleNormalForm:
    """Exact normal form of the dynamic unicycle for one assigned planar curve.

    Parameters
    ----------
    curve : Curve
        Planar closed curve (p = 2).
    plant : Unicycle, optional
        The vehicle model (default ``Unicycle()``).
    window : float, optional
        Tracking window of the projection in the curve parameter (default P/16).

    Notes
    -----
    The compiled kernels of this module serve controllers: :func:`linearize` (coordinates,
    decoupling matrix and drift of the regular chart, and the singular chart's variables in
    ``info``, fields :data:`INFO_FIELDS`) and :func:`feedback`: chart 0 (regular; ``v2`` is
    ``v_perp``) or chart 1 (singular; ``v2`` is ``u0``, the heading-error rate).
    """

    def __init__(
        self, curve: Curve, plant: Unicycle | None = None, *, window: float | None = None
    ) -> None:
        if curve.p != 2:
            raise ValueError(f"the unicycle follows planar curves, got a curve in R^{curve.p}")
        self.curve = curve
        self.plant = plant or Unicycle()
        self.window = curve.default_window if window is None else float(window)
        self.length = curve.length

    def _linearize(self, x, lam_hint: float):
        z, zd, D, drift, info = (
            np.empty(2),
            np.empty(2),
            np.empty((2, 2)),
            np.empty(2),
            np.empty(5),
        )
        linearize(
            self.curve.record,
            self.plant.record,
            np.ascontiguousarray(x, dtype=float),
            float(lam_hint),
            self.window,
            z,
            zd,
            D,
            drift,
            info,
        )
        return z, zd, D, drift, info

    def state(self, x, lam_hint: float = math.nan) -> UnicycleState:
        """Path coordinates of state ``x`` (shape (4,)) in both charts."""
        z, zd, D, _, info = self._linearize(x, lam_hint)
        return UnicycleState(
            lam=info[0],
            eta=z[0] % self.length,
            eta_dot=zd[0],
            xi1=z[1],
            xi1_dot=zd[1],
            l=info[1],
            theta_tilde=info[2],
            det_D=D[0, 0] * D[1, 1] - D[0, 1] * D[1, 0],
            dist=info[4],
        )

    def feedback(
        self, x, v_par: float, v2: float, chart: int = 0, lam_hint: float = math.nan
    ) -> np.ndarray:
        """Input u = (u1, u2) that imposes ``eta_dd = v_par`` and, in chart 0,
        ``xi1_dd = v2`` (in chart 1, ``theta_tilde_dot = v2``)."""
        _, zd, D, drift, info = self._linearize(x, lam_hint)
        u = np.empty(2)
        feedback(int(chart), float(v_par), float(v2), zd, D, drift, info, u)
        return u

    def decoupling_matrix(self, x, lam_hint: float = math.nan) -> tuple[np.ndarray, np.ndarray]:
        """(D, drift) of the regular chart: ``[eta_dd; xi_dd] = D u + drift``."""
        _, _, D, drift, _ = self._linearize(x, lam_hint)
        return D, drift
