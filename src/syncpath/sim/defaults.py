"""Defaults of a simulation run: the one place each is written (imports nothing heavy)."""

from __future__ import annotations

__all__ = ["ATOL", "MAX_STEPS", "MAX_WALL_TIME", "OUTPUT_DT", "RTOL"]

#: Output sampling of trajectory.csv (s).
OUTPUT_DT = 0.01
#: Integrator tolerances (relative, absolute).
RTOL = 1e-10
ATOL = 1e-12
#: Step budget of one agent or one continuously coupled team.
MAX_STEPS = 50_000_000
#: Wall-clock budget of a run (s).
MAX_WALL_TIME = 3600.0
