"""The wall-clock schedule of a launch: deadlines, the collector kept out of the real-time
path, per-tick latency figures, real-time scheduling (``syncpath.launch.schedule``)."""

from __future__ import annotations

import gc
import json
import os
import subprocess
import sys
import threading
import weakref

import numpy as np
import pytest

from syncpath.launch import schedule
from syncpath.launch.schedule import (
    NEIGHBOUR_DEADLINE_RT,
    SlackCollector,
    WallSchedule,
    enter_realtime,
    latency_figures,
    realtime_counts,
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


def test_real_time_share_waits_longer_for_neighbours_and_before_the_command():
    s = WallSchedule(0.0, 5e-3, NEIGHBOUR_DEADLINE_RT)
    assert s.neighbour_deadline(4) - s.start(4) == pytest.approx(3.5e-3, abs=1e-12)
    assert s.neighbour_deadline(4) < s.command_deadline(4)


def _may_be_real_time() -> bool:
    import resource

    return os.geteuid() == 0 or resource.getrlimit(resource.RLIMIT_RTPRIO)[0] >= 7


# A child process (the test process itself stays normally scheduled): a thread started
# before the switch and one started after, then every thread's policy and priority.
_CHILD = """
import json, os, threading, time
from syncpath.launch.schedule import enter_realtime
stop = threading.Event()
before = threading.Thread(target=stop.wait, daemon=True); before.start()
why = enter_realtime(7, whole_process={whole})
after = threading.Thread(target=stop.wait, daemon=True); after.start()
time.sleep(0.05)
tids = [int(t) for t in os.listdir("/proc/self/task")]
print(json.dumps({{"why": why, "main": threading.get_native_id(),
                  "threads": {{t: [os.sched_getscheduler(t), os.sched_getparam(t).sched_priority]
                              for t in tids}}}}))
stop.set()
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SCHED_FIFO is Linux's")
@pytest.mark.parametrize("whole", [True, False])
def test_enter_realtime_switches_the_threads_of_the_process(whole):
    if not _may_be_real_time():
        pytest.skip("this user may not use SCHED_FIFO (not root, RLIMIT_RTPRIO < 7)")
    out = subprocess.run([sys.executable, "-c", _CHILD.format(whole=whole)], check=True,
                         capture_output=True, text=True, timeout=60).stdout
    r = json.loads(out)
    assert r["why"] is None
    threads = {int(t): v for t, v in r["threads"].items()}
    assert len(threads) >= 3
    fifo = {t for t, (policy, prio) in threads.items()
            if policy == os.SCHED_FIFO and prio == 7}
    if whole:  # every thread, the one started before included and the one after inherits
        assert fifo == set(threads)
    else:  # the caller, and the thread it started afterwards (inherited); not the other
        assert r["main"] in fifo and len(fifo) == 2
        others = set(threads) - fifo
        assert all(threads[t][0] == os.SCHED_OTHER for t in others)


def test_enter_realtime_refused_says_why_and_undoes_what_it_did(monkeypatch):
    """A refusal part-way (the second thread) switches the first one back, and the reason
    names the priority and what the process lacks."""
    policies: dict[int, tuple[int, int]] = {}
    calls = []

    def setscheduler(tid, policy, param):
        calls.append((tid, policy, param.sched_priority))
        if len(calls) == 2:
            raise PermissionError(1, "Operation not permitted")
        policies[tid] = (policy, param.sched_priority)

    monkeypatch.setattr(os, "listdir", lambda path: ["101", "102"] if "task" in str(path)
                        else [])
    monkeypatch.setattr(os, "sched_getscheduler", lambda tid: os.SCHED_OTHER)
    monkeypatch.setattr(os, "sched_getparam", lambda tid: os.sched_param(0))
    monkeypatch.setattr(os, "sched_setscheduler", setscheduler)
    why = enter_realtime(42, whole_process=True)
    assert why is not None and "priority 42" in why and "not permitted" in why
    assert "CAP_SYS_NICE" in why
    assert calls[0] == (101, os.SCHED_FIFO, 42) and calls[-1] == (101, os.SCHED_OTHER, 0)
    assert policies[101] == (os.SCHED_OTHER, 0)
    assert realtime_counts(True, 42, why) == {"rt_priority": 0, "realtime_error": why}
    assert realtime_counts(True, 42, None) == {"rt_priority": 42}
    assert realtime_counts(False, 42, None) == {}


def test_rt_priority_zero_leaves_scheduling_alone(monkeypatch):
    from contextlib import ExitStack

    monkeypatch.setattr(schedule, "enter_realtime", lambda *a, **k: pytest.fail("called"))
    monkeypatch.setattr(gc, "freeze", lambda: None)  # the test process's heap stays as is
    with ExitStack() as stack:
        gcs, why = schedule.enter_wall_loop(stack, 0)
        assert why is None and not gc.isenabled()
        assert isinstance(gcs, SlackCollector)
    assert gc.isenabled()


def test_launch_time_takes_round_tripped_tick_stamps_as_the_ticks_starts():
    """Stamps of tick starts near 1.8e9 s, through the ROS time type (nanoseconds) and
    back, come back up to 2.4e-7 s off; ``launch_time`` gives exactly k T for them, and the
    time since tick 0 for any other stamp."""
    from syncpath.runtime.ros_types import time_from_seconds, time_to_seconds

    s = WallSchedule(1.79e9 + 0.123456789, 5e-3)
    off = []
    for k in range(0, 20_000, 7):
        stamp = time_to_seconds(time_from_seconds(s.start(k)))
        off.append(abs(stamp - s.start(k)))
        assert s.launch_time(stamp) == k * 5e-3
    assert max(off) > 0.0  # the round trip does move them
    assert s.launch_time(s.start(10) + 1e-3) == pytest.approx(10 * 5e-3 + 1e-3, abs=5e-7)
