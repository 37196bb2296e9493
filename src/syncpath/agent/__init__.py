"""Agents: what runs on one robot.

* :mod:`.definitions`: agent definitions (curve, plant, gains, compiled record):
  :class:`UnicycleAgent`, :class:`EulerLagrangeAgent`;
* :mod:`.controller`: :class:`PathFollowingController`, one per robot and run: ``step``
  from a measured state and a tangential input, ``measure`` for the neighbours;
* :mod:`.layout`: the parameter vector's layout and the named controller state;
* :mod:`.kernels`: the compiled closed-loop kernels (control law, dynamics, chart events).

Imports are lazy: ``syncpath.agent.layout`` loads without numba.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__all__ = [
    "Agent",
    "EulerLagrangeAgent",
    "PathFollowingController",
    "TangentialMeasurement",
    "UnicycleAgent",
]

_LAZY = {
    "Agent": ".definitions",
    "EulerLagrangeAgent": ".definitions",
    "UnicycleAgent": ".definitions",
    "PathFollowingController": ".controller",
    "TangentialMeasurement": ".controller",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
