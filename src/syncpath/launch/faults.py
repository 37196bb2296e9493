"""Faults injected into a launch: a node killed at one time and restarted at another.

``--fault ACTION:AGENT.ROLE@T`` (repeatable), T in seconds of the launch's time:

* ``kill:arm.controller@20`` ends the node's process with SIGKILL at t = 20 s, as a crash
  would (it writes nothing more; its journal keeps the rows it had recorded);
* ``restart:arm.controller@25`` starts the node again at t = 25 s; it joins the running
  launch (it takes up the schedule, projects its robot's state onto the curve, and its
  neighbours' messages resume its law).

Faults need real processes and real time: ``--transport dds --clock wall``. A plant may
be killed (its controller then stops commanding it and the launch ends failed); only a
controller is restarted, since a plant's process stands for the robot itself.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from ..errors import SpecError

__all__ = ["ACTIONS", "Fault", "parse_faults"]

ACTIONS = ("kill", "restart")
_ROLES = ("controller", "plant")
_SPEC = re.compile(r"^(?P<action>[a-z]+):(?P<agent>[^.@:\s]+)\.(?P<role>[a-z]+)@(?P<t>\S+)$")
_KEY = "--fault"


@dataclass(frozen=True)
class Fault:
    """One fault: ``action`` of the node ``role`` of ``agent`` at launch time ``t`` (s)."""

    action: str
    agent: str
    role: str
    t: float

    @property
    def node(self) -> str:
        """The node's name, ``AGENT.ROLE``."""
        return f"{self.agent}.{self.role}"


def _parse(spec: str) -> Fault:
    m = _SPEC.match(spec.strip())
    if m is None:
        raise SpecError(f"{spec!r}: expected ACTION:AGENT.ROLE@T, e.g. kill:arm.controller@20",
                        _KEY)
    action, role = m["action"], m["role"]
    if action not in ACTIONS:
        raise SpecError(f"{spec!r}: unknown action {action!r}, expected one of "
                        f"{', '.join(ACTIONS)}", _KEY)
    if role not in _ROLES:
        raise SpecError(f"{spec!r}: unknown role {role!r}, expected controller or plant", _KEY)
    try:
        t = float(m["t"])
    except ValueError:
        raise SpecError(f"{spec!r}: the time {m['t']!r} is not a number (s)", _KEY) from None
    if not math.isfinite(t) or t <= 0.0:
        raise SpecError(f"{spec!r}: the time must be a positive number of seconds", _KEY)
    return Fault(action, m["agent"], role, t)


def parse_faults(specs: list[str] | tuple[str, ...], agents: list[str], t_final: float, *,
                 transport: str, clock: str) -> list[Fault]:
    """Check the ``--fault`` options of a launch and return them in time order.

    Raises
    ------
    SpecError
        Naming ``--fault``: a malformed option, an unknown agent, a time not before the
        horizon, a restart of a node not killed before it or of a plant, a node killed
        twice without a restart between, or faults on a launch that is not
        ``--transport dds --clock wall``.
    """
    faults = [_parse(s) for s in specs]
    if not faults:
        return []
    if transport != "dds" or clock != "wall":
        raise SpecError("faults kill and restart node processes in real time: they need "
                        f"--transport dds --clock wall (got {transport}, {clock})", _KEY)
    for f in faults:
        if f.agent not in agents:
            raise SpecError(f"{f.node}: no agent {f.agent!r} in the scenario (agents: "
                            f"{', '.join(agents)})", _KEY)
        if f.t >= t_final:
            raise SpecError(f"{f.action}:{f.node}@{f.t:g}: the time must be before the "
                            f"horizon, {t_final:g} s", _KEY)
        if f.action == "restart" and f.role == "plant":
            raise SpecError(f"restart:{f.node}: only a controller is restarted (a plant "
                            "stands for the robot itself)", _KEY)
    faults.sort(key=lambda f: f.t)
    down: dict[str, float] = {}
    for f in faults:
        if f.action == "kill":
            if f.node in down:
                raise SpecError(f"kill:{f.node}@{f.t:g}: already killed at {down[f.node]:g} s "
                                "and not restarted", _KEY)
            down[f.node] = f.t
        else:
            if f.node not in down or down[f.node] >= f.t:
                raise SpecError(f"restart:{f.node}@{f.t:g}: the node is not killed before "
                                f"{f.t:g} s", _KEY)
            del down[f.node]
    return faults
