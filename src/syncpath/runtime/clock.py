"""Clocks for the runtime: a clock is any callable returning the current time in seconds.

Two time bases are in use:

* **wall time** (:func:`wall_clock`, Unix time in seconds, the base of ROS 2 stamps), for
  ``--clock wall``: every process of a launch on one host reads the same system clock;
* **simulated time** (:class:`ManualClock`), for ``--clock lockstep`` and for tests: the
  time is whatever the driver last set, so runs are repeatable.

Everything that needs the time (:class:`~syncpath.runtime.security.ReceiveFilter`, the
in-process bus's liveliness, the MCAP recorder) takes a clock argument.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from syncpath.errors import SpecError

__all__ = ["Clock", "ManualClock", "monotonic_clock", "wall_clock"]

#: A clock: returns the current time in seconds (float).
Clock = Callable[[], float]


def wall_clock() -> float:
    """Unix time (s), the time base of ROS 2 stamps under a wall clock."""
    return time.time()


def monotonic_clock() -> float:
    """Monotonic time (s) of this host, for measuring intervals; not comparable to stamps."""
    return time.monotonic()


class ManualClock:
    """A clock that shows the time it is set to (simulated time, lockstep, tests).

    Parameters
    ----------
    t : float
        Initial time (s).

    Examples
    --------
    >>> clock = ManualClock(0.0)
    >>> clock.advance(0.001)
    >>> clock()
    0.001
    """

    def __init__(self, t: float = 0.0) -> None:
        self._t = self._check(t)

    @staticmethod
    def _check(t: float) -> float:
        if not isinstance(t, int | float) or not math.isfinite(t):
            raise SpecError(f"clock time {t!r}: expected a finite number of seconds")
        return float(t)

    def __call__(self) -> float:
        return self._t

    def set(self, t: float) -> None:
        """Set the time (s); it may go back (a test may replay a scene)."""
        self._t = self._check(t)

    def advance(self, dt: float) -> None:
        """Advance the time by ``dt`` >= 0 seconds."""
        dt = self._check(dt)
        if dt < 0:
            raise SpecError(f"clock step {dt!r}: expected a non-negative number of seconds")
        self._t += dt
