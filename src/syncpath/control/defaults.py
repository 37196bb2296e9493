"""Defaults of the control laws: the one place each is written.

The scenario schema, the agent and law classes and the docs take these values from here
(this module imports only math, so the schema can use it without loading the numerical
stack). Units: gains of ``v = K1 xi + K2 xi'`` in 1/s^2 and 1/s, speeds in m/s, angles in
rad, rates in Hz.
"""

from __future__ import annotations

import math

__all__ = [
    "ALPHA",
    "ARM_SPEED",
    "ERROR_GAINS",
    "EXTRA_JOINT_GAINS",
    "FINITE_TIME_RATE",
    "PACER_COUPLING",
    "PACER_GAIN",
    "PACER_SPEED",
    "SINGULAR_BAND",
    "SINGULAR_GAINS",
    "SINGULAR_HYSTERESIS",
    "SPEED_GAIN",
    "TRANSVERSAL_GAINS",
    "UNICYCLE_SPEED",
    "VELOCITY_GAINS",
]

#: (K1, K2) of the transversal PD law (5.1), both negative: poles of s^2 - K2 s - K1.
TRANSVERSAL_GAINS: tuple[float, float] = (-1.0, -1.0)
#: delta (m/s): a unicycle uses the singular chart (2.9) while |x4| <= delta.
SINGULAR_BAND = 0.01
#: (a, b) of the singular-chart law u0 = -a x4 l - b theta_tilde (5.2).
SINGULAR_GAINS: tuple[float, float] = (1.0, math.sqrt(2.0))
#: The regular chart resumes at |x4| >= SINGULAR_HYSTERESIS * delta (the thesis switches
#: back at delta; a single threshold lets an event-located switch chatter).
SINGULAR_HYSTERESIS = 2.0
#: Speed set points of an agent's own speed regulation, used without a synchronization law.
UNICYCLE_SPEED = 0.2
ARM_SPEED = 0.1
#: Gain (1/s) of the speed regulation v_par = -SPEED_GAIN (eta' - speed).
SPEED_GAIN = 1.0
#: (Kw1, Kw2) of the extra joints' law v = -Kw1 (q - q_ref) - Kw2 q' (both positive).
EXTRA_JOINT_GAINS: tuple[float, float] = (1.0, 1.0)

# --------------------------------------------------------------------------- synchronization

#: Rate (Hz) at which a sampled synchronization law runs when ``[sync] rate`` is absent and
#: the law cannot run continuously: the finite-time law (5.13) is not Lipschitz and must
#: never reach an adaptive integrator as a continuous right-hand side (MATH_NOTES.md 7).
FINITE_TIME_RATE = 1000.0
#: (K_vs1, K_vs2) of velocity synchronization (5.4), both negative.
VELOCITY_GAINS: tuple[float, float] = (-1.0, -1.0)
#: (k_e1, k_e2) of the linear error law (5.12), both negative.
ERROR_GAINS: tuple[float, float] = (-1.0, -1.0)
#: Exponent alpha of the finite-time law (5.13), in (0, 1).
ALPHA = 0.5
#: Speed (m/s) the pacer (the root of a leader tree) regulates, and the speed an agent
#: falls back to while its neighbours are stale.
PACER_SPEED = 0.1
#: Coupling k_c of the pacer to its edges' errors: v = -(eta' - pacer_speed) - k_c e1.
PACER_COUPLING = 1.0
#: Gain (1/s) of the pacer's speed regulation and of the phase-rate regulation.
PACER_GAIN = 1.0
