"""The worker side of a sweep: a chunk of runs, grouped by structure, run in batches.

A worker receives a :class:`Chunk` (the base scenario's data and the runs' values: plain,
picklable data, so that workers of an external cluster need nothing but the installed
package) and returns one row per run (:func:`run_chunk`). The runs are first validated by
the normal schema (an invalid combination is an error row), then grouped by their
*structure* (:func:`structure_key`: the curves, models, wrist set points and constraint:
what is expensive to build), and each group goes through :func:`run_batch`.

:func:`run_batch` builds each variation with the structure's expensive objects reused
(:func:`syncpath.scenario.reuse.reuse`: curves and their compiled callbacks, the arm's
reachability and normal-form checks, the compiled constraint, built once per worker process
and structure), then simulates them together (:func:`simulate_batched`): the runs of one
agent alone go through one compiled call per batch (:func:`syncpath.sim.batch.simulate_many`,
not one Python round trip per run), the others one by one. :func:`simulate_each`, one
:func:`syncpath.scenario.build.run` per variation, is the reference it equals. Every
variation's build is the full :func:`syncpath.scenario.build.build` with its checks, so each
row equals what ``syncpath run`` gives for that scenario.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

__all__ = ["Chunk", "ChunkResult", "Variation", "flatten_summary", "run_batch", "run_chunk",
           "simulate_batched", "simulate_each", "structure_key"]

#: Summary entries that are not figures of the run (differ between identical runs).
NOT_FIGURES = ("wall_time_s", "name", "warnings")

#: Agent and sync keys of the scenario whose values the build's expensive objects depend on.
STRUCTURAL_AGENT_KEYS = ("model", "curve", "wrist_setpoint", "elbow")
STRUCTURAL_SYNC_KEYS = ("type", "agents", "constraint", "controller", "pacer", "communication")

#: Structures kept per worker process (each holds a scenario's curves and checks).
MAX_STRUCTURES = 64


@dataclass(frozen=True)
class Chunk:
    """A task of the sweep: runs of one base scenario.

    Attributes
    ----------
    index : int
        Chunk number (its part file).
    data : dict
        The base scenario's file data.
    base : dict
        The validated base scenario as plain data (defaults for :func:`~.keys.apply`).
    keys : tuple of str
        The varied keys.
    runs : tuple of (int, tuple of float)
        Run number and its values, one per key.
    """

    index: int
    data: dict[str, Any]
    base: dict[str, Any]
    keys: tuple[str, ...]
    runs: tuple[tuple[int, tuple[float, ...]], ...]


@dataclass
class ChunkResult:
    """Rows of a chunk and where its time went (s)."""

    index: int
    rows: list[dict[str, Any]]
    timing: dict[str, float] = field(default_factory=dict)


@dataclass
class Variation:
    """One run of a batch.

    Attributes
    ----------
    run : int
    values : dict of str to float
        The varied keys' values.
    scenario : Scenario
        Validated.
    build : Build or None
        Set by :func:`run_batch` (None when the build failed).
    error : str or None
        The error line of a failed build or simulation.
    result : SimulationResult or None
    """

    run: int
    values: dict[str, float]
    scenario: Any
    build: Any = None
    error: str | None = None
    result: Any = None


# --------------------------------------------------------------------------- structure


def structure_key(scenario: Any) -> str:
    """What the expensive build objects of a scenario depend on, as a string.

    Two scenarios with the same key share their curves (and compiled callbacks), plant
    models, reachability and normal-form checks and constraint; they may differ in initial
    states, gains, speeds, plant parameter overrides and the simulation settings.
    """
    agents = {}
    for name, spec in scenario.agents.items():
        d = spec.model_dump(mode="json")
        agents[name] = {k: d[k] for k in STRUCTURAL_AGENT_KEYS if k in d}
    s = scenario.sync.model_dump(mode="json")
    sync = {k: s[k] for k in STRUCTURAL_SYNC_KEYS if k in s}
    return json.dumps({"agents": agents, "sync": sync}, sort_keys=True)


class _Structures:
    """Per-process cache: structure key -> memo of the reused build objects."""

    def __init__(self, limit: int = MAX_STRUCTURES) -> None:
        self.limit = limit
        self.memos: dict[str, dict[Hashable, Any]] = {}

    def memo(self, key: str) -> tuple[dict[Hashable, Any], bool]:
        """The memo of a structure and whether it existed."""
        if key in self.memos:
            memo = self.memos.pop(key)
            self.memos[key] = memo  # most recently used last
            return memo, True
        while len(self.memos) >= self.limit:
            self.memos.pop(next(iter(self.memos)))
        memo: dict[Hashable, Any] = {}
        self.memos[key] = memo
        return memo, False


_STRUCTURES = _Structures()


# --------------------------------------------------------------------------- rows


def _error_line(exc: BaseException) -> str:
    from ..errors import SpecError
    from ..sim.simulator import SimulationError

    text = " ".join(str(exc).split())
    if isinstance(exc, SpecError | SimulationError):
        return text
    return f"internal error: {type(exc).__name__}: {text}"


def flatten_summary(summary: Mapping[str, Any]) -> dict[str, float]:
    """The figures of a summary as flat columns.

    ``t_final``, ``AGENT.FIGURE`` for every numeric figure of every agent (e.g.
    ``vehicle.settling_time``), ``sync.FIGURE`` (and ``sync.EDGE.FIGURE`` for graphs).
    Figures that are None (e.g. a settling time that never came) become NaN; text entries
    and the wall time are left out.
    """
    out: dict[str, float] = {}

    def put(prefix: str, value: Any) -> None:
        if isinstance(value, Mapping):
            for k, v in value.items():
                put(f"{prefix}.{k}" if prefix else str(k), v)
        elif value is None:
            out[prefix] = math.nan
        elif isinstance(value, bool):
            out[prefix] = float(value)
        elif isinstance(value, int | float):
            out[prefix] = float(value)

    for key, value in summary.items():
        if key in NOT_FIGURES:
            continue
        if key == "agents":
            put("", value)
        else:
            put(key, value)
    return out


def _row(run: int, keys: Sequence[str], values: Sequence[float], status: str,
         error: str | None, figures: Mapping[str, float] | None = None,
         warnings: Sequence[str] = ()) -> dict[str, Any]:
    row: dict[str, Any] = {"run": int(run)}
    row.update({k: float(v) for k, v in zip(keys, values, strict=True)})
    row["status"] = status
    row["error"] = error
    row["warnings"] = " | ".join(warnings) if warnings else None
    if figures:
        row.update(figures)
    return row


def result_row(v: Variation, keys: Sequence[str]) -> dict[str, Any]:
    """The table row of a finished variation."""
    values = [v.values[k] for k in keys]
    if v.error is not None or v.result is None:
        warns = getattr(v.build, "warnings", None) or []
        return _row(v.run, keys, values, "error", v.error or "no result", None, warns)
    res = v.result
    return _row(v.run, keys, values, "ok", None, flatten_summary(res.summary), res.warnings)


# --------------------------------------------------------------------------- batches


def simulate_each(variations: list[Variation]) -> None:
    """Simulate every built variation, one :func:`~syncpath.scenario.build.run` call each
    (the reference of :func:`simulate_batched`).

    Sets ``result`` (or ``error``) of each variation.
    """
    from ..scenario.build import run

    for v in variations:
        if v.build is None:
            continue
        try:
            v.result = run(v.build)
        except Exception as exc:
            v.error = _error_line(exc)


def simulate_batched(variations: list[Variation]) -> None:
    """Simulate every built variation, in batched compiled calls where they allow it
    (:func:`syncpath.scenario.build.run_many`); sets the same ``result`` (or ``error``) of
    each as :func:`simulate_each`.

    The variations share their structure (same curves, models and constraint records;
    different initial states, parameter vectors and law parameters).
    """
    from ..scenario.build import run_many

    built = [v for v in variations if v.build is not None]
    for v, out in zip(built, run_many([v.build for v in built]), strict=True):
        if isinstance(out, Exception):
            v.error = _error_line(out)
        else:
            v.result = out


def run_batch(structure: str, base_build: dict[Hashable, Any],
              variations: list[Variation], timing: dict[str, float] | None = None
              ) -> list[dict[str, Any]]:
    """Build and simulate the variations of one structure; one table row each.

    Parameters
    ----------
    structure : str
        Their :func:`structure_key`.
    base_build : dict
        The structure's build objects (curves with their compiled callbacks, checks,
        constraint; :mod:`syncpath.scenario.reuse`), made by the first build of the
        structure in this process and reused by all later ones.
    variations : list of Variation
        Validated scenarios of that structure (their ``values`` in the sweep's key order).
    timing : dict, optional
        Adds ``build_s`` and ``simulate_s`` (seconds).

    Returns
    -------
    list of dict
        The rows, in the order of ``variations`` (``result`` or ``error`` of each variation
        is set on the way).
    """
    from ..scenario.build import build
    from ..scenario.reuse import reuse

    t0 = time.perf_counter()
    with reuse(base_build):
        for v in variations:
            try:
                v.build = build(v.scenario)
            except Exception as exc:
                v.error = _error_line(exc)
    t1 = time.perf_counter()
    simulate_batched(variations)
    t2 = time.perf_counter()
    if timing is not None:
        timing["build_s"] = timing.get("build_s", 0.0) + (t1 - t0)
        timing["simulate_s"] = timing.get("simulate_s", 0.0) + (t2 - t1)
    return [result_row(v, list(v.values)) for v in variations]


def run_chunk(chunk: Chunk) -> ChunkResult:
    """Run a chunk of a sweep on this process (the task function of the Dask workers).

    Never raises for a failing run: validation, build and simulation errors become rows
    with ``status = "error"`` and the error line.
    """
    from ..scenario.schema import validate_scenario
    from .keys import apply

    t0 = time.perf_counter()
    timing = {"validate_s": 0.0, "build_s": 0.0, "simulate_s": 0.0, "structures_new": 0.0,
              "runs": float(len(chunk.runs))}
    rows: dict[int, dict[str, Any]] = {}
    groups: dict[str, list[Variation]] = {}
    for run, vals in chunk.runs:
        values = dict(zip(chunk.keys, vals, strict=True))
        try:
            sc = validate_scenario(apply(chunk.data, chunk.base, values))
        except Exception as exc:
            rows[run] = _row(run, chunk.keys, vals, "error", _error_line(exc))
            continue
        groups.setdefault(structure_key(sc), []).append(Variation(run, values, sc))
    t1 = time.perf_counter()
    timing["validate_s"] = t1 - t0
    for key, group in groups.items():
        memo, known = _STRUCTURES.memo(key)
        timing["structures_new"] += 0.0 if known else 1.0
        for v, row in zip(group, run_batch(key, memo, group, timing), strict=True):
            rows[v.run] = row
            v.build = v.result = None
    timing["total_s"] = time.perf_counter() - t0
    return ChunkResult(chunk.index, [rows[r] for r, _ in chunk.runs], timing)
