"""Layout of an agent's parameter vector: the one module that knows which entry is which.

Every agent owns a small float64 vector ``par`` that its compiled kernels read and update.
It holds the controller's *state* (the tangential input held from the synchronization
law, the projection hint, the unicycle's active chart) and its *parameters* (gains, set
points). The offsets below are module constants, so numba compiles them in as literals;
every other module names entries through them (the kernels) or through
:class:`ControllerState` (Python).

Common entries (every model)
    ``V_HELD``    tangential input held from the synchronization law (m/s^2), state
    ``K_SPEED``   speed-regulation gain (1/s); 0 while a synchronization law drives the agent
    ``SPEED``     speed set point of that regulation (m/s)
    ``LAM_HINT``  curve parameter of the last closest point (tracked projection), state
Unicycle (after the common entries)
    ``CHART`` (0 regular, 1 singular; state), ``K1``, ``K2`` (transversal PD, 1/s^2, 1/s),
    ``SING_A``, ``SING_B`` (singular-chart law (5.2)), ``BAND`` (delta, m/s),
    ``HYSTERESIS`` (the regular chart resumes at ``HYSTERESIS * BAND``)
Euler-Lagrange (after the common entries)
    ``(K1, K2)`` per transversal channel from ``EL_TRANSVERSAL``, then
    ``(set point, Kw1, Kw2)`` per extra joint (rad, 1/s^2, 1/s)

The tangential input of the agent's own law is ``v_par = V_HELD - K_SPEED (eta' - SPEED)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "BAND",
    "CHART",
    "EL_TRANSVERSAL",
    "HYSTERESIS",
    "K1",
    "K2",
    "K_SPEED",
    "LAM_HINT",
    "SING_A",
    "SING_B",
    "SPEED",
    "V_HELD",
    "ControllerState",
    "euler_lagrange_par",
    "extra_joint_base",
    "unicycle_par",
]

# --------------------------------------------------------------------------- offsets
V_HELD = 0
K_SPEED = 1
SPEED = 2
LAM_HINT = 3
# unicycle
CHART = 4
K1 = 5
K2 = 6
SING_A = 7
SING_B = 8
BAND = 9
HYSTERESIS = 10
UNICYCLE_SIZE = 11
# Euler-Lagrange: (K1, K2) of channel k (1-based) at EL_TRANSVERSAL + 2 (k - 1)
EL_TRANSVERSAL = 4


def extra_joint_base(n_channels: int) -> int:
    """Offset of the first extra joint's ``(set point, Kw1, Kw2)`` for ``n_channels``."""
    return EL_TRANSVERSAL + 2 * n_channels


def unicycle_par(
    *,
    speed: float,
    speed_gain: float,
    gains: Sequence[float],
    singular_gains: Sequence[float],
    band: float,
    hysteresis: float,
    chart: int,
) -> np.ndarray:
    """A fresh unicycle parameter vector (see the module docstring)."""
    par = np.empty(UNICYCLE_SIZE)
    par[V_HELD] = 0.0
    par[K_SPEED] = speed_gain
    par[SPEED] = speed
    par[LAM_HINT] = math.nan
    par[CHART] = float(chart)
    par[K1], par[K2] = gains
    par[SING_A], par[SING_B] = singular_gains
    par[BAND] = band
    par[HYSTERESIS] = hysteresis
    return par


def euler_lagrange_par(
    *,
    speed: float,
    speed_gain: float,
    gains: np.ndarray,
    setpoints: Sequence[float],
    extra_gains: Sequence[float],
) -> np.ndarray:
    """A fresh Euler-Lagrange parameter vector; ``gains`` has shape (n_channels, 2)."""
    gains = np.asarray(gains, dtype=float).reshape(-1, 2)
    base = extra_joint_base(gains.shape[0])
    par = np.empty(base + 3 * len(setpoints))
    par[V_HELD] = 0.0
    par[K_SPEED] = speed_gain
    par[SPEED] = speed
    par[LAM_HINT] = math.nan
    par[EL_TRANSVERSAL:base] = gains.ravel()
    for r, ref in enumerate(setpoints):
        par[base + 3 * r : base + 3 * r + 3] = (float(ref), extra_gains[0], extra_gains[1])
    return par


@dataclass
class ControllerState:
    """Named view of the state entries of a parameter vector (reads and writes ``par``).

    Parameters
    ----------
    par : ndarray
        The agent's parameter vector (shared, not copied).
    has_chart : bool
        Whether the model has the unicycle's two charts.
    """

    par: np.ndarray
    has_chart: bool = False

    @property
    def v_held(self) -> float:
        """Tangential input held from the synchronization law (m/s^2)."""
        return float(self.par[V_HELD])

    @v_held.setter
    def v_held(self, value: float) -> None:
        self.par[V_HELD] = value

    @property
    def lam_hint(self) -> float:
        """Curve parameter of the last closest point (NaN before the first projection)."""
        return float(self.par[LAM_HINT])

    @lam_hint.setter
    def lam_hint(self, value: float) -> None:
        self.par[LAM_HINT] = value

    @property
    def chart(self) -> int:
        """Active chart of a unicycle (0 regular, 1 singular); 0 for other models."""
        return int(self.par[CHART]) if self.has_chart else 0

    @chart.setter
    def chart(self, value: int) -> None:
        if not self.has_chart:
            raise AttributeError("this model has a single chart")
        self.par[CHART] = float(value)

    @property
    def speed_regulation(self) -> tuple[float, float]:
        """(gain (1/s), set point (m/s)) of the agent's own speed regulation."""
        return float(self.par[K_SPEED]), float(self.par[SPEED])

    def drive_by_sync(self) -> None:
        """Hand the tangential input to the synchronization law (no own speed regulation)."""
        self.par[K_SPEED] = 0.0

    def as_dict(self) -> dict[str, float]:
        """The state entries by name."""
        out = {"v_held": self.v_held, "lam_hint": self.lam_hint}
        if self.has_chart:
            out["chart"] = float(self.chart)
        return out
