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

The symbolic model is in :mod:`.arm4_model`, the actuator map in :mod:`.arm4_actuator` and
the reachability checks in :mod:`.arm4_reach`; :class:`Arm4` inherits their methods.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from .arm4_actuator import ActuatorGeometry, Arm4ActuatorMap
from .arm4_model import ARM4_PARAM_NAMES, _arm4_model
from .arm4_reach import ArcInterval, Arm4Reachability, ReachabilityError
from .euler_lagrange import EulerLagrangeSystem

__all__ = ["ARM4_PARAM_NAMES", "Arm4", "check_reachable"]

FloatArray = np.ndarray


# --------------------------------------------------------------------------------------------
# The arm
# --------------------------------------------------------------------------------------------


class Arm4(Arm4Reachability, Arm4ActuatorMap, EulerLagrangeSystem):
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
