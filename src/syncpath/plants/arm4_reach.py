"""Reachability of curves by the thesis's 4-DOF arm with its wrist held at a set point.

The arc-length intervals of a sampled curve that the arm cannot follow (outside the
reachable shell, near its boundary or the base axis, near a singularity), and the wrist
set points for which a curve passes, as methods that :class:`~.arm4.Arm4` inherits.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

__all__ = ["ArcInterval", "Arm4Reachability", "ReachabilityError"]

FloatArray = np.ndarray


class ReachabilityError(ValueError):
    """A task-space point or curve is outside the arm's reachable set."""


class ArcInterval(NamedTuple):
    """An arc-length interval ``[start, end]`` (m) of a curve that fails a check.

    Attributes
    ----------
    start, end : float
        Arc-length positions (m) of the first and last offending samples.
    reason : str
        What fails there (outside the shell, near a singularity, ...).
    """

    start: float
    end: float
    reason: str


class Arm4Reachability:
    """The reachability methods of :class:`~.arm4.Arm4` (a mixin; it reads the arm's
    ``lengths``, ``d1`` and :meth:`~.arm4.Arm4.wrist_link`)."""

    def check_reachable(
        self,
        points: Any,
        arclength: Any,
        q4_ref: float = 0.0,
        *,
        margin: float = 0.01,
        det_tol: float | None = None,
    ) -> list[ArcInterval]:
        """Arc-length intervals of a sampled curve that the arm cannot follow at ``q4_ref``.

        A sample fails when it is outside the shell ``[r_min, r_max]`` of
        :meth:`reachable_shell`, within ``margin`` of its boundary (elbow stretched or folded),
        within ``margin`` of the base axis (``q1`` undefined), or where the determinant of
        the 3x3 Jacobian of ``(q1, q2, q3) -> y`` (:meth:`task_jacobian_det`, independent of
        the elbow branch) is below ``det_tol`` in magnitude.

        Parameters
        ----------
        points : array-like, shape (n, 3)
            Samples of the curve (m).
        arclength : array-like, shape (n,)
            Their arc-length positions (m), increasing.
        q4_ref : float
            Wrist set point (rad).
        margin : float
            Distance margin (m) to the shell boundary and to the base axis.
        det_tol : float, optional
            Threshold on ``|det|`` (m^3); default ``1e-3 * l2 * l34 * (l2 + l34)``, a thousandth
            of the largest possible value.

        Returns
        -------
        list of ArcInterval
            ``(start, end, reason)`` for each maximal run of failing samples (empty when the
            curve is reachable). Resolution is the sample spacing; a run touching both ends
            of a closed curve is reported as two intervals.
        """
        pts = np.asarray(points, dtype=float)
        s = np.asarray(arclength, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"expected points of shape (n, 3), got {pts.shape}")
        if s.shape != (pts.shape[0],):
            raise ValueError(f"expected arclength of shape ({pts.shape[0]},), got {s.shape}")
        if margin < 0.0:
            raise ValueError(f"expected margin >= 0, got {margin!r}")
        l2 = self.lengths[0]
        l34, _ = self.wrist_link(q4_ref)
        r_min, r_max = abs(l2 - l34), l2 + l34
        if det_tol is None:
            det_tol = 1e-3 * l2 * l34 * (l2 + l34)
        rho = np.hypot(pts[:, 0], pts[:, 1])
        r = np.hypot(rho, pts[:, 2] - self.d1)
        cos_psi = np.clip((r**2 - l2**2 - l34**2) / (2.0 * l2 * l34), -1.0, 1.0)
        det = rho * l2 * l34 * np.sqrt(1.0 - cos_psi**2)
        outside = (r < r_min) | (r > r_max)
        reasons = [
            (outside, f"outside the reachable shell [{r_min:.4g}, {r_max:.4g}] m"),
            (
                ~outside & ((r < r_min + margin) | (r > r_max - margin)),
                f"within {margin:g} m of the shell boundary (elbow stretched or folded)",
            ),
            (rho < margin, f"within {margin:g} m of the base axis (q1 undefined)"),
            (~outside & (det < det_tol), f"|det J| below {det_tol:.3g} m^3 (singular)"),
        ]
        failing = np.zeros(len(s), dtype=bool)
        for mask, _ in reasons:
            failing |= mask
        intervals: list[ArcInterval] = []
        idx = np.flatnonzero(failing)
        if idx.size == 0:
            return intervals
        breaks = np.flatnonzero(np.diff(idx) > 1)
        starts = np.concatenate([[idx[0]], idx[breaks + 1]])
        ends = np.concatenate([idx[breaks], [idx[-1]]])
        for a, b in zip(starts, ends, strict=True):
            why = "; ".join(text for mask, text in reasons if mask[a : b + 1].any())
            intervals.append(ArcInterval(float(s[a]), float(s[b]), why))
        return intervals

    def require_reachable(
        self,
        points: Any,
        arclength: Any,
        q4_ref: float = 0.0,
        *,
        margin: float = 0.01,
        det_tol: float | None = None,
    ) -> None:
        """Raise :class:`ReachabilityError` naming the first failing arc-length interval."""
        bad = self.check_reachable(points, arclength, q4_ref, margin=margin, det_tol=det_tol)
        if bad:
            iv = bad[0]
            more = f" (and {len(bad) - 1} more interval(s))" if len(bad) > 1 else ""
            raise ReachabilityError(
                f"curve unreachable for arc length in [{iv.start:.6g}, {iv.end:.6g}] m with "
                f"q4_ref = {q4_ref:g} rad: {iv.reason}{more}"
            )

    def feasible_wrist_setpoints(
        self,
        points: Any,
        arclength: Any,
        candidates: Sequence[float] | FloatArray | None = None,
        *,
        margin: float = 0.01,
        det_tol: float | None = None,
    ) -> FloatArray:
        """Wrist set points (rad) among ``candidates`` for which the curve passes the check.

        ``candidates`` defaults to 181 values evenly spaced in ``[-pi, pi]``.
        """
        grid = np.linspace(-np.pi, np.pi, 181) if candidates is None else candidates
        ok = [
            float(c)
            for c in np.asarray(grid, dtype=float)
            if not self.check_reachable(points, arclength, float(c), margin=margin, det_tol=det_tol)
        ]
        return np.asarray(ok, dtype=float)

    def feasible_wrist_intervals(
        self,
        points: Any,
        *,
        margin: float = 0.01,
        det_tol: float | None = None,
        n_grid: int = 3601,
        xtol: float = 1e-12,
    ) -> list[tuple[float, float]]:
        """The wrist set points (rad) for which a sampled curve passes :meth:`check_reachable`.

        Where :meth:`feasible_wrist_setpoints` tests given candidates, this returns the
        feasible set itself, as intervals of ``q4_ref`` in ``[-pi, pi]`` whose ends are
        found by root-finding rather than read off a grid. With the wrist held at ``q4``
        every sample must satisfy, as in :meth:`check_reachable`,

        * ``r_min(q4) + margin <= r <= r_max(q4) - margin`` (distance ``r`` from the
          shoulder, shell of :meth:`reachable_shell`),
        * ``rho >= margin`` (horizontal distance from the base axis; independent of ``q4``),
        * ``|det J| >= det_tol(q4)`` (:meth:`task_jacobian_det`).

        The smallest of these margins over the samples (the determinant's divided by
        ``l2 l34`` to make it a length) is a continuous function ``g(q4)``, and the feasible
        set is ``g >= 0``. ``g`` is evaluated on ``n_grid`` points of ``[-pi, pi]`` to find its
        sign changes, and each is refined by Brent's method to ``xtol``.

        Parameters
        ----------
        points : array-like, shape (n, 3)
            Samples of the curve (m). The result is exact for these samples; sample the
            curve densely enough for its extremes of distance to be resolved.
        margin : float
            Distance margin (m) to the shell boundary and to the base axis, as in
            :meth:`check_reachable`.
        det_tol : float, optional
            Threshold on ``|det J|`` (m^3); default ``1e-3 l2 l34 (l2 + l34)``, as in
            :meth:`check_reachable`.
        n_grid : int
            Points of the bracketing grid over ``[-pi, pi]`` (default: every 0.1 degree).
            A feasible or infeasible stretch narrower than its spacing can be missed.
        xtol : float
            Absolute tolerance (rad) of the interval ends.

        Returns
        -------
        list of (float, float)
            Disjoint intervals ``(lo, hi)`` (rad), increasing; empty if no set point works.
            An interval that reaches ``-pi`` or ``pi`` is cut there (``q4 = +-pi`` is one
            set point; the two ends are not merged).
        """
        from scipy.optimize import brentq

        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] == 0:
            raise ValueError(f"expected points of shape (n, 3), got {pts.shape}")
        if margin < 0.0:
            raise ValueError(f"expected margin >= 0, got {margin!r}")
        if n_grid < 3:
            raise ValueError(f"expected n_grid >= 3, got {n_grid!r}")
        rho = np.hypot(pts[:, 0], pts[:, 1])
        if float(rho.min()) < margin:
            return []  # a sample near the base axis fails for every set point
        r = np.hypot(rho, pts[:, 2] - self.d1)
        l2 = self.lengths[0]

        def g(q4: float) -> float:
            l34, _ = self.wrist_link(q4)
            r_min, r_max = abs(l2 - l34), l2 + l34
            tol = 1e-3 * l2 * l34 * (l2 + l34) if det_tol is None else det_tol
            cos_psi = np.clip((r**2 - l2**2 - l34**2) / (2.0 * l2 * l34), -1.0, 1.0)
            sin_psi = np.sqrt(1.0 - cos_psi**2)
            return float(min(np.min(r - r_min - margin), np.min(r_max - margin - r),
                             np.min(rho * sin_psi - tol / (l2 * l34))))

        grid = np.linspace(-np.pi, np.pi, int(n_grid))
        vals = np.array([g(float(q)) for q in grid])
        ok = vals >= 0.0

        def edge(i: int) -> float:
            """The root of g between grid[i] and grid[i + 1] (where ok changes)."""
            a, b = float(grid[i]), float(grid[i + 1])
            if vals[i] == 0.0 or vals[i + 1] == 0.0:
                return a if vals[i] == 0.0 else b
            return float(brentq(g, a, b, xtol=xtol, rtol=4.0 * np.finfo(float).eps))

        out: list[tuple[float, float]] = []
        idx = np.flatnonzero(ok)
        if idx.size == 0:
            return out
        breaks = np.flatnonzero(np.diff(idx) > 1)
        starts = np.concatenate([[idx[0]], idx[breaks + 1]])
        ends = np.concatenate([idx[breaks], [idx[-1]]])
        for a, b in zip(starts, ends, strict=True):
            lo = float(grid[0]) if a == 0 else edge(int(a) - 1)
            hi = float(grid[-1]) if b == grid.size - 1 else edge(int(b))
            out.append((lo, hi))
        return out
