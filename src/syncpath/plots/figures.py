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
    "chart_figure",
    "inputs_figure",
    "output_trajectory",
    "path_figure",
    "sync_figure",
    "tangential_figure",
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
    """The assigned curve (dense) and the agent's output trajectory, start marked.

    Planar (equal aspect) for a unicycle, 3D for an arm (with the shoulder marked).
    """
    agent = _agent(result, name)
    C = _curve_points(agent)
    Y = output_trajectory(result, agent)
    fig = Figure(figsize=FIGSIZE, dpi=DPI)
    if C.shape[1] == 2:
        ax = fig.add_subplot()
        ax.plot(C[:, 0], C[:, 1], color="0.55", lw=2.5, label="assigned curve")
        ax.plot(Y[:, 0], Y[:, 1], color="C0", lw=1.2, label="trajectory")
        ax.plot(*Y[0], "o", color="C3", ms=7, label="start")
        ax.plot(*Y[-1], "s", color="C2", ms=6, label="end")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x1 (m)")
        ax.set_ylabel("x2 (m)")
        ax.grid(True, alpha=0.3)
    else:
        from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the projection)

        ax = fig.add_subplot(projection="3d")
        ax.plot(C[:, 0], C[:, 1], C[:, 2], color="0.55", lw=2.5, label="assigned curve")
        ax.plot(Y[:, 0], Y[:, 1], Y[:, 2], color="C0", lw=1.2, label="end effector")
        ax.scatter(*Y[0], color="C3", s=40, label="start", depthshade=False)
        ax.scatter(*Y[-1], color="C2", marker="s", s=30, label="end", depthshade=False)
        shoulder = getattr(agent.plant, "shoulder", None)
        pts = np.vstack([C, Y])
        if shoulder is not None:
            ax.scatter(*shoulder, color="k", marker="^", s=40, label="shoulder",
                       depthshade=False)
            pts = np.vstack([pts, shoulder])
        span = np.ptp(pts, axis=0)
        ax.set_box_aspect(np.maximum(span, 1e-3 * max(float(span.max()), 1e-9)))
        ax.set_xlabel("y1 (m)")
        ax.set_ylabel("y2 (m)")
        ax.set_zlabel("y3 (m)")
    model = getattr(agent, "model", "")
    ax.set_title(_title(result, f"{name} ({model}) on its curve (L = {agent.length:.4f} m)"))
    ax.legend(loc="best", fontsize="small")
    fig.tight_layout()
    return fig


def _log_positive(ax: Any, t: np.ndarray, y: np.ndarray, **kw: Any) -> bool:
    """Plot |y| on a log axis (zeros left out); False if y is identically 0."""
    a = np.abs(np.asarray(y, dtype=float))
    pos = a > 0
    if not pos.any():
        return False
    ax.plot(t, np.where(pos, a, np.nan), **kw)
    return True


def transversal_figure(result: Any) -> Figure:
    """|xi_k| of every agent and channel against time, log scale."""
    fig = Figure(figsize=FIGSIZE, dpi=DPI)
    ax = fig.add_subplot()
    t = result.t
    drawn = False
    zero = []
    for a in _agents(result):
        for k in range(1, a.n_channels + 1):
            key = f"{a.name}.xi{k}"
            if _log_positive(ax, t, result[key], lw=1.2, label=f"|{key}|"):
                drawn = True
            else:
                zero.append(key)
    if drawn:
        ax.set_yscale("log")
    if zero:
        ax.text(0.99, 0.98, "identically 0: " + ", ".join(zero), transform=ax.transAxes,
                ha="right", va="top", fontsize="small")
    ax.set_xlabel("t (s)")
    implicit = any(isinstance(getattr(a.curve, "spec", None), dict) and a.curve.spec.get("implicit")
                   for a in _agents(result))
    ax.set_ylabel("|xi_k| (implicit-function units)" if implicit else "|xi_k| (m)")
    ax.set_title(_title(result, "transversal errors"))
    ax.grid(True, which="both", alpha=0.3)
    if drawn:
        ax.legend(loc="best", fontsize="small")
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
    for a in _agents(result):
        ax1.plot(t, _break_wraps(result[f"{a.name}.eta"], a.length), lw=1.2,
                 label=f"{a.name}.eta (L = {a.length:.4f} m)")
        ax2.plot(t, result[f"{a.name}.eta_dot"], lw=1.2, label=f"{a.name}.eta_dot")
    ax1.set_ylabel("eta (m)")
    ax1.set_title(_title(result, "tangential states"))
    ax2.set_ylabel("eta_dot (m/s)")
    ax2.set_xlabel("t (s)")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    fig.tight_layout()
    return fig


def sync_figure(result: Any) -> Figure | None:
    """The synchronization error against time, and its magnitude on a log scale.

    Returns None when no synchronization law couples two agents.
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
    fig = Figure(figsize=(FIGSIZE[0], FIGSIZE[1] * 1.3), dpi=DPI)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.plot(t, e, color="C4", lw=1.2, label=label)
    ax1.axhline(0.0, color="0.5", lw=0.8)
    ax1.set_ylabel(f"error ({unit})")
    ax1.set_title(_title(result, f"{kind} synchronization error"))
    if _log_positive(ax2, t, e, color="C4", lw=1.2, label=f"|{label.split(' =')[0]}|"):
        ax2.set_yscale("log")
        ax2.legend(loc="best", fontsize="small")
    else:
        ax2.text(0.5, 0.5, "identically 0", transform=ax2.transAxes, ha="center")
    ax2.set_ylabel(f"|error| ({unit})")
    ax2.set_xlabel("t (s)")
    ax1.legend(loc="best", fontsize="small")
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def chart_figure(result: Any, name: str) -> Figure:
    """A unicycle's active chart (0 regular, 1 singular) as a step signal, with its speed."""
    agent = _agent(result, name)
    t = result.t
    fig = Figure(figsize=FIGSIZE, dpi=DPI)
    ax = fig.add_subplot()
    ax.plot(t, result[f"{name}.chart"], drawstyle="steps-post", color="C3", lw=1.5,
            label="chart (0 regular, 1 singular)")
    ax.set_ylim(-0.1, 1.1)
    ax.set_yticks([0, 1], labels=["regular", "singular"])
    ax.set_xlabel("t (s)")
    ax.set_ylabel("chart")
    ax2 = ax.twinx()
    ax2.plot(t, result[f"{name}.x4"], color="C0", lw=1.0, label="x4 (speed)")
    band = float(getattr(agent.singular, "band", np.nan))
    if np.isfinite(band):
        for s in (-band, band):
            ax2.axhline(s, color="C0", ls=":", lw=0.8)
    ax2.set_ylabel("x4 (m/s)")
    lines = ax.get_lines()[:1] + ax2.get_lines()[:1]
    ax.legend(lines, [ln.get_label() for ln in lines], loc="best", fontsize="small")
    ax.set_title(_title(result, f"{name}: chart switching (band |x4| <= {band:g} m/s)"))
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def inputs_figure(result: Any) -> Figure:
    """Every agent's inputs against time (one panel per agent)."""
    agents = _agents(result)
    fig = Figure(figsize=(FIGSIZE[0], max(FIGSIZE[1], 2.6 * len(agents))), dpi=DPI)
    axes = np.atleast_1d(fig.subplots(len(agents), 1, sharex=True))
    for ax, a in zip(axes, agents, strict=True):
        for n in a.input_names:
            unit = {"u1": "m/s^2", "u2": "rad/s"}.get(n, "N m")
            ax.plot(result.t, result[f"{a.name}.{n}"], lw=1.0, label=f"{n} ({unit})")
        ax.set_ylabel(f"{a.name} inputs")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small", ncol=2)
    axes[0].set_title(_title(result, "inputs"))
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    return fig


def _switched(result: Any, name: str) -> bool:
    chart = np.asarray(result.signals.get(f"{name}.chart", []), dtype=float)
    return chart.size > 1 and bool(np.any(np.diff(chart) != 0))


def write_figures(result: Any, directory: str | os.PathLike[str], *, dpi: int = DPI) -> list[Path]:
    """Save every figure of a run as PNG into ``directory``.

    Files: ``path_<agent>.png`` per agent, ``transversal.png``, ``tangential.png``,
    ``inputs.png``, ``sync.png`` (with a synchronization law) and ``chart_<agent>.png`` for
    each unicycle whose chart switched.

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
    out = []
    for fname, fig in figs:
        if fig is None:
            continue
        path = d / fname
        fig.savefig(path, dpi=dpi)
        out.append(path)
    return out
