"""The row pass of a lone agent's dense sweep (syncpath.sim.rows) on several threads.

Each output row is the law at an interpolated state, computed from that row's own state
and parameter vector: the table must therefore be the same, to the last bit, whatever
the number of threads and wherever the blocks are cut.
"""

from __future__ import annotations

import itertools
import threading
import time

import numpy as np
import pytest

import syncpath
from syncpath.scenario import bundled
from syncpath.sim import rows


def _circle(t_final: float, output_dt: float) -> dict:
    data = bundled.read("circle-regular")
    data["simulation"].update(t_final=t_final, output_dt=output_dt)
    return data


def _with_threads(monkeypatch, n: int, data: dict):
    monkeypatch.setattr(rows, "row_threads", lambda: n)
    return syncpath.simulate(data)


def test_rows_are_the_same_on_one_two_and_five_threads(monkeypatch):
    data = _circle(20.0, 0.001)  # 20,001 rows: blocks of 10,000 and of 4,000
    ref = _with_threads(monkeypatch, 1, data)
    for n in (2, 5):
        got = _with_threads(monkeypatch, n, data)
        assert got.signals.keys() == ref.signals.keys()
        for k in ref.signals:
            assert np.array_equal(got.signals[k], ref.signals[k]), (n, k)


def test_short_runs_stay_on_the_calling_thread(monkeypatch):
    calls = []
    real = rows.record_rows

    def spy(*args):
        calls.append((threading.current_thread() is threading.main_thread(), *args[5:7]))
        return real(*args)

    monkeypatch.setattr(rows, "record_rows", spy)
    monkeypatch.setattr(rows, "row_threads", lambda: 8)
    res = syncpath.simulate(_circle(2.0, 0.001))  # 2,000 rows after row 0: no helper
    assert res.ok
    assert all(main for main, _, _ in calls)
    spans = sorted((r0, r1) for _, r0, r1 in calls)
    assert spans[0][0] == 1 and spans[-1][1] == 2001
    assert all(a[1] == b[0] for a, b in itertools.pairwise(spans))


def _fake_rows(monkeypatch, seen):
    def fake(*args):
        r0, r1 = args[5:7]
        seen.append((r0, r1, threading.current_thread().name))
        return r1 - 1 if r0 > 7 else -1  # every block but the first finds one at its end

    monkeypatch.setattr(rows, "record_rows", fake)


@pytest.mark.parametrize("n", [2_000, 4_001, 9_999])
def test_blocks_cover_the_rows_fed_once_and_the_first_row_outside_the_tube_wins(monkeypatch, n):
    seen: list = []
    _fake_rows(monkeypatch, seen)
    pipe = rows.RowPipeline(0, None, None, None, 0, 3, 0.1, expected=n, threads=4)
    cut = 7 + n // 3
    pipe.feed(7, cut)  # as a chunk of the sweep leaves them
    pipe.feed(cut, cut)
    pipe.feed(cut, 7 + n)
    first = pipe.close()
    spans = sorted((r0, r1) for r0, r1, _ in seen)
    assert spans[0][0] == 7 and spans[-1][1] == 7 + n
    assert all(a[1] == b[0] for a, b in itertools.pairwise(spans))
    helpers = min(4, n // rows.MIN_ROWS_PER_THREAD) - 1
    if helpers:
        assert all(r1 - r0 <= rows.BLOCK_ROWS for r0, r1 in spans)
    else:  # alone: each range fed in one call
        assert spans == [(7, cut), (cut, 7 + n)]
    assert first == (spans[1][1] - 1 if len(spans) > 1 else -1)


def test_helpers_record_rows_before_the_caller_closes_the_pipeline(monkeypatch):
    """The point of the pipeline: rows of a chunk are recorded while the caller goes on
    integrating (here: before it calls close)."""
    seen: list = []
    _fake_rows(monkeypatch, seen)
    pipe = rows.RowPipeline(0, None, None, None, 0, 3, 0.1, expected=10_000, threads=2)
    try:
        pipe.feed(1, 1 + rows.BLOCK_ROWS)
        for _ in range(1000):  # at most 10 s
            if seen:
                break
            time.sleep(0.01)
        assert seen and seen[0][2].startswith("syncpath-rows")
    finally:
        pipe.close()


def test_an_interrupt_between_chunks_keeps_every_integrated_row(monkeypatch):
    """SIGINT (KeyboardInterrupt) after a chunk of the sweep: the run stops as
    interrupted, and every row it integrated is recorded and equal to the full run's."""
    from syncpath.sim.result import SimulationError

    data = _circle(20.0, 0.001)
    full = syncpath.simulate(data)
    calls = [0]
    real = rows.RowPipeline.feed

    def feed(self, r0, r1):
        real(self, r0, r1)
        calls[0] += 1
        if calls[0] == 4:  # the fourth chunk's rows are fed: Ctrl-C
            raise KeyboardInterrupt

    monkeypatch.setattr(rows.RowPipeline, "feed", feed)
    with pytest.raises(SimulationError, match="interrupted") as info:
        syncpath.simulate(data)
    res = info.value.result
    n = res.t.size
    assert 100 < n < full.t.size
    for k in ("vehicle.x1", "vehicle.u1", "vehicle.xi1", "vehicle.dist"):
        assert np.array_equal(res.signals[k], full.signals[k][:n]), k


def test_the_tube_check_of_the_row_pass_stops_where_a_scan_of_the_rows_does(monkeypatch):
    """A start that leaves its tube (0.9 m outside the unit circle, whose reach is 1 m,
    heading away at 0.6 m/s: it stops at t = 0.222 s): the run's last row is the first one
    outside, found by the row pass."""
    from syncpath.sim.loops import first_out_of_tube
    from syncpath.sim.result import SimulationError

    data = _circle(5.0, 0.001)
    data["agents"]["vehicle"]["initial_state"] = [1.9, 0.0, 0.0, 0.6]
    with pytest.raises(SimulationError, match="left the tube") as info:
        _with_threads(monkeypatch, 2, data)
    res = info.value.result
    d = res.signals["vehicle.dist"]
    assert d.size > 10 and d[-1] >= 1.0 and np.all(d[:-1] < 1.0)
    scan = first_out_of_tube(d[:, None].copy(), 0, d.size, np.array([0]), np.array([1.0]))
    assert scan == d.size - 1


def test_row_threads_honours_numba_num_threads(monkeypatch):
    import numba

    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 1)
    assert rows.row_threads() == 1


def _helper_free(timeout: float = 10.0) -> bool:
    """Whether the row pool's threads are free: a trivial task runs within ``timeout``."""
    pool = rows._pool
    return pool is None or pool.submit(lambda: True).result(timeout=timeout)


def test_an_error_out_of_a_chunk_leaves_no_helper_behind(monkeypatch):
    """An exception other than SIGINT out of the driver (here MemoryError from the 4th
    engine call) propagates, and the pool's threads are free again: the next run still
    records rows on a helper (before, the helper waited for its pipeline for good, later
    runs lost it and the process hung at exit)."""
    from syncpath.sim import simulator

    data = _circle(20.0, 0.001)
    syncpath.simulate(data)
    real = simulator.engine
    calls = [0]

    def engine(*args):
        calls[0] += 1
        if calls[0] == 4:
            raise MemoryError("injected")
        return real(*args)

    monkeypatch.setattr(simulator, "engine", engine)
    with pytest.raises(MemoryError, match="injected"):
        syncpath.simulate(data)
    monkeypatch.setattr(simulator, "engine", real)
    assert _helper_free()
    names = []
    record = rows.record_rows

    def spy(*args):
        names.append(threading.current_thread().name)
        return record(*args)

    monkeypatch.setattr(rows, "record_rows", spy)
    monkeypatch.setattr(rows, "row_threads", lambda: 2)
    assert syncpath.simulate(data).ok
    assert any(n.startswith("syncpath-rows") for n in names)


@pytest.mark.parametrize("when", ["before", "after"])
def test_sigint_while_the_caller_records_a_block_loses_no_row(monkeypatch, when):
    """SIGINT arriving while the calling thread records a block (raised before or after
    that block's rows are written): the run stops as interrupted, and every row up to the
    stop is recorded, equal to the full run's (before, that block was lost: NaN rows, or a
    tube exit in it unseen)."""
    from syncpath.sim.result import SimulationError

    data = _circle(20.0, 0.001)
    monkeypatch.setattr(rows, "row_threads", lambda: 2)
    full = syncpath.simulate(data)
    real = rows.record_rows
    armed = [True]

    def record(*args):
        main = threading.current_thread() is threading.main_thread()
        hit = main and armed[0] and args[6] - args[5] == rows.BLOCK_ROWS and args[5] > 1
        if hit and when == "before":
            armed[0] = False
            raise KeyboardInterrupt
        first = real(*args)
        if hit:
            armed[0] = False
            raise KeyboardInterrupt
        return first

    monkeypatch.setattr(rows, "record_rows", record)
    with pytest.raises(SimulationError, match="interrupted") as info:
        syncpath.simulate(data)
    assert not armed[0]  # the interrupt came
    res = info.value.result
    n = res.t.size
    assert rows.BLOCK_ROWS < n <= full.t.size
    for k in ("vehicle.x1", "vehicle.u1", "vehicle.xi1", "vehicle.dist"):
        assert np.array_equal(res.signals[k], full.signals[k][:n]), k


def test_a_helper_error_reaches_close_even_after_later_feeds(monkeypatch):
    """An error inside a helper (its block then stays unrecorded) is raised by close, also
    when further rows were fed after it (before, feeding forgot finished helpers and their
    errors, and close returned as if every row were written)."""
    def fake(*args):
        if threading.current_thread() is not threading.main_thread():
            raise ZeroDivisionError("in a helper")
        return -1

    monkeypatch.setattr(rows, "record_rows", fake)
    pipe = rows.RowPipeline(0, None, None, None, 0, 3, 0.1, expected=10_000, threads=2)
    pipe.feed(1, 1 + rows.BLOCK_ROWS)
    for _ in range(1000):  # at most 10 s for the helper to fail
        with pipe._done:
            if pipe._errors:
                break
        time.sleep(0.01)
    pipe.feed(1 + rows.BLOCK_ROWS, 1 + 2 * rows.BLOCK_ROWS)
    with pytest.raises(ZeroDivisionError, match="in a helper"):
        pipe.close()


def test_a_larger_pool_leaves_the_smaller_one_usable():
    """A run that needs more helpers than the pool has gets a new pool; a pipeline that
    took the old one still submits to it (it was shut down: 'cannot schedule new futures
    after shutdown')."""
    small = rows._executor(1)
    rows._executor(rows._pool_size + 1)
    assert small.submit(lambda: 7).result(timeout=10) == 7
