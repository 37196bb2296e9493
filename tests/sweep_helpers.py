"""Helpers of the sweep tests: the ellipse sweep they share, TOML output, free ports."""

from __future__ import annotations

import copy
import json
import math
import socket
from typing import Any

#: The random sweep of the tests: random starts in the tube of the thesis ellipse, 20 s each.
VARY = ["agents.vehicle.initial_state.0=0.46:0.74",   # x1 = 0.6 + offset (m)
        "agents.vehicle.initial_state.2=-3.1415927:3.1415927",  # heading (rad)
        "agents.vehicle.initial_state.3=0:0.3"]       # speed (m/s)
N_RUNS = 24
SEED = 7


def ellipse_data(t_final: float = 20.0) -> dict[str, Any]:
    """The base scenario of the ellipse-roa study with another horizon."""
    from syncpath.sweep.bundled import study

    data = copy.deepcopy(study("ellipse-roa")["scenario"])
    data["simulation"]["t_final"] = t_final
    return data


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, float):
        assert math.isfinite(v)
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def toml_text(data: dict[str, Any], prefix: str = "") -> str:
    """A scenario dict as TOML (tables of tables become [a.b] sections)."""
    lines, tables = [], []
    for k, v in data.items():
        if isinstance(v, dict) and (not prefix or prefix == "agents" or k in ("simulation",
                                                                               "sync")):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    out = "\n".join(lines) + "\n"
    for k, v in tables:
        name = f"{prefix}.{k}" if prefix else k
        if name == "agents":
            out += toml_text(v, "agents")
        else:
            out += f"\n[{name}]\n" + toml_text(v, name)
    return out


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on (at the time of asking)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])
