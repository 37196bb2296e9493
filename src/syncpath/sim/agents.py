"""Agents: a plant, its assigned curve, its normal form and its path-following law.

An agent owns a small float64 parameter vector ``par`` that the compiled kernels read and
update: the tangential input held by a synchronization law, the speed-regulation law used
when no synchronization law drives it, its projection hint (the closest parameter at the
last evaluation, so that the projection is tracked), and, for the unicycle, the active
chart. The generic kernels of :mod:`.kernels` (``agent_control``, ``agent_rhs``, the chart
events) take the agent's *record* :attr:`Agent.record` (curve record, plant record, extra
joints, tracking window, sizes), and :func:`.integrate.integrate` advances it.

The tangential input is ``v_par = v_held - k_speed (eta_dot - speed)``: with a
synchronization law ``k_speed = 0`` and ``v_held`` is what the law sends; alone, an agent
regulates its speed along the curve (``v_held = 0``).

Parameter layouts
-----------------
* unicycle: ``v_held, k_speed, speed, lam_hint, chart, K1, K2, a, b, delta, hysteresis``;
* Euler-Lagrange: ``v_held, k_speed, speed, lam_hint``, then ``(K1, K2)`` per transversal
  channel, then ``(setpoint, Kw1, Kw2)`` per extra joint.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..control.transversal import SingularChartLaw, TransversalPD
from ..geometry.curves import Curve
from ..kernel_types import address
from ..normal_form.euler_lagrange import EulerLagrangeNormalForm
from ..normal_form.unicycle import UnicycleNormalForm
from ..plants.euler_lagrange import EulerLagrangeSystem
from ..plants.unicycle import Unicycle
from . import kernels as sk
from .integrate import integrate as _integrate

__all__ = ["NO_LAW", "Agent", "EulerLagrangeAgent", "UnicycleAgent"]

#: The law record of "no synchronization law".
_NO_LAW_PARAMS = np.zeros(2)
NO_LAW = (0, address(_NO_LAW_PARAMS), 2, 0)
_NO_EXTRA = np.zeros(1, dtype=np.int64)  # placeholder buffer (length 0 is used)


@dataclass
class Agent:
    """Common interface of the agents (see the module docstring)."""

    name: str
    curve: Curve
    x0: np.ndarray
    par0: np.ndarray = field(init=False)
    n_channels: int = field(init=False)

    state_names: tuple[str, ...] = field(init=False)
    input_names: tuple[str, ...] = field(init=False)
    n_inputs: int = field(init=False)
    n_z: int = field(init=False)
    n_info: int = field(init=False)
    record: tuple = field(init=False, repr=False)

    @property
    def length(self) -> float:
        """Length of the assigned curve (m)."""
        return self.curve.length

    def initial_par(self) -> np.ndarray:
        """A fresh copy of the parameter vector for a new run."""
        return self.par0.copy()

    @property
    def system_record(self) -> tuple:
        """System record advancing this agent's closed loop alone (mode 0)."""
        A = self.record
        return (
            0,
            A,
            A,
            NO_LAW,
            len(self.state_names),
            len(self.par0),
            0,
        )

    @property
    def held_record(self) -> tuple:
        """System record advancing this agent's plant under a held input (mode 2)."""
        A = self.record
        return (
            2,
            A,
            A,
            NO_LAW,
            len(self.state_names),
            int(self.n_inputs),
            0,
        )

    def integrate(
        self,
        t0: float,
        t1: float,
        x: np.ndarray,
        par: np.ndarray,
        rtol: float = 1e-10,
        atol: float = 1e-12,
        h: float = 0.0,
        stats: np.ndarray | None = None,
    ) -> float:
        """Advance state x (in place) from t0 to t1; returns the next step size to try."""
        st = np.zeros(3, dtype=np.int64) if stats is None else stats
        return _integrate(
            self.system_record, float(t0), float(t1), x, par, float(rtol), float(atol), float(h), st
        )

    def control(self, x: np.ndarray, par: np.ndarray) -> tuple[np.ndarray, ...]:
        """(u, z, zd, info) at state x; updates the projection hint in par."""
        u = np.empty(self.n_inputs)
        z = np.empty(self.n_z)
        zd = np.empty(self.n_z)
        info = np.empty(self.n_info)
        sk.agent_control(self.record, np.ascontiguousarray(x, dtype=float), par, u, z, zd, info)
        return u, z, zd, info

    def coordinates(self, x: np.ndarray, par: np.ndarray) -> dict[str, float]:
        """Input and path coordinates at state x (par is updated: projection hint)."""
        u, z, zd, info = self.control(x, par)
        out = {
            "eta": float(z[0] % self.length),
            "eta_unwrapped": float(z[0]),
            "eta_dot": float(zd[0]),
        }
        for k in range(1, self.n_channels + 1):
            out[f"xi{k}"] = float(z[k])
            out[f"xi{k}_dot"] = float(zd[k])
        out["dist"] = float(info[-1])
        out["lam"] = float(info[0])
        for name, val in zip(self.input_names, u, strict=True):
            out[name] = float(val)
        return out

    def chart(self, par: np.ndarray) -> int:
        """Active chart (0 regular, 1 singular)."""
        return 0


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
    window : float, optional
        Tracking window of the projection (default P/16).
    tracked : bool
        Continue the projection from the previous evaluation (default; required on
        self-intersecting curves); False projects globally at every evaluation.
    true_plant : Unicycle, optional
        The plant that is integrated, when it differs from the controller's model ``plant``
        (model error studies); default ``plant``.
    """

    transversal: TransversalPD = field(
        default_factory=lambda: TransversalPD(np.array([[-1.0, -1.0]]))
    )
    singular: SingularChartLaw = field(default_factory=SingularChartLaw)
    speed: float = 0.2
    speed_gain: float = 1.0
    plant: Unicycle = field(default_factory=Unicycle)
    window: float | None = None
    tracked: bool = True
    true_plant: Unicycle | None = None

    CHART, DELTA = 4, 9

    def __post_init__(self) -> None:
        self.x0 = np.asarray(self.x0, dtype=float)
        self.state_names = ("x1", "x2", "x3", "x4")
        self.input_names = ("u1", "u2")
        self.n_inputs, self.n_z, self.n_info, self.n_channels = 2, 2, 5, 1
        self.nf = UnicycleNormalForm(self.curve, self.plant, window=self.window)
        K1, K2 = self.transversal.gains[0]
        s = self.singular
        chart = 1.0 if abs(self.x0[3]) <= s.band else 0.0
        self.par0 = np.array(
            [
                0.0,
                self.speed_gain,
                self.speed,
                math.nan,
                chart,
                K1,
                K2,
                s.a,
                s.b,
                s.band,
                s.hysteresis,
            ]
        )
        self.record = (
            0,
            self.curve.record,
            self.plant.record,
            address(_NO_EXTRA),
            float(self.nf.window) if self.tracked else 0.0,
            2,
            5,
            0,
            (self.true_plant or self.plant).record,
        )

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
    window : float, optional
        Tracking window of the projection (default P/16).
    tracked : bool
        Continue the projection from the previous evaluation (default).
    true_plant : EulerLagrangeSystem, optional
        The plant that is integrated, when it differs from the controller's model ``plant``
        (e.g. perturbed masses); same sizes; default ``plant``.
    """

    plant: EulerLagrangeSystem = None  # type: ignore[assignment]
    transversal: TransversalPD = None  # type: ignore[assignment]
    extra_joints: Sequence[int] = ()
    extra_setpoints: Sequence[float] = ()
    extra_gains: Sequence[float] = (1.0, 1.0)
    speed: float = 0.1
    speed_gain: float = 1.0
    window: float | None = None
    tracked: bool = True
    true_plant: EulerLagrangeSystem | None = None

    def __post_init__(self) -> None:
        if self.plant is None:
            raise ValueError("an EulerLagrangeAgent needs a plant")
        self.x0 = np.asarray(self.x0, dtype=float)
        N, p = self.plant.n_dof, self.plant.n_outputs
        tp = self.true_plant
        if tp is not None and (tp.n_dof, tp.n_inputs, tp.n_outputs) != (N, self.plant.n_inputs, p):
            raise ValueError("the true plant must have the sizes of the controller's model")
        self.n_channels = p - 1
        if self.transversal is None:
            self.transversal = TransversalPD(np.tile([-1.0, -1.0], (p - 1, 1)))
        self.nf = EulerLagrangeNormalForm(
            self.curve, self.plant, self.extra_joints, window=self.window
        )
        self.state_names = tuple(self.plant.state_names)
        self.input_names = tuple(self.plant.input_names)
        self.n_inputs, self.n_z, self.n_info = N, N, 2
        sp_ = list(self.extra_setpoints) or [0.0] * len(self.extra_joints)
        if len(sp_) != len(self.extra_joints):
            raise ValueError("one setpoint per extra joint is needed")
        wg = np.asarray(self.extra_gains, dtype=float)
        par = [0.0, self.speed_gain, self.speed, math.nan]
        par += self.transversal.gains.ravel().tolist()
        for ref in sp_:
            par += [float(ref), float(wg[0]), float(wg[1])]
        self.par0 = np.array(par)
        self._extra = np.ascontiguousarray(self.nf.extra, dtype=np.int64)
        self.record = (
            1,
            self.curve.record,
            self.plant.record,
            address(self._extra),
            float(self.nf.window) if self.tracked else 0.0,
            int(N),
            2,
            int(self._extra.shape[0]),
            (self.true_plant or self.plant).record,
        )
