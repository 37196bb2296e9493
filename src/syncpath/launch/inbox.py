"""A node's view of one topic: the messages received and not yet used, and bounded waits.

Every wait of a node is bounded in time (``NodeTimeoutError`` names what did not come) and keeps
the node's own writers alive while it waits (a lockstep node that waits for a peer is not a
dead node).
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from ..errors import SyncpathError
from ..runtime.transport import Reader
from ..sim import status as st

__all__ = ["Inbox", "NodeStoppedError", "NodeTimeoutError", "raise_if_stopped", "stopped_result",
           "wait_matched"]

#: Longest single wait on a reader (s); between two, the node asserts its liveliness.
_SLICE = 0.05
#: Shortest time between two of those assertions (s): well inside a lease (200 ms), and a
#: wait woken by every message does not pay for one at each wake-up.
_KEEP_ALIVE_EVERY = 0.02


class NodeStoppedError(SyncpathError):
    """A node cannot go on: its peer went away, or a message it needs is invalid."""


class NodeTimeoutError(NodeStoppedError):
    """A message a node waits for did not come within its time bound."""


def stopped_result(stop: Any, exc: NodeStoppedError) -> tuple[int, str]:
    """The (status, message) of a node that could not go on (``exc``).

    Once an in-process launch has set ``stop``, its nodes end one after the other, and a
    node may find its peer gone before it sees ``stop`` itself: it was stopped by the
    launch as its peer was (``INTERRUPTED``), not by a peer's failure.
    """
    if stop is not None and stop.is_set():
        return st.INTERRUPTED, "interrupted"
    return st.NODE_STOPPED, str(exc)


def raise_if_stopped(stop: Any) -> None:
    """Raise KeyboardInterrupt once ``stop`` (a :class:`threading.Event`, or None) is set.

    An in-process launch stops its node threads this way (Ctrl-C, or the run's wall-time
    budget spent): each node then ends as a node process ends on SIGINT, with its result.
    Called at every tick and between the slices of every wait.
    """
    if stop is not None and stop.is_set():
        raise KeyboardInterrupt


class Inbox:
    """The messages of one reader, oldest first, and the peer events seen on it.

    Parameters
    ----------
    reader : Reader
    keep_alive : callable
        Called between the slices of a wait (asserts the node's writers' liveliness).
    """

    def __init__(self, reader: Reader, keep_alive: Callable[[], None]) -> None:
        self.reader = reader
        self.topic = reader.topic
        self.queue: deque[Any] = deque()
        self.keep_alive = keep_alive
        self._alive_at = -math.inf  # monotonic time of the last keep_alive() call
        self.losses = 0
        self.gone = 0
        self.alive = 0
        self.events: list[tuple[str, float]] = []  # ("lost" or "gone", Unix time seen)

    def left(self) -> bool:
        """Whether the topic's writers have all gone (one leaving while another stays, a
        foreign one say, is not the peer leaving)."""
        return self.gone > 0 and self.reader.matched_writers() == 0

    def drain(self) -> None:
        """Move what the reader has into the queue; count the peer events."""
        self.queue.extend(self.reader.take())
        for ev in self.reader.events():
            if ev.kind == "lost":
                self.losses += 1
                self.events.append(("lost", time.time()))
            elif ev.kind == "gone":
                self.gone += 1
                self.events.append(("gone", time.time()))
            else:
                self.alive += 1

    def wait_until(self, ready: Callable[[], bool], timeout: float, what: str, *,
                   quiet: bool = False) -> bool:
        """Drain until ``ready()`` holds; after ``timeout`` s raise
        :class:`NodeTimeoutError`, or return False when ``quiet``."""
        self.drain()
        if ready():
            return True
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                if quiet:
                    return False
                raise NodeTimeoutError(f"no {what} on {self.topic} within {timeout:g} s")
            self.reader.wait(min(_SLICE, left))
            now = time.monotonic()
            if now - self._alive_at >= _KEEP_ALIVE_EVERY:
                self._alive_at = now
                self.keep_alive()
            self.drain()
            if ready():
                return True

    def pop(self, timeout: float, what: str) -> Any:
        """The oldest message, waiting for one if there is none."""
        self.wait_until(lambda: bool(self.queue), timeout, what)
        return self.queue.popleft()


def wait_matched(endpoints: list[tuple[Any, int]], timeout: float,
                 keep_alive: Callable[[], None]) -> None:
    """Wait until every (writer or reader, expected count) sees that many peers.

    Writers count their matched readers, readers their matched writers; a transport
    without such counts (none so far) passes at once.
    """
    deadline = time.monotonic() + timeout
    while True:
        short = [(e.topic, n, _matched(e)) for e, n in endpoints if _matched(e) < n]
        if not short:
            return
        if time.monotonic() > deadline:
            topic, n, have = short[0]
            raise NodeTimeoutError(f"{topic}: {have} of {n} peer(s) matched within {timeout:g} s "
                              "(did a node of the launch not start?)")
        keep_alive()
        time.sleep(0.01)


def _matched(endpoint: Any) -> int:
    for name in ("matched_readers", "matched_writers"):
        f = getattr(endpoint, name, None)
        if f is not None:
            return int(f())
    return 1 << 30
