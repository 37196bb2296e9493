"""Figures of a run: paths, transversal and tangential states, synchronization, charts.

Every function takes a :class:`~syncpath.sim.simulator.SimulationResult` (with its
``system``) and returns a :class:`matplotlib.figure.Figure` built without pyplot, so no
GUI backend is needed and nothing is shown; :func:`write_figures` saves them as PNG files
(rendered by the Agg canvas).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

__all__ = [
    "FIGSIZE",
    "agent_colors",
    "chart_figure",
    "inputs_figure",
    "log_abs",
    "output_trajectory",
    "path_figure",
    "stopped_early",
    "sync_figure",
    "tangential_figure",
    "team_figures",
    "transversal_figure",
    "write_figures",
]

#: Default figure size (in) and resolution (dpi).
FIGSIZE = (8.0, 5.0)
DPI = 120
#: Samples used to draw an assigned curve.
CURVE_SAMPLES = 2000


def _agents(result: Any) -> list[Any]:
    return list(result.system.agents)


def _agent(result: Any, name: str) -> Any:
    for a in _agents(result):
        if a.name == name:
            return a
    raise KeyError(f"no agent {name!r} in this result")


def _is_unicycle(agent: Any) -> bool:
    return "x4" in agent.state_names and getattr(agent, "model", "unicycle") == "unicycle"


def _title(result: Any, what: str) -> str:
    name = getattr(result.system, "name", "") or ""
    return f"{name}: {what}" if name else what


#: Tab10 colours; agent k of the scenario (in its order) is drawn in ``PALETTE[k % 10]``.
PALETTE = tuple(f"C{k}" for k in range(10))
#: Line styles of an agent's transversal channels 1, 2, ... (the colour is the agent's).
CHANNEL_STYLES = ("-", "--", ":", "-.")
#: Colour of the markers and lines that say a run stopped before its horizon.
STOP_COLOR = "C3"


def agent_colors(result: Any) -> dict[str, str]:
    """The colour of every agent, the same in every figure of a run.

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    dict of str to str
        ``name -> "C<k>"``, k the agent's index in the scenario (modulo 10).
    """
    return {a.name: PALETTE[k % len(PALETTE)] for k, a in enumerate(_agents(result))}


def _legend_outside(ax: Any, handles: list[Any] | None = None, **kw: Any) -> Any:
    """A legend to the right of ``ax``, outside the data area (it can cover nothing)."""
    kw = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0,
          "fontsize": "small", **kw}
    if handles is not None:
        return ax.legend(handles, [h.get_label() for h in handles], **kw)
    return ax.legend(**kw)


def log_abs(ax: Any, t: np.ndarray, series: list[tuple[str, Any, dict[str, Any]]]) -> list[str]:
    """Plot ``|y|`` of every series on a log axis, exact zeros shown, not dropped.

    A log axis cannot show 0: samples that are exactly 0 are marked (``|`` markers in the
    series' colour, ``gid`` ``"zeros:NAME"``) on a floor one decade below the smallest
    nonzero magnitude of all the series, and the floor is drawn as a dotted line labelled
    as such (``gid`` ``"zero-floor"``); the line of the series itself is broken there. A
    series that is identically 0 is not drawn; its name is returned (the caller says so
    on the figure). Non-finite samples stay gaps.

    Parameters
    ----------
    ax : Axes
    t : ndarray, shape (n,)
        Time (s).
    series : list of (name, y, line keywords)

    Returns
    -------
    list of str
        The names of the series that are identically 0 (all of them when nothing is drawn;
        the axis is then left linear).
    """
    mags = [(name, np.abs(np.asarray(y, dtype=float)), kw) for name, y, kw in series]
    nonzero = [m[np.isfinite(m) & (m > 0)] for _, m, _ in mags]
    if not any(v.size for v in nonzero):
        return [name for name, _, _ in mags]
    smallest = min(float(v.min()) for v in nonzero if v.size)
    floor = 10.0 ** (np.floor(np.log10(smallest)) - 1.0)
    zero_names: list[str] = []
    any_zero = False
    for (name, m, kw), nz in zip(mags, nonzero, strict=True):
        if not nz.size:
            zero_names.append(name)
            continue
        exact = m == 0
        (line,) = ax.plot(t, np.where(exact, np.nan, m), **kw)
        if exact.any():
            any_zero = True
            ax.plot(np.asarray(t, dtype=float)[exact], np.full(int(exact.sum()), floor),
                    ls="none", marker="|", ms=6, mew=0.8, color=line.get_color(),
                    gid=f"zeros:{name}", label="_zeros")
    ax.set_yscale("log")
    if any_zero:
        ax.axhline(floor, color="0.35", ls=":", lw=0.9, gid="zero-floor",
                   label=f"exactly 0 (drawn at {floor:.0e})")
        ax.set_ylim(bottom=floor / 2.0)
    return zero_names


def _time_axis(ax: Any, result: Any) -> None:
    """x label ``t (s)`` and limits from the first to the last output instant."""
    t = np.asarray(result.t, dtype=float)
    ax.set_xlabel("t (s)")
    if t.size > 1 and t[-1] > t[0]:
        ax.set_xlim(float(t[0]), float(t[-1]))


def stopped_early(result: Any) -> str:
    """Why the run stopped before its horizon, or ``""`` when it reached it.

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    str
    """
    if getattr(result, "ok", True):
        return ""
    return str(getattr(result, "message", "") or "the run stopped before its horizon")


def _mark_stop(fig: Figure, result: Any, time_axes: list[Any] = ()) -> None:
    """On a run that stopped early: a banner saying so, and the stop instant marked."""
    why = stopped_early(result)
    if not why:
        return
    t = np.asarray(result.t, dtype=float)
    if t.size:
        for ax in time_axes:
            ax.axvline(float(t[-1]), color=STOP_COLOR, ls="--", lw=1.2, gid="stop")
            if t.size > 1 and t[-1] > t[0]:  # the stop line off the frame, not on it
                ax.set_xlim(float(t[0]), float(t[-1] + 0.03 * (t[-1] - t[0])))
    import textwrap

    fig.suptitle("\n".join(textwrap.wrap("RUN STOPPED EARLY: " + why, 95)),
                 color=STOP_COLOR, fontsize="small", fontweight="bold")


def output_trajectory(result: Any, agent: Any) -> np.ndarray:
    """The agent's output over time, shape (n, p) (m): unicycle position, arm end effector."""
    if _is_unicycle(agent):
        return np.column_stack([result[f"{agent.name}.x1"], result[f"{agent.name}.x2"]])
    n = len(agent.plant.state_names) // 2
    q = np.column_stack([result[f"{agent.name}.q{i}"] for i in range(1, n + 1)])
    return np.asarray(agent.plant.forward_kinematics(q), dtype=float)


def _curve_points(agent: Any) -> np.ndarray:
    c = agent.curve
    lam = np.linspace(0.0, c.period, CURVE_SAMPLES + 1)
    return np.asarray(c(lam), dtype=float)


def path_figure(result: Any, name: str) -> Figure:
    """The assigned curve (dashed) and the agent's output trajectory, start and end marked.

    Planar (equal aspect) for a unicycle, 3D (true proportions) for an arm, with the
    shoulder marked. The trajectory is drawn in the agent's colour (:func:`agent_colors`),
    wide, and the curve over it thin, black and dashed, so both stay visible where they
    coincide. On a run that stopped early the last point is marked as the stop.
    """
    agent = _agent(result, name)
    color = agent_colors(result)[name]
    C = _curve_points(agent)
    Y = output_trajectory(result, agent)
    stop = stopped_early(result)
    t_end = float(result.t[-1]) if len(result.t) else 0.0
    end_label = f"stopped at t = {t_end:g} s" if stop else f"end (t = {t_end:g} s)"
    end_style = {"marker": "X", "color": STOP_COLOR} if stop else {"marker": "s", "color": "C2"}
    fig = Figure(figsize=FIGSIZE, dpi=DPI)
    if C.shape[1] == 2:
        ax = fig.add_subplot()
        ax.plot(Y[:, 0], Y[:, 1], color=color, lw=2.4, alpha=0.8, label="trajectory",
                gid="trajectory")
        ax.plot(C[:, 0], C[:, 1], color="k", ls="--", lw=0.9, label="assigned curve",
                gid="curve", zorder=3)
        ax.plot(*Y[0], "o", color="k", mfc="w", ms=7, label="start (t = 0 s)", zorder=4)
        ax.plot(*Y[-1], ls="none", ms=7, label=end_label, zorder=4, **end_style)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x1 (m)")
        ax.set_ylabel("x2 (m)")
        ax.grid(True, alpha=0.3)
        what = "position"
    else:
        from matplotlib.ticker import MaxNLocator
        from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the projection)

        ax = fig.add_subplot(projection="3d")
        ax.plot(Y[:, 0], Y[:, 1], Y[:, 2], color=color, lw=2.4, alpha=0.8, label="end effector",
                gid="trajectory")
        ax.plot(C[:, 0], C[:, 1], C[:, 2], color="k", ls="--", lw=0.9, label="assigned curve",
                gid="curve")
        ax.scatter(*Y[0], color="w", edgecolors="k", s=45, label="start (t = 0 s)",
                   depthshade=False)
        ax.scatter(*Y[-1], color=end_style["color"], marker=end_style["marker"], s=45,
                   label=end_label, depthshade=False)
        shoulder = getattr(agent.plant, "shoulder", None)
        pts = np.vstack([C, Y])
        if shoulder is not None:
            ax.scatter(*shoulder, color="k", marker="^", s=40, label="shoulder",
                       depthshade=False)
            pts = np.vstack([pts, shoulder])
        span = np.ptp(pts, axis=0)
        ax.set_box_aspect(np.maximum(span, 0.15 * max(float(span.max()), 1e-9)))
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(MaxNLocator(nbins=4))
        ax.tick_params(labelsize="small")
        ax.set_xlabel("y1 (m)", labelpad=6)
        ax.set_ylabel("y2 (m)", labelpad=6)
        ax.set_zlabel("y3 (m)", labelpad=6)
        what = "end effector"
    model = getattr(agent, "model", "")
    ax.set_title(_title(result, f"{name} ({model}): {what} and assigned curve "
                                f"(L = {agent.length:.4f} m)"), fontsize="medium")
    _legend_outside(ax)
    _mark_stop(fig, result)
    if C.shape[1] == 2:
        fig.tight_layout()
    else:  # tight_layout does not see 3D axis labels: leave room for them and the legend
        fig.subplots_adjust(left=0.02, right=0.76, bottom=0.08,
                            top=0.86 if stopped_early(result) else 0.92)
    return fig


def transversal_figure(result: Any) -> Figure:
    """|xi_k| of every agent and channel against time, log scale.

    One colour per agent (:func:`agent_colors`), one line style per channel. Exact zeros
    are drawn on a marked floor (:func:`log_abs`); identically zero channels are named.
    """
    fig = Figure(figsize=FIGSIZE, dpi=DPI)
    ax = fig.add_subplot()
    t = result.t
    colors = agent_colors(result)
    series = []
    for a in _agents(result):
        for k in range(1, a.n_channels + 1):
            key = f"{a.name}.xi{k}"
            style = CHANNEL_STYLES[(k - 1) % len(CHANNEL_STYLES)]
            series.append((key, result[key], {"color": colors[a.name], "ls": style, "lw": 1.2,
                                              "label": f"|{key}|", "gid": f"xi:{key}"}))
    zero = log_abs(ax, t, series)
    if zero:
        ax.text(0.99, 0.98, "identically 0: " + ", ".join(zero), transform=ax.transAxes,
                ha="right", va="top", fontsize="small")
    _time_axis(ax, result)
    implicit = any(isinstance(getattr(a.curve, "spec", None), dict) and a.curve.spec.get("implicit")
                   for a in _agents(result))
    ax.set_ylabel("|xi_k| (implicit-function units)" if implicit else "|xi_k| (m)")
    ax.set_title(_title(result, "transversal errors |xi_k| (log scale)"))
    ax.grid(True, which="major", alpha=0.3)
    if ax.get_lines():
        _legend_outside(ax)
    _mark_stop(fig, result, [ax])
    fig.tight_layout()
    return fig


def _break_wraps(y: np.ndarray, period: float) -> np.ndarray:
    """A copy of y with NaN inserted where it wraps (jumps by more than period / 2)."""
    y = np.asarray(y, dtype=float).copy()
    jumps = np.flatnonzero(np.abs(np.diff(y)) > 0.5 * period)
    y[jumps + 1] = np.nan
    return y


def tangential_figure(result: Any) -> Figure:
    """eta (arc-length position, wrapped into [0, L)) and eta_dot against time."""
    fig = Figure(figsize=(FIGSIZE[0], FIGSIZE[1] * 1.3), dpi=DPI)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    t = result.t
    colors = agent_colors(result)
    for a in _agents(result):
        ax1.plot(t, _break_wraps(result[f"{a.name}.eta"], a.length), lw=1.2,
                 color=colors[a.name], label=f"{a.name} (L = {a.length:.4f} m)")
        ax2.plot(t, result[f"{a.name}.eta_dot"], lw=1.2, color=colors[a.name], label=a.name)
    ax1.set_ylabel("eta, arc length (m)")
    ax1.set_title(_title(result, "tangential states: position eta and speed eta_dot"))
    ax2.set_ylabel("eta_dot (m/s)")
    _time_axis(ax2, result)
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        _legend_outside(ax)
    _mark_stop(fig, result, [ax1, ax2])
    fig.tight_layout()
    return fig


def _edge_color(result: Any) -> str:
    """The colour of a one-edge run's error: the edge's colour in the team figures."""
    graph = getattr(result.system, "graph", None)
    if graph is not None and len(getattr(graph, "edge_names", ()) or ()) == 1:
        from .team import edge_colors

        return next(iter(edge_colors(result, graph).values()))
    return "C4"


def sync_figure(result: Any) -> Figure | None:
    """The synchronization error against time, and its magnitude on a log scale.

    Returns None when no synchronization law couples two agents. Exact zeros of the
    magnitude are drawn on a marked floor (:func:`log_abs`).
    """
    if "sync.error" not in result.signals:
        return None
    kind = result.system.sync_kind
    t = result.t
    e = np.asarray(result["sync.error"], dtype=float)
    if kind == "velocity":
        label, unit = "e_v = eta_dot_1 - eta_dot_2", "m/s"
    else:
        label, unit = "e1 = eta_2 - f(eta_1), wrapped", "m"
    color = _edge_color(result)
    fig = Figure(figsize=(FIGSIZE[0], FIGSIZE[1] * 1.3), dpi=DPI)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.plot(t, e, color=color, lw=1.2, label=label)
    ax1.axhline(0.0, color="0.5", lw=0.8)
    ax1.set_ylabel(f"error ({unit})")
    ax1.set_title(_title(result, f"{kind} synchronization error"))
    short = label.split(" =")[0]
    if log_abs(ax2, t, [(short, e, {"color": color, "lw": 1.2, "label": f"|{short}|"})]):
        ax2.text(0.5, 0.5, "identically 0", transform=ax2.transAxes, ha="center")
    ax2.set_ylabel(f"|error| ({unit})")
    _time_axis(ax2, result)
    for ax in (ax1, ax2):
        ax.grid(True, which="major", alpha=0.3)
        if ax.get_lines():
            _legend_outside(ax)
    _mark_stop(fig, result, [ax1, ax2])
    fig.tight_layout()
    return fig


def chart_figure(result: Any, name: str) -> Figure:
    """A unicycle's active chart (0 regular, 1 singular) as a step signal, with its speed.

    The speed ``x4`` is drawn in the agent's colour on the right axis with the band
    ``|x4| <= delta``; the intervals spent in the singular chart are listed.
    """
    from .team import intervals

    agent = _agent(result, name)
    t = result.t
    color = agent_colors(result)[name]
    chart_color = "k" if color != "C7" else "C3"
    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    chart = np.asarray(result[f"{name}.chart"], dtype=float)
    ax.plot(t, chart, drawstyle="steps-post", color=chart_color, lw=1.5,
            label="chart (left axis)", gid="chart")
    ax.set_ylim(-0.1, 1.1)
    ax.set_yticks([0, 1], labels=["regular", "singular"])
    _time_axis(ax, result)
    ax.set_ylabel("active chart")
    ax2 = ax.twinx()
    ax2.plot(t, result[f"{name}.x4"], color=color, lw=1.2, label="speed x4 (right axis)",
             gid="x4")
    band = float(getattr(agent.singular, "band", np.nan))
    if np.isfinite(band):
        for k, s in enumerate((-band, band)):
            ax2.axhline(s, color=color, ls=":", lw=0.9,
                        label=f"band |x4| <= {band:g} m/s" if k == 0 else None)
    ax2.set_ylabel("speed x4 (m/s)", color=color)
    ax2.tick_params(axis="y", colors=color)
    spans = intervals(np.asarray(t, dtype=float), chart)
    if spans:
        text = ", ".join(f"[{a:.3g}, {b:.3g})" for a, b in spans[:4])
        more = f" and {len(spans) - 4} more" if len(spans) > 4 else ""
        ax.text(0.99, 0.6, f"singular chart: t in {text}{more} s", transform=ax.transAxes,
                fontsize="small", va="center", ha="right", zorder=5,
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.7", "alpha": 0.9})
    handles = ax.get_lines()[:1] + [ln for ln in ax2.get_lines() if ln.get_label()[:1] != "_"]
    fig.legend(handles, [h.get_label() for h in handles], loc="outside lower center", ncol=3,
               fontsize="small")
    ax.set_title(_title(result, f"{name}: chart switching"))
    ax.grid(True, alpha=0.3)
    _mark_stop(fig, result, [ax])
    return fig


#: Units of the inputs of a unicycle; every other input is a joint's generalized force: a
#: torque (N m), or a force (N) for a prismatic joint.
INPUT_UNITS = {"u1": "m/s$^2$", "u2": "rad/s"}


def _input_panels(agent: Any) -> list[tuple[str, list[str]]]:
    """``(unit, input names)`` per panel of an agent: one panel per unit."""
    out: dict[str, list[str]] = {}
    kinds = getattr(getattr(agent, "plant", None), "joint_kinds", None) or ()
    for i, n in enumerate(agent.input_names):
        if _is_unicycle(agent) and n in INPUT_UNITS:
            unit = INPUT_UNITS[n]
        else:
            unit = "N" if i < len(kinds) and kinds[i] == "prismatic" else "N m"
        out.setdefault(unit, []).append(n)
    return list(out.items())


def inputs_figure(result: Any) -> Figure:
    """Every agent's inputs against time: one panel per agent and unit (SI, on the axis)."""
    agents = _agents(result)
    panels = [(a, unit, names) for a in agents for unit, names in _input_panels(a)]
    fig = Figure(figsize=(FIGSIZE[0], max(FIGSIZE[1], 1.9 * len(panels) + 0.8)), dpi=DPI)
    axes = np.atleast_1d(fig.subplots(len(panels), 1, sharex=True))
    for ax, (a, unit, names) in zip(axes, panels, strict=True):
        for k, n in enumerate(names):
            # a lone input in the agent's colour; several told apart by the colour cycle
            c = agent_colors(result)[a.name] if len(names) == 1 else f"C{k % 10}"
            ax.plot(result.t, result[f"{a.name}.{n}"], lw=1.0, color=c, label=n)
        what = "/".join(names) if len(names) <= 2 else "tau"
        ax.set_ylabel(f"{a.name}: {what}\n({unit})", fontsize="small")
        ax.grid(True, alpha=0.3)
        _legend_outside(ax, ncol=1 if len(names) <= 4 else 2)
    axes[0].set_title(_title(result, "control inputs"))
    _time_axis(axes[-1], result)
    fig.align_ylabels(axes)
    _mark_stop(fig, result, list(axes))
    fig.tight_layout()
    return fig


def _switched(result: Any, name: str) -> bool:
    chart = np.asarray(result.signals.get(f"{name}.chart", []), dtype=float)
    return chart.size > 1 and bool(np.any(np.diff(chart) != 0))


def team_figures(result: Any) -> list[tuple[str, Figure | None]]:
    """``(file name, figure)`` of the team figures of :mod:`.team` that a run gets.

    ``graph.png`` (:func:`~.team.graph_figure`) and ``edges.png``
    (:func:`~.team.edge_errors_figure`) when the synchronization graph has more than one
    edge (a one-edge scenario keeps exactly its ``sync.png``), and ``network.png``
    (:func:`~.team.network_figure`) whenever the run had a simulated network.
    """
    from .team import edge_errors_figure, graph_figure, network_figure

    graph = getattr(result.system, "graph", None)
    if graph is None:
        return []
    out: list[tuple[str, Figure | None]] = []
    if len(graph.edge_names) > 1:
        out.append(("graph.png", graph_figure(result)))
        out.append(("edges.png", edge_errors_figure(result)))
    out.append(("network.png", network_figure(result)))
    return out


def write_figures(result: Any, directory: str | os.PathLike[str], *, dpi: int = DPI) -> list[Path]:
    """Save every figure of a run as PNG into ``directory``.

    Files: ``path_<agent>.png`` per agent, ``transversal.png``, ``tangential.png``,
    ``inputs.png``, ``sync.png`` (with a synchronization law) and ``chart_<agent>.png`` for
    each unicycle whose chart switched; for a team (:func:`team_figures`) ``graph.png``
    and ``edges.png``, and ``network.png`` with a simulated network.

    Returns
    -------
    list of Path
    """
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    figs: list[tuple[str, Figure | None]] = []
    for a in _agents(result):
        figs.append((f"path_{a.name}.png", path_figure(result, a.name)))
    figs.append(("transversal.png", transversal_figure(result)))
    figs.append(("tangential.png", tangential_figure(result)))
    figs.append(("inputs.png", inputs_figure(result)))
    figs.append(("sync.png", sync_figure(result)))
    for a in _agents(result):
        if _is_unicycle(a) and _switched(result, a.name):
            figs.append((f"chart_{a.name}.png", chart_figure(result, a.name)))
    figs += team_figures(result)
    out = []
    for fname, fig in figs:
        if fig is None:
            continue
        path = d / fname
        fig.savefig(path, dpi=dpi)
        out.append(path)
    return out
