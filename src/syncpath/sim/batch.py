"""Many runs of one kind in one compiled call: the batch driver of sweeps.

A sweep simulates thousands of systems that differ only in initial states, gains or plant
parameters. :func:`simulate_many` plans each run as :func:`~.simulator.simulate_system`
would (:func:`~.simulator.new_run`), then advances every *batchable* run (one agent, no
graph, its outputs interpolated, no zero-order hold, no external plant) together: each
call of the compiled engine (:data:`~.loops.BATCH_DENSE`) gives every unfinished run of a
batch one chunk of its dense sweep (up to its next pause, :func:`~.loops.next_pause`),
through the very loop a lone run takes and with the same pauses, so each run's rows, step
counts and status equal those of its own :func:`~.simulator.simulate_system`; a run of a
thousand steps takes seven calls. The other runs go through :func:`~.simulator.execute` one
by one.

Between calls the driver checks each run's wall-clock budget and SIGINT, as a lone run
does between its chunks, and a run stopped there is not advanced any further. A run cannot
be timed alone inside a call: it is charged its share of each call it took part in (the
call's time over the number of runs the call advanced), which is also its summary's
``wall_time_s``. A SIGINT stops every unfinished run of the batch.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..kernel_types import address
from ..sync.network import NO_NETWORK
from ..sync.tables import N_M
from . import defaults
from . import status as st
from .integrate import STATUS
from .loops import BATCH_DENSE, SOLO_DENSE, engine
from .result import SimulationResult
from .simulator import System, _Run, _Solo, execute, new_run, result_of_run
from .systems import NO_GRAPH

__all__ = ["BATCH_BYTES", "FinishedRun", "batchable", "simulate_many"]

#: Bound of the combined output record of one batch (bytes; each run keeps its own record
#: as well): runs are batched in groups whose records together stay below it.
BATCH_BYTES = 64 * 2**20


@dataclass
class FinishedRun:
    """A run that reached its horizon or stopped (its plan and how it ended), or that could
    not be planned or run (``error``)."""

    run: _Run | None
    status: int
    who: str
    wall: float
    t_final: float
    error: Exception | None = None

    def result(self) -> SimulationResult:
        """Its :class:`SimulationResult` (:func:`~.simulator.result_of_run`); raises
        :class:`SimulationError` when nothing was simulated, or the run's ``error``."""
        if self.error is not None:
            raise self.error
        return result_of_run(self.run, self.status, self.who, self.wall, self.t_final)


def batchable(run: _Run) -> bool:
    """Whether a planned run can go through the batch call: one agent alone, integrated in
    one dense sweep (no graph, no zero-order hold, interpolated outputs, no external
    plant)."""
    return (not run.stepped and len(run.groups) == 1 and isinstance(run.groups[0], _Solo)
            and run.groups[0].kind == SOLO_DENSE)


def simulate_many(systems: Sequence[System], t_final: float, *,
                  output_dt: float = defaults.OUTPUT_DT, rtol: float = defaults.RTOL,
                  atol: float = defaults.ATOL, control_rate: float | None = None,
                  interpolate: bool = True, max_steps: int = defaults.MAX_STEPS,
                  max_wall_time: float = math.inf) -> list[FinishedRun]:
    """Simulate many systems with the same settings (those of
    :func:`~.simulator.simulate_system`), batchable ones together.

    Returns
    -------
    list of FinishedRun
        In the order of ``systems``; ``.result()`` gives each one's SimulationResult, equal
        to that of ``simulate_system`` of the system alone (but for the wall time).
    """
    done: dict[int, FinishedRun] = {}
    batches: dict[tuple[int, int], list[tuple[int, _Run]]] = {}
    for i, system in enumerate(systems):
        try:
            r = new_run(system, t_final, output_dt=output_dt, rtol=rtol, atol=atol,
                        control_rate=control_rate, interpolate=interpolate,
                        max_steps=max_steps, max_wall_time=max_wall_time)
        except Exception as exc:  # an invalid combination of settings: this run's error
            done[i] = FinishedRun(None, st.OK, "", 0.0, t_final, exc)
            continue
        if batchable(r):
            g = r.groups[0]
            batches.setdefault((len(g.x), len(g.par)), []).append((i, r))
            continue
        try:
            done[i] = FinishedRun(r, *execute(r), t_final)
        except Exception as exc:
            done[i] = FinishedRun(r, st.OK, "", 0.0, t_final, exc)
    for members in batches.values():
        per_call = max(1, BATCH_BYTES // max(8 * members[0][1].rec.size, 1))
        for k in range(0, len(members), per_call):
            part = members[k : k + per_call]
            try:
                finished = _Batch([r for _, r in part]).run(t_final)
            except Exception as exc:  # e.g. no memory for the batch: each run's error
                finished = [FinishedRun(r, st.OK, "", 0.0, t_final, exc) for _, r in part]
            for (i, _), fin in zip(part, finished, strict=True):
                done[i] = fin
    return [done[i] for i in range(len(systems))]


class _Batch:
    """Batchable runs of equal state and parameter sizes, advanced together."""

    def __init__(self, runs: list[_Run]) -> None:
        self.runs = runs
        groups = [r.groups[0] for r in runs]
        self.groups = groups
        n = len(groups)
        sim = runs[0]
        self.n = n
        self.x = np.concatenate([g.x for g in groups])
        self.par = np.concatenate([g.par for g in groups])
        sx = np.cumsum([0] + [len(g.x) for g in groups])
        sp = np.cumsum([0] + [len(g.par) for g in groups])
        self.off = np.concatenate([sx, sp]).astype(np.int64)
        self.addrs = np.array([int(g.members_addr[0]) for g in groups], dtype=np.int64)
        widths = [r.rec.shape[1] for r in runs]
        self.starts = np.cumsum([0, *widths[:-1]]).astype(np.int64)
        self.rec = np.full((sim.n_out, int(sum(widths))), np.nan)
        self.hs = np.zeros(n)
        self.stats = np.stack([g.stats[0] for g in groups])
        self.ts = np.zeros(n)
        self.js = np.zeros(n, dtype=np.int64)
        self.xout = np.empty((sim.n_out, len(groups[0].x)))
        self.pout = np.empty((sim.n_out, len(groups[0].par)))
        self.view = np.zeros((n, N_M))
        self.unused = np.zeros(n)
        self.share = np.zeros(n)  # each run's share of the calls it took part in (s)
        self.no_offsets = int(groups[0].S[2])

    def _finished(self, sim: _Run) -> np.ndarray:
        """Runs that reached the end (after their first row) or stopped (see
        :func:`~.loops.batch_dense`)."""
        return (((self.js > 0) & (self.ts >= sim.t_end))
                | (self.stats[:, STATUS] != st.OK))

    def run(self, t_final: float) -> list[FinishedRun]:
        """Advance every run to its end or stop; their :class:`FinishedRun` in order."""
        sim = self.runs[0]
        budgets = np.array([r.max_wall_time for r in self.runs])
        stopped = np.full(self.n, st.OK, dtype=np.int64)  # wall-clock budget, SIGINT
        active = np.ones(self.n, dtype=bool)  # every run records its first row
        try:
            while active.any():
                t0 = time.perf_counter()
                engine(BATCH_DENSE, self.groups[0].S, self.groups[0].Sh, address(self.addrs),
                       self.n, NO_GRAPH, self.no_offsets, self.x, self.par, self.par,
                       self.off, self.off, sim.dt, 1, 1, False, sim.rtol, sim.atol, 0.0,
                       self.hs, self.stats, 0.0, sim.t_end, sim.tout, self.xout, self.pout,
                       self.rec, self.starts, self.view, self.js, self.unused, self.ts,
                       NO_NETWORK, self.unused, sim.n_ticks, 0, 0, 0)
                self.share[active] += (time.perf_counter() - t0) / int(active.sum())
                # as a lone run: the budget is checked after each chunk, even the last one,
                # unless the chunk failed
                over = active & (self.share > budgets) & (self.stats[:, STATUS] == st.OK)
                stopped[over] = st.WALL_TIME
                active &= ~self._finished(sim) & ~over
                self.stats[over, STATUS] = st.WALL_TIME  # skipped by the next calls
        except KeyboardInterrupt:
            stopped[active & ~self._finished(sim)] = st.INTERRUPTED
        return [self._finish(a, int(stopped[a]), t_final) for a in range(self.n)]

    def _finish(self, a: int, stopped: int, t_final: float) -> FinishedRun:
        run, g = self.runs[a], self.groups[a]
        s0, s1 = self.off[a], self.off[a + 1]
        p0, p1 = self.off[self.n + 1 + a], self.off[self.n + 2 + a]
        g.x[:] = self.x[s0:s1]
        g.par[:] = self.par[p0:p1]
        g.stats[0] = self.stats[a]
        if stopped != st.OK:  # the driver's stop, not the integration's
            g.stats[0, STATUS] = st.OK
        g.h, g.t, g.j = float(self.hs[a]), float(self.ts[a]), int(self.js[a])
        g.after_chunk(run, 0)
        width = run.rec.shape[1]
        run.rec[:, :] = self.rec[:, self.starts[a] : self.starts[a] + width]
        status, who = stopped, ""
        if g.failure() != st.OK:
            status, who = g.failure(), g.agent.name
        status, who = run.conclude(status, who)
        return FinishedRun(run, status, who, float(self.share[a]), t_final)
