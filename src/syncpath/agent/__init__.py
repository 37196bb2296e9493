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

from ..lazy_exports import lazy_exports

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

__getattr__ = lazy_exports(__name__, _LAZY)
