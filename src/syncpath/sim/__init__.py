"""Simulation: system records, the compiled integrator and loops, the driver, results.

Imports are lazy: ``syncpath.sim.defaults`` and ``syncpath.sim.status`` load without numba.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__all__ = ["SimulationError", "SimulationResult", "System", "simulate_system"]

_LAZY = {
    "SimulationError": ".result",
    "SimulationResult": ".result",
    "System": ".simulator",
    "simulate_system": ".simulator",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
