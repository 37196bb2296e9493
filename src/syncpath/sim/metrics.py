"""Run metrics: the content of summary.json (CONTRACT.md)."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["settling_time", "summarize"]

TAIL_FRACTION = 0.1
BAND = 0.02


def settling_time(t: np.ndarray, signal: np.ndarray, band: float = BAND) -> float | None:
    """Last time |signal| is above ``band`` times its initial magnitude.

    Returns None when the signal starts at 0 or never enters the band (is outside it at
    the end of the run).
    """
    s0 = abs(float(signal[0]))
    if s0 == 0.0 or not np.isfinite(s0):
        return None
    above = np.abs(signal) > band * s0
    if above[-1]:
        return None
    idx = np.flatnonzero(above)
    if idx.size == 0:
        return float(t[0])
    # the band is entered between samples idx[-1] and idx[-1] + 1: interpolate linearly
    i = int(idx[-1])
    a, b = abs(signal[i]), abs(signal[i + 1])
    thr = band * s0
    frac = (a - thr) / (a - b) if a != b else 0.0
    return float(t[i] + frac * (t[i + 1] - t[i]))


def _tail(t: np.ndarray) -> np.ndarray:
    return t >= t[-1] - TAIL_FRACTION * (t[-1] - t[0])


def summarize(
    system: Any, t: np.ndarray, signals: dict[str, np.ndarray], *, t_final: float, wall_time: float
) -> dict[str, Any]:
    """summary.json as a dict (see CONTRACT.md).

    Per edge ``FROM-TO``: ``error_final``, ``error_max_tail``, ``settling_time`` of its
    ``e1``; the top-level figures of ``sync`` are the worst over the edges (the final error
    of largest magnitude, with its sign; the largest tail error; the latest settling time,
    None if an edge never settles), so that a one-edge scenario keeps their meaning.
    """
    tail = _tail(t)
    agents: dict[str, Any] = {}
    for a in system.agents:
        n = a.name
        d = signals[f"{n}.dist"]
        entry: dict[str, Any] = {
            "model": getattr(a, "model", getattr(a.plant, "name", type(a.plant).__name__)),
            "curve_length": float(a.length),
            "dist_final": float(d[-1]),
            "dist_max_tail": float(np.max(d[tail])),
            "settling_time": settling_time(t, signals[f"{n}.xi1"]),
        }
        if f"{n}.chart" in signals:
            entry["chart_switches"] = int(np.count_nonzero(np.diff(signals[f"{n}.chart"])))
        agents[n] = entry
    out: dict[str, Any] = {
        "name": system.name,
        "t_final": float(t_final),
        "wall_time_s": float(wall_time),
        "agents": agents,
    }
    graph = getattr(system, "graph", None)
    if graph is None:
        out["sync"] = {"type": "none"}
        return out
    edges: dict[str, Any] = {}
    for name in graph.edge_names:
        e = signals[f"sync.{name}.e1"]
        edges[name] = {
            "error_final": float(e[-1]),
            "error_max_tail": float(np.max(np.abs(e[tail]))),
            "settling_time": settling_time(t, e),
            "_never_settles": bool(abs(float(e[0])) > 0.0 and settling_time(t, e) is None),
        }
    worst = max(edges.values(), key=lambda d: abs(d["error_final"]))
    settled = [d["settling_time"] for d in edges.values() if d["settling_time"] is not None]
    never = any(d["_never_settles"] for d in edges.values())
    for d in edges.values():
        del d["_never_settles"]
    out["sync"] = {
        "type": graph.spec.kind,
        "topology": graph.spec.topology,
        "edges": edges,
        "error_final": worst["error_final"],
        "error_max_tail": max(d["error_max_tail"] for d in edges.values()),
        # the worst over the edges: None if an edge never enters its band
        "settling_time": None if never or not settled else max(settled),
    }
    return out
