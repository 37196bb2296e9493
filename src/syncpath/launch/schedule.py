"""When a node acts: the lockstep and wall-clock schedules, and the start gate.

Under ``--clock wall`` the plants keep real time: tick k of every agent starts at the wall
time ``t0 + k T`` (Unix time, the base of the stamps), for one ``t0`` shared by the launch.
The plant publishes its state at the start of the tick and applies the newest command that
has come by its deadline, ``t0 + (k + 1) T`` less the time it keeps to integrate the tick
(``COMMAND_RESERVE``: 0.3 ms, at most 0.2 T); a controller derives ``t0``
from its plant's first state (tick 0), waits for its neighbours' messages of the instant
until ``t0 + (k + NEIGHBOUR_DEADLINE) T`` at most (``NEIGHBOUR_DEADLINE_RT`` under
``SCHED_FIFO``), and is late when its command goes out after the plant's deadline.

Before its loop, a wall-clock node freezes its heap, tightens its timer slack, takes the
garbage collection out of the tick's critical path and, when asked (``--rt-priority N``),
runs every thread of its process under ``SCHED_FIFO`` at priority N
(:func:`enter_wall_loop`).

The start gate gives the plants their common ``t0`` once every node is ready (its endpoints
matched, its kernels warmed up): threads share one object, processes a directory of the
launcher's in which each node leaves a file and the launcher then writes the start time.
The controllers pass the gate too, so that tick 0 never finds one still starting (before,
the first 5-6 ticks of each agent missed their deadline at 200 Hz).
"""

from __future__ import annotations

import contextlib
import ctypes
import gc
import os
import sys
import threading
import time
from collections.abc import Callable
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import numpy as np

from .inbox import NodeTimeoutError

__all__ = [
    "COMMAND_RESERVE",
    "COMMAND_RESERVE_SHARE",
    "NEIGHBOUR_DEADLINE",
    "NEIGHBOUR_DEADLINE_RT",
    "RT_PRIORITY_MAX",
    "DirectoryGate",
    "SlackCollector",
    "ThreadGate",
    "WallSchedule",
    "enter_realtime",
    "enter_wall_loop",
    "freeze_heap",
    "latency_figures",
    "realtime_counts",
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
#: The same share for a controller that runs under ``SCHED_FIFO`` (``--rt-priority``): it
#: is not preempted between the neighbours' message and its command (0.5-1 ms at p99 on the
#: standard machine), so it can wait longer. At 200 Hz, 3.5 ms of the 4.7 ms before the
#: plant's deadline: no wait ran out and no deadline was missed in four runs (2 x 30 s,
#: 2 x 60 s), where 0.5 left 1-8 waits per run that ran out.
NEIGHBOUR_DEADLINE_RT = 0.7
#: Highest ``SCHED_FIFO`` priority (Linux; ``--rt-priority`` takes 1 to this).
RT_PRIORITY_MAX = 99
#: Largest distance (s) of a stamp from a tick's start for it to be taken as that start
#: (:meth:`WallSchedule.launch_time`): far above the rounding of Unix-time stamps (< 1e-6
#: s), far below any period.
STAMP_SNAP = 1e-6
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


def enter_realtime(priority: int, *, whole_process: bool) -> str | None:
    """Run the calling node under ``SCHED_FIFO`` at ``priority`` (1-99), as real-time robot
    software does (ros2_control's ``thread_priority``).

    A thread of this policy preempts every normally scheduled thread as soon as it wakes,
    so the node's wake-ups no longer wait behind the other nodes' time slices on a shared
    core; between themselves, real-time threads of one priority run until they block.
    With ``whole_process`` every thread of the process is switched (the middleware's
    receive and event threads deliver the node's messages); otherwise only the calling
    thread (a node that is a thread of a larger process). Threads started later inherit
    the policy of the thread that starts them.

    Parameters
    ----------
    priority : int
        ``SCHED_FIFO`` priority, 1 (lowest) to 99.
    whole_process : bool
        Switch every thread of this process, not only the calling one.

    Returns
    -------
    str or None
        None when done; otherwise why not (not Linux, or not permitted: the process needs
        ``CAP_SYS_NICE`` or an ``RLIMIT_RTPRIO`` of at least ``priority``). Threads
        switched before a refusal are switched back.
    """
    if not hasattr(os, "sched_setscheduler") or not sys.platform.startswith("linux"):
        return "real-time scheduling needs Linux"
    me = threading.get_native_id()
    tids = [me]
    if whole_process:
        try:
            tids = [int(t) for t in os.listdir("/proc/self/task")]
        except OSError as exc:
            return f"cannot list the threads of this process: {exc.strerror or exc}"
    done: list[tuple[int, int, os.sched_param]] = []
    try:
        for tid in tids:
            try:
                before = (os.sched_getscheduler(tid), os.sched_getparam(tid))
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
            except ProcessLookupError:  # a thread that ended in between
                continue
            done.append((tid, *before))
    except OSError as exc:
        for tid, policy, param in done:
            with contextlib.suppress(OSError):
                os.sched_setscheduler(tid, policy, param)
        reason = "not permitted" if isinstance(exc, PermissionError) else exc.strerror or exc
        return (f"SCHED_FIFO priority {priority}: {reason} (needs CAP_SYS_NICE, e.g. root, "
                f"or an rtprio limit of at least {priority} in limits.conf)")
    return None


def enter_wall_loop(stack: ExitStack, rt_priority: int = 0, *,
                    whole_process: bool = True) -> tuple[SlackCollector, str | None]:
    """Make the calling node ready for its real-time loop, once its warm-up is done.

    Freezes the heap (:func:`freeze_heap`), sets the timer slack to 1 ns
    (:func:`tighten_timer_slack`), switches to ``SCHED_FIFO`` when ``rt_priority`` > 0
    (:func:`enter_realtime`) and takes the garbage collection out of the loop
    (:class:`SlackCollector`, left when ``stack`` closes).

    Returns
    -------
    (SlackCollector, str or None)
        The collector the loop calls after each tick's work, and why the real-time
        policy could not be set (None when it was, or was not asked for).
    """
    freeze_heap()
    tighten_timer_slack()
    why = enter_realtime(rt_priority, whole_process=whole_process) if rt_priority else None
    return stack.enter_context(SlackCollector()), why


def realtime_counts(wall: bool, rt_priority: int, error: str | None) -> dict[str, Any]:
    """A node's result figures of its scheduling: ``rt_priority`` (the ``SCHED_FIFO``
    priority its loop ran at, 0 for normal scheduling) and ``realtime_error`` (why the
    priority asked for could not be had); nothing for a lockstep node."""
    if not wall:
        return {}
    out: dict[str, Any] = {"rt_priority": 0 if error else int(rt_priority)}
    if error:
        out["realtime_error"] = error
    return out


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
    neighbour_share : float
        Share of the period a controller waits for its neighbours
        (:data:`NEIGHBOUR_DEADLINE`, or :data:`NEIGHBOUR_DEADLINE_RT` in real time).
    """

    def __init__(self, t0: float, period: float,
                 neighbour_share: float = NEIGHBOUR_DEADLINE) -> None:
        self.t0 = float(t0)
        self.period = float(period)
        self.neighbour_share = float(neighbour_share)

    def start(self, k: int) -> float:
        """Wall time (s) at which tick k starts (its stamp)."""
        return self.t0 + k * self.period

    def command_deadline(self, k: int) -> float:
        """Wall time (s) by which the plant must have the command of tick k."""
        reserve = min(COMMAND_RESERVE, COMMAND_RESERVE_SHARE * self.period)
        return self.t0 + (k + 1) * self.period - reserve

    def neighbour_deadline(self, k: int) -> float:
        """Wall time (s) until which a controller waits for its neighbours at tick k."""
        return self.t0 + (k + self.neighbour_share) * self.period

    def tick_of(self, stamp: float) -> int:
        """The tick a stamp (s) belongs to."""
        return round((stamp - self.t0) / self.period)

    def launch_time(self, stamp: float) -> float:
        """Seconds since tick 0 of a stamp (Unix time, s), exact for the start of a tick.

        Stamps are Unix times near 1.8e9 s, whose doubles are 2.4e-7 s apart and which the
        ROS time type rounds to the nanosecond; a message stamped at the start of tick j
        therefore comes back up to a few 1e-7 s off ``start(j)``. A stamp within
        ``STAMP_SNAP`` of a tick's start is taken as that tick's ``j T``, so that the
        age of a message of the current instant is exactly 0, as under the lockstep
        clock (an age of up to 2.4e-7 s extrapolated a neighbour by about 1e-8 m, which
        the finite-time law turned into differences of 1e-3 in the inputs)."""
        k = self.tick_of(stamp)
        if abs(stamp - self.start(k)) <= STAMP_SNAP:
            return k * self.period
        return stamp - self.t0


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
