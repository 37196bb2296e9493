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
    "ARM_PANEL",
    "DPI",
    "FIGSIZE",
    "arm_instants",
    "arm_postures",
    "curve_points",
    "fmt_vector",
    "inputs_figure",
    "new_figure",
    "on_manifold_error_figure",
    "on_manifold_transversal_figure",
    "output_path",
    "pair_figure",
    "phase_portrait_figure",
    "plane_coordinates",
    "plane_frame",
    "save",
    "switch_window",
    "unicycle_comparison_figure",
]

#: Size (in) of a one-panel figure and resolution (dpi) of every figure.
FIGSIZE = (8.0, 5.0)
#: Size (in) of a 2 x 2 figure.
FIGSIZE_GRID = (11.0, 8.0)
DPI = 120
#: Height / width of a panel of a 2 x 2 figure (the equal-scale arm panel is shaped to it).
PANEL_ASPECT = 0.68
#: How captions describe the arm panel of :func:`pair_figure`.
ARM_PANEL = ("the arm seen along the normal of its curve's plane, with its curve, the end "
             "effector's path and the arm's links (dots: base and joints) at the start and "
             "after a quarter, half and three quarters of a lap")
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


def plane_frame(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The best-fitting plane of ``points`` (n, 3) and an orthonormal frame in it.

    The plane is the least-squares fit through the centroid: its normal ``n`` is the
    singular vector of the centred points with the smallest singular value, taken pointing
    upwards (``n_z >= 0``); ``u`` is the direction of largest spread and ``v = n x u``, so
    that ``(u, v)`` are right and up for a viewer on the side ``n`` points to.

    Returns
    -------
    centre, u, v, n : ndarray, shape (3,)
        The centroid (m) and the unit vectors.
    """
    P = np.asarray(points, dtype=float)
    if len(P) > 1 and np.allclose(P[0], P[-1], rtol=0.0, atol=1e-12 * float(np.ptp(P))):
        P = P[:-1]  # a closed polyline repeats its first point: count it once
    centre = P.mean(axis=0)
    _, _, vt = np.linalg.svd(P - centre, full_matrices=False)
    n = vt[2] / np.linalg.norm(vt[2])
    u = vt[0] / np.linalg.norm(vt[0])
    if n[2] < 0.0:
        n = -n
    if u[int(np.argmax(np.abs(u)))] < 0.0:
        u = -u
    return centre, u, np.cross(n, u), n


def arm_postures(res: Any) -> list[float]:
    """The times (s) at which :func:`pair_figure` draws the arm: 0 and :func:`arm_instants`."""
    arm = _agent(res, "arm")
    return [0.0, *arm_instants(res.t, res.signals["arm.eta"], arm.length)]


def plane_coordinates(points: np.ndarray, frame: tuple[np.ndarray, ...]
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The coordinates ``(u, v)`` (m) of ``points`` (n, 3) projected onto the plane of
    ``frame = (centre, u, v, n)`` (:func:`plane_frame`)."""
    centre, u, v, _ = frame
    D = np.asarray(points, dtype=float) - centre
    return D @ u, D @ v


def arm_instants(t: np.ndarray, eta: np.ndarray, length: float,
                 fractions: Sequence[float] = (0.25, 0.5, 0.75)) -> list[float]:
    """The first times (s) the arm has travelled ``fractions`` of its curve's length.

    ``eta`` is the wrapped arc length (m); it is unwrapped before the distance travelled is
    measured. Fractions not reached within the run are left out.
    """
    e = np.unwrap(np.asarray(eta, dtype=float), period=length)
    run = np.abs(e - e[0])
    out = []
    for f in fractions:
        k = np.flatnonzero(run >= f * length)
        if k.size:
            out.append(float(t[k[0]]))
    return out


def fmt_vector(x: np.ndarray) -> str:
    """A unit vector as ``(0.89, 0.00, 0.45)`` (components below 5e-3 as 0.00)."""
    return "(" + ", ".join(f"{0.0 if abs(c) < 5e-3 else c:.2f}" for c in x) + ")"


def _arm_plane_panel(ax: Any, curve: Any, Y: np.ndarray, title: str, *, plant: Any = None,
                     t: np.ndarray | None = None, q: np.ndarray | None = None,
                     instants: Sequence[float] = ()) -> None:
    """The arm seen along the normal of its curve's best-fitting plane (a 2-D panel).

    Everything is projected orthogonally onto that plane, in coordinates ``(u, v)`` (m)
    about the curve's centroid (:func:`plane_frame`): the assigned curve (in true shape for
    a planar curve), the end effector's path and the arm's links at the start (black; dots:
    the base and joints 2-4, from ``plant.joint_positions``) and at ``instants`` (s).
    """
    C = curve_points(curve)
    frame = plane_frame(C)
    _, u, v, n = frame

    def uv(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return plane_coordinates(P, frame)

    ax.plot(*uv(C), color="0.6", lw=3.0, label="assigned curve", zorder=1)
    ax.plot(*uv(Y), color=COLORS["arm"], lw=1.2, label="end effector", zorder=2)
    if plant is not None and q is not None and t is not None:
        postures = [(0, "k", "arm, t = 0 (dots: base, joints)", 2.2)]
        for k, tk in enumerate(instants):
            i = int(np.argmin(np.abs(t - tk)))
            postures.append((i, f"C{k + 2}", f"arm, t = {t[i]:.1f} s", 1.5))
        for i, color, label, lw in postures:
            pu, pv = uv(plant.joint_positions(q[i]))
            ax.plot(pu, pv, "-", color=color, lw=lw, label=label, zorder=4)
            ax.plot(pu[:4], pv[:4], "o", color=color, mec="k", ms=5, zorder=5)
    y0u, y0v = uv(Y[:1])
    ax.plot(y0u, y0v, "o", color=COLORS["arm"], mec="k", ms=7, label="its start", zorder=6)
    # equal scales; the legend gets a band of its own above the data, and the limits are
    # widened to the panel's shape (height / width = PANEL_ASPECT) so that it is filled
    xy = np.vstack([np.column_stack(ln.get_data()) for ln in ax.get_lines()])
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    pad = 0.06 * float(np.max(hi - lo))
    x0, x1 = lo[0] - pad, hi[0] + pad
    y0, y1 = lo[1] - pad, hi[1] + pad
    y1 += 0.45 * (y1 - y0)
    w, h = x1 - x0, y1 - y0
    if h / w < PANEL_ASPECT:
        grow = 0.5 * (PANEL_ASPECT * w - h)
        y0, y1 = y0 - grow, y1 + grow
    else:
        grow = 0.5 * (h / PANEL_ASPECT - w)
        x0, x1 = x0 - grow, x1 + grow
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(f"u (m), along {fmt_vector(u)}")
    ax.set_ylabel(f"v (m), along {fmt_vector(v)}")
    ax.set_title(f"{title}\nseen along the normal {fmt_vector(n)} of the curve's plane",
                 fontsize="medium")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper center", ncol=3, fontsize="x-small", framealpha=0.85,
              columnspacing=1.0, handlelength=1.5)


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
                title: str, vehicle_marks: Sequence[tuple[np.ndarray, str, str]] = (),
                instants: Sequence[float] | None = None) -> str:
    """A 2 x 2 figure of a vehicle-arm run: both paths, then two custom panels.

    The arm's panel is seen along the normal of its curve's plane and draws the arm at the
    start and at ``instants`` (s; default: when it has gone a quarter, a half and three
    quarters of its curve, :func:`arm_instants`)."""
    fig = new_figure(FIGSIZE_GRID)
    a = fig.add_subplot(2, 2, 1)
    b = fig.add_subplot(2, 2, 2)
    c = fig.add_subplot(2, 2, 3)
    d = fig.add_subplot(2, 2, 4)
    veh, arm = _agent(res, "vehicle"), _agent(res, "arm")
    _planar_path(a, veh.curve, [(output_path(res, "vehicle"), "vehicle", COLORS["vehicle"])],
                 f"(a) vehicle (L_u = {veh.length:.6f} m)", marks=vehicle_marks)
    sig = res.signals
    q = np.column_stack([sig[f"arm.q{i}"] for i in range(1, 5)])
    _arm_plane_panel(b, arm.curve, output_path(res, "arm"),
                     f"(b) arm (L_r = {arm.length:.6f} m)", plant=arm.plant, t=res.t, q=q,
                     instants=(arm_instants(res.t, sig["arm.eta"], arm.length)
                               if instants is None else instants))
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


def switch_window(t: np.ndarray, t_switch: Sequence[float], pad: float = 0.3
                  ) -> tuple[float, float]:
    """The time window (s) of a zoom on the chart switches: from ``pad`` (s, or a quarter of
    the switches' span if larger) before the first to as much after the last; the whole run
    if there is no switch."""
    if not len(t_switch):
        return float(t[0]), float(t[-1])
    lo, hi = float(min(t_switch)), float(max(t_switch))
    p = max(pad, 0.25 * (hi - lo))
    return max(float(t[0]), lo - p), min(float(t[-1]), hi + p)


def _singular_spans(ax: Any, t: np.ndarray, chart: np.ndarray, label: bool) -> None:
    """Shade the sample intervals in which the singular chart is active."""
    on = np.asarray(chart) == 1
    idx = np.flatnonzero(on)
    if idx.size == 0:
        return
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    ends = np.concatenate([idx[breaks], [idx[-1]]])
    for k, (a, b) in enumerate(zip(starts, ends, strict=True)):
        t1 = t[min(b + 1, t.size - 1)]
        ax.axvspan(t[a], t1, color=COLORS["chart"], alpha=0.18, lw=0,
                   label="singular chart active" if (label and k == 0) else None)


def on_manifold_transversal_figure(out_dir: Path, name: str, res: Any,
                                   t_switch: Sequence[float], band: float, hysteresis: float,
                                   title: str, window: tuple[float, float] | None = None
                                   ) -> str:
    """Figures 6.4 and 6.7: the vehicle's transversal state and speed, over the run and zoomed
    on the chart switches.

    Left, the whole run: (a) ``|xi1|``, ``|xi1_dot|`` (log scale) and (b) the speed ``x4``;
    right, the same over ``window`` (s; default :func:`switch_window`) ((c), (d)). The singular
    chart's intervals are shaded; (b) and (d) mark the band ``|x4| <= delta`` where the
    singular chart is entered and ``|x4| = hysteresis delta`` where it is left.
    """
    fig = new_figure((12.0, 8.5))
    (a, c), (b, d) = fig.subplots(2, 2)
    t = res.t
    sig = res.signals
    chart = np.asarray(sig["vehicle.chart"])
    lo, hi = switch_window(t, t_switch) if window is None else window
    keep = (t >= lo - 1e-9) & (t <= hi + 1e-9)
    xi1, xid, dist = sig["vehicle.xi1"], sig["vehicle.xi1_dot"], sig["vehicle.dist"]
    # xi1 is the signed distance unless the curve has an implicit override (1e-12 m: far
    # below any distance that matters, far above the rounding of either)
    dist_differs = not np.allclose(np.abs(xi1), dist, rtol=1e-6, atol=1e-12)
    for ax, m, zoom in ((a, slice(None), False), (c, keep, True)):
        _log(ax, t[m], xi1[m], color="C0", lw=1.2,
             label="|xi1| (m)" if dist_differs else "|xi1| = distance to the path (m)")
        _log(ax, t[m], xid[m], color="C1", lw=1.2, label="|xi1_dot| (m/s)")
        if dist_differs:
            _log(ax, t[m], dist[m], color="0.4", lw=0.8, ls="--",
                 label="distance to the path (m)")
        _singular_spans(ax, t[m] if zoom else t, chart[m] if zoom else chart, label=True)
        top = max(float(np.max(np.abs(xi1[m]))), float(np.max(np.abs(xid[m]))), LOG_FLOOR)
        ax.set_ylim(LOG_FLOOR / 3.0, top * 1e4)  # headroom for the legend
        ax.set_ylabel("vehicle transversal state")
        ax.legend(loc="upper left", ncol=2, fontsize="small", framealpha=0.9)
    a.axvspan(lo, hi, color="0.5", alpha=0.15, lw=0)
    a.set_title("(a) whole run: xi1 and xi1_dot (log scale; they start at 0)")
    c.set_title(f"(c) zoom on the chart switches, {lo:.2f}-{hi:.2f} s (log scale)")
    for ax, m, zoom in ((b, slice(None), False), (d, keep, True)):
        ax.plot(t[m], sig["vehicle.x4"][m], color="C0", lw=1.4, label="x4 (m/s)")
        for k, sgn in enumerate((1.0, -1.0)):
            ax.axhline(sgn * band, color="C3", ls=":", lw=1.0,
                       label=f"+-delta = +-{band:g} m/s (enter)" if k == 0 else None)
            ax.axhline(sgn * hysteresis * band, color="C3", ls="-.", lw=0.9,
                       label=f"+-{hysteresis:g} delta (leave)" if k == 0 else None)
        _singular_spans(ax, t[m] if zoom else t, chart[m] if zoom else chart, label=True)
        if zoom:
            for ts in t_switch:
                ax.axvline(ts, color=COLORS["chart"], ls="-", lw=0.8)
        y = np.asarray(sig["vehicle.x4"][m], dtype=float)
        ymin = min(float(y.min()), -hysteresis * band)
        ymax = max(float(y.max()), hysteresis * band)
        ax.set_ylim(ymin - 0.05 * (ymax - ymin), ymax + 0.6 * (ymax - ymin))
        ax.set_ylabel("x4 (m/s)")
        ax.legend(loc="upper left", ncol=2, fontsize="small", framealpha=0.9)
    b.axvspan(lo, hi, color="0.5", alpha=0.15, lw=0)
    b.set_title("(b) whole run: speed (shaded grey: the zoom window)")
    d.set_title(f"(d) zoom: speed; {len(t_switch)} chart switches (green lines)")
    for ax in (a, b, c, d):
        ax.grid(True, which="both", alpha=0.3)
        ax.set_xlabel("t (s)")
    c.set_xlim(lo, hi)
    d.set_xlim(lo, hi)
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
