"""Synchronization error laws of thesis section 5.3, as compiled scalar functions.

After transverse feedback linearization the tangential dynamics of every agent is a double
integrator ``eta'' = v`` (5.3). For a position constraint ``eta_to = f(eta_from)`` the
errors ``e1 = eta_to - f(eta_from)``, ``e2 = eta_to' - f'(eta_from) eta_from'`` obey
``e1' = e2``, ``e2' = u_e := v_to - f''(eta_from) eta_from'^2 - f'(eta_from) v_from``
(5.11). The agent that enforces the constraint chooses its input so that ``u_e`` is

* the linear law (5.12): ``u_e = k_e1 e1 + k_e2 e2`` (both gains negative), or
* the finite-time law on the cylinder (5.13), :func:`finite_time_input`, continuous but
  not Lipschitz; it runs sampled and held (MATH_NOTES.md 7).

Conventions: ``e1`` is the error on the cylinder, wrapped into ``(-L/2, L/2]``
(:func:`wrap_centered`): every ``e1 = n L`` is the same synchronized configuration. The
graph of constraints, the agents' roles and the per-agent laws that use these functions are
in :mod:`syncpath.sync`.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["error_input", "finite_time_input", "wrap_centered"]


@njit(cache=True, inline="always")
def wrap_centered(e, period):
    """Wrap e into (-period/2, period/2]."""
    w = e - period * math.floor(e / period + 0.5)
    if w <= -0.5 * period:
        w += period
    return w


@njit(cache=True, inline="always")
def finite_time_input(e1, e2, alpha, period):
    """u_e of (5.13): continuous, finite-time stable at every e1 = n L, e2 = 0."""
    a2 = 2.0 - alpha
    # reduce phi to (-L/2, L/2] first: sin(2 pi phi / L) at phi = n L must be exactly 0,
    # since the fractional power below turns a rounding error of 1e-16 into 1e-3
    phi = wrap_centered(e1 + math.copysign(abs(e2) ** a2, e2) / a2, period)
    s = math.sin(2.0 * math.pi * phi / period)
    return -math.copysign(abs(e2) ** alpha, e2) - math.copysign(abs(s) ** (alpha / a2), s)


@njit(cache=True, inline="always")
def error_input(law, k1, k2, alpha, e1, e2, period):
    """u_e of the linear law (law 0: ``k1 e1 + k2 e2``) or the finite-time law (law 1)."""
    if law == 0:
        return k1 * e1 + k2 * e2
    return finite_time_input(e1, e2, alpha, period)
