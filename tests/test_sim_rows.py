"""The row pass of a lone agent's dense sweep (syncpath.sim.rows) on several threads.

Each output row is the law at an interpolated state, computed from that row's own state
and parameter vector: the table must therefore be the same, to the last bit, whatever
the number of threads and wherever the blocks are cut.
"""

from __future__ import annotations

import itertools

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


def test_short_ranges_stay_on_the_calling_thread(monkeypatch):
    calls = []
    real = rows.record_rows

    def spy(*args):
        calls.append(args[-2:])
        return real(*args)

    monkeypatch.setattr(rows, "record_rows", spy)
    monkeypatch.setattr(rows, "row_threads", lambda: 8)
    res = syncpath.simulate(_circle(2.0, 0.001))  # 2,000 rows after row 0: one block
    assert res.ok
    assert calls == [(1, 2001)]


@pytest.mark.parametrize("n", [2_000, 4_001, 9_999])
def test_blocks_cover_the_range_once(monkeypatch, n):
    seen = []
    monkeypatch.setattr(rows, "record_rows", lambda *args: seen.append(args[-2:]))
    rows.record_rows_parallel(0, None, None, None, 0, 7, 7 + n, threads=4)
    seen.sort()
    assert seen[0][0] == 7 and seen[-1][1] == 7 + n
    assert all(a[1] == b[0] for a, b in itertools.pairwise(seen))
    assert len(seen) == min(4, max(1, n // rows.MIN_ROWS_PER_THREAD))


def test_row_threads_honours_numba_num_threads(monkeypatch):
    import numba

    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 1)
    assert rows.row_threads() == 1
