"""Agents: a plant, its assigned curve, its normal form and its path-following law.

An agent owns a small float64 parameter vector ``par`` that its compiled functions read
and update: the tangential input held by the synchronization law, the speed-regulation
law used when no synchronization law drives it, its projection hint (the closest
parameter at the last evaluation, so that the projection is tracked), and, for the
unicycle, the active chart. The compiled functions are

* ``control(x, par, u, z, zd, info)``: input and normal-form coordinates;
* ``rhs(t, x, par, xdot)``: the closed loop;
* ``event(x, par)`` / ``on_event(x, par)``: chart switching (unicycle);
* ``integrate(t0, t1, x, par, rtol, atol, h, stats)``: see :mod:`.integrate`.

The tangential input is ``v_par = v_held - k_speed (eta_dot - speed)``: with a
synchronization law ``k_speed = 0`` and ``v_held`` is what the law sends; alone, an agent
regulates its speed along the curve (``v_held = 0``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ..control.transversal import SingularChartLaw, TransversalPD
from ..geometry.curves import Curve
from ..normal_form.euler_lagrange import EulerLagrangeNormalForm
from ..normal_form.unicycle import UnicycleNormalForm
from ..plants.euler_lagrange import EulerLagrangeSystem
from ..plants.unicycle import Unicycle
from .integrate import make_integrator

__all__ = ["Agent", "EulerLagrangeAgent", "UnicycleAgent"]

# common par layout
V_HELD, K_SPEED, SPEED, LAM_HINT = 0, 1, 2, 3


@dataclass
class Agent:
    """Common interface of the agents (see the module docstring)."""

    name: str
    curve: Curve
    x0: np.ndarray
    par0: np.ndarray = field(init=False)
    n_channels: int = field(init=False)

    @property
    def length(self) -> float:
        return self.curve.length

    def initial_par(self) -> np.ndarray:
        """A fresh copy of the parameter vector for a new run."""
        return self.par0.copy()

    def coordinates(self, x: np.ndarray, par: np.ndarray) -> dict[str, float]:
        """Input and path coordinates at state x (par is updated: projection hint)."""
        u = np.empty(self.n_inputs)
        z = np.empty(self.n_z)
        zd = np.empty(self.n_z)
        info = np.empty(self.n_info)
        self.control(np.asarray(x, dtype=float), par, u, z, zd, info)
        out = {"eta": float(z[0] % self.length), "eta_unwrapped": float(z[0]),
               "eta_dot": float(zd[0])}
        for k in range(1, self.n_channels + 1):
            out[f"xi{k}"] = float(z[k])
            out[f"xi{k}_dot"] = float(zd[k])
        out["dist"] = float(info[-1])
        out["lam"] = float(info[0])
        for name, val in zip(self.input_names, u, strict=True):
            out[name] = float(val)
        return out


@dataclass
class UnicycleAgent(Agent):
    """A dynamic unicycle following a planar curve (chapters 2 and 5.1).

    Parameters
    ----------
    name : str
    curve : Curve
        Planar curve.
    x0 : array_like, shape (4,)
        Initial state (x1, x2 m; x3 rad; x4 m/s).
    transversal : TransversalPD
        Gains of v_perp = K1 xi1 + K2 xi1_dot.
    singular : SingularChartLaw
        Band delta, hysteresis and the gains a, b of u0 = -a x4 l - b theta_tilde.
    speed, speed_gain : float
        Speed regulation v_par = -speed_gain (eta_dot - speed) when not synchronized.
    plant : Unicycle, optional
    tracked : bool
        Tracked projection (needed on self-intersecting curves).
    """

    transversal: TransversalPD = field(default_factory=lambda: TransversalPD(np.array([[-1.0, -1.0]])))
    singular: SingularChartLaw = field(default_factory=SingularChartLaw)
    speed: float = 0.2
    speed_gain: float = 1.0
    plant: Unicycle = field(default_factory=Unicycle)
    tracked: bool = True

    state_names = ("x1", "x2", "x3", "x4")
    input_names = ("u1", "u2")
    n_inputs = 2
    n_z = 2
    n_info = 5

    # par layout beyond the common part
    CHART, K1, K2, A_S, B_S, DELTA, HYST = 4, 5, 6, 7, 8, 9, 10

    def __post_init__(self) -> None:
        self.x0 = np.asarray(self.x0, dtype=float)
        self.n_channels = 1
        self.nf = UnicycleNormalForm(self.curve, self.plant, tracked=self.tracked)
        K1, K2 = self.transversal.gains[0]
        s = self.singular
        chart = 1.0 if abs(self.x0[3]) <= s.band else 0.0
        self.par0 = np.array([0.0, self.speed_gain, self.speed, math.nan, chart, K1, K2, s.a, s.b,
                              s.band, s.hysteresis])
        self._compile()

    def _compile(self) -> None:
        linearize = self.nf.linearize
        feedback = self.nf.feedback_kernel
        dyn = self.plant.dynamics_kernel
        pp = self.plant.params_array.copy()

        @njit
        def control(x, par, u, z, zd, info):
            D = np.empty((2, 2))
            drift = np.empty(2)
            linearize(x, par[3], z, zd, D, drift, info)
            par[3] = info[0]
            v_par = par[0] - par[1] * (zd[0] - par[2])
            chart = int(par[4])
            if chart == 0:
                v2 = par[5] * z[1] + par[6] * zd[1]
            else:
                v2 = -par[7] * x[3] * info[1] - par[8] * info[2]
            feedback(chart, v_par, v2, zd, D, drift, info, u)

        @njit
        def rhs(t, x, par, xdot):
            u = np.empty(2)
            z = np.empty(2)
            zd = np.empty(2)
            info = np.empty(5)
            control(x, par, u, z, zd, info)
            dyn(x, u, pp, xdot)

        @njit
        def event(x, par):
            if par[4] == 0.0:
                return abs(x[3]) - par[9]
            return par[9] * par[10] - abs(x[3])

        @njit
        def on_event(x, par):
            par[4] = 1.0 - par[4]

        self.control = control
        self.rhs = rhs
        self.event = event
        self.on_event = on_event
        self.integrate = make_integrator(rhs, event, on_event)

    def chart(self, par: np.ndarray) -> int:
        return int(par[self.CHART])


@dataclass
class EulerLagrangeAgent(Agent):
    """A fully actuated Euler-Lagrange system following a curve in its task space.

    Parameters
    ----------
    name : str
    curve : Curve
    x0 : array_like, shape (2N,)
        Initial (q, dq).
    plant : EulerLagrangeSystem
    transversal : TransversalPD
        Gains per transversal channel (p - 1 of them).
    extra_joints : sequence of int
        Joints used as extra virtual outputs (N - p), stabilized at ``extra_setpoints``
        by v = -Kw1 (q_j - q_ref) - Kw2 dq_j with ``extra_gains`` (Kw1, Kw2 > 0).
    speed, speed_gain : float
        Speed regulation when not synchronized.
    """

    plant: EulerLagrangeSystem = None  # type: ignore[assignment]
    transversal: TransversalPD = None  # type: ignore[assignment]
    extra_joints: Sequence[int] = ()
    extra_setpoints: Sequence[float] = ()
    extra_gains: Sequence[float] = (1.0, 1.0)
    speed: float = 0.1
    speed_gain: float = 1.0
    tracked: bool = True

    def __post_init__(self) -> None:
        if self.plant is None:
            raise ValueError("an EulerLagrangeAgent needs a plant")
        self.x0 = np.asarray(self.x0, dtype=float)
        N, p = self.plant.n_dof, self.plant.n_outputs
        self.n_channels = p - 1
        if self.transversal is None:
            self.transversal = TransversalPD(np.tile([-1.0, -1.0], (p - 1, 1)))
        self.nf = EulerLagrangeNormalForm(self.curve, self.plant, self.extra_joints,
                                          tracked=self.tracked)
        self.state_names = tuple(self.plant.state_names)
        self.input_names = tuple(self.plant.input_names)
        self.n_inputs = N
        self.n_z = N
        self.n_info = 2
        sp_ = list(self.extra_setpoints) or [0.0] * len(self.extra_joints)
        if len(sp_) != len(self.extra_joints):
            raise ValueError("one setpoint per extra joint is needed")
        wg = np.asarray(self.extra_gains, dtype=float)
        par = [0.0, self.speed_gain, self.speed, math.nan]
        par += self.transversal.gains.ravel().tolist()
        for ref in sp_:
            par += [float(ref), float(wg[0]), float(wg[1])]
        self.par0 = np.array(par)
        self._compile()

    def _compile(self) -> None:
        linearize = self.nf.linearize
        dyn = self.plant.dynamics_kernel
        pp = self.plant.params_array.copy()
        N = self.plant.n_dof
        p = self.plant.n_outputs
        nw = len(self.extra_joints)

        @njit
        def control(x, par, u, z, zd, info):
            D = np.empty((N, N))
            drift = np.empty(N)
            linearize(x, par[3], z, zd, D, drift, info)
            par[3] = info[0]
            v = np.empty(N)
            v[0] = par[0] - par[1] * (zd[0] - par[2])
            for k in range(1, p):
                v[k] = par[4 + 2 * (k - 1)] * z[k] + par[5 + 2 * (k - 1)] * zd[k]
            base = 4 + 2 * (p - 1)
            for r in range(nw):
                ref = par[base + 3 * r]
                v[p + r] = -par[base + 3 * r + 1] * (z[p + r] - ref) - par[base + 3 * r + 2] * zd[p + r]
            for i in range(N):
                v[i] -= drift[i]
            sol = np.linalg.solve(D, v)
            for i in range(N):
                u[i] = sol[i]

        @njit
        def rhs(t, x, par, xdot):
            u = np.empty(N)
            z = np.empty(N)
            zd = np.empty(N)
            info = np.empty(2)
            control(x, par, u, z, zd, info)
            dyn(x, u, pp, xdot)

        self.control = control
        self.rhs = rhs
        self.event = None
        self.on_event = None
        self.integrate = make_integrator(rhs)

    def chart(self, par: np.ndarray) -> int:
        return 0
