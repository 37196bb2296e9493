"""When a node acts: the lockstep and wall-clock schedules, and the start gate.

Under ``--clock wall`` the plants keep real time: tick k of every agent starts at the wall
time ``t0 + k T`` (Unix time, the base of the stamps), for one ``t0`` shared by the launch.
The plant publishes its state at the start of the tick and applies the newest command that
has come by its deadline, ``t0 + (k + COMMAND_DEADLINE) T``; a controller derives ``t0``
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

import gc
import os
import threading
import time
from collections.abc import Callable
from pathlib import Path

from .inbox import NodeTimeoutError

__all__ = ["COMMAND_DEADLINE", "NEIGHBOUR_DEADLINE", "DirectoryGate", "ThreadGate",
           "WallSchedule", "freeze_heap", "sleep_until"]

#: Fraction of the period by which a plant must have its command.
COMMAND_DEADLINE = 0.8
#: Fraction of the period a controller waits for its neighbours' messages of the instant.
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


def sleep_until(t: float) -> float:
    """Sleep until wall time t (s); return how late the wake-up is (s, >= 0; Linux wakes a
    sleeper about 0.1 ms after its time)."""
    left = t - time.time()
    while left > 0:
        time.sleep(left)
        left = t - time.time()
    return -left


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
        return self.t0 + (k + COMMAND_DEADLINE) * self.period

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
