"""Output rows of a lone agent's dense sweep, recorded on all cores.

A dense sweep (:func:`.loops.solo_dense`) integrates with steps set by accuracy alone and
leaves, for every output instant inside a step, the interpolated state and the parameter
vector of that moment in its work arrays ``xout`` and ``pout``. Each row is then the
agent's control law evaluated at that state (inputs, normal-form coordinates, distance:
:func:`~syncpath.agent.kernels.record_row`), and at one row per millisecond the rows cost
several times more than the integration itself. A row depends only on its own ``xout[r]``
and ``pout[r]`` (the law starts its projection from the hint of ``pout[r]`` and restores
it), so the rows are independent: :func:`record_rows` releases the GIL and
:func:`record_rows_parallel` splits a range of rows between threads. Each row is the same
computation on the same numbers whatever the split, so the table does not depend on the
number of threads.
"""

from __future__ import annotations

import itertools
import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np
from numba import carray, njit

from ..agent import records as pk
from ..agent.kernels import record_row
from ..kernel_types import as_fptr

__all__ = ["BLOCKS_PER_THREAD", "MIN_ROWS_PER_THREAD", "record_rows", "record_rows_parallel",
           "row_threads"]

#: Fewest rows worth a thread of their own: a thread's hand-off costs about 50 us, some
#: 100 rows of a unicycle's law.
MIN_ROWS_PER_THREAD = 2_000
#: Blocks of rows per thread, taken in turn (at most one per MIN_ROWS_PER_THREAD rows).
BLOCKS_PER_THREAD = 8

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


def record_rows_parallel(agent: int, xout: np.ndarray, pout: np.ndarray, rec: np.ndarray,
                         col: int, r0: int, r1: int, dcol: int, tube: float,
                         threads: int | None = None) -> int:
    """:func:`record_rows` over [r0, r1), split into contiguous blocks that the threads take
    in turn (:data:`BLOCKS_PER_THREAD` per thread).

    Parameters
    ----------
    agent : int
        Address of the agent's packed record (kept alive by the caller).
    xout, pout : ndarray, shapes (rows, n_x) and (rows, n_par)
        States and parameter vectors at the output instants.
    rec : ndarray, shape (rows, width)
        The run's rows; row r is written from column ``col``.
    r0, r1 : int
        The rows to record.
    dcol : int
        The column of the agent's distance to its curve (m).
    tube : float
        The radius of its tube (m).
    threads : int, optional
        At most this many threads (default :func:`row_threads`); fewer when the range is
        short (:data:`MIN_ROWS_PER_THREAD`).

    Returns
    -------
    int
        The first recorded row outside the tube, or -1.
    """
    n = r1 - r0
    if n <= 0:
        return -1
    k = min(threads or row_threads(), max(1, n // MIN_ROWS_PER_THREAD))
    if k <= 1:
        return int(record_rows(agent, xout, pout, rec, col, r0, r1, dcol, tube))
    # blocks taken in turn from a shared counter, several per thread: a thread whose core is
    # busy with other work takes fewer (with one block per thread, the pass waited for the
    # slower thread, and on a shared machine two threads were at times no faster than one)
    n_blocks = min(BLOCKS_PER_THREAD * k, max(k, n // MIN_ROWS_PER_THREAD))
    bounds = [r0 + (n * i) // n_blocks for i in range(n_blocks + 1)]
    taken = itertools.count()  # next() is atomic under the GIL
    firsts: list[int] = []

    def take() -> None:
        while (i := next(taken)) < n_blocks:
            first = int(record_rows(agent, xout, pout, rec, col, bounds[i], bounds[i + 1],
                                    dcol, tube))
            if first >= 0:
                firsts.append(first)

    pool = _executor(k - 1)
    futures = [pool.submit(take) for _ in range(k - 1)]
    try:
        take()  # the calling thread works too
    finally:
        for f in futures:
            f.result()
    return min(firsts) if firsts else -1
