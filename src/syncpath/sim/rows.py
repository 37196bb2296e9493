"""Output rows of a lone agent's dense sweep, recorded on all cores.

A dense sweep (:func:`.loops.solo_dense`) integrates with steps set by accuracy alone and
leaves, for every output instant inside a step, the interpolated state and the parameter
vector of that moment in its work arrays ``xout`` and ``pout``. Each row is then the
agent's control law evaluated at that state (inputs, normal-form coordinates, distance:
:func:`~syncpath.agent.kernels.record_row`), and at one row per millisecond the rows cost
several times more than the integration itself. A row depends only on its own ``xout[r]``
and ``pout[r]`` (the law starts its projection from the hint of ``pout[r]`` and restores
it), so the rows are independent: :func:`record_rows` releases the GIL, and
:class:`RowPipeline` has helper threads record the rows of each chunk of the sweep while the
engine (which releases the GIL too) integrates the next one; once the integration is done,
the calling thread records rows as well. Each row is the same computation on the same
numbers whatever the split, so the table does not depend on the number of threads.
"""

from __future__ import annotations

import collections
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np
from numba import carray, njit

from ..agent import records as pk
from ..agent.kernels import record_row
from ..kernel_types import as_fptr

__all__ = ["BLOCK_ROWS", "CLOSE_LIMIT_S", "MAX_BACKLOG", "MIN_ROWS_PER_THREAD", "RowPipeline",
           "record_rows", "row_threads"]

#: Fewest rows worth a thread of their own: a thread's hand-off costs about 50 us, some
#: 100 rows of a unicycle's law.
MIN_ROWS_PER_THREAD = 2_000
#: Rows of one block of :class:`RowPipeline` (about 0.3 ms of a unicycle's law): small
#: enough that the threads end together, large enough that handing a block over (some
#: 10 us) costs little.
BLOCK_ROWS = 1_000
#: Blocks that may wait for a helper before the caller of :meth:`RowPipeline.feed` records
#: the excess itself.
MAX_BACKLOG = 4
#: Longest wait of :meth:`RowPipeline.close` for its helpers (s); a helper never waits, so
#: it ends within one block's time.
CLOSE_LIMIT_S = 600.0

_pool: ThreadPoolExecutor | None = None
_pool_size = 0
_pool_lock = threading.Lock()


@njit(cache=True, nogil=True)
def record_rows(agent, xout, pout, rec, col, r0, r1, dcol, tube):
    """Rows [r0, r1) of ``rec`` from column ``col``: the law of the agent whose packed
    record is at address ``agent`` at the states ``xout[r]`` with parameters ``pout[r]``
    (shapes (rows, n_x), (rows, n_par), (rows, width)). Returns the first of these rows
    whose distance (column ``dcol``) is not below ``tube`` (or is NaN), or -1: the tube
    check of :func:`.loops.first_out_of_tube`, done while the row is at hand."""
    # views without a reference count: slicing the arrays themselves would update their
    # counts at every row, atomically, and threads working on the same arrays would then
    # contend for those counts' cache line (the pass ran 1.4x, not 2x, faster on 2 cores)
    X = carray(as_fptr(xout.ctypes.data), xout.shape)
    Pv = carray(as_fptr(pout.ctypes.data), pout.shape)
    R = carray(as_fptr(rec.ctypes.data), rec.shape)
    r = carray(as_fptr(agent), (pk.SIZE,))
    first = -1
    for k in range(r0, r1):
        record_row(r, X[k], Pv[k], R[k, col:])
        if first < 0 and not R[k, dcol] < tube:
            first = k
    return first


def row_threads() -> int:
    """Threads the row pass may use: the cores this process may run on, at most numba's
    ``NUMBA_NUM_THREADS`` (so that the variable that limits numba's own threads limits
    these too)."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return max(1, min(cores, int(numba.config.NUMBA_NUM_THREADS)))


def _executor(n: int) -> ThreadPoolExecutor:
    """The pool of helper threads, with at least ``n`` of them (made on first use). A
    smaller pool it replaces is left to finish what it was given (it is not shut down: a
    pipeline may still submit to it)."""
    global _pool, _pool_size
    with _pool_lock:
        if _pool is None or _pool_size < n:
            _pool = ThreadPoolExecutor(max_workers=n, thread_name_prefix="syncpath-rows")
            _pool_size = n
        return _pool


class RowPipeline:
    """Rows recorded by helper threads while the caller integrates further.

    The caller :meth:`feed` s the output rows whose states its last chunk left in
    ``xout``, ``pout``; they are cut into blocks of :data:`BLOCK_ROWS`, and helper tasks of
    the process's pool (``threads - 1`` threads) record blocks until none is left, then
    end: a helper never waits, so a pipeline holds no thread between chunks and several
    pipelines share the pool. When more than :data:`MAX_BACKLOG` blocks wait, the caller
    records the excess itself before it goes on, so that the rows keep up with the
    integration (and the driver's wall-clock checks between chunks see the rows' time).
    :meth:`close` records what is left on the calling thread and waits until no helper
    runs. With one thread, or a run of fewer rows than :data:`MIN_ROWS_PER_THREAD` per
    thread, :meth:`feed` records the rows at once on the calling thread.

    Every helper counts itself in and out under the pipeline's lock and keeps its error
    there, so :meth:`close` needs no record of the tasks it submitted (a task still queued
    when the pipeline is closed starts, finds it closed and ends), and a SIGINT anywhere in
    :meth:`feed` or :meth:`close` leaves nothing running behind the next :meth:`close`.

    Parameters
    ----------
    agent : int
        Address of the agent's packed record (kept alive by the caller).
    xout, pout : ndarray, shapes (rows, n_x) and (rows, n_par)
        States and parameter vectors at the output instants.
    rec : ndarray, shape (rows, width)
        The run's rows; row r is written from column ``col``.
    col : int
    dcol : int
        The column of the agent's distance to its curve (m).
    tube : float
        The radius of its tube (m).
    expected : int
        About how many rows will be fed (the run's remaining rows): below
        :data:`MIN_ROWS_PER_THREAD` per thread, no helper is used.
    threads : int, optional
        At most this many threads, the caller's included (default :func:`row_threads`).
    """

    def __init__(self, agent: int, xout: np.ndarray, pout: np.ndarray, rec: np.ndarray,
                 col: int, dcol: int, tube: float, expected: int,
                 threads: int | None = None) -> None:
        self._args = (agent, xout, pout, rec, col)
        self._dcol, self._tube = dcol, tube
        k = min(threads or row_threads(), max(1, expected // MIN_ROWS_PER_THREAD))
        self._helpers = k - 1
        self._done = threading.Condition()  # guards everything below
        self._blocks: collections.deque[tuple[int, int]] = collections.deque()
        self._closed = False
        self._active = 0  # helpers recording now
        self._queued = 0  # helper tasks submitted and not started
        self._errors: list[BaseException] = []
        self._firsts: list[int] = []

    def feed(self, r0: int, r1: int) -> None:
        """Rows [r0, r1) are ready to be recorded (their states are in ``xout``)."""
        if r1 <= r0:
            return
        if not self._helpers:  # alone: at once, in one call
            self._record((r0, r1))
            return
        with self._done:
            self._closed = False  # a close cut short by SIGINT: fed again, then closed
            for a in range(r0, r1, BLOCK_ROWS):
                self._blocks.append((a, min(a + BLOCK_ROWS, r1)))
            start = min(self._helpers - self._active - self._queued, len(self._blocks))
            self._queued += max(0, start)
        if start > 0:
            pool = _executor(self._helpers)
            for _ in range(start):
                pool.submit(self._work)
        while (block := self._take(keep=MAX_BACKLOG)) is not None:
            self._record(block)

    def _take(self, keep: int = 0) -> tuple[int, int] | None:
        """The next block, unless no more than ``keep`` wait."""
        with self._done:
            return self._blocks.popleft() if len(self._blocks) > keep else None

    def _record(self, block: tuple[int, int]) -> None:
        first = int(record_rows(*self._args, block[0], block[1], self._dcol, self._tube))
        if first >= 0:
            self._firsts.append(first)

    def _work(self) -> None:
        """A helper: record blocks until none is left (or the pipeline is closed), then
        end; an error is kept for :meth:`close`."""
        with self._done:
            self._queued = max(0, self._queued - 1)
            self._active += 1
        try:
            while True:
                with self._done:
                    if self._closed or not self._blocks:
                        return
                    block = self._blocks.popleft()
                self._record(block)
        except BaseException as exc:  # handed to the caller by close
            with self._done:
                self._errors.append(exc)
        finally:
            with self._done:
                self._active -= 1
                self._done.notify_all()

    def close(self, limit: float = CLOSE_LIMIT_S) -> int:
        """Record every row fed and not yet recorded, on this thread too, wait until no
        helper runs (at most ``limit`` s), then raise the first error a helper met, if any.
        Returns the first recorded row outside the tube, or -1."""
        while (block := self._take()) is not None:
            self._record(block)
        deadline = time.monotonic() + limit
        with self._done:
            self._closed = True
            while self._active:
                left = deadline - time.monotonic()
                if left <= 0.0:
                    raise RuntimeError(f"row helpers still running after {limit:g} s")
                self._done.wait(timeout=min(left, 1.0))
            errors, self._errors = self._errors, []
        if errors:
            raise errors[0]
        return min(self._firsts) if self._firsts else -1
