"""Figures of a team run: the synchronization graph, per-edge errors, the network's effect.

Like :mod:`.figures`, every function takes a
:class:`~syncpath.sim.result.SimulationResult` (with its ``system``) and returns a
:class:`matplotlib.figure.Figure` built without pyplot, or None when the result has
nothing to draw (no graph, no edges, no network columns).

The artists the figures are made of carry a ``gid`` so that they can be found again
(tests, or a user restyling a figure): ``node:NAME`` (a :class:`~matplotlib.patches.Circle`
per agent), ``edge:FROM-TO`` (a :class:`~matplotlib.patches.FancyArrowPatch` per graph edge;
a line per edge in the error panels), ``age:NAME`` and ``fallback:NAME`` per agent.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyArrowPatch

from .figures import (
    DPI,
    FIGSIZE,
    PALETTE,
    _legend_outside,
    _mark_stop,
    _time_axis,
    _title,
    agent_colors,
    log_abs,
)

__all__ = [
    "edge_colors",
    "edge_errors_figure",
    "graph_figure",
    "graph_layout",
    "intervals",
    "network_figure",
]

#: Radius of a node in the graph figure (layout units).
NODE_RADIUS = 0.32
#: Distance between the layers of a tree and between neighbours on a circle (layout units).
SPACING = 1.8


def _graph(result: Any) -> Any:
    return getattr(result.system, "graph", None)


def _models(result: Any) -> dict[str, str]:
    out = {a.name: str(getattr(a, "model", "")) for a in result.system.agents}
    for name, a in (result.summary.get("agents") or {}).items():
        if isinstance(a, dict) and a.get("model"):
            out[name] = str(a["model"])
    return out


def _tree_parents(spec: Any) -> dict[str, tuple[str, Any]]:
    """``child -> (parent, edge)`` of a leader tree (breadth-first from the root)."""
    from ..sync.topology import spanning_order

    out = {}
    for a, e in spanning_order(spec.leader, spec.edges)[1:]:
        out[a] = (e.frm if e.to == a else e.to, e)
    return out


def edge_colors(result: Any, graph: Any) -> dict[str, str]:
    """The colour of every edge of the graph, the same in every figure of a run.

    In a leader tree an edge takes the colour of the child that enforces it (its agent's
    colour, :func:`~.figures.agent_colors`); in a leaderless graph edge k takes the
    colour after the agents' (``PALETTE[(n_agents + k) % 10]``), so that, up to ten lines,
    no edge is drawn in an agent's colour.

    Parameters
    ----------
    result : SimulationResult
    graph : the run's synchronization graph

    Returns
    -------
    dict of str to str
        ``edge name -> colour``.
    """
    spec = graph.spec
    agents = agent_colors(result)
    if spec.topology == "leader" and spec.leader is not None:
        child = {e.name: c for c, (_, e) in _tree_parents(spec).items()}
        return {e.name: agents.get(child.get(e.name, ""), PALETTE[(len(agents) + k) % 10])
                for k, e in enumerate(spec.edges)}
    return {e.name: PALETTE[(len(agents) + k) % 10] for k, e in enumerate(spec.edges)}


def graph_layout(spec: Any, names: list[str]) -> dict[str, tuple[float, float]]:
    """Deterministic node positions of a graph (layout units, :data:`SPACING` apart).

    A leader tree is drawn in layers from left to right, the root on the left and each
    child one layer right of its parent; leaves take consecutive rows (top down) in
    breadth-first order and a parent sits level with the middle of its children. A
    leaderless graph is drawn on a circle, the first member on top, the others clockwise
    in the scenario's order.

    Parameters
    ----------
    spec : GraphSpec
    names : list of str
        The graph's members in the scenario's order.

    Returns
    -------
    dict of str to (x, y)
    """
    if spec.topology == "leader" and spec.leader is not None:
        parents = _tree_parents(spec)
        children: dict[str, list[str]] = {n: [] for n in names}
        for child, (parent, _) in parents.items():  # breadth-first order
            children[parent].append(child)
        pos: dict[str, tuple[float, float]] = {}
        column = [0.0]

        def place(node: str, depth: int) -> float:
            if children[node]:
                xs = [place(c, depth + 1) for c in children[node]]
                x = 0.5 * (xs[0] + xs[-1])
            else:
                x = column[0]
                column[0] -= SPACING
            pos[node] = (1.9 * SPACING * depth, x)
            return x

        place(spec.leader, 0)
        return pos
    n = len(names)
    if n == 1:
        return {names[0]: (0.0, 0.0)}
    radius = max(SPACING, SPACING * n / (2.0 * math.pi))
    return {a: (radius * math.sin(2.0 * math.pi * k / n), radius * math.cos(2.0 * math.pi * k / n))
            for k, a in enumerate(names)}


def _edge_text(spec: Any, e: Any) -> str:
    """What an edge enforces, in two short lines."""
    if spec.kind == "velocity":
        return f"eta_dot consensus\nK = ({e.gains[0]:g}, {e.gains[1]:g})"
    if spec.topology == "leaderless":
        gains = f"({e.error_gains[0]:g}, {e.error_gains[1]:g})"
        return f"phase difference -> {e.offset:g} cycles\ngains {gains}"
    law = e.controller
    if law == "finite-time":
        law = f"finite-time, alpha = {e.alpha:g}"
    else:
        law = f"linear, K = ({e.error_gains[0]:g}, {e.error_gains[1]:g})"
    return f"eta_{e.to} = f(eta_{e.frm})\nf(s) = {e.constraint}\n{law}"


def graph_figure(result: Any) -> Figure | None:
    """The synchronization graph: agents as nodes, edges with their constraint and law.

    Nodes are filled with the agent's colour (the colour of its lines in every other
    figure) and labelled, under the node, with the agent's name and model. In a leader
    tree the arrows go from parent to child (the child enforces the edge) and the root is
    drawn with a double ring; leaderless graphs are drawn undirected. The figure's height
    follows the layout's proportions (no empty bands). Returns None without a graph.
    """
    graph = _graph(result)
    if graph is None or not getattr(graph, "edge_names", None):
        return None
    spec = graph.spec
    names = list(graph.names)
    pos = graph_layout(spec, names)
    models = _models(result)
    leader = spec.topology == "leader" and spec.leader is not None
    parents = _tree_parents(spec) if leader else {}
    xs = np.array([p[0] for p in pos.values()])
    ys = np.array([p[1] for p in pos.values()])
    pad = 1.2
    lims = (xs.min() - pad, xs.max() + pad), (ys.min() - pad - 0.3, ys.max() + pad)
    aspect = (lims[1][1] - lims[1][0]) / (lims[0][1] - lims[0][0])
    height = float(np.clip(0.9 * FIGSIZE[0] * aspect + 0.9, 3.2, 7.0))
    fig = Figure(figsize=(FIGSIZE[0], height), dpi=DPI)
    ax = fig.add_subplot()
    ax.set_aspect("equal")
    ax.axis("off")
    r = NODE_RADIUS
    colors = agent_colors(result)
    for e in spec.edges:
        a, b = e.frm, e.to
        directed = False
        if leader:
            # arrow from parent to child, whichever side of the edge the child is on
            for child, (parent, pe) in parents.items():
                if pe is e:
                    a, b, directed = parent, child, True
        (x0, y0), (x1, y1) = pos[a], pos[b]
        arrow = FancyArrowPatch((x0, y0), (x1, y1), arrowstyle="-|>" if directed else "-",
                                mutation_scale=16, lw=1.5, color="0.25",
                                shrinkA=0, shrinkB=0, zorder=1, gid=f"edge:{e.name}")
        # shrink by the node radius in data units (shrinkA/B are in points)
        d = math.hypot(x1 - x0, y1 - y0) or 1.0
        ux, uy = (x1 - x0) / d, (y1 - y0) / d
        arrow.set_positions((x0 + r * ux, y0 + r * uy), (x1 - r * ux, y1 - r * uy))
        ax.add_patch(arrow)
        mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        if not leader:  # on a circle: push the label outward, off the other edges
            cx = float(np.mean([p[0] for p in pos.values()]))
            cy = float(np.mean([p[1] for p in pos.values()]))
            mx, my = cx + 1.25 * (mx - cx), cy + 1.25 * (my - cy)
        ax.text(mx, my, f"{e.name}\n{_edge_text(spec, e)}", ha="center", va="center",
                fontsize=7.5, zorder=3,
                bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": "0.7", "alpha": 0.9})
    for k, a in enumerate(names):
        x, y = pos[a]
        color = colors.get(a, PALETTE[k % 10])
        ax.add_patch(Circle((x, y), r, fc=color, ec="k", lw=1.2, alpha=0.85, zorder=2,
                            gid=f"node:{a}"))
        ring = 1.0
        if leader and a == spec.leader:
            ring = 1.25
            ax.add_patch(Circle((x, y), r * ring, fill=False, ec="k", lw=1.2, zorder=2,
                                gid="root"))
        # under the node, not in it: a name and a model do not fit in a node
        ax.text(x, y - r * ring - 0.06, f"{a}\n({models.get(a, '')})", ha="center", va="top",
                fontsize="small", zorder=4,
                bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.8})
    ax.set_xlim(*lims[0])
    ax.set_ylim(*lims[1])
    if leader:
        what = (f"leader tree ({spec.kind}), arrows parent -> child\n"
                f"root {spec.leader} (double ring) paces at {spec.pacer_speed:g} m/s")
    else:
        what = f"leaderless {spec.kind} graph"
        if spec.kind == "position" and spec.phase_rate is not None:
            what += f", phase rate {spec.phase_rate:g} cycles/s"
    rate = f"; laws sampled at {spec.rate:g} Hz" if spec.rate else "; continuous laws"
    ax.set_title(_title(result, what + rate), fontsize="medium")
    fig.tight_layout()
    return fig


def _e1_unit(spec: Any) -> str:
    if spec.kind == "velocity":
        return "m/s"
    return "cycles" if spec.topology == "leaderless" else "m"


def _draw_edge_errors(ax: Any, result: Any, graph: Any) -> list[str]:
    """|e1| per edge on a log axis (:func:`~.figures.log_abs`: exact zeros on a marked
    floor), in the edges' colours (:func:`edge_colors`); returns the edges that are
    identically 0 (named on the panel)."""
    spec = graph.spec
    colors = edge_colors(result, graph)
    series = []
    for e in spec.edges:
        label = f"|e1| {e.name}"
        if spec.kind == "position" and spec.topology == "leader":
            label += f" ({e.controller})"
        series.append((e.name, result[f"sync.{e.name}.e1"],
                       {"lw": 1.1, "color": colors[e.name], "label": label,
                        "gid": f"edge:{e.name}"}))
    zero = log_abs(ax, result.t, series)
    if ax.get_lines():
        _legend_outside(ax, ncol=1 if len(spec.edges) < 8 else 2)
    if zero:
        ax.text(0.99, 0.98, "identically 0: " + ", ".join(zero), transform=ax.transAxes,
                ha="right", va="top", fontsize="small")
    what = {"velocity": "speed difference", "position": "position error"}[spec.kind]
    if spec.kind == "position" and spec.topology == "leaderless":
        what = "phase difference"
    ax.set_ylabel(f"|e1|, {what}\n({_e1_unit(spec)})")
    ax.grid(True, which="major", alpha=0.3)
    return zero


def edge_errors_figure(result: Any) -> Figure | None:
    """|e1| of every edge of the graph against time, log scale (one line per edge).

    Returns None without a graph or without edge columns.
    """
    graph = _graph(result)
    if graph is None or not graph.edge_names or \
            f"sync.{graph.edge_names[0]}.e1" not in result.signals:
        return None
    fig = Figure(figsize=FIGSIZE, dpi=DPI)
    ax = fig.add_subplot()
    _draw_edge_errors(ax, result, graph)
    _time_axis(ax, result)
    ax.set_title(_title(result, "per-edge synchronization errors |e1| (log scale)"))
    _mark_stop(fig, result, [ax])
    fig.tight_layout()
    return fig


def intervals(t: np.ndarray, flag: np.ndarray) -> list[tuple[float, float]]:
    """Maximal intervals ``[t_start, t_end)`` (s) where ``flag > 0``.

    A run of flagged samples ``t[i] .. t[j]`` gives ``[t[i], t[j + 1])`` (to the end of the
    last flagged sample's interval; the last sample of the run ends at ``t[-1]``).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Output instants (s), increasing.
    flag : ndarray, shape (n,)

    Returns
    -------
    list of (float, float)
    """
    t = np.asarray(t, dtype=float)
    on = np.asarray(flag, dtype=float) > 0
    if not on.any():
        return []
    edges = np.diff(np.concatenate([[0], on.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)  # index one past the run
    return [(float(t[i]), float(t[min(j, t.size - 1)])) for i, j in zip(starts, ends, strict=True)]


def network_figure(result: Any) -> Figure | None:
    """Per-edge errors, message age per agent and fallback intervals, on one time axis.

    Top: |e1| per edge (log). Middle: ``NAME.msg_age`` per agent (s), the age of the
    newest message it uses (the worst over its neighbours). Bottom: one row per agent,
    shaded where ``NAME.fallback`` is 1 (its neighbours are stale and it regulates its own
    speed); the union of the fallback intervals is shaded lightly in the panels above.
    Returns None when the run had no simulated network.
    """
    graph = _graph(result)
    names = [a.name for a in result.system.agents if f"{a.name}.msg_age" in result.signals]
    if graph is None or not names:
        return None
    t = result.t
    fig = Figure(figsize=(FIGSIZE[0], FIGSIZE[1] * 1.6), dpi=DPI)
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True,
                                 gridspec_kw={"height_ratios": [3, 2, 0.5 + 0.35 * len(names)]})
    _draw_edge_errors(ax1, result, graph)
    colors = agent_colors(result)
    union = np.zeros(t.size, dtype=bool)
    for row, n in enumerate(names):
        color = colors.get(n, PALETTE[row % 10])
        ax2.plot(t, result[f"{n}.msg_age"], lw=1.0, color=color, label=n, gid=f"age:{n}")
        flag = np.asarray(result.signals.get(f"{n}.fallback", np.zeros(t.size)), dtype=float)
        union |= flag > 0
        spans = [(a, b - a) for a, b in intervals(t, flag)]
        ax3.broken_barh(spans, (row - 0.4, 0.8), facecolors=color, gid=f"fallback:{n}")
    for a, b in intervals(t, union):
        for ax in (ax1, ax2):
            ax.axvspan(a, b, color="0.5", alpha=0.15, lw=0)
    net = getattr(result.system, "network", None)
    timeout = getattr(net, "timeout", None)
    if isinstance(timeout, int | float) and math.isfinite(timeout):
        ax2.axhline(timeout, color="k", ls=":", lw=0.8, label=f"timeout {timeout:g} s")
    ax2.set_ylabel("message age (s)")
    ax2.grid(True, alpha=0.3)
    _legend_outside(ax2)
    total = {n: (result.summary.get("agents", {}).get(n, {}) or {}).get("fallback_time")
             for n in names}
    ticks = [f"{n}\n({total[n]:.3g} s)" if isinstance(total[n], int | float) else n
             for n in names]
    ax3.set_yticks(range(len(names)), labels=ticks, fontsize="small")
    ax3.set_ylim(-0.6, len(names) - 0.4)
    ax3.invert_yaxis()
    ax3.set_ylabel("fallback\n(total time)")
    _time_axis(ax3, result)
    ax3.grid(True, axis="x", alpha=0.3)
    if all(v == 0 for v in total.values()):
        ax3.text(0.5, 0.5, "no fallback", transform=ax3.transAxes, ha="center", va="center",
                 fontsize="small")
    ax1.set_title(_title(result, "per-edge errors, message age and fallback (shaded)"))
    _mark_stop(fig, result, [ax1, ax2, ax3])
    fig.tight_layout()
    return fig
