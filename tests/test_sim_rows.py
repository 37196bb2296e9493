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
        calls.append(args[5:7])
        return real(*args)

    monkeypatch.setattr(rows, "record_rows", spy)
    monkeypatch.setattr(rows, "row_threads", lambda: 8)
    res = syncpath.simulate(_circle(2.0, 0.001))  # 2,000 rows after row 0: one block
    assert res.ok
    assert calls == [(1, 2001)]


@pytest.mark.parametrize("n", [2_000, 4_001, 9_999])
def test_blocks_cover_the_range_once_and_the_first_row_outside_the_tube_wins(monkeypatch, n):
    seen = []

    def fake(*args):
        r0, r1 = args[5:7]
        seen.append((r0, r1))
        return r1 - 1 if r0 > 7 else -1  # every block but the first finds one at its end

    monkeypatch.setattr(rows, "record_rows", fake)
    first = rows.record_rows_parallel(0, None, None, None, 0, 7, 7 + n, 3, 0.1, threads=4)
    seen.sort()
    assert seen[0][0] == 7 and seen[-1][1] == 7 + n
    assert all(a[1] == b[0] for a, b in itertools.pairwise(seen))
    assert len(seen) == min(4, max(1, n // rows.MIN_ROWS_PER_THREAD))
    assert first == (seen[1][1] - 1 if len(seen) > 1 else -1)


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
