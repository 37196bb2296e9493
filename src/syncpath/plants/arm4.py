"""The thesis's 4-DOF revolute manipulator (section 3.3).

Kinematics follow the thesis's (3.11): joint 1 turns the arm about the vertical axis, joints 2-4
are parallel horizontal axes; ``q2`` is the elevation of link 2 above the horizontal, ``q3`` and
``q4`` are relative angles. With ``rho = l2 c2 + l3 c23 + l4 c234`` (horizontal reach) ::

    y = (c1 rho, s1 rho, d1 + l2 s2 + l3 s23 + l4 s234).

The thesis gives no inertial data. The dynamic model here (documented in ``docs/plants.md``):

* link 1 (the base column) turns about z with inertia ``I1`` (kg m^2); its mass does not move;
* links 2, 3, 4 are uniform slender rods of masses ``m2, m3, m4`` (kg) and lengths
  ``l2, l3, l4``; a rod's inertia about its centre is ``m l^2 / 12`` about any axis
  perpendicular to it and zero about its own axis;
* a point mass ``m_tool`` (kg) sits at the end effector;
* gravity ``g`` (m/s^2) acts along ``-z``; the joints are driven by torques, ``B = I``.

The Lagrangian is built symbolically and compiled through
:meth:`EulerLagrangeSystem.from_lagrangian`, so this class is also the main user of the
generic route.

Also provided: the actuator map ``T0`` of (3.15) with Table 3.1, inverse kinematics for a
chosen wrist angle, the reachable shell with the wrist held at ``q4_ref``, and a reachability
and singularity check of sampled curves.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Literal, NamedTuple

import numpy as np
import sympy as sp

from .euler_lagrange import EulerLagrangeSystem
from .lagrangian import _compile_lagrangian, _CompiledModel

__all__ = [
    "ARM4_PARAM_NAMES",
    "ActuatorGeometry",
    "ActuatorMapError",
    "ArcInterval",
    "Arm4",
    "ReachabilityError",
    "check_reachable",
]

FloatArray = np.ndarray

#: Order of :attr:`Arm4.params_array`.
ARM4_PARAM_NAMES: tuple[str, ...] = (
    "d1",
    "l2",
    "l3",
    "l4",
    "m2",
    "m3",
    "m4",
    "m_tool",
    "I1",
    "g",
)


class ReachabilityError(ValueError):
    """A task-space point or curve is outside the arm's reachable set."""


class ActuatorMapError(ValueError):
    """The actuator map ``T0`` is not a local diffeomorphism at the given configuration."""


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


# --------------------------------------------------------------------------------------------
# Symbolic model (derived once per process; cached on disk by the codegen layer)
# --------------------------------------------------------------------------------------------


def _arm4_lagrangian() -> tuple[
    list[sp.Symbol], list[sp.Symbol], sp.Expr, list[sp.Expr], list[sp.Symbol]
]:
    q = list(sp.symbols("q1:5", real=True))
    dq = list(sp.symbols("dq1:5", real=True))
    d1, l2, l3, l4, m2, m3, m4, mt, I1, g = sp.symbols(" ".join(ARM4_PARAM_NAMES), real=True)
    params = [d1, l2, l3, l4, m2, m3, m4, mt, I1, g]
    th2 = q[1]
    th3 = q[1] + q[2]
    th4 = q[1] + q[2] + q[3]

    def rate(expr: sp.Expr) -> sp.Expr:
        return sum(sp.diff(expr, qi) * vi for qi, vi in zip(q, dq, strict=True))

    # points in the vertical arm plane: (horizontal distance from the z axis, height)
    def point(frac2: sp.Expr, frac3: sp.Expr, frac4: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        rho = frac2 * l2 * sp.cos(th2) + frac3 * l3 * sp.cos(th3) + frac4 * l4 * sp.cos(th4)
        z = d1 + frac2 * l2 * sp.sin(th2) + frac3 * l3 * sp.sin(th3) + frac4 * l4 * sp.sin(th4)
        return rho, z

    half = sp.Rational(1, 2)
    centres = [
        (m2, l2, th2, point(half, 0, 0)),
        (m3, l3, th3, point(1, half, 0)),
        (m4, l4, th4, point(1, 1, half)),
    ]
    w1 = dq[0]
    T = I1 * w1**2 / 2
    V = sp.Integer(0)
    for mass, length, theta, (rho, z) in centres:
        # translation of the centre: in-plane velocity plus the azimuthal rho * dq1
        T += mass * (rate(rho) ** 2 + rate(z) ** 2 + rho**2 * w1**2) / 2
        # rotation about the centre: omega = dq1 e_z + dtheta n, n perpendicular to the plane;
        # a slender rod along a = (cos theta e_r + sin theta e_z) has inertia m l^2/12 (1 - a a^T)
        T += mass * length**2 / 24 * (rate(theta) ** 2 + sp.cos(theta) ** 2 * w1**2)
        V += mass * g * z
    rho_e, z_e = point(1, 1, 1)
    T += mt * (rate(rho_e) ** 2 + rate(z_e) ** 2 + rho_e**2 * w1**2) / 2
    V += mt * g * z_e
    output = [sp.cos(q[0]) * rho_e, sp.sin(q[0]) * rho_e, z_e]
    return q, dq, T - V, output, params


@lru_cache(maxsize=1)
def _arm4_model() -> _CompiledModel:
    q, dq, L, output, params = _arm4_lagrangian()
    return _compile_lagrangian(q, dq, L, output, None, tuple(params))


# --------------------------------------------------------------------------------------------
# Actuator map T0 of (3.15)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ActuatorGeometry:
    """Linear-actuator geometry of joints 2-4 for the map ``T0`` of (3.15).

    ``d_i = sqrt(ell_i^2 + h_i^2 - 2 ell_i h_i cos(beta_i - q_i))`` for i = 2, 3, 4.

    Parameters
    ----------
    beta_deg : tuple of 3 float
        Mounting angles ``beta_2, beta_3, beta_4`` (degrees).
    h : tuple of 3 float
        Offsets ``h_2, h_3, h_4`` (m).
    ell : tuple of 3 float
        Lever lengths used in the rows ``d_2, d_3, d_4`` (m). As printed in (3.15) these are
        ``(l_2, l_2, l_3)`` (not ``(l_2, l_3, l_4)``); with Table 3.1 all equal 0.335 m.
    """

    beta_deg: tuple[float, float, float] = (65.38, 152.45, 45.0)
    h: tuple[float, float, float] = (0.054, 0.054, 0.054)
    ell: tuple[float, float, float] = (0.335, 0.335, 0.335)

    @property
    def beta(self) -> FloatArray:
        """Mounting angles (rad), shape (3,)."""
        return np.radians(np.asarray(self.beta_deg, dtype=float))


# --------------------------------------------------------------------------------------------
# The arm
# --------------------------------------------------------------------------------------------


class Arm4(EulerLagrangeSystem):
    """The 4-DOF manipulator of section 3.3 with a documented rigid-body model.

    State ``x = (q1, q2, q3, q4, dq1, dq2, dq3, dq4)`` (rad, rad/s), input
    ``tau = (tau1, .., tau4)`` (N m), output ``y`` = end-effector position (m), shape (3,).

    Parameters
    ----------
    d1 : float
        Height of the shoulder (joint 2 axis) above the base frame (m); thesis: 0.070.
    l2, l3, l4 : float
        Link lengths (m); thesis: 0.335 each.
    m2, m3, m4 : float
        Masses of links 2-4, uniform slender rods (kg). Assumed (not in the thesis).
    m_tool : float
        Point mass at the end effector (kg). Assumed.
    I1 : float
        Yaw inertia of the base column about z (kg m^2). Assumed.
    g : float
        Gravitational acceleration along -z (m/s^2).
    actuator : ActuatorGeometry
        Geometry of the map ``T0``; defaults to Table 3.1.

    Notes
    -----
    ``params_array`` holds ``(d1, l2, l3, l4, m2, m3, m4, m_tool, I1, g)``
    (:data:`ARM4_PARAM_NAMES`). The kernels are those of :class:`EulerLagrangeSystem`; the
    normal form appends ``q4`` as a fourth output through :attr:`config_jet_kernel`.
    """

    def __init__(
        self,
        *,
        d1: float = 0.070,
        l2: float = 0.335,
        l3: float = 0.335,
        l4: float = 0.335,
        m2: float = 0.5,
        m3: float = 0.5,
        m4: float = 0.3,
        m_tool: float = 0.1,
        I1: float = 0.01,
        g: float = 9.81,
        actuator: ActuatorGeometry | None = None,
    ) -> None:
        values = (d1, l2, l3, l4, m2, m3, m4, m_tool, I1, g)
        for key, value in zip(ARM4_PARAM_NAMES, values, strict=True):
            if not math.isfinite(value):
                raise ValueError(f"expected a finite {key}, got {value!r}")
        for key in ("l2", "l3", "l4", "m2", "m3", "m4", "I1"):
            if dict(zip(ARM4_PARAM_NAMES, values, strict=True))[key] <= 0.0:
                raise ValueError(f"expected {key} > 0")
        if m_tool < 0.0:
            raise ValueError(f"expected m_tool >= 0, got {m_tool!r}")
        self.actuator = actuator or ActuatorGeometry()
        self._init_from_model(
            _arm4_model(),
            params=dict(zip(ARM4_PARAM_NAMES, map(float, values), strict=True)),
            state_names=[f"q{i}" for i in range(1, 5)] + [f"dq{i}" for i in range(1, 5)],
            input_names=[f"tau{i}" for i in range(1, 5)],
            output_names=["y1", "y2", "y3"],
            name="arm4",
        )

    # -- geometry -------------------------------------------------------------------------

    def _p(self, key: str) -> float:
        return float(self.params_array[ARM4_PARAM_NAMES.index(key)])

    @property
    def d1(self) -> float:
        """Shoulder height (m)."""
        return self._p("d1")

    @property
    def lengths(self) -> tuple[float, float, float]:
        """Link lengths ``(l2, l3, l4)`` (m)."""
        return self._p("l2"), self._p("l3"), self._p("l4")

    @property
    def shoulder(self) -> FloatArray:
        """Shoulder point ``(0, 0, d1)`` (m), shape (3,)."""
        return np.array([0.0, 0.0, self.d1])

    def forward_kinematics(self, q: Any) -> FloatArray:
        """End-effector position (3.11), closed form and vectorized.

        Parameters
        ----------
        q : array-like, shape (..., 4)
            Joint angles (rad). Complex input is kept complex (for complex-step
            differentiation).

        Returns
        -------
        ndarray, shape (..., 3)
            Position (m).
        """
        q = np.asarray(q)
        q = q.astype(complex if np.iscomplexobj(q) else float, copy=False)
        if q.shape[-1:] != (4,):
            raise ValueError(f"expected q of shape (..., 4), got {q.shape}")
        l2, l3, l4 = self.lengths
        t2 = q[..., 1]
        t3 = t2 + q[..., 2]
        t4 = t3 + q[..., 3]
        rho = l2 * np.cos(t2) + l3 * np.cos(t3) + l4 * np.cos(t4)
        z = self.d1 + l2 * np.sin(t2) + l3 * np.sin(t3) + l4 * np.sin(t4)
        return np.stack([np.cos(q[..., 0]) * rho, np.sin(q[..., 0]) * rho, z], axis=-1)

    def joint_positions(self, q: Any) -> FloatArray:
        """Positions of the base, the joints and the end effector (3.11), for drawing the arm.

        Parameters
        ----------
        q : array-like, shape (..., 4)
            Joint angles (rad).

        Returns
        -------
        ndarray, shape (..., 5, 3)
            In order: the base ``(0, 0, 0)``, the shoulder (joint 2) ``(0, 0, d1)``, the
            elbow (joint 3) at ``l2`` along link 2, the wrist (joint 4) at ``l3`` further
            along link 3, and the end effector at ``l4`` further along link 4, which is
            :meth:`forward_kinematics` (m).
        """
        q = np.asarray(q, dtype=float)
        if q.shape[-1:] != (4,):
            raise ValueError(f"expected q of shape (..., 4), got {q.shape}")
        l2, l3, l4 = self.lengths
        t2 = q[..., 1]
        t3 = t2 + q[..., 2]
        t4 = t3 + q[..., 3]
        c1, s1 = np.cos(q[..., 0]), np.sin(q[..., 0])
        out = np.zeros((*q.shape[:-1], 5, 3))
        out[..., 1, 2] = self.d1
        for k, (length, angle) in enumerate(((l2, t2), (l3, t3), (l4, t4)), start=2):
            rho = length * np.cos(angle)
            out[..., k, 0] = out[..., k - 1, 0] + c1 * rho
            out[..., k, 1] = out[..., k - 1, 1] + s1 * rho
            out[..., k, 2] = out[..., k - 1, 2] + length * np.sin(angle)
        return out

    def jacobian(self, q: Any) -> FloatArray:
        """Task Jacobian ``dy/dq`` (3, 4) at ``q`` (4,) (same as :meth:`task_jacobian`)."""
        return self.task_jacobian(q)

    def jacobian_dot(self, q: Any, dq: Any) -> FloatArray:
        """``dJ/dt`` (3, 4) at ``(q, dq)`` (same as :meth:`task_jacobian_dot`)."""
        return self.task_jacobian_dot(q, dq)

    def wrist_link(self, q4: float) -> tuple[float, float]:
        """Links 3 and 4 with the wrist held at ``q4`` (rad) as one link.

        Returns
        -------
        length : float
            ``l34 = |l3 + l4 exp(i q4)| = sqrt(l3^2 + l4^2 + 2 l3 l4 cos q4)`` (m).
        phi : float
            Its angle relative to link 3, ``atan2(l4 sin q4, l3 + l4 cos q4)`` (rad).
        """
        _, l3, l4 = self.lengths
        re = l3 + l4 * math.cos(q4)
        im = l4 * math.sin(q4)
        return math.hypot(re, im), math.atan2(im, re)

    def reachable_shell(self, q4_ref: float = 0.0) -> tuple[float, float]:
        """Distances from the shoulder ``(0, 0, d1)`` reachable with the wrist at ``q4_ref``.

        Parameters
        ----------
        q4_ref : float
            Wrist angle (rad).

        Returns
        -------
        (r_min, r_max) : tuple of float
            ``(|l2 - l34|, l2 + l34)`` (m); ``(0.335, 1.005)`` for the thesis's arm at
            ``q4_ref = 0``.
        """
        l2 = self.lengths[0]
        l34, _ = self.wrist_link(q4_ref)
        return abs(l2 - l34), l2 + l34

    def task_jacobian_det(self, q: Any) -> FloatArray:
        """Determinant of the 3x3 Jacobian of ``(q1, q2, q3) -> y`` at fixed ``q4``.

        Closed form ``-rho l2 l34 sin(q3 + phi)`` with ``rho`` the horizontal reach and
        ``(l34, phi)`` from :meth:`wrist_link`; zero on the base axis (``rho = 0``) and with the
        elbow stretched or folded. It is also the determinant of the 4x4 decoupling matrix of
        the outputs ``(y, q4)``.

        Parameters
        ----------
        q : array-like, shape (..., 4)

        Returns
        -------
        ndarray, shape (...)
            Determinant (m^3).
        """
        q = np.asarray(q, dtype=float)
        l2, l3, l4 = self.lengths
        t2 = q[..., 1]
        t3 = t2 + q[..., 2]
        t4 = t3 + q[..., 3]
        rho = l2 * np.cos(t2) + l3 * np.cos(t3) + l4 * np.cos(t4)
        # l34 sin(q3 + phi) = cross(l3 e(q3) + l4 e(q3 + q4)) with the link-2 direction
        cross = l3 * np.sin(q[..., 2]) + l4 * np.sin(q[..., 2] + q[..., 3])
        return -rho * l2 * cross

    def inverse_kinematics(
        self,
        y: Any,
        q4: float = 0.0,
        elbow: Literal["up", "down"] = "up",
        q1_on_axis: float = 0.0,
    ) -> FloatArray:
        """Joint angles reaching ``y`` with the wrist angle fixed at ``q4``.

        Parameters
        ----------
        y : array-like, shape (3,) or (n, 3)
            End-effector position(s) (m).
        q4 : float
            Wrist angle (rad).
        elbow : {"up", "down"}
            ``"up"``: the elbow lies above the line from the shoulder to ``y``
            (``q3 + phi <= 0``); ``"down"``: below it.
        q1_on_axis : float
            Value of ``q1`` (rad) for points on the base axis, where it is undefined.

        Returns
        -------
        ndarray, shape (4,) or (n, 4)
            ``(q1, q2, q3, q4)`` (rad) with ``q1 = atan2(y2, y1)``.

        Raises
        ------
        ReachabilityError
            If a point is farther from the shoulder than ``l2 + l34`` or closer than
            ``|l2 - l34|``.
        ValueError
            For an invalid ``elbow``.
        """
        if elbow not in ("up", "down"):
            raise ValueError(f"expected elbow 'up' or 'down', got {elbow!r}")
        pts = np.asarray(y, dtype=float)
        single = pts.ndim == 1
        pts = np.atleast_2d(pts)
        if pts.shape[-1] != 3 or pts.ndim != 2:
            raise ValueError(f"expected y of shape (3,) or (n, 3), got {np.shape(y)}")
        l2 = self.lengths[0]
        l34, phi = self.wrist_link(q4)
        rho = np.hypot(pts[:, 0], pts[:, 1])
        zr = pts[:, 2] - self.d1
        r = np.hypot(rho, zr)
        r_min, r_max = abs(l2 - l34), l2 + l34
        tol = 1e-12 * (l2 + l34)
        bad = (r > r_max + tol) | (r < r_min - tol)
        if np.any(bad):
            k = int(np.flatnonzero(bad)[0])
            raise ReachabilityError(
                f"point {pts[k].tolist()} is at distance {r[k]:.6g} m from the shoulder "
                f"(0, 0, {self.d1:g}); with q4 = {q4:g} rad the arm reaches "
                f"[{r_min:.6g}, {r_max:.6g}] m"
            )
        cos_psi = np.clip((r**2 - l2**2 - l34**2) / (2.0 * l2 * l34), -1.0, 1.0)
        psi = np.arccos(cos_psi)
        if elbow == "up":
            psi = -psi
        on_axis = rho <= 1e-15 * max(l2 + l34, 1.0)
        q1 = np.where(on_axis, q1_on_axis, np.arctan2(pts[:, 1], pts[:, 0]))
        q2 = np.arctan2(zr, rho) - np.arctan2(l34 * np.sin(psi), l2 + l34 * np.cos(psi))
        q3 = psi - phi
        out = np.column_stack([q1, q2, q3, np.full_like(q1, q4)])
        return out[0] if single else out

    # -- reachability -----------------------------------------------------------------------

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

    # -- actuator map T0 ---------------------------------------------------------------------

    def check_actuator_map(self, q: Any, tol: float = 1e-6) -> None:
        """Raise :class:`ActuatorMapError` where ``T0`` is not locally invertible.

        ``d(d_i)/dq_i = -ell_i h_i sin(beta_i - q_i) / d_i`` vanishes when ``q_i = beta_i``
        (actuator fully retracted, the case named in the thesis) and also when
        ``beta_i - q_i = pi`` (mod 2 pi; fully extended).

        Parameters
        ----------
        q : array-like, shape (4,)
            Joint angles (rad).
        tol : float
            Tolerance on ``|sin(beta_i - q_i)|`` (rad, for small angles).
        """
        q = _as_q(q)
        beta = self.actuator.beta
        for k, i in enumerate((2, 3, 4)):
            delta = beta[k] - q[i - 1]
            if abs(math.sin(delta)) < tol:
                wrapped = math.remainder(delta, 2.0 * math.pi)
                case = (
                    f"q{i} = beta{i} = {math.degrees(beta[k]):g} deg (actuator fully retracted)"
                    if abs(wrapped) < 0.5 * math.pi
                    else f"beta{i} - q{i} = 180 deg (actuator fully extended)"
                )
                raise ActuatorMapError(
                    f"actuator map T0 is singular at joint {i}: {case}; q{i} = {q[i - 1]!r} rad"
                )

    def actuator_map(self, q: Any) -> FloatArray:
        """``T0(q) = (q1, d2, d3, d4)`` of (3.15): joint angles to actuator lengths.

        Parameters
        ----------
        q : array-like, shape (..., 4)
            Joint angles (rad).

        Returns
        -------
        ndarray, shape (..., 4)
            ``q1`` (rad) and the actuator lengths ``d2, d3, d4`` (m).
        """
        q = np.asarray(q, dtype=float)
        if q.shape[-1:] != (4,):
            raise ValueError(f"expected q of shape (..., 4), got {q.shape}")
        ell, h, beta = self._actuator_arrays()
        d = np.sqrt(ell**2 + h**2 - 2.0 * ell * h * np.cos(beta - q[..., 1:]))
        return np.concatenate([q[..., :1], d], axis=-1)

    def actuator_map_jacobian(self, q: Any, check: bool = True, tol: float = 1e-6) -> FloatArray:
        """Jacobian ``dT0/dq`` (4, 4), diagonal, at ``q`` (4,).

        Entries ``1`` and ``-ell_i h_i sin(beta_i - q_i) / d_i`` (m/rad). With ``check`` (the
        default), :meth:`check_actuator_map` is called first and raises at singular points.
        """
        q = _as_q(q)
        if check:
            self.check_actuator_map(q, tol)
        ell, h, beta = self._actuator_arrays()
        d = self.actuator_map(q)[1:]
        diag = np.concatenate([[1.0], -ell * h * np.sin(beta - q[1:]) / d])
        return np.diag(diag)

    def actuator_map_inverse(self, qd: Any, branch: Sequence[int] = (1, 1, 1)) -> FloatArray:
        """Inverse of ``T0``: joint angles from ``(q1, d2, d3, d4)``.

        Parameters
        ----------
        qd : array-like, shape (4,)
            ``q1`` (rad) and actuator lengths (m).
        branch : sequence of 3 int (+1 or -1)
            Sign of ``sin(beta_i - q_i)`` per joint; ``+1`` gives ``beta_i - q_i`` in
            ``[0, pi]`` (the branch containing ``q = 0`` for Table 3.1).

        Returns
        -------
        ndarray, shape (4,)
        """
        qd = _as_q(qd)
        ell, h, beta = self._actuator_arrays()
        c = (ell**2 + h**2 - qd[1:] ** 2) / (2.0 * ell * h)
        if np.any(np.abs(c) > 1.0 + 1e-12):
            k = int(np.flatnonzero(np.abs(c) > 1.0 + 1e-12)[0])
            lo, hi = abs(ell[k] - h[k]), ell[k] + h[k]
            raise ActuatorMapError(
                f"actuator length d{k + 2} = {qd[k + 1]!r} m outside [{lo:.6g}, {hi:.6g}] m"
            )
        sign = np.asarray(branch, dtype=float)
        q = beta - sign * np.arccos(np.clip(c, -1.0, 1.0))
        return np.concatenate([qd[:1], q])

    def _actuator_arrays(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        a = self.actuator
        return np.asarray(a.ell, dtype=float), np.asarray(a.h, dtype=float), a.beta


def _as_q(q: Any) -> FloatArray:
    arr = np.asarray(q, dtype=float)
    if arr.shape != (4,):
        raise ValueError(f"expected an array of shape (4,), got {arr.shape}")
    return arr


def check_reachable(
    points: Any,
    arclength: Any,
    q4_ref: float = 0.0,
    *,
    margin: float = 0.01,
    det_tol: float | None = None,
    arm: Arm4 | None = None,
) -> list[ArcInterval]:
    """:meth:`Arm4.check_reachable` for ``arm`` (default: the thesis's arm, ``Arm4()``)."""
    arm = arm or Arm4()
    return arm.check_reachable(points, arclength, q4_ref, margin=margin, det_tol=det_tol)
