"""Workspace checks of a redundant arm along a curve, for any URDF arm.

The arm follows a curve in R^3 with ``N`` joints; ``N - 3`` of them (the *extra* joints)
are held at set points as extra virtual outputs, the other three (the *moving* joints) place
the end effector. Before a run, :func:`check_curve` samples the curve and solves the inverse
kinematics of the moving joints with the extra joints at their set points, by continuation
along the curve (each sample's Newton iteration starts from the previous sample's
solution, so that the solution stays on one branch), and reports the arc-length intervals
where

* no solution is found (the point is out of reach with these set points), or
* the 3x3 Jacobian of the moving joints is (nearly) singular: there the decoupling matrix
  of the normal form, ``D = [A J; E] M^-1`` (``E`` selects the extra joints' rows), is
  singular, since ``det [J; E] = +- det J_moving`` (Lemma 3.2.2 fails);

and, separately, where the solution leaves the URDF's joint limits (the controller's model
has no limits; this is reported as a warning). :func:`suggest_setpoints` searches set points
of the extra joints for which the whole curve passes.

The Newton iterations run compiled (:func:`ik_along`), one kernel for every arm.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from . import rigid_body as rb
from .arm4_reach import ArcInterval
from .rigid_body_layout import BLOCK, HEADER

__all__ = ["CurveIK", "check_curve", "ik_along", "ik_point", "solve_curve_ik",
           "suggest_setpoints"]

FloatArray = np.ndarray

#: Newton: position tolerance (m) and iteration cap per sample.
IK_TOL = 1e-10
IK_MAX_ITER = 60


@njit(cache=True)
def _newton(p, x, moving, target, tol, max_iter):
    """Damped Newton on the moving joints of x (in place); returns (ok, sigma_min)."""
    N = int(p[1])
    y = np.empty(3)
    J = np.empty((3, N))
    Jm = np.empty((3, 3))
    e = np.empty(3)
    ok = False
    for _ in range(max_iter):
        rb.position_jacobian(x, p, y, J)
        err = 0.0
        for r in range(3):
            e[r] = target[r] - y[r]
            err += e[r] * e[r]
        if math.sqrt(err) < tol:
            ok = True
            break
        for r in range(3):
            for c in range(3):
                Jm[r, c] = J[r, moving[c]]
        # Levenberg-Marquardt step (J^T J + mu 1) d = J^T e, mu small near singularities
        JtJ = Jm.T @ Jm
        mu = 1e-12 * (JtJ[0, 0] + JtJ[1, 1] + JtJ[2, 2]) + 1e-14
        for i in range(3):
            JtJ[i, i] += mu
        d = np.linalg.solve(JtJ, Jm.T @ e)
        step = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        if step > 0.5:  # limit the step (rad or m) to stay on the branch
            d *= 0.5 / step
        for c in range(3):
            x[moving[c]] += d[c]
    rb.position_jacobian(x, p, y, J)
    for r in range(3):
        for c in range(3):
            Jm[r, c] = J[r, moving[c]]
    ev = np.linalg.eigvalsh(Jm.T @ Jm)
    return ok, math.sqrt(max(ev[0], 0.0))


@njit(cache=True)
def ik_along(p, pts, moving, q_start, start, tol, max_iter, Q, ok, sigma):
    """Continuation around a closed sampled curve from sample ``start``.

    ``Q`` (n, N) <- solutions (moving joints solved, the others as in ``q_start``), ``ok``
    (n,) <- converged, ``sigma`` (n,) <- smallest singular value of the moving joints'
    Jacobian. After a failure the next sample restarts from the last solution found.
    """
    n = pts.shape[0]
    N = int(p[1])
    x = np.zeros(2 * N)
    for i in range(N):
        x[i] = q_start[i]
    last = x.copy()
    for k in range(n):
        i = (start + k) % n
        for j in range(N):
            x[j] = last[j]
        good, s = _newton(p, x, moving, pts[i], tol, max_iter)
        ok[i] = good
        sigma[i] = s
        for j in range(N):
            Q[i, j] = x[j]
        if good:
            for j in range(N):
                last[j] = x[j]


def ik_point(arm: Any, y: Any, q_seed: Any, extra: Sequence[int],
             tol: float = IK_TOL) -> tuple[FloatArray, bool]:
    """Joint positions reaching ``y`` (3,) from ``q_seed`` (N,), the ``extra`` joints kept.

    Returns ``(q, converged)``.
    """
    moving = _moving(arm.n_dof, extra)
    x = np.zeros(2 * arm.n_dof)
    x[: arm.n_dof] = np.asarray(q_seed, dtype=float)
    ok, _ = _newton(arm.params_array, x, moving, np.asarray(y, dtype=float), tol, IK_MAX_ITER)
    return x[: arm.n_dof].copy(), bool(ok)


def _moving(N: int, extra: Sequence[int]) -> np.ndarray:
    moving = np.array([j for j in range(N) if j not in set(extra)], dtype=np.int64)
    if moving.size != 3:
        raise ValueError(f"expected N - 3 = {N - 3} extra joints, got {len(extra)}")
    return moving


@dataclass
class CurveIK:
    """Inverse kinematics along a sampled curve.

    Attributes
    ----------
    q : ndarray, shape (n, N)
        Configurations (rad or m); meaningful where ``ok``.
    ok : ndarray of bool, shape (n,)
        Converged to the curve point (1e-10 m).
    sigma : ndarray, shape (n,)
        Smallest singular value of the moving joints' 3x3 Jacobian (m/rad).
    in_limits : ndarray of bool, shape (n,)
        Within the URDF's joint limits.
    """

    q: FloatArray
    ok: np.ndarray
    sigma: FloatArray
    in_limits: np.ndarray


def solve_curve_ik(arm: Any, points: Any, extra: Sequence[int], setpoints: Sequence[float],
                   seeds: Sequence[Any], start: int = 0) -> CurveIK:
    """Continuation IK along ``points`` (n, 3) with the ``extra`` joints at ``setpoints``.

    Each seed (N,) is tried at sample ``start`` until one converges; the continuation then
    goes once around the (closed) curve. With no converging seed nothing is reachable.
    """
    pts = np.ascontiguousarray(points, dtype=float)
    n, N = pts.shape[0], arm.n_dof
    moving = _moving(N, extra)
    Q = np.full((n, N), np.nan)
    ok = np.zeros(n, dtype=np.bool_)
    sigma = np.zeros(n)
    for seed in seeds:
        q0 = np.asarray(seed, dtype=float).copy()
        q0[list(extra)] = setpoints
        qs, good = ik_point(arm, pts[start], q0, extra)
        if good:
            ik_along(arm.params_array, pts, moving, qs, start, IK_TOL, IK_MAX_ITER, Q, ok, sigma)
            break
    in_limits = np.all((Q >= arm.lower - 1e-9) & (Q <= arm.upper + 1e-9), axis=1) & ok
    return CurveIK(Q, ok, sigma, in_limits)


def _runs(mask: np.ndarray, s: FloatArray) -> list[tuple[float, float, int, int]]:
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    ends = np.concatenate([idx[breaks], [idx[-1]]])
    return [(float(s[a]), float(s[b]), int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


def arm_scale(arm: Any) -> float:
    """A length scale of the arm (m): the distance from the base to the end effector summed
    over the joint placements of its chain, used for the singularity threshold."""
    p = arm.params_array
    b = int(p[6])
    total = float(np.linalg.norm(p[7:10]))
    while b >= 0:
        base = HEADER + b * BLOCK
        total += float(np.linalg.norm(p[base + 12: base + 15]))
        b = int(p[base])
    return max(total, 1e-9)


def check_curve(arm: Any, points: Any, arclength: Any, extra: Sequence[int],
                setpoints: Sequence[float], seeds: Sequence[Any], *, start: int = 0,
                sigma_tol: float | None = None) -> tuple[list[ArcInterval], list[ArcInterval],
                                                         CurveIK]:
    """Arc-length intervals where the curve is unreachable or singular, and where the
    solution leaves the joint limits.

    Parameters
    ----------
    arm : UrdfArm
    points : array-like, shape (n, 3)
        Samples of the closed curve (m).
    arclength : array-like, shape (n,)
        Their arc-length positions (m).
    extra : sequence of int
        The extra joints (N - 3), held at ``setpoints`` (rad or m).
    seeds : sequence of array-like (N,)
        Starting configurations tried at sample ``start`` (e.g. the initial joints).
    sigma_tol : float, optional
        Threshold on the smallest singular value of the moving joints' Jacobian (m/rad);
        default ``1e-3 * arm_scale(arm)``.

    Returns
    -------
    failures : list of ArcInterval
        Unreachable or singular runs of samples (empty when the curve passes).
    limits : list of ArcInterval
        Runs where the reachable solution is outside the URDF's joint limits.
    ik : CurveIK
    """
    s = np.asarray(arclength, dtype=float)
    ik = solve_curve_ik(arm, points, extra, setpoints, seeds, start)
    tol = 1e-3 * arm_scale(arm) if sigma_tol is None else float(sigma_tol)
    unreachable = ~ik.ok
    singular = ik.ok & (ik.sigma < tol)
    failures = []
    for a, b, i, j in _runs(unreachable | singular, s):
        why = []
        if unreachable[i : j + 1].any():
            why.append("no inverse kinematics solution (out of reach with these set points)")
        if singular[i : j + 1].any():
            why.append(f"the moving joints' Jacobian is singular (smallest singular value "
                       f"{float(np.min(ik.sigma[i : j + 1])):.3g} < {tol:.3g} m/rad), so is the "
                       "decoupling matrix")
        failures.append(ArcInterval(a, b, "; ".join(why)))
    limits = [ArcInterval(a, b, "outside the URDF's joint limits")
              for a, b, _, _ in _runs(ik.ok & ~ik.in_limits, s)]
    return failures, limits, ik


def suggest_setpoints(arm: Any, points: Any, extra: Sequence[int], current: Sequence[float],
                      seeds: Sequence[Any], *, n_random: int = 48, seed: int = 0,
                      sigma_tol: float | None = None, start: int = 0,
                      limit: int = 3) -> list[FloatArray]:
    """Set points of the extra joints for which the curve passes :func:`check_curve`.

    Candidates: each extra joint moved alone over 13 values in its range (limits, or
    [-pi, pi]), then ``n_random`` uniform samples of all of them (fixed ``seed``). Points are
    subsampled to at most 256. Returns up to ``limit`` set-point vectors, those closest to
    ``current`` first.
    """
    pts = np.ascontiguousarray(points, dtype=float)
    if pts.shape[0] > 256:
        pts = pts[:: -(-pts.shape[0] // 256)]
    s = np.arange(pts.shape[0], dtype=float)
    lo = np.array([arm.lower[j] if math.isfinite(arm.lower[j]) else -math.pi for j in extra])
    hi = np.array([arm.upper[j] if math.isfinite(arm.upper[j]) else math.pi for j in extra])
    cur = np.asarray(current, dtype=float)
    cands: list[FloatArray] = []
    for k in range(len(extra)):
        for v in np.linspace(lo[k], hi[k], 13):
            c = cur.copy()
            c[k] = v
            cands.append(c)
    rng = np.random.default_rng(seed)
    cands += list(rng.uniform(lo, hi, size=(n_random, len(extra))))
    found: list[FloatArray] = []
    for c in cands:
        fails, _, _ = check_curve(arm, pts, s, extra, c, seeds, start=start,
                                  sigma_tol=sigma_tol)
        if not fails:
            found.append(np.asarray(c, dtype=float))
    found.sort(key=lambda c: float(np.linalg.norm(c - cur)))
    return found[:limit]
