"""Agent definitions: a plant, its assigned curve, its normal form and its own laws.

An agent definition is immutable configuration (what Drake calls a *System*): the curve,
the plant model the controller uses (and, for model-error studies, the plant that is
integrated), the gains, and the compiled-kernel *record* that describes all of it to the
kernels of :mod:`.kernels`. The mutable part of a run (the projection hint, the active
chart, the held tangential input) lives in the agent's parameter vector, laid out by
:mod:`.layout`, and is owned by a :class:`~syncpath.agent.controller.PathFollowingController`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..control import defaults
from ..control.transversal import SingularChartLaw, TransversalPD
from ..geometry.curve_base import Curve
from ..kernel_types import address
from ..normal_form.euler_lagrange import EulerLagrangeNormalForm
from ..normal_form.unicycle import UnicycleNormalForm
from ..plants.euler_lagrange import EulerLagrangeSystem
from ..plants.unicycle import Unicycle
from . import kernels as ak
from . import layout
from .records import pack

__all__ = ["Agent", "EulerLagrangeAgent", "UnicycleAgent"]

_NO_EXTRA = np.zeros(1, dtype=np.int64)  # placeholder buffer (length 0 is used)


@dataclass
class Agent:
    """Common interface of the agent definitions.

    Attributes
    ----------
    name : str
    curve : Curve
    x0 : ndarray
        Initial state.
    state_names, input_names : tuple of str
    n_inputs, n_z, n_info, n_channels : int
        Sizes: inputs, normal-form outputs z, the ``info`` array, transversal channels.
    record : tuple
        The agent record of :mod:`.kernels`.
    packed : ndarray
        The same, packed (:mod:`.records`): what the compiled loops take.
    external_plant : object or None
        A plant simulated outside the compiled kernels (e.g. by a physics engine); see
        :class:`syncpath.sim.external.ExternalPlant`.
    """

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
    packed: np.ndarray = field(init=False, repr=False)
    external_plant: object | None = field(default=None, init=False, repr=False)

    #: Whether the model has the unicycle's two charts.
    has_chart = False

    @property
    def length(self) -> float:
        """Length of the assigned curve (m)."""
        return self.curve.length

    def initial_par(self, x0: np.ndarray | None = None) -> np.ndarray:
        """A fresh parameter vector for a run starting at ``x0`` (default ``self.x0``)."""
        return self.par0.copy()

    def controller(self, x0: np.ndarray | None = None):
        """A :class:`~syncpath.agent.controller.PathFollowingController` of this agent."""
        from .controller import PathFollowingController

        return PathFollowingController(self, x0)

    def control(self, x: np.ndarray, par: np.ndarray) -> tuple[np.ndarray, ...]:
        """(u, z, zd, info) at state x; updates the projection hint in par."""
        u = np.empty(self.n_inputs)
        z = np.empty(self.n_z)
        zd = np.empty(self.n_z)
        info = np.empty(self.n_info)
        ak.control(self.packed, np.ascontiguousarray(x, dtype=float), par, u, z, zd, info)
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
        return layout.ControllerState(par, self.has_chart).chart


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
        default_factory=lambda: TransversalPD(np.array([defaults.TRANSVERSAL_GAINS]))
    )
    singular: SingularChartLaw = field(default_factory=SingularChartLaw)
    speed: float = defaults.UNICYCLE_SPEED
    speed_gain: float = defaults.SPEED_GAIN
    plant: Unicycle = field(default_factory=Unicycle)
    window: float | None = None
    tracked: bool = True
    true_plant: Unicycle | None = None

    has_chart = True

    def __post_init__(self) -> None:
        self.x0 = np.asarray(self.x0, dtype=float)
        self.state_names = ("x1", "x2", "x3", "x4")
        self.input_names = ("u1", "u2")
        self.n_inputs, self.n_z, self.n_info, self.n_channels = 2, 2, 5, 1
        self.nf = UnicycleNormalForm(self.curve, self.plant, window=self.window)
        s = self.singular
        self.par0 = layout.unicycle_par(
            speed=self.speed,
            speed_gain=self.speed_gain,
            gains=self.transversal.gains[0],
            singular_gains=(s.a, s.b),
            band=s.band,
            hysteresis=s.hysteresis,
            chart=self._start_chart(self.x0),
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
        self.packed = pack(self.record, ak.control_callback().address)

    def _start_chart(self, x0: np.ndarray) -> int:
        """The chart a run starting at x0 begins in: singular while |x4| <= delta."""
        return 1 if abs(float(x0[3])) <= self.singular.band else 0

    def initial_par(self, x0: np.ndarray | None = None) -> np.ndarray:
        par = self.par0.copy()
        par[layout.CHART] = float(self._start_chart(self.x0 if x0 is None else x0))
        return par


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
    extra_gains: Sequence[float] = defaults.EXTRA_JOINT_GAINS
    speed: float = defaults.ARM_SPEED
    speed_gain: float = defaults.SPEED_GAIN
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
            self.transversal = TransversalPD(np.tile(defaults.TRANSVERSAL_GAINS, (p - 1, 1)))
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
        self.par0 = layout.euler_lagrange_par(
            speed=self.speed,
            speed_gain=self.speed_gain,
            gains=self.transversal.gains,
            setpoints=sp_,
            extra_gains=(float(wg[0]), float(wg[1])),
        )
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
        self.packed = pack(self.record, ak.control_callback().address)
