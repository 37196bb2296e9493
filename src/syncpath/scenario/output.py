"""Output files of a run (CONTRACT.md "Output files"): trajectory.csv, summary.json, figures.

:func:`write_outputs` writes everything into a temporary directory next to the target and
moves the files into place only when all of them were written, so that a failed run leaves
an existing directory untouched (other files in it are kept).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["check_out_dir", "extra_columns", "trajectory_columns", "write_outputs",
           "write_summary", "write_trajectory"]


def trajectory_columns(system: Any) -> list[str]:
    """Column names of trajectory.csv in the contract's order.

    ``t``; per agent (in scenario order) its state, ``eta``, ``eta_dot``, ``xi<k>`` and
    ``xi<k>_dot`` per transversal channel, ``dist``, ``chart`` (unicycles), its inputs; then
    ``sync.error`` when one edge couples two agents, and ``sync.FROM-TO.e1``,
    ``sync.FROM-TO.e2`` per edge of the synchronization graph.
    """
    cols = ["t"]
    for a in system.agents:
        names = [*a.state_names, "eta", "eta_dot"]
        for k in range(1, a.n_channels + 1):
            names += [f"xi{k}", f"xi{k}_dot"]
        names.append("dist")
        if a.has_chart:
            names.append("chart")
        names += list(a.input_names)
        cols += [f"{a.name}.{n}" for n in names]
    graph = system.graph
    if graph is not None:
        if len(graph.edge_names) == 1:
            cols.append("sync.error")
        for e in graph.edge_names:
            cols += [f"sync.{e}.e1", f"sync.{e}.e2"]
    return cols


def extra_columns(result: Any) -> list[str]:
    """Signals of a result beyond the contract's columns (e.g. a unicycle's ``l`` and
    ``theta_tilde``, the singular chart's coordinates), in the result's order."""
    known = set(trajectory_columns(result.system))
    return [k for k in result.signals if k not in known and not k.split(".")[-1].startswith("_")]


def write_trajectory(result: Any, path: str | os.PathLike[str]) -> list[str]:
    """Write trajectory.csv (a header row, then one row per output instant).

    The contract's columns (:func:`trajectory_columns`) come first, in its order; any
    further signals of the result follow after ``sync.error`` (:func:`extra_columns`).

    Returns
    -------
    list of str
        The columns written.
    """
    cols = trajectory_columns(result.system) + extra_columns(result)
    data = np.column_stack([np.asarray(result[c], dtype=float) for c in cols])
    np.savetxt(path, data, fmt="%.12g", delimiter=",", header=",".join(cols), comments="")
    return cols


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN or infinity
    return value


def write_summary(result: Any, path: str | os.PathLike[str]) -> dict[str, Any]:
    """Write summary.json (the contract's structure; non-finite numbers become null)."""
    summary = _jsonable(result.summary)
    Path(path).write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return summary


def check_out_dir(out: str | os.PathLike[str]) -> Path:
    """Check an output directory before running (it may not exist yet).

    Raises
    ------
    ScenarioError
        If the path exists and is not a directory, or an existing ancestor is not one.
    """
    from .schema import ScenarioError

    if not os.fspath(out).strip():
        raise ScenarioError("expected a directory name, got an empty one (use --out . for "
                            "the current directory)", "--out")
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise ScenarioError(f"{p} exists and is not a directory", "--out")
    anc = p.absolute().parent
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        raise ScenarioError(f"{anc} is not a directory", "--out")
    return p


def write_outputs(result: Any, out: str | os.PathLike[str], *,
                  figures: Callable[[Any, Path], list[Path]] | None = None) -> list[Path]:
    """Write summary.json, trajectory.csv and the figures into ``out`` atomically.

    Parameters
    ----------
    result : SimulationResult
    out : path
        Target directory; created if missing. Files of the same names are replaced, other
        files are kept.
    figures : callable, optional
        ``figures(result, directory) -> list of paths``; default
        :func:`syncpath.plots.write_figures`. If it fails to draw (any error but OSError),
        the figures drawn until then are kept and a warning goes to ``result.warnings``
        and summary.json; an OSError (cannot write) leaves ``out`` untouched.

    Returns
    -------
    list of Path
        The files now in ``out``.
    """
    if figures is None:
        from ..plots import write_figures as figures
    out = Path(out).absolute()  # "." has no name; its absolute path has
    parent = out.parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=parent))
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it private; it may become ``out``
        write_summary(result, tmp / "summary.json")
        write_trajectory(result, tmp / "trajectory.csv")
        try:
            figures(result, tmp)
        except OSError:  # cannot write (disk full, ...): nothing is replaced
            raise
        except Exception as exc:  # a figure that cannot be drawn must not cost the data
            text = " ".join(f"{type(exc).__name__}: {exc}".split())
            note = (f"figures: not all drawn ({text}); summary.json and trajectory.csv are "
                    "written")
            result.warnings = [*getattr(result, "warnings", []), note]
            result.summary["warnings"] = [*result.summary.get("warnings", []), note]
            write_summary(result, tmp / "summary.json")
        written = sorted(p.name for p in tmp.iterdir())
        if not out.exists():
            try:
                os.replace(tmp, out)
                return [out / n for n in written]
            except OSError:
                out.mkdir(parents=True, exist_ok=True)
        if not out.is_dir():
            raise NotADirectoryError(f"{out} is not a directory")
        clashes = [n for n in written if (out / n).exists() and not (out / n).is_file()]
        if clashes:  # check everything before replacing anything
            raise IsADirectoryError(f"{out / clashes[0]} exists and is not a regular file")
        for n in written:
            os.replace(tmp / n, out / n)
        return [out / n for n in written]
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
