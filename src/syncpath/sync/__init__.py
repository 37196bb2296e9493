"""Synchronization of N agents: graphs of constraints, messages, and per-agent laws.

* :mod:`.topology`: :class:`GraphSpec`, :class:`EdgeSpec` and the structural checks (plain
  Python, used by the scenario schema);
* :mod:`.graph`: :class:`SyncGraph`, the checked graph with its compiled tables;
* :mod:`.laws`: the compiled law of one agent (:func:`node_input`) and edge errors;
* :mod:`.messages`: :class:`TangentialMessage`;
* :mod:`.node`: :class:`SyncNode`, one agent's law driven message by message.

Imports are lazy: the topology checks load without numba.
"""

from __future__ import annotations

from ..lazy_exports import lazy_exports

__all__ = ["EdgeSpec", "GraphSpec", "SyncGraph", "SyncNode", "TangentialMessage"]

_LAZY = {
    "EdgeSpec": ".topology",
    "GraphSpec": ".topology",
    "SyncGraph": ".graph",
    "SyncNode": ".node",
    "TangentialMessage": ".messages",
}

__getattr__ = lazy_exports(__name__, _LAZY)
