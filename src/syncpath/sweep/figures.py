"""Figures of a sweep: heat maps of settling times and final errors over two varied keys.

For every agent, ``AGENT.settling_time`` and ``AGENT.dist_final`` (log scale), and with a
synchronization law ``sync.settling_time`` and ``|sync.error_final|``, over the first two
varied keys (the first along x). A grid sweep with more keys gets one panel per combination
of the other keys' values (up to :data:`MAX_PANELS`, else the worst value over them); a
random sweep is drawn as a scatter plot. Cells of failed runs (status error) are light grey,
runs without the figure (e.g. never settled) dark grey. Figures are built without pyplot and
written as PNG files (Agg). :func:`poles_figure` compares settling times of the linear
synchronization law with the analytic poles of its error dynamics (a study's extra figure).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

__all__ = ["MAX_PANELS", "figure_columns", "heatmap", "poles_figure", "write_figures"]

#: Most panels of one heat map (combinations of the keys beyond the first two).
MAX_PANELS = 6
DPI = 110
_ERROR_GREY, _NONE_GREY = "#d9d9d9", "#555555"


def figure_columns(columns: Sequence[str]) -> list[str]:
    """The columns that get a heat map, in table order."""
    out = []
    for c in columns:
        leaf = c.rsplit(".", 1)[-1]
        if leaf in ("settling_time", "dist_final") or c == "sync.error_final":
            out.append(c)
    return out


def _values(df: Any, col: str) -> np.ndarray:
    v = df[col].to_numpy(dtype=float)
    return np.abs(v) if col.endswith("error_final") else v


def _label(col: str) -> str:
    unit = "s" if col.endswith("settling_time") else "m"
    if col == "sync.error_final":
        return "|sync.error_final|"
    return f"{col} ({unit})"


def _norm(col: str, v: np.ndarray) -> Any:
    from matplotlib.colors import LogNorm, Normalize

    finite = v[np.isfinite(v)]
    if col.endswith("settling_time"):
        hi = float(finite.max()) if finite.size else 1.0
        return Normalize(0.0, hi if hi > 0 else 1.0)
    pos = finite[finite > 0]
    lo = max(float(pos.min()) if pos.size else 1e-16, 1e-16)
    hi = float(pos.max()) if pos.size else 1.0
    return LogNorm(lo, max(hi, lo * 10))


def _panels(df: Any, keys: Sequence[str], grid: bool) -> tuple[list[tuple[str, Any]], str]:
    """(title, rows) per panel and a note for the figure's title."""
    rest = list(keys[2:])
    if not rest or not grid:
        return [("", df)], ""
    combos = df[rest].drop_duplicates().to_numpy()
    if len(combos) <= MAX_PANELS:
        out = []
        for combo in combos:
            mask = np.ones(len(df), dtype=bool)
            for k, v in zip(rest, combo, strict=True):
                mask &= df[k].to_numpy() == v
            out.append((", ".join(f"{k} = {v:.4g}" for k, v in zip(rest, combo, strict=True)),
                        df[mask]))
        return out, ""
    return [("", df)], f" (worst over {', '.join(rest)})"


def heatmap(df: Any, keys: Sequence[str], col: str, *, grid: bool = True,
            title: str = "") -> Figure:
    """One figure: ``col`` over the first two varied keys (a line over one key).

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep table.
    keys : sequence of str
        The varied keys, in order.
    col : str
        The figure column.
    grid : bool
        A grid sweep (heat map) or random samples (scatter plot).
    title : str
    """
    from matplotlib.patches import Patch

    panels, note = _panels(df, keys, grid)
    n = len(panels)
    ncol = min(n, 3)
    nrow = math.ceil(n / ncol)
    fig = Figure(figsize=(5.2 * ncol + 0.8, 4.2 * nrow), dpi=DPI, layout="constrained")
    allv = _values(df, col)
    norm = _norm(col, allv)
    mappable = None
    for i, (sub, part) in enumerate(panels):
        ax = fig.add_subplot(nrow, ncol, i + 1)
        failed = part["status"].to_numpy() != "ok"
        v = _values(part, col)
        if len(keys) == 1:
            x = part[keys[0]].to_numpy(dtype=float)
            order = np.argsort(x, kind="stable")
            ax.plot(x[order], v[order], "o-", ms=3)
            if failed.any():
                ax.plot(x[failed], np.zeros(failed.sum()), "x", color="0.5", label="error")
                ax.legend(loc="best")
            if not col.endswith("settling_time"):
                ax.set_yscale("log")
            ax.set_xlabel(keys[0])
            ax.set_ylabel(_label(col))
            ax.set_title(sub, fontsize=9)
            continue
        x = part[keys[0]].to_numpy(dtype=float)
        y = part[keys[1]].to_numpy(dtype=float)
        if grid:
            xs, ys = np.unique(x), np.unique(y)
            M = np.full((ys.size, xs.size), np.nan)
            code = np.zeros((ys.size, xs.size))
            ix, iy = np.searchsorted(xs, x), np.searchsorted(ys, y)
            for a, b, val, bad in zip(iy, ix, v, failed, strict=True):
                if bad:
                    code[a, b] = max(code[a, b], 1.0)
                elif not np.isfinite(val):
                    code[a, b] = max(code[a, b], 2.0)
                elif not np.isfinite(M[a, b]) or val > M[a, b]:
                    M[a, b] = val  # the worst over the other keys
            code[np.isfinite(M) & (code == 0)] = 0
            from matplotlib.colors import ListedColormap

            ex, ey = _edges(xs), _edges(ys)
            ax.pcolormesh(ex, ey, np.ma.masked_equal(code, 0),
                          cmap=ListedColormap([_ERROR_GREY, _NONE_GREY]), vmin=1, vmax=2)
            mappable = ax.pcolormesh(ex, ey, np.ma.masked_invalid(M), norm=norm,
                                     cmap="viridis")
        else:
            ok = ~failed & np.isfinite(v)
            ax.scatter(x[failed], y[failed], s=6, c=_ERROR_GREY, marker="s")
            none = ~failed & ~np.isfinite(v)
            ax.scatter(x[none], y[none], s=6, c=_NONE_GREY, marker="s")
            mappable = ax.scatter(x[ok], y[ok], s=8, c=v[ok], norm=norm, cmap="viridis")
        ax.set_xlabel(keys[0])
        ax.set_ylabel(keys[1])
        ax.set_title(sub, fontsize=9)
    if mappable is not None:
        fig.colorbar(mappable, ax=fig.axes, label=_label(col), shrink=0.9)
        fig.legend(handles=[Patch(color=_ERROR_GREY, label="run failed (error row)"),
                            Patch(color=_NONE_GREY, label="no value (e.g. never settled)")],
                   loc="outside lower center", ncols=2, fontsize=8, frameon=False)
    fig.suptitle(f"{title}: {_label(col)}{note}" if title else f"{_label(col)}{note}",
                 fontsize=10)
    return fig


def _edges(c: np.ndarray) -> np.ndarray:
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def poles_figure(df: Any, k1: str, k2: str, col: str = "sync.settling_time",
                 title: str = "") -> Figure:
    """Simulated settling times of the linear law against its analytic poles.

    The error of the linear law (5.12) obeys ``e1'' = k_e1 e1 + k_e2 e1'`` exactly on the
    path-following manifolds, with poles the roots of ``s^2 - k_e2 s - k_e1``. The slowest
    pole's real part ``sigma`` sets the 2 % settling time ``~ ln(50) / |sigma|`` (exact up
    to the initial conditions' weight on the slow mode). The figure plots the simulated
    settling time against that estimate, with the line of equality.
    """
    fig = Figure(figsize=(6.0, 5.0), dpi=DPI, layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    ok = df["status"].to_numpy() == "ok"
    a = df[k1].to_numpy(dtype=float)[ok]
    b = df[k2].to_numpy(dtype=float)[ok]
    t = df[col].to_numpy(dtype=float)[ok]
    sigma = np.array([max(np.roots([1.0, -bb, -aa]).real) for aa, bb in zip(a, b, strict=True)])
    est = np.log(50.0) / np.abs(sigma)
    damp = b / (2.0 * np.sqrt(np.abs(a)))
    sc = ax.scatter(est, t, c=np.abs(damp), s=10, cmap="plasma")
    lim = [0.0, float(np.nanmax(np.concatenate([est, t]))) * 1.05 if t.size else 1.0]
    ax.plot(lim, lim, "k--", lw=1, label="equality")
    ax.set_xlabel("ln(50) / |Re(slowest pole)| (s)")
    ax.set_ylabel(f"{col} (s), simulated")
    fig.colorbar(sc, ax=ax, label="damping ratio |k_e2| / (2 sqrt|k_e1|)")
    ax.legend(loc="upper left")
    ax.set_title(title or "settling time against the analytic poles", fontsize=10)
    return fig


def write_figures(table: Any, keys: Sequence[str], out: str | os.PathLike[str], *,
                  grid: bool = True, title: str = "", extra: Sequence[str] = (),
                  extra_keys: Sequence[str] = ()) -> list[Path]:
    """Write ``heatmap-COLUMN.png`` per figure column (and extra figures) into ``out``.

    Parameters
    ----------
    table : pyarrow.Table or pandas.DataFrame
    keys : sequence of str
        The varied keys.
    out : path
    grid : bool
        A grid sweep (else random samples).
    title : str
    extra : sequence of str
        Extra figures: ``"poles"`` (:func:`poles_figure`, over ``extra_keys`` = the keys of
        k_e1 and k_e2).

    Returns
    -------
    list of Path
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    df = table.to_pandas() if hasattr(table, "to_pandas") and not hasattr(table, "iloc") \
        else table
    out = Path(out)
    written = []
    figs: list[tuple[str, Figure]] = []
    for col in figure_columns(list(df.columns)):
        figs.append((f"heatmap-{col}.png", heatmap(df, keys, col, grid=grid, title=title)))
    if "poles" in extra and "sync.settling_time" in df.columns:
        k1, k2 = (list(extra_keys) or list(keys))[:2]
        figs.append(("poles.png", poles_figure(df, k1, k2, title=title)))
    for name, fig in figs:
        FigureCanvasAgg(fig)
        path = out / name
        tmp = out / f".{name}.tmp.png"
        fig.savefig(tmp, dpi=DPI)
        os.replace(tmp, path)
        written.append(path)
    return written
