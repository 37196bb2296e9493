"""The per-robot controller object: an agent definition plus the state of one run.

A :class:`PathFollowingController` is what runs on one robot. It maps (time, measured
plant state, tangential input) to the plant input, and publishes its tangential
measurement (eta, eta_dot) for its neighbours. Its state is declared and named
(:class:`~syncpath.agent.layout.ControllerState`: held tangential input, projection hint,
chart); it lives in the parameter vector that the compiled kernels read, so the simulator's
compiled loops and a node stepping the controller sample by sample compute the same
numbers.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import kernels as ak
from .layout import ControllerState

__all__ = ["PathFollowingController", "TangentialMeasurement"]


class TangentialMeasurement(NamedTuple):
    """What an agent measures of its own motion along its curve.

    Attributes
    ----------
    eta : float
        Arc length of the closest point (m), unwrapped (continuous across laps).
    eta_dot : float
        Its rate (m/s).
    length : float
        Length of the curve (m); ``eta mod length`` is the position on the curve.
    """

    eta: float
    eta_dot: float
    length: float


class PathFollowingController:
    """One agent's controller: ``step(t, x, v) -> u`` and ``measure(x)``.

    Parameters
    ----------
    agent : Agent
        The definition (:mod:`syncpath.agent.definitions`).
    x0 : array_like, optional
        Start state; decides the unicycle's initial chart (default ``agent.x0``).

    Notes
    -----
    Between samples the simulator integrates the same law continuously (the compiled
    kernels read :attr:`par`); :meth:`step` is the sampled form a node runs: the chart
    guard is checked at the sample (as under ``control_rate``), then the input is computed.
    """

    def __init__(self, agent, x0: np.ndarray | None = None) -> None:
        self.agent = agent
        self.par = agent.initial_par(x0)
        self.state = ControllerState(self.par, agent.has_chart)

    def reset(self, x0: np.ndarray | None = None) -> None:
        """Start a new run (fresh state; chart from ``x0``)."""
        self.par[:] = self.agent.initial_par(x0)

    @property
    def packed(self) -> np.ndarray:
        """The agent's packed record (what the compiled kernels take)."""
        return self.agent.packed

    def drive_by_sync(self) -> None:
        """Let a synchronization law choose the tangential input (no own speed regulation)."""
        self.state.drive_by_sync()

    def measure(self, x: np.ndarray) -> TangentialMeasurement:
        """The tangential measurement (eta, eta_dot) at plant state x (updates the hint)."""
        eta, eta_dot = ak.tangential(self.agent.packed, _as_state(x), self.par)
        return TangentialMeasurement(float(eta), float(eta_dot), float(self.agent.length))

    def step(self, t: float, x: np.ndarray, v_tangential: float | None = None) -> np.ndarray:
        """The plant input at time t (s) for measured state x.

        Parameters
        ----------
        t : float
            Time (s); the laws are time-invariant, it is kept for the node's log.
        x : ndarray
            Measured plant state.
        v_tangential : float, optional
            Tangential input from the synchronization law (m/s^2), held until the next
            step; None keeps the held value.

        Returns
        -------
        ndarray, shape (n_inputs,)
        """
        xs = _as_state(x)
        if v_tangential is not None:
            self.state.v_held = float(v_tangential)
        rec = self.agent.packed
        if ak.agent_event(rec, xs, self.par) <= 0.0:
            ak.agent_on_event(rec, xs, self.par)
        u = np.empty(self.agent.n_inputs)
        z = np.empty(self.agent.n_z)
        zd = np.empty(self.agent.n_z)
        info = np.empty(self.agent.n_info)
        ak.control(rec, xs, self.par, u, z, zd, info)
        return u


def _as_state(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64)
