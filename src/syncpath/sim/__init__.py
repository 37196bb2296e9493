"""Simulation: system records, the compiled integrator and loops, the driver, results.

Imports are lazy: ``syncpath.sim.defaults`` and ``syncpath.sim.status`` load without numba.
"""

from __future__ import annotations

from ..lazy_exports import lazy_exports

__all__ = ["SimulationError", "SimulationResult", "System", "simulate_system"]

_LAZY = {
    "SimulationError": ".result",
    "SimulationResult": ".result",
    "System": ".simulator",
    "simulate_system": ".simulator",
}

__getattr__ = lazy_exports(__name__, _LAZY)
