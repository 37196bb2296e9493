"""When a node acts: the lockstep and wall-clock schedules, and the start gate.

Under ``--clock wall`` the plants keep real time: tick k of every agent starts at the wall
time ``t0 + k T`` (Unix time, the base of the stamps), for one ``t0`` shared by the launch.
The plant publishes its state at the start of the tick and applies the newest command that
has come by its deadline, ``t0 + (k + 1) T`` less the time it keeps to integrate the tick
(``COMMAND_RESERVE``: 0.3 ms, at most 0.2 T); a controller derives ``t0``
from its plant's first state (tick 0), waits for its neighbours' messages of the instant
until ``t0 + (k + NEIGHBOUR_DEADLINE) T`` at most, and is late when its command goes out
after the plant's deadline.

The start gate gives the plants their common ``t0`` once every node is ready (its endpoints
matched, its kernels warmed up): threads share one object, processes a directory of the
launcher's in which each node leaves a file and the launcher then writes the start time.
The controllers pass the gate too, so that tick 0 never finds one still starting (before,
the first 5-6 ticks of each agent missed their deadline at 200 Hz).
"""

from __future__ import annotations

import ctypes
import gc
import os
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .inbox import NodeTimeoutError

__all__ = [
    "COMMAND_RESERVE",
    "COMMAND_RESERVE_SHARE",
    "NEIGHBOUR_DEADLINE",
    "DirectoryGate",
    "SlackCollector",
    "ThreadGate",
    "WallSchedule",
    "freeze_heap",
    "latency_figures",
    "sleep_until",
    "tighten_timer_slack",
]

#: Time a plant keeps at the end of each tick to integrate it before its next state is
#: due (s): the command of tick k is due at ``t0 + (k + 1) T - reserve``, with the reserve
#: this or ``COMMAND_RESERVE_SHARE`` of the period, whichever is less. One tick of the
#: plants of the bundled scenarios integrates in 0.05-0.15 ms on the standard machine.
COMMAND_RESERVE = 0.3e-3
#: Largest share of the period kept for the integration (a short period).
COMMAND_RESERVE_SHARE = 0.2
#: Share of the period a controller waits for its neighbours' messages of the instant.
#: (Waiting up to 1 ms before the plant's deadline instead, 3.7 ms at 200 Hz, halved the
#: waits that ran out but doubled the deadline misses in a 60 s run on the standard machine.)
NEIGHBOUR_DEADLINE = 0.5
#: Seconds between the last plant being ready and tick 0 (time to reach every node).
START_MARGIN = 0.3


def freeze_heap() -> None:
    """Collect, then exempt every object alive now from the garbage collector's scans.

    A node's heap holds numba, numpy and the scenario's objects, hundreds of thousands of
    them; a full collection in the middle of a real-time loop would scan them all. After
    this, the collector scans only what the loop allocates (messages, small arrays)."""
    gc.collect()
    gc.freeze()


class SlackCollector:
    """Python's cyclic garbage collection taken out of the real-time path of a node.

    Inside ``with SlackCollector() as gcs:`` the automatic collector is off, and
    ``gcs.collect()``, which a node calls once its tick's deadline work is done (a
    controller once its command has gone, a plant once it has integrated the tick), runs
    the collection CPython would have run by then: the oldest generation whose count is
    over its threshold, as CPython chooses. A collection then never falls between a state
    and its command. The collector is process-wide: nodes that are threads of one process
    share it, and it is back on when the last of them leaves.
    """

    _lock = threading.Lock()
    _users = 0
    _was_enabled = True

    def __enter__(self) -> SlackCollector:
        with SlackCollector._lock:
            if SlackCollector._users == 0:
                SlackCollector._was_enabled = gc.isenabled()
                gc.disable()
            SlackCollector._users += 1
        return self

    def __exit__(self, *exc: object) -> None:
        with SlackCollector._lock:
            SlackCollector._users -= 1
            if SlackCollector._users == 0 and SlackCollector._was_enabled:
                gc.enable()

    @staticmethod
    def collect() -> int:
        """Collect what is due now; return the generation collected, or -1 for none."""
        counts, limits = gc.get_count(), gc.get_threshold()
        due = [g for g in range(len(counts)) if limits[g] > 0 and counts[g] > limits[g]]
        if not due:
            return -1
        gc.collect(due[-1])
        return due[-1]


def tighten_timer_slack() -> None:
    """Let the kernel wake the calling thread as close to its timers as it can.

    Linux delays a normal thread's timer wake-ups by up to its *timer slack* (50 us by
    default) to batch them; a real-time loop wants its tick, so the slack is set to 1 ns
    (``prctl(PR_SET_TIMERSLACK)``, per thread). Elsewhere, or if the call fails, nothing
    changes."""
    if not sys.platform.startswith("linux"):
        return
    try:
        ctypes.CDLL(None, use_errno=True).prctl(29, 1, 0, 0, 0)  # PR_SET_TIMERSLACK
    except (OSError, AttributeError):
        pass


def sleep_until(t: float) -> float:
    """Sleep until wall time t (s); return how late the wake-up is (s, >= 0; Linux wakes a
    sleeper about 0.1 ms after its time)."""
    left = t - time.time()
    while left > 0:
        time.sleep(left)
        left = t - time.time()
    return -left


def latency_figures(name: str, seconds: np.ndarray) -> dict[str, float]:
    """Percentiles of per-tick times after the ticks' starts: ``NAME_p50_ms``,
    ``NAME_p99_ms`` and ``NAME_max_ms`` (ms) over the finite entries of ``seconds`` (a
    nan is a tick at which the event did not happen); nothing when there are none."""
    a = np.asarray(seconds, dtype=float)
    a = a[np.isfinite(a)] * 1e3
    if a.size == 0:
        return {}
    return {f"{name}_p50_ms": float(np.percentile(a, 50)),
            f"{name}_p99_ms": float(np.percentile(a, 99)), f"{name}_max_ms": float(a.max())}


class WallSchedule:
    """Tick times of a wall-clock launch.

    Parameters
    ----------
    t0 : float
        Unix time (s) of tick 0.
    period : float
        The tick T (s).
    """

    def __init__(self, t0: float, period: float) -> None:
        self.t0 = float(t0)
        self.period = float(period)

    def start(self, k: int) -> float:
        """Wall time (s) at which tick k starts (its stamp)."""
        return self.t0 + k * self.period

    def command_deadline(self, k: int) -> float:
        """Wall time (s) by which the plant must have the command of tick k."""
        reserve = min(COMMAND_RESERVE, COMMAND_RESERVE_SHARE * self.period)
        return self.t0 + (k + 1) * self.period - reserve

    def neighbour_deadline(self, k: int) -> float:
        """Wall time (s) until which a controller waits for its neighbours at tick k."""
        return self.t0 + (k + NEIGHBOUR_DEADLINE) * self.period

    def tick_of(self, stamp: float) -> int:
        """The tick a stamp (s) belongs to."""
        return round((stamp - self.t0) / self.period)


class ThreadGate:
    """The start gate of nodes that are threads of one process."""

    def __init__(self, n: int) -> None:
        self._n = n
        self._ready = 0
        self._t0: float | None = None
        self._cond = threading.Condition()

    def wait(self, name: str, timeout: float, keep_alive: Callable[[], None]) -> float:
        """Say that ``name`` is ready; return t0 once all are."""
        with self._cond:
            self._ready += 1
            if self._ready == self._n:
                self._t0 = time.time() + START_MARGIN
                self._cond.notify_all()
            deadline = time.monotonic() + timeout
            while self._t0 is None:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise NodeTimeoutError(f"{self._ready} of {self._n} nodes were ready "
                                           f"within {timeout:g} s; {name} did not start")
                self._cond.wait(min(left, 0.05))
                keep_alive()
            return self._t0


class DirectoryGate:
    """The start gate of node processes: ``DIR/ready.NAME`` files, then ``DIR/start``."""

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.dir = Path(directory)

    def wait(self, name: str, timeout: float, keep_alive: Callable[[], None]) -> float:
        """Leave ``ready.NAME``; return the t0 the launcher writes into ``start``."""
        (self.dir / f"ready.{name}").write_text("ready\n")
        start = self.dir / "start"
        deadline = time.monotonic() + timeout
        while not start.exists():
            if time.monotonic() > deadline:
                raise NodeTimeoutError(f"no start time in {self.dir} within {timeout:g} s")
            keep_alive()
            time.sleep(0.005)
        return float(start.read_text())

    @staticmethod
    def open(directory: str | os.PathLike[str], names: list[str], timeout: float,
             alive: Callable[[], bool]) -> float:
        """The launcher's side: once every plant is ready, write the start time."""
        d = Path(directory)
        deadline = time.monotonic() + timeout
        while not all((d / f"ready.{n}").exists() for n in names):
            if time.monotonic() > deadline or not alive():
                missing = [n for n in names if not (d / f"ready.{n}").exists()]
                raise NodeTimeoutError(f"the nodes {', '.join(missing)} were not ready "
                                       f"within {timeout:g} s")
            time.sleep(0.005)
        t0 = time.time() + START_MARGIN
        part = d / ".start.part"
        part.write_text(repr(t0))
        os.replace(part, d / "start")
        return t0
