"""Transverse feedback linearization of fully actuated Euler-Lagrange systems (chapter 3).

Outputs: ``z = (eta, xi_1, ..., xi_{p-1}, w_1, ..., w_{N-p})`` where ``eta, xi`` are the
path coordinates of the task output ``y = h(q)`` and ``w`` are extra virtual outputs that
resolve kinematic redundancy (joint coordinates, e.g. the 4-DOF arm's wrist ``q4``,
thesis (3.12)-(3.14)). With ``y_dd = a_y + b_y tau`` from the plant, the path jet
``[eta_dd; xi_dd] = A y_dd + c`` and ``q_dd = a_q + b_q tau``, the decoupling matrix is

    D = [A b_y; b_q[extra]],   drift = [A a_y + c; a_q[extra]],

and ``tau = D^-1 (v - drift)`` makes every output a double integrator,
``z_dd = v``, exactly in the tube (thesis (3.9)-(3.10), (3.13)-(3.14), with the exact
projection derivative of MATH_NOTES.md 1). D is invertible where the conditions of
Lemma 3.2.2 hold; :meth:`EulerLagrangeNormalForm.check_along` checks them along the curve.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from ..geometry.curve_base import Curve
from ..geometry.path_jet import path_jet
from ..geometry.projection import project
from ..kernel_types import as_fptr, call_p4, call_p6
from ..plants.euler_lagrange import EulerLagrangeSystem
from ..scratch import local1, local2

__all__ = ["EulerLagrangeNormalForm"]


class EulerLagrangeNormalForm:
    """Exact normal form of a fully actuated Euler-Lagrange system for one curve.

    Parameters
    ----------
    curve : Curve
        Closed curve in the task space R^p (p = plant.n_outputs).
    plant : EulerLagrangeSystem
        Fully actuated (``n_inputs = n_dof``) with compiled kernels.
    extra_joints : sequence of int
        Indices (0-based) of the joints used as extra virtual outputs, ``N - p`` of them.
    window : float, optional
        Tracking window of the projection in the curve parameter (default P/16).

    Notes
    -----
    The compiled kernel :func:`linearize` fills the outputs
    ``z = (eta, xi_1..xi_{p-1}, w..)`` (N,), their rates, ``D`` (N, N) and ``drift`` (N,)
    with ``z_dd = D tau + drift``, and ``info = (lam, dist)``.
    """

    def __init__(
        self,
        curve: Curve,
        plant: EulerLagrangeSystem,
        extra_joints: Sequence[int] = (),
        *,
        window: float | None = None,
    ) -> None:
        N, m, p = plant.n_dof, plant.n_inputs, plant.n_outputs
        if m != N:
            raise ValueError(
                f"the normal form needs a fully actuated system (m = N), got m = {m}, N = {N}"
            )
        if curve.p != p:
            raise ValueError(f"the curve is in R^{curve.p} but the plant's output is in R^{p}")
        extra = tuple(int(j) for j in extra_joints)
        if len(extra) != N - p:
            raise ValueError(f"expected {N - p} extra virtual outputs (N - p), got {len(extra)}")
        if any(not 0 <= j < N for j in extra) or len(set(extra)) != len(extra):
            raise ValueError(
                f"extra_joints must be distinct joint indices in [0, {N}), got {extra}"
            )
        plant.record  # noqa: B018 - raises if the plant has no compiled kernels
        self.curve = curve
        self.plant = plant
        self.extra_joints = extra
        self.n = N
        self.p = p
        self.extra = np.array(extra, dtype=np.int64)
        self.window = curve.default_window if window is None else float(window)
        self.length = curve.length

    def _linearize(self, x, lam_hint: float):
        N = self.n
        z, zd, D, drift, info = (
            np.empty(N),
            np.empty(N),
            np.empty((N, N)),
            np.empty(N),
            np.empty(2),
        )
        linearize(
            self.curve.record,
            self.plant.record,
            self.extra,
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

    def output_names(self) -> list[str]:
        """Names of the entries of z: eta, xi1.., and the extra joints (q<j+1>)."""
        return (
            ["eta"]
            + [f"xi{k}" for k in range(1, self.p)]
            + [self.plant.state_names[j] for j in self.extra_joints]
        )

    def coordinates(self, x, lam_hint: float = math.nan) -> dict[str, float]:
        """Normal-form coordinates of ``x``: ``{name: value, name_dot: rate}``, lam, dist."""
        z, zd, _, _, info = self._linearize(x, lam_hint)
        out = {"lam": float(info[0]), "dist": float(info[1])}
        for name, a, b in zip(self.output_names(), z, zd, strict=True):
            out[name] = float(a)
            out[f"{name}_dot"] = float(b)
        out["eta"] %= self.length
        return out

    def feedback(self, x, v, lam_hint: float = math.nan) -> np.ndarray:
        """Input ``tau`` imposing ``z_dd = v`` (v ordered as :meth:`output_names`)."""
        _, _, D, drift, _ = self._linearize(x, lam_hint)
        return np.linalg.solve(D, np.asarray(v, dtype=float) - drift)

    def decoupling(self, x, lam_hint: float = math.nan) -> tuple[np.ndarray, np.ndarray]:
        """(D, drift) with ``z_dd = D tau + drift``."""
        _, _, D, drift, _ = self._linearize(x, lam_hint)
        return D, drift

    def check_along(
        self, configuration, n: int = 400, cond_max: float = 1e8
    ) -> list[tuple[float, float, float]]:
        """Where along the curve the decoupling matrix is singular (Lemma 3.2.2).

        Parameters
        ----------
        configuration : callable
            ``configuration(y) -> q`` (N,): the configuration used at the curve point y
            (e.g. the arm's inverse kinematics with its wrist at the set point).
        n : int
            Number of samples along the curve.
        cond_max : float
            Largest acceptable condition number of D.

        Returns
        -------
        list of (s_start, s_end, worst_cond)
            Arc-length intervals (m) where cond(D) exceeds ``cond_max`` (or D is not
            finite), with the worst condition number found there; empty when the
            relative-degree conditions hold along the whole curve.
        """
        c = self.curve
        lam = np.linspace(0.0, c.period, n, endpoint=False)
        s = c.arc_length(lam)
        pts = c(lam)
        conds = np.empty(n)
        for i in range(n):
            q = np.asarray(configuration(pts[i]), dtype=float)
            x = np.concatenate([q, np.zeros(self.n)])
            D, _ = self.decoupling(x, lam_hint=float(lam[i]))
            conds[i] = np.linalg.cond(D) if np.all(np.isfinite(D)) else np.inf
        bad = ~(conds <= cond_max)
        out: list[tuple[float, float, float]] = []
        i = 0
        while i < n:
            if bad[i]:
                j = i
                while j + 1 < n and bad[j + 1]:
                    j += 1
                out.append((float(s[i]), float(s[j]), float(np.max(conds[i : j + 1]))))
                i = j + 1
            else:
                i += 1
        return out


@njit(cache=True)
def linearize(C, P, ex, x, lam_hint, window, z, zd, D, drift, info):
    """z = (eta, xi.., w..) (N,), zd, D (N, N), drift (N,) with z_dd = D tau + drift.

    C is the curve record, P the plant record, ex the extra joints; info = (lam, dist).
    """
    nx = P[0]
    N = nx // 2
    p = P[2]
    y = local1(p)
    yd = local1(p)
    ay = local1(p)
    by = local2(p, N)
    call_p6(P[5], x.ctypes, as_fptr(P[3]), y.ctypes, yd.ctypes, ay.ctypes, by.ctypes)
    lam, dist = project(C, y, lam_hint, window)
    A = local2(p, p)
    c = local1(p)
    zp = local1(p)
    zdp = local1(p)
    path_jet(C, y, yd, lam, zp, zdp, A, c)
    for i in range(p):
        z[i] = zp[i]
        zd[i] = zdp[i]
        f = c[i]
        for k in range(p):
            f += A[i, k] * ay[k]
        drift[i] = f
        for j in range(N):
            s = 0.0
            for k in range(p):
                s += A[i, k] * by[k, j]
            D[i, j] = s
    nw = ex.shape[0]
    if nw > 0:
        aq = local1(N)
        bq = local2(N, N)
        call_p4(P[6], x.ctypes, as_fptr(P[3]), aq.ctypes, bq.ctypes)
        for r in range(nw):
            jj = ex[r]
            z[p + r] = x[jj]
            zd[p + r] = x[N + jj]
            drift[p + r] = aq[jj]
            for j in range(N):
                D[p + r, j] = bq[jj, j]
    info[0] = lam
    info[1] = dist
