"""Transversal (path-following) laws of thesis section 5.1.

After transverse feedback linearization each transversal output is a double integrator
``xi_dd = v_perp``; the PD law ``v_perp = K1 xi + K2 xi_dot`` (5.1) with ``K1, K2 < 0``
makes ``xi'' = K2 xi' + K1 xi`` exponentially stable. In the unicycle's singular chart the
heading-error law ``u0 = -a x4 l - b theta_tilde`` (5.2), ``a, b > 0``, keeps the path
following manifold invariant.
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import SpecError
from . import defaults

__all__ = ["SingularChartLaw", "TransversalPD", "pd_gains_from_poles"]


def pd_gains_from_poles(p1: complex, p2: complex) -> tuple[float, float]:
    """Gains (K1, K2) of ``v = K1 xi + K2 xi_dot`` placing the closed-loop poles at p1, p2.

    ``s^2 - K2 s - K1 = (s - p1)(s - p2)``, so ``K2 = p1 + p2`` and ``K1 = -p1 p2``.
    The poles must be real or a complex-conjugate pair, with negative real parts.
    """
    p1, p2 = complex(p1), complex(p2)
    if (p1.imag != 0 or p2.imag != 0) and abs(p1 - p2.conjugate()) > 1e-12 * (1 + abs(p1)):
        raise SpecError(f"poles must be real or a conjugate pair, got {p1}, {p2}", "poles")
    if p1.real >= 0 or p2.real >= 0:
        raise SpecError(f"poles must have negative real parts, got {p1}, {p2}", "poles")
    return float((-p1 * p2).real), float((p1 + p2).real)


@dataclass(frozen=True)
class TransversalPD:
    """``v_perp_k = K1_k xi_k + K2_k xi_dot_k`` for every transversal channel k (5.1).

    Parameters
    ----------
    gains : array_like, shape (2,) or (n_channels, 2)
        (K1, K2) per channel, both negative (1/s^2 and 1/s).
    """

    gains: np.ndarray

    @classmethod
    def from_gains(
        cls,
        gains: Sequence[float] | Sequence[Sequence[float]],
        n_channels: int,
        key: str = "transversal_gains",
    ) -> TransversalPD:
        g = np.asarray(gains, dtype=float)
        if g.shape == (2,):
            g = np.tile(g, (n_channels, 1))
        if g.shape != (n_channels, 2):
            raise SpecError(f"expected [K1, K2] or {n_channels} pairs, got {gains!r}", key)
        if not np.all(np.isfinite(g)) or np.any(g >= 0):
            raise SpecError(
                f"expected negative gains (K1, K2 < 0 make xi'' = K2 xi' + K1 xi "
                f"stable), got {gains!r}",
                key,
            )
        return cls(g)

    @classmethod
    def from_poles(cls, poles: Sequence[complex], n_channels: int) -> TransversalPD:
        """Gains placing the poles ``(p1, p2)`` of every channel."""
        return cls(np.tile(pd_gains_from_poles(*poles), (n_channels, 1)))

    def poles(self) -> np.ndarray:
        """Closed-loop poles, shape (n_channels, 2) complex: roots of s^2 - K2 s - K1."""
        K1, K2 = self.gains[:, 0], self.gains[:, 1]
        disc = np.sqrt((K2**2 + 4 * K1).astype(complex))
        return np.stack([(K2 + disc) / 2, (K2 - disc) / 2], axis=1)

    def response(self, xi0: float, xi_dot0: float, t: np.ndarray, channel: int = 0) -> np.ndarray:
        """Analytic solution xi(t) of ``xi'' = K2 xi' + K1 xi`` (for verification)."""
        K1, K2 = self.gains[channel]
        return linear_response(K1, K2, xi0, xi_dot0, t)


def linear_response(K1: float, K2: float, x0: float, v0: float, t: np.ndarray) -> np.ndarray:
    """Solution of ``x'' = K2 x' + K1 x``, x(0) = x0, x'(0) = v0, at times t."""
    t = np.asarray(t, dtype=float)
    disc = K2 * K2 + 4.0 * K1
    if abs(disc) <= 1e-14 * (K2 * K2 + abs(K1)):
        r = K2 / 2.0
        return (x0 + (v0 - r * x0) * t) * np.exp(r * t)
    s = cmath.sqrt(disc)
    r1 = (K2 + s) / 2.0
    r2 = (K2 - s) / 2.0
    c1 = (v0 - r2 * x0) / (r1 - r2)
    c2 = x0 - c1
    out = c1 * np.exp(r1 * t) + c2 * np.exp(r2 * t)
    return np.real(out)


@dataclass(frozen=True)
class SingularChartLaw:
    """The unicycle's singular-chart law ``u0 = -a x4 l - b theta_tilde`` (5.2).

    Parameters
    ----------
    a, b : float
        Positive gains: a in 1/m^2 (it multiplies x4 l, m^2/s), b in 1/s.
    band : float
        delta (m/s): the singular chart is used while |x4| <= delta.
    hysteresis : float
        The regular chart is resumed when |x4| >= hysteresis * delta (> 1), so that the
        chart cannot chatter.
    """

    a: float = defaults.SINGULAR_GAINS[0]
    b: float = defaults.SINGULAR_GAINS[1]
    band: float = defaults.SINGULAR_BAND
    hysteresis: float = defaults.SINGULAR_HYSTERESIS

    def __post_init__(self) -> None:
        for name in ("a", "b", "band"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise SpecError(f"expected a positive number, got {v!r}", name)
        if not (math.isfinite(self.hysteresis) and self.hysteresis > 1.0):
            raise SpecError(f"expected a number > 1, got {self.hysteresis!r}", "hysteresis")
