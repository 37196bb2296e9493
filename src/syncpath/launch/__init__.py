"""Every robot its own node: ``syncpath launch``, ``syncpath node`` and ``syncpath plant``.

The layer above :mod:`syncpath.sim`, :mod:`syncpath.sync` and :mod:`syncpath.runtime`:

* :mod:`.plan`: ticks, topics, and who waits for whose message at each instant;
* :mod:`.robot_io`: plant states and commands as ROS 2 messages;
* :mod:`.inbox`: a node's queue of one topic and its bounded waits;
* :mod:`.plant_node` and :mod:`.controller_node`: the two nodes of an agent;
* :mod:`.node_result`: what a node hands back to the launcher;
* :mod:`.schedule`: the wall clock's tick times and deadlines, and the start gate;
* :mod:`.session`: the set-up every process shares, and the joining of the results;
* :mod:`.launcher`: the launch itself (threads or processes);
* :mod:`.commands`: the command line.

See ``docs/launch.md``.
"""

from __future__ import annotations

from ..lazy_exports import lazy_exports

__all__ = ["Prepared", "launch", "prepare"]

# imported on first use: the command line builds its parsers from .commands alone
_LAZY = {"launch": ".launcher", "Prepared": ".session", "prepare": ".session"}

__getattr__ = lazy_exports(__name__, _LAZY)
