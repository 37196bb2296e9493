"""``syncpath.sweep(...)``: a sweep from start to table (the CLI's ``syncpath sweep``).

The steps: the base scenario is validated and its varied keys resolved (:mod:`.spec`); the
runs are the grid or random samples (:mod:`.sampling`), cut into chunks of consecutive runs;
the chunks not yet in the output directory run on Dask (:mod:`.runner`, :mod:`.batch`) and
each is stored as it ends (:mod:`.results`); the table is assembled from all parts in run
order, written to ``DIR/sweep.parquet`` and drawn (:mod:`.figures`).
"""

from __future__ import annotations

import contextlib
import math
import numbers
import sys
import tempfile
import time
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, TextIO

from ..errors import SpecError

__all__ = ["SweepInterrupted", "chunk_size_for", "plan", "sweep"]

#: Chunks a sweep is cut into at most (before the upper bound on their size).
TARGET_CHUNKS = 64
#: Largest number of runs per chunk (one task).
MAX_CHUNK = 100


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by Ctrl-C; the finished chunks are stored (``done``, ``total`` runs)."""

    def __init__(self, done: int, total: int, out: Path | None) -> None:
        self.done, self.total, self.out = done, total, out
        super().__init__(f"interrupted after {done} of {total} runs")


def chunk_size_for(n_runs: int) -> int:
    """Runs per chunk: a function of the number of runs only (so resuming matches)."""
    return max(1, min(MAX_CHUNK, math.ceil(n_runs / TARGET_CHUNKS)))


def plan(scenario: Any, vary: Mapping[str, Any] | Sequence[str], *, random: int | None = None,
         seed: int = 0, chunk_size: int | None = None) -> dict[str, Any]:
    """Resolve a sweep without running it.

    Returns
    -------
    dict
        ``data`` (the base scenario's file data), ``base`` (validated, plain data), ``ranges``,
        ``keys``, ``points`` (the values of every run), ``chunk_size`` and ``manifest``.

    Raises
    ------
    SpecError
        For an invalid base scenario, key, range, sample count or seed.
    """
    from ..scenario.schema import load_scenario
    from .keys import check_key, plain_tables, scenario_data
    from .sampling import points
    from .spec import vary_ranges

    data = scenario_data(scenario)
    sc = load_scenario(data)
    ranges = vary_ranges(vary, random=random is not None)
    for r in ranges:
        check_key(sc, data, r.key)
    pts = points(ranges, random, seed)
    if chunk_size is None:
        cs = chunk_size_for(len(pts))
    elif isinstance(chunk_size, bool) or not isinstance(chunk_size, numbers.Integral) \
            or chunk_size < 1:
        raise SpecError(f"expected a chunk size as an integer >= 1, got {chunk_size!r}",
                        "chunk_size")
    else:
        cs = int(chunk_size)
    keys = [r.key for r in ranges]
    manifest = {"scenario": data, "ranges": [r.to_json() for r in ranges],
                "random": random, "seed": seed if random is not None else None,
                "runs": len(pts), "chunk_size": cs}
    return {"data": data, "base": plain_tables(sc.model_dump()), "ranges": ranges, "keys": keys,
            "points": pts, "chunk_size": cs, "manifest": manifest, "scenario": sc}


def sweep(scenario: Any, vary: Mapping[str, Any] | Sequence[str], *, random: int | None = None,
          seed: int = 0, out: str | Path | None = None, scheduler: Any = None,
          workers: int | None = None, chunk_size: int | None = None,
          progress: TextIO | bool | None = False, figures: bool = True,
          title: str | None = None, extra_figures: Sequence[str] = ()) -> Any:
    """Run a scenario over a grid or random samples of some of its settings.

    Parameters
    ----------
    scenario : str, os.PathLike, Mapping or Scenario
        The base scenario (a TOML file, a bundled name, a dict of the file's shape).
    vary : mapping or sequence of str
        ``{"agents.vehicle.initial_state.0": (0.5, 0.7, 11), "sync.alpha": [0.3, 0.5]}``
        (``(START, STOP, N)``, ``"START:STOP:N"``, explicit values) or the CLI strings
        ``["KEY=START:STOP:N", ...]``. With ``random``, ``(START, STOP)`` or
        ``"KEY=START:STOP"`` without N (the number of samples is ``random``).
    random : int, optional
        Number of uniform random samples in the box of the ranges instead of the grid.
    seed : int
        Seed of the random samples.
    out : path, optional
        Output directory: ``sweep.parquet``, figures, and the state that makes a re-run
        resume. Default: a temporary directory, removed afterwards (no resuming, no
        figures).
    scheduler : str or distributed.Client, optional
        Address of a Dask scheduler (``tcp://HOST:PORT``) or a client; default a local
        cluster on this machine's cores.
    workers : int, optional
        Worker processes of the local cluster.
    chunk_size : int, optional
        Runs per task (default from the number of runs only, see :func:`chunk_size_for`).
    progress : bool or file
        Show progress on stderr (True) or on the given stream.
    figures : bool
        Write the heat maps into ``out``.
    title : str, optional
        Title of the figures (default: the scenario's name).
    extra_figures : sequence of str
        Extra figures (``"poles"``, see :func:`syncpath.sweep.figures.write_figures`).

    Returns
    -------
    pandas.DataFrame
        One row per run (see docs/sweeps.md): ``run``, the varied keys, ``status``
        (``"ok"``/``"error"``), ``error``, ``warnings``, then every summary figure.
        ``df.attrs["timing"]`` says where the time went in this call (s).

    Raises
    ------
    SpecError
        Invalid scenario, keys, ranges, scheduler or output directory; nothing is run.
    SweepInterrupted
        On Ctrl-C; the finished chunks are kept in ``out``.
    """
    from .batch import Chunk, ChunkResult
    from .results import TABLE, PartStore, assemble, write_parquet
    from .runner import Progress, check_address, client, execute

    t_start = time.perf_counter()
    p = plan(scenario, vary, random=random, seed=seed, chunk_size=chunk_size)
    if isinstance(scheduler, str):
        scheduler = check_address(scheduler)  # before anything is written
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise SpecError(f"expected a number of worker processes >= 1, got {workers!r}",
                        "--workers")
    pts, keys, cs = p["points"], p["keys"], p["chunk_size"]
    stream: TextIO | None = sys.stderr if progress is True else (progress or None)
    with contextlib.ExitStack() as stack:
        if out is None:
            out_dir = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="sweep-")))
            figures = False
        else:
            out_dir = Path(out)
        store = PartStore(out_dir, p["manifest"])
        runs = list(enumerate(pts))
        n_chunks = math.ceil(len(runs) / cs)
        done = store.done() & set(range(n_chunks))
        todo = [Chunk(i, p["data"], p["base"], tuple(keys),
                      tuple((r, tuple(v)) for r, v in runs[i * cs:(i + 1) * cs]))
                for i in range(n_chunks) if i not in done]
        bar = Progress(len(runs), len(runs) - sum(len(c.runs) for c in todo), stream)
        timing: dict[str, float] = {}

        def stored(res: ChunkResult) -> None:
            store.write(res.index, res.rows)
            for k, v in res.timing.items():
                timing[k] = timing.get(k, 0.0) + v
            bar.update(len(res.rows), sum(r["status"] != "ok" for r in res.rows))

        if todo:
            t0 = time.perf_counter()
            try:
                with client(scheduler, workers) as c:
                    timing["cluster_start_s"] = time.perf_counter() - t0
                    t1 = time.perf_counter()
                    execute(c, todo, stored, prefix=f"syncpath-sweep-{uuid.uuid4().hex[:12]}")
                    timing["execute_s"] = time.perf_counter() - t1
            except KeyboardInterrupt:
                if stream is not None and bar.tty:
                    stream.write("\n")
                raise SweepInterrupted(bar.done, len(runs), out_dir if out else None) from None
        store.ensure()
        rows = store.rows(range(n_chunks))
        table = assemble(rows, keys)
        write_parquet(table, out_dir / TABLE)
        if figures:
            from .figures import write_figures

            write_figures(table, keys, out_dir, grid=random is None,
                          title=title or p["scenario"].name, extra=extra_figures)
        df = table.to_pandas()
    timing["wall_s"] = time.perf_counter() - t_start
    df.attrs["timing"] = timing
    return df
