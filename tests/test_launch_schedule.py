"""The wall-clock schedule of a launch: deadlines, the collector kept out of the real-time
path, per-tick latency figures (``syncpath.launch.schedule``)."""

from __future__ import annotations

import gc
import threading
import weakref

import numpy as np
import pytest

from syncpath.launch.schedule import (
    SlackCollector,
    WallSchedule,
    latency_figures,
    tighten_timer_slack,
)


@pytest.mark.parametrize("rate, deadline, neighbours", [
    # 200 Hz: the plant keeps 0.3 ms to integrate; neighbours until half the period
    (200.0, 5e-3 - 0.3e-3, 2.5e-3),
    # 1 kHz: the reserve is capped at 0.2 T
    (1000.0, 0.8e-3, 0.5e-3),
    # 10 Hz, as the wall-clock tests' plants
    (10.0, 0.1 - 0.3e-3, 0.05),
])
def test_deadlines_within_a_tick(rate, deadline, neighbours):
    T = 1.0 / rate
    s = WallSchedule(1000.0, T)
    for k in (0, 1, 12_345):
        assert s.start(k) == pytest.approx(1000.0 + k * T, abs=1e-9)
        assert s.command_deadline(k) - s.start(k) == pytest.approx(deadline, abs=1e-9)
        assert s.neighbour_deadline(k) - s.start(k) == pytest.approx(neighbours, abs=1e-9)
        # the order of a tick: start < neighbours < command < next start
        assert s.start(k) < s.neighbour_deadline(k) < s.command_deadline(k) < s.start(k + 1)
        assert s.tick_of(s.start(k) + 0.4 * T) == k


def test_collector_is_off_inside_and_back_after_the_last_user():
    assert gc.isenabled()
    outer, inner = SlackCollector(), SlackCollector()
    with outer:
        assert not gc.isenabled()
        with inner:  # a second node thread of the same process
            assert not gc.isenabled()
        assert not gc.isenabled()  # one user is still in its real-time loop
    assert gc.isenabled()


def test_collector_left_off_stays_off():
    gc.disable()
    try:
        with SlackCollector():
            pass
        assert not gc.isenabled()  # it was off before: not switched on behind the caller
    finally:
        gc.enable()


def test_collector_collects_garbage_cycles_when_due():
    """With the collector off, cycles pile up; collect() frees them once gen 0 is over its
    threshold, and does nothing while it is not."""

    class Node:
        def __init__(self) -> None:
            self.me = self

    with SlackCollector() as gcs:
        gc.collect()
        assert gcs.collect() == -1  # nothing due right after a full collection
        probe = Node()
        alive = threading.Event()
        ref = weakref.ref(probe, lambda _r: alive.set())
        del probe
        assert ref() is not None  # a cycle: reference counting alone does not free it
        junk = [Node() for _ in range(gc.get_threshold()[0] + 10)]
        del junk
        assert gcs.collect() >= 0
        assert ref() is None and alive.is_set()


def test_latency_figures_skip_ticks_without_the_event():
    a = np.array([1e-3, 2e-3, np.nan, 3e-3, 4e-3])
    f = latency_figures("command_latency", a)
    assert f["command_latency_p50_ms"] == pytest.approx(2.5)
    assert f["command_latency_max_ms"] == pytest.approx(4.0)
    assert f["command_latency_p99_ms"] == pytest.approx(float(np.percentile([1, 2, 3, 4], 99)))
    assert latency_figures("x", np.array([np.nan])) == {}


def test_timer_slack_is_tightened_on_linux():
    import sys

    tighten_timer_slack()
    if sys.platform.startswith("linux"):
        import ctypes

        assert ctypes.CDLL(None).prctl(30, 0, 0, 0, 0) == 1  # PR_GET_TIMERSLACK, in ns
