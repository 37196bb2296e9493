"""Figures of ``syncpath reproduce`` (thesis Figures 5.1-5.3, 5.6 and 6.2-6.8).

Figures are :class:`matplotlib.figure.Figure` objects rendered by the Agg canvas
(:class:`matplotlib.backends.backend_agg.FigureCanvasAgg`): pyplot is never imported, so no
GUI backend is selected, nothing is shown, and no figure outlives :func:`save` (there is no
pyplot registry to close them in). Every figure has axis labels with units, a legend, the
assigned curve drawn under the trajectory, the start marked, and log scales for errors that
converge.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = [
    "DPI",
    "FIGSIZE",
    "curve_points",
    "inputs_figure",
    "new_figure",
    "on_manifold_error_figure",
    "on_manifold_transversal_figure",
    "output_path",
    "pair_figure",
    "phase_portrait_figure",
    "save",
    "unicycle_comparison_figure",
]

#: Size (in) of a one-panel figure and resolution (dpi) of every figure.
FIGSIZE = (8.0, 5.0)
#: Size (in) of a 2 x 2 figure.
FIGSIZE_GRID = (11.0, 8.0)
DPI = 120
#: Samples used to draw an assigned curve.
CURVE_SAMPLES = 2000
#: Smallest magnitude drawn on a log axis (values below are clipped to it).
LOG_FLOOR = 1e-16

COLORS = {"regular": "C0", "singular": "C3", "vehicle": "C0", "arm": "C1", "sync": "C4",
          "model": "k", "chart": "C2"}


def new_figure(size: tuple[float, float] = FIGSIZE) -> Figure:
    """A figure attached to an Agg canvas."""
    fig = Figure(figsize=size, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def save(fig: Figure, out_dir: Path, name: str) -> str:
    """Save ``fig`` as ``out_dir/name`` (PNG) and return ``name``."""
    fig.tight_layout()
    fig.savefig(Path(out_dir) / name, dpi=DPI, format="png")
    fig.clear()
    return name


def curve_points(curve: Any) -> np.ndarray:
    """Dense samples of an assigned curve, closed (n, p)."""
    lam = np.linspace(0.0, curve.period, CURVE_SAMPLES + 1)
    return np.asarray(curve(lam), dtype=float)


def output_path(res: Any, name: str) -> np.ndarray:
    """The agent's output over time (n, p): unicycle position or arm end effector (m)."""
    sig = res.signals
    if f"{name}.x1" in sig:
        return np.column_stack([sig[f"{name}.x1"], sig[f"{name}.x2"]])
    agent = _agent(res, name)
    q = np.column_stack([sig[f"{name}.q{i}"] for i in range(1, 5)])
    return np.asarray(agent.plant.forward_kinematics(q), dtype=float)


def _agent(res: Any, name: str) -> Any:
    for a in res.system.agents:
        if a.name == name:
            return a
    raise KeyError(name)


def _log(ax: Any, t: np.ndarray, y: np.ndarray, **kw: Any) -> None:
    """Plot |y| on a log axis (values below LOG_FLOOR clipped)."""
    ax.semilogy(t, np.maximum(np.abs(np.asarray(y, dtype=float)), LOG_FLOOR), **kw)


def _planar_path(ax: Any, curve: Any, paths: Sequence[tuple[np.ndarray, str, str]],
                 title: str, marks: Sequence[tuple[np.ndarray, str, str]] = ()) -> None:
    C = curve_points(curve)
    ax.plot(C[:, 0], C[:, 1], color="0.6", lw=3.0, label="assigned curve", zorder=1)
    for Y, label, color in paths:
        ax.plot(Y[:, 0], Y[:, 1], color=color, lw=1.2, label=label, zorder=2)
        ax.plot(Y[0, 0], Y[0, 1], "o", color=color, ms=7, mec="k", zorder=3,
                label=f"start ({label})" if len(paths) > 1 else "start")
    for P, label, style in marks:
        ax.plot(P[0], P[1], style, ms=9, mfc="none", mew=1.8, label=label, zorder=4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x1 (m)")
    ax.set_ylabel("x2 (m)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")


def _spatial_path(ax: Any, curve: Any, Y: np.ndarray, title: str,
                  shoulder: np.ndarray | None = None) -> None:
    C = curve_points(curve)
    ax.plot(C[:, 0], C[:, 1], C[:, 2], color="0.6", lw=3.0, label="assigned curve")
    ax.plot(Y[:, 0], Y[:, 1], Y[:, 2], color=COLORS["arm"], lw=1.2, label="end effector")
    ax.scatter(*Y[0], color=COLORS["arm"], edgecolor="k", s=45, depthshade=False,
               label="start")
    pts = np.vstack([C, Y])
    if shoulder is not None:
        ax.scatter(*shoulder, color="k", marker="^", s=40, depthshade=False, label="shoulder")
        pts = np.vstack([pts, shoulder])
    span = np.ptp(pts, axis=0)
    ax.set_box_aspect(np.maximum(span, 0.05 * float(span.max())))
    ax.set_xlabel("y1 (m)")
    ax.set_ylabel("y2 (m)")
    ax.set_zlabel("y3 (m)")
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize="small")


def unicycle_comparison_figure(out_dir: Path, name: str, reg: Any, sing: Any, curve: Any,
                               settle: dict[str, float | None], title: str) -> str:
    """Figure 5.1: paths under (5.1) and (5.2), path and orientation errors, distance."""
    fig = new_figure(FIGSIZE_GRID)
    (a, b), (c, d) = fig.subplots(2, 2)
    _planar_path(a, curve, [(output_path(reg, "vehicle"), "(5.1) regular chart",
                             COLORS["regular"]),
                            (output_path(sing, "vehicle"), "(5.2) singular chart",
                             COLORS["singular"])],
                 "(a) paths on the unit circle")
    t = reg.t
    _log(b, t, reg.signals["vehicle.xi1"], color=COLORS["regular"],
         label="(5.1): |xi1| = |x1^2 + x2^2 - 1| (m^2)")
    _log(b, sing.t, sing.signals["vehicle.l"], color=COLORS["singular"],
         label="(5.2): |l|, signed offset (m)")
    _log(c, t, reg.signals["vehicle.xi1_dot"], color=COLORS["regular"],
         label="(5.1): |xi1_dot| (m^2/s)")
    _log(c, sing.t, sing.signals["vehicle.theta_tilde"], color=COLORS["singular"],
         label="(5.2): |theta_tilde| (rad)")
    _log(d, t, reg.signals["vehicle.dist"], color=COLORS["regular"], label="(5.1)")
    _log(d, sing.t, sing.signals["vehicle.dist"], color=COLORS["singular"], label="(5.2)")
    for key, ax, color in (("path_regular", b, COLORS["regular"]),
                           ("path_singular", b, COLORS["singular"]),
                           ("orientation_regular", c, COLORS["regular"]),
                           ("orientation_singular", c, COLORS["singular"])):
        ts = settle.get(key)
        if ts is not None:
            ax.axvline(ts, color=color, ls="--", lw=0.9,
                       label=f"2% settling time {ts:.2f} s")
    b.set_title("(b) path errors (log scale)")
    b.set_ylabel("|path error|")
    c.set_title("(c) orientation errors (log scale)")
    c.set_ylabel("|orientation error|")
    d.set_title("(d) Euclidean distance to the circle (log scale)")
    d.set_ylabel("distance (m)")
    for ax in (b, c, d):
        ax.set_xlabel("t (s)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    fig.suptitle(title)
    return save(fig, out_dir, name)


def inputs_figure(out_dir: Path, name: str, reg: Any, sing: Any, signal: str, unit: str,
                  title: str, t_max: float | None = None) -> str:
    """Figures 5.2 and 5.3: one input of the unicycle under both laws."""
    fig = new_figure(FIGSIZE)
    ax = fig.add_subplot()
    for res, label, color in ((reg, "(5.1) regular chart", COLORS["regular"]),
                              (sing, "(5.2) singular chart", COLORS["singular"])):
        t = res.t
        keep = t <= (t_max if t_max is not None else t[-1]) + 1e-9
        ax.plot(t[keep], res.signals[f"vehicle.{signal}"][keep], color=color, lw=1.2,
                label=label)
    ax.axhline(0.0, color="0.5", lw=0.7)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"{signal} ({unit})")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    return save(fig, out_dir, name)


def phase_portrait_figure(out_dir: Path, name: str, E1: np.ndarray, E2: np.ndarray,
                          U: np.ndarray, stable: Sequence[tuple[float, float]],
                          unstable: Sequence[tuple[float, float]],
                          trajectories: Sequence[tuple[np.ndarray, np.ndarray]],
                          title: str) -> str:
    """Figure 5.6: stream plot of (e2, u_e), equilibria, optional sampled trajectories."""
    fig = new_figure((9.0, 5.5))
    ax = fig.add_subplot()
    speed = np.hypot(E2, U)
    strm = ax.streamplot(E1, E2, E2, U, color=speed, cmap="viridis", density=1.6,
                         linewidth=0.8, arrowsize=0.9)
    cb = fig.colorbar(strm.lines, ax=ax, pad=0.02)
    cb.set_label("|(e2, u_e)| (vector field magnitude)")
    for k, (e1, e2) in enumerate(trajectories):
        ax.plot(e1, e2, color="C3", lw=1.6, label="sampled law (1 kHz hold)" if k == 0 else None)
        ax.plot(e1[0], e2[0], "o", color="C3", mec="k", ms=6,
                label="start of a sampled run" if k == 0 else None)
    ax.plot([p[0] for p in stable], [p[1] for p in stable], "o", color="k", ms=9,
            label="stable equilibria (n L, 0)")
    ax.plot([p[0] for p in unstable], [p[1] for p in unstable], "o", mfc="w", mec="k",
            mew=1.5, ms=8, label="unstable equilibria (L/2 + n L, 0)")
    ax.set_xlim(float(E1.min()), float(E1.max()))
    ax.set_ylim(float(E2.min()), float(E2.max()))
    ax.set_xlabel("e1 (m)")
    ax.set_ylabel("e2 (m/s)")
    ax.set_title(title)
    ax.legend(loc="lower left", fontsize="small", framealpha=0.9)
    return save(fig, out_dir, name)


Panel = Callable[[Any], None]


def pair_figure(out_dir: Path, name: str, res: Any, panel_c: Panel, panel_d: Panel,
                title: str, vehicle_marks: Sequence[tuple[np.ndarray, str, str]] = ()) -> str:
    """A 2 x 2 figure of a vehicle-arm run: both paths, then two custom panels."""
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3d projection)

    fig = new_figure(FIGSIZE_GRID)
    a = fig.add_subplot(2, 2, 1)
    b = fig.add_subplot(2, 2, 2, projection="3d")
    c = fig.add_subplot(2, 2, 3)
    d = fig.add_subplot(2, 2, 4)
    veh, arm = _agent(res, "vehicle"), _agent(res, "arm")
    _planar_path(a, veh.curve, [(output_path(res, "vehicle"), "vehicle", COLORS["vehicle"])],
                 f"(a) vehicle (L_u = {veh.length:.6f} m)", marks=vehicle_marks)
    shoulder = getattr(arm.plant, "shoulder", None)
    _spatial_path(b, arm.curve, output_path(res, "arm"),
                  f"(b) arm end effector (L_r = {arm.length:.6f} m)",
                  None if shoulder is None else np.asarray(shoulder, dtype=float))
    panel_c(c)
    panel_d(d)
    for ax in (c, d):
        ax.grid(True, which="both", alpha=0.3)
        ax.set_xlabel("t (s)")
    fig.suptitle(title)
    return save(fig, out_dir, name)


def _switch_lines(ax: Any, t_switch: Sequence[float], label: bool = True) -> None:
    for k, ts in enumerate(t_switch):
        ax.axvline(ts, color=COLORS["chart"], ls=":", lw=1.0,
                   label="chart switch" if (label and k == 0) else None)


def on_manifold_transversal_figure(out_dir: Path, name: str, res: Any,
                                   t_switch: Sequence[float], band: float,
                                   title: str) -> str:
    """Figures 6.4 and 6.7: the vehicle's xi1, xi1_dot (log) and its chart and speed."""
    fig = new_figure((9.0, 7.0))
    top, bottom = fig.subplots(2, 1, sharex=True)
    t = res.t
    sig = res.signals
    _log(top, t, sig["vehicle.xi1"], color="C0", label="|xi1| (m)")
    _log(top, t, sig["vehicle.xi1_dot"], color="C1", label="|xi1_dot| (m/s)")
    _log(top, t, sig["vehicle.dist"], color="0.4", lw=0.8, ls="--",
         label="distance to the curve (m)")
    _switch_lines(top, t_switch)
    top.set_ylabel("vehicle transversal state")
    top.set_title("(a) transversal state of the vehicle (log scale; it starts at 0)")
    top.legend(loc="best", fontsize="small")
    bottom.plot(t, sig["vehicle.x4"], color="C0", lw=1.2, label="x4, speed (m/s)")
    for s in (-band, band):
        bottom.axhline(s, color="C0", ls=":", lw=0.8)
    bottom.set_ylabel("x4 (m/s)")
    tw = bottom.twinx()
    tw.plot(t, sig["vehicle.chart"], drawstyle="steps-post", color=COLORS["chart"], lw=1.5,
            label="chart (0 regular (2.7), 1 singular (2.9))")
    tw.set_ylim(-0.1, 1.1)
    tw.set_yticks([0, 1])
    tw.set_ylabel("chart")
    lines = bottom.get_lines()[:1] + tw.get_lines()[:1]
    bottom.legend(lines, [ln.get_label() for ln in lines], loc="best", fontsize="small")
    bottom.set_title(f"(b) speed and active chart (band |x4| <= {band:g} m/s)")
    bottom.set_xlabel("t (s)")
    for ax in (top, bottom):
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(title)
    return save(fig, out_dir, name)


def on_manifold_error_figure(out_dir: Path, name: str, res: Any, t_switch: Sequence[float],
                             title: str) -> str:
    """Figures 6.5 and 6.8: e1 over the run (log) and around the chart switches."""
    fig = new_figure((9.0, 7.0))
    top, bottom = fig.subplots(2, 1)
    t = res.t
    e = res.signals["sync.error"]
    _log(top, t, e, color=COLORS["sync"], label="|e1| (m)")
    _switch_lines(top, t_switch)
    top.set_xlabel("t (s)")
    top.set_ylabel("|e1| (m)")
    top.set_title("(a) synchronization error e1 = eta_r - f(eta_u), wrapped (log scale)")
    top.legend(loc="best", fontsize="small")
    if len(t_switch):
        lo = max(float(t[0]), min(t_switch) - 0.5)
        hi = min(float(t[-1]), max(t_switch) + 0.5)
    else:
        lo, hi = float(t[0]), float(t[-1])
    keep = (t >= lo) & (t <= hi)
    bottom.plot(t[keep], e[keep], ".-", color=COLORS["sync"], ms=3, lw=0.8,
                label="e1 at the output samples (m)")
    _switch_lines(bottom, t_switch)
    tw = bottom.twinx()
    tw.plot(t[keep], res.signals["vehicle.chart"][keep], drawstyle="steps-post",
            color=COLORS["chart"], lw=1.2, label="chart")
    tw.set_ylim(-0.1, 1.1)
    tw.set_yticks([0, 1])
    tw.set_ylabel("chart (0 regular, 1 singular)")
    bottom.set_xlabel("t (s)")
    bottom.set_ylabel("e1 (m)")
    bottom.set_title("(b) e1 around the chart switches (linear scale): no jump")
    bottom.legend(loc="best", fontsize="small")
    for ax in (top, bottom):
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(title)
    return save(fig, out_dir, name)
