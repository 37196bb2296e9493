"""Synchronization laws of thesis section 5.3, as compiled functions of the tangential states.

After transverse feedback linearization the tangential dynamics of two agents are double
integrators ``eta_i'' = v_i`` (5.3). The laws here choose ``(v_1, v_2)`` from
``(eta_1, eta_1', eta_2, eta_2')``:

* velocity synchronization (5.4): ``v_1 = K1 (eta_1' - eta_2')``, ``v_2 = K2 (eta_2' -
  eta_1')``; the error ``e_v = eta_1' - eta_2'`` obeys ``e_v' = (K1 + K2) e_v``;
* position synchronization (5.5): ``eta_2 = f(eta_1)`` with the errors
  ``e1 = eta_2 - f(eta_1)``, ``e2 = eta_2' - f'(eta_1) eta_1'`` and the error dynamics
  ``e1' = e2``, ``e2' = u_e := v_2 - f''(eta_1) eta_1'^2 - f'(eta_1) v_1`` (5.11); ``u_e`` from
  the linear law (5.12) or the finite-time law on the cylinder (5.13). The *pacer*
  chooses its input freely, ``v_p = -(eta_p' - c) - k_c e1``, and the other agent enforces
  the constraint: ``v_2 = u_e + f'' eta_1'^2 + f' v_1`` (pacer 1) or
  ``v_1 = (v_2 - f'' eta_1'^2 - u_e) / f'`` (pacer 2, needs ``f' != 0``).

Conventions: ``eta_1`` is wrapped into ``[0, L1)`` before ``f`` is evaluated, and ``e1`` is
the error on the cylinder, wrapped into ``(-L2/2, L2/2]``: every ``e1 = n L2`` is the same
synchronized configuration. For a circle map ``f(s + L1) = f(s) + k L2`` both errors are
continuous; otherwise ``e2`` jumps when ``eta_1`` wraps (MATH_NOTES.md 6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sympy as sp
from numba import carray, cfunc, njit

from ..errors import SpecError
from ..kernel_types import CONSTRAINT_SIG, address, as_fptr, call_constraint

__all__ = ["Constraint", "PositionSync", "VelocitySync", "evaluate_law", "finite_time_input"]

from .constraints import Constraint

_S = sp.Symbol("s", real=True)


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


@cfunc(CONSTRAINT_SIG, cache=True)
def _no_constraint(s, out):  # pragma: no cover - placeholder, never called
    return


@njit(cache=True)
def evaluate_law(L, eta1, etad1, eta2, etad2, v, err):
    """Tangential inputs v (2,) and errors err (2,) of the law record L.

    L = (kind, params address, n_params, constraint address): kind 1 velocity (params
    K1, K2), kind 2 position (params k_e1, k_e2, alpha, L1, L2, pacer, pacer_speed,
    pacer_coupling, communication (0 full, 1 input, 2 none), law (0 linear, 1 finite-time)).
    err = (e1, e2) for position synchronization, (e_v, 0) for velocity synchronization.
    """
    prm = carray(as_fptr(L[1]), (L[2],))
    if L[0] == 1:
        v[0] = prm[0] * (etad1 - etad2)
        v[1] = prm[1] * (etad2 - etad1)
        err[0] = etad1 - etad2
        err[1] = 0.0
        return
    if L[0] != 2:
        v[0] = 0.0
        v[1] = 0.0
        err[0] = 0.0
        err[1] = 0.0
        return
    L1 = prm[3]
    L2 = prm[4]
    s = eta1 - L1 * math.floor(eta1 / L1)
    f = np.empty(3)
    call_constraint(L[3], s, f.ctypes)
    fv = f[0]
    f1 = f[1]
    f2 = f[2]
    e1 = wrap_centered(eta2 - fv, L2)
    e2 = etad2 - f1 * etad1
    err[0] = e1
    err[1] = e2
    mode = int(prm[8])
    if mode == 0:
        if int(prm[9]) == 0:
            ue = prm[0] * e1 + prm[1] * e2
        else:
            ue = finite_time_input(e1, e2, prm[2], L2)
        coupling = prm[7] * e1
        curv = f2 * etad1 * etad1
    else:
        # without the partner's tangential state the error is not observed: the constraint
        # is only maintained (Prop. 5.3.6 (i), (ii))
        ue = 0.0
        coupling = 0.0
        curv = 0.0
    if int(prm[5]) == 0:
        vp = -(etad1 - prm[6]) - coupling
        v[0] = vp
        v[1] = 0.0 if mode == 2 else ue + curv + f1 * vp
    else:
        vp = -(etad2 - prm[6]) - coupling
        v[1] = vp
        v[0] = 0.0 if mode == 2 else (vp - curv - ue) / f1


@dataclass
class VelocitySync:
    """Velocity synchronization (5.4) between two agents; ``gains = (K_vs1, K_vs2) < 0``."""

    gains: tuple[float, float]
    rate: float | None = None
    kind: str = "velocity"

    def __post_init__(self) -> None:
        K1, K2 = (float(g) for g in self.gains)
        if not (K1 < 0 and K2 < 0):
            raise SpecError(f"expected two negative gains, got {list(self.gains)!r}", "sync.gains")
        self.params = np.array([K1, K2])

    @property
    def record(self) -> tuple:
        """Law record ``(kind, params address, n_params, constraint address)`` for
        :func:`evaluate_law`; the law keeps ``params`` alive."""
        return (1, address(self.params), int(self.params.shape[0]),
                int(_no_constraint.address))


@dataclass
class PositionSync:
    """Position synchronization ``eta_2 = f(eta_1)`` with a pacer (see module docstring).

    Parameters
    ----------
    constraint : Constraint
    controller : {"linear", "finite-time"}
    error_gains : (k_e1, k_e2), both negative (linear law)
    alpha : float in (0, 1) (finite-time law)
    pacer : 0 or 1
        Index of the pacer in the pair.
    pacer_speed, pacer_coupling : float
        ``v_pacer = -(eta_p' - pacer_speed) - pacer_coupling e1``.
    communication : {"full", "input", "none"}
        What the enforcing agent receives (Prop. 5.3.6 (iii), (ii), (i)).
    rate : float or None
        Evaluation rate (Hz); None = continuous (linear law only).
    """

    constraint: Constraint
    controller: str = "linear"
    error_gains: tuple[float, float] = (-1.0, -1.0)
    alpha: float = 0.5
    pacer: int = 1
    pacer_speed: float = 0.1
    pacer_coupling: float = 1.0
    communication: str = "full"
    rate: float | None = None
    kind: str = "position"

    def __post_init__(self) -> None:
        f = self.constraint
        if self.controller not in ("linear", "finite-time"):
            raise SpecError(
                f"expected 'linear' or 'finite-time', got {self.controller!r}", "sync.controller"
            )
        k1, k2 = (float(g) for g in self.error_gains)
        if self.controller == "linear" and not (k1 < 0 and k2 < 0):
            raise SpecError(
                f"expected two negative gains, got {list(self.error_gains)!r}", "sync.error_gains"
            )
        if self.controller == "finite-time":
            if not (0.0 < self.alpha < 1.0):
                raise SpecError(f"expected a number in (0, 1), got {self.alpha!r}", "sync.alpha")
            if self.rate is None:
                self.rate = 1000.0  # never integrated as a continuous field (MATH_NOTES.md 7)
        if self.pacer not in (0, 1):
            raise SpecError("the pacer must be one of the two synchronized agents", "sync.pacer")
        if self.communication not in ("full", "input", "none"):
            raise SpecError(
                f"expected 'full', 'input' or 'none', got {self.communication!r}",
                "sync.communication",
            )
        self._check_feasible()
        mode = {"full": 0, "input": 1, "none": 2}[self.communication]
        law = 0 if self.controller == "linear" else 1
        self.params = np.array(
            [
                k1,
                k2,
                float(self.alpha),
                f.L1,
                f.L2,
                float(self.pacer),
                float(self.pacer_speed),
                float(self.pacer_coupling),
                float(mode),
                float(law),
            ]
        )

    @property
    def record(self) -> tuple:
        """Law record ``(kind, params address, n_params, constraint address)`` for
        :func:`evaluate_law`; the law keeps ``params`` alive."""
        return (2, address(self.params), int(self.params.shape[0]),
                int(self.constraint.address))

    def _check_feasible(self) -> None:
        f = self.constraint
        if not (math.isfinite(self.pacer_coupling) and self.pacer_coupling >= 0.0):
            raise SpecError(
                f"expected a non-negative number, got {self.pacer_coupling!r}",
                "sync.pacer_coupling",
            )
        if self.communication == "none":
            if self.pacer != 0:
                raise SpecError(
                    "with communication 'none' the constrained (second) agent holds its "
                    "position and only the first agent can pace; make the first agent the "
                    "pacer",
                    "sync.pacer",
                )
            if not (f.linear and abs(f.slope_min) <= 1e-12 and abs(f.slope_max) <= 1e-12):
                raise SpecError(
                    "communication 'none' is feasible only for a constant constraint "
                    f"(f' = 0, Prop. 5.3.6 (i)); {f.text!r} has f' in "
                    f"[{f.slope_min:.4g}, {f.slope_max:.4g}]",
                    "sync.communication",
                )
        elif self.communication == "input":
            if not (f.linear and abs(f.slope_min) > 1e-12):
                raise SpecError(
                    "communication 'input' is feasible only when f' is a non-zero constant "
                    f"(Prop. 5.3.6 (ii)); {f.text!r} is not linear with non-zero slope",
                    "sync.communication",
                )
        if self.pacer == 1 and self.communication != "none":
            # the first agent enforces the constraint: v_1 = (v_2 - f'' eta_1'^2 - u_e) / f'
            if f.slope_min <= 0.0 <= f.slope_max:
                raise SpecError(
                    f"with the second agent as pacer the first divides by f'(s), but f' of "
                    f"{f.text!r} vanishes on [0, L1] (f' in [{f.slope_min:.4g}, "
                    f"{f.slope_max:.4g}]); make the first agent the pacer",
                    "sync.pacer",
                )
