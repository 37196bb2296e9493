"""The actuator map ``T0`` of the thesis's 4-DOF arm (3.15): joint angles to actuator lengths.

The actuator geometry of joints 2-4 (Table 3.1), the map, its Jacobian and inverse, and
the check that it is a local diffeomorphism, as methods that :class:`~.arm4.Arm4` inherits.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["ActuatorGeometry", "ActuatorMapError", "Arm4ActuatorMap"]

FloatArray = np.ndarray


class ActuatorMapError(ValueError):
    """The actuator map ``T0`` is not a local diffeomorphism at the given configuration."""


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


class Arm4ActuatorMap:
    """The actuator-map methods of :class:`~.arm4.Arm4` (a mixin; it reads ``self.actuator``)."""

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
