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
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np
from numba import carray, njit

from ..agent import records as pk
from ..agent.kernels import record_row
from ..kernel_types import as_fptr

__all__ = ["BLOCK_ROWS", "MIN_ROWS_PER_THREAD", "RowPipeline", "record_rows", "row_threads"]

#: Fewest rows worth a thread of their own: a thread's hand-off costs about 50 us, some
#: 100 rows of a unicycle's law.
MIN_ROWS_PER_THREAD = 2_000
#: Rows of one block of :class:`RowPipeline` (about 0.3 ms of a unicycle's law): small
#: enough that the threads end together, large enough that handing a block over (some
#: 10 us) costs little.
BLOCK_ROWS = 1_000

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
    """The pool of helper threads, with at least ``n`` of them (made on first use)."""
    global _pool, _pool_size
    with _pool_lock:
        if _pool is None or _pool_size < n:
            _pool = ThreadPoolExecutor(max_workers=n, thread_name_prefix="syncpath-rows")
            _pool_size = n
        return _pool


class RowPipeline:
    """Rows recorded by helper threads while the caller integrates further.

    The caller :meth:`feed` s the output rows whose states its last chunk left in
    ``xout``, ``pout``; the helpers (``threads - 1`` of the process's pool) record them in
    blocks of :data:`BLOCK_ROWS` as they come, and :meth:`close`, which the caller must
    call, records what is left on the calling thread too and waits for the helpers. With
    one thread, or a run of fewer rows than :data:`MIN_ROWS_PER_THREAD` per thread,
    :meth:`feed` records the rows at once on the calling thread.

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
        :data:`MIN_ROWS_PER_THREAD` per thread, no helper is started.
    threads : int, optional
        At most this many threads, the caller's included (default :func:`row_threads`).
    """

    def __init__(self, agent: int, xout: np.ndarray, pout: np.ndarray, rec: np.ndarray,
                 col: int, dcol: int, tube: float, expected: int,
                 threads: int | None = None) -> None:
        self._args = (agent, xout, pout, rec, col)
        self._dcol, self._tube = dcol, tube
        k = min(threads or row_threads(), max(1, expected // MIN_ROWS_PER_THREAD))
        self._blocks: collections.deque[tuple[int, int]] = collections.deque()
        self._ready = threading.Condition()
        self._closed = False
        self._firsts: list[int] = []
        self._helpers = [] if k <= 1 else [_executor(k - 1).submit(self._work)
                                           for _ in range(k - 1)]

    def feed(self, r0: int, r1: int) -> None:
        """Rows [r0, r1) are ready to be recorded (their states are in ``xout``)."""
        if not self._helpers:  # alone: at once, in one call
            if r1 > r0:
                self._record((r0, r1))
            return
        with self._ready:
            for a in range(r0, r1, BLOCK_ROWS):
                self._blocks.append((a, min(a + BLOCK_ROWS, r1)))
            self._ready.notify_all()

    def _take(self, wait: bool) -> tuple[int, int] | None:
        with self._ready:
            while wait and not self._blocks and not self._closed:
                self._ready.wait(timeout=1.0)
            return self._blocks.popleft() if self._blocks else None

    def _record(self, block: tuple[int, int]) -> None:
        first = int(record_rows(*self._args, block[0], block[1], self._dcol, self._tube))
        if first >= 0:
            self._firsts.append(first)

    def _work(self) -> None:
        while (block := self._take(wait=True)) is not None:
            self._record(block)

    def close(self) -> int:
        """Record every row fed and not yet recorded, on this thread too, and wait for the
        helpers. Returns the first recorded row outside the tube, or -1."""
        with self._ready:
            self._closed = True
            self._ready.notify_all()
        while (block := self._take(wait=False)) is not None:
            self._record(block)
        for f in self._helpers:
            if not f.cancel():  # a helper still queued behind another run's is not needed
                f.result()
        return min(self._firsts) if self._firsts else -1
