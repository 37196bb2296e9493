"""What a robot's driver does when its controller falls silent: it brakes.

A real driver does not keep applying the last set point forever: after a command timeout
it stops the robot. The plant node, the stand-in for the driver, does the same under the
wall clock once no command has come for a lease (:data:`~syncpath.runtime.transport.
DEFAULT_LEASE`, 0.2 s), and until commands come again:

* a base (the dynamic unicycle) lets its speed decay, ``u1 = -x4 / BRAKE_TIME``, and stops
  turning, ``u2 = 0``;
* an arm holds the configuration it had when braking began, with a critically damped
  computed-torque law on its own model, ``qdd = -2 w qd - w^2 (q - q_hold)`` with
  ``w = HOLD_FREQUENCY``: gravity is compensated, the joints come to rest near where they
  were (a driver's "hold position").

Either input is held over a tick like any command.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["BRAKE_TIME", "HOLD_FREQUENCY", "Brake"]

#: Time constant (s) of a braking base's speed.
BRAKE_TIME = 0.5
#: Natural frequency (rad/s) of an arm's position hold (critically damped).
HOLD_FREQUENCY = 5.0


class Brake:
    """The input of a braking robot.

    Parameters
    ----------
    agent : Agent
        The agent whose plant brakes (an arm's hold uses the plant that is integrated:
        ``true_plant`` when the scenario perturbs it, else the controller's model).
    base : bool
        Whether the robot is the unicycle (else an Euler-Lagrange arm).
    """

    def __init__(self, agent: Any, base: bool) -> None:
        self.base = bool(base)
        self.plant = getattr(agent, "true_plant", None) or agent.plant
        self.n = len(agent.x0) // 2
        self.q_hold = np.zeros(self.n)
        self._aq = np.empty(self.n)
        self._bq = np.empty((self.n, agent.n_inputs))

    def start(self, x: np.ndarray) -> None:
        """Begin braking at state x (an arm holds its configuration q of now)."""
        if not self.base:
            self.q_hold = np.array(x[:self.n], dtype=float)

    def input(self, x: np.ndarray) -> np.ndarray:
        """The braking input at state x: (u1, u2) for a base, torques for an arm."""
        if self.base:
            return np.array([-float(x[3]) / BRAKE_TIME, 0.0])
        n, w = self.n, HOLD_FREQUENCY
        self.plant.config_jet_kernel(np.ascontiguousarray(x, dtype=float),
                                     self.plant.params_array, self._aq, self._bq)
        want = -2.0 * w * x[n:] - w * w * (x[:n] - self.q_hold) - self._aq
        u, *_ = np.linalg.lstsq(self._bq, want, rcond=None)
        return u
