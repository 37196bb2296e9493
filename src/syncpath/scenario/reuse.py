"""Reuse of the expensive build objects across scenarios that share their structure.

A sweep builds thousands of scenarios that differ only in initial states, gains or plant
parameters. Their curves (with the generated and compiled callbacks, the arc-length tables
and the curve checks), the arm's reachability check, the check of the normal form along the
curve and the compiled synchronization constraint are the same for all of them. Inside
``with reuse(memo):`` the builders take these objects from ``memo`` (a plain dict, one per
structure) when it has them and store them there otherwise; everything that depends on the
varied values (the start in the tube, the initial configuration, gains, the agents) is
built and checked anew, exactly as :func:`syncpath.scenario.build.build` does alone.

Every memoized entry is keyed by the inputs it depends on, so a wrong grouping can only
cost time, never change a result. The warnings a memoized step produced are kept with it
and replayed, so that a reused build reports the same warnings as a fresh one.

Outside any ``reuse`` block the builds of one process share a small memo of their own
(:data:`PROCESS_MEMO_SIZE` entries, least recently used dropped first): a script or a
notebook that simulates the same curve again and again, with other gains or starts, then
pays for the curve's set-up once, as a sweep's worker does.
"""

from __future__ import annotations

import contextvars
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

from ..errors import SpecError

__all__ = ["PROCESS_MEMO_SIZE", "ProcessMemo", "memoized", "reuse"]

#: Entries of the memo the builds of a process share outside any ``reuse`` block.
PROCESS_MEMO_SIZE = 32

T = TypeVar("T")

_MEMO: contextvars.ContextVar[dict[Hashable, Any] | None] = contextvars.ContextVar(
    "syncpath_build_memo", default=None)


class ProcessMemo:
    """A memo with at most ``size`` entries, the least recently used dropped first (safe
    for builds in several threads)."""

    def __init__(self, size: int) -> None:
        self.size = int(size)
        self._data: OrderedDict[Hashable, Any] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: Hashable) -> Any:
        """The entry of ``key`` (now the most recently used), or None."""
        with self._lock:
            if key not in self._data:
                return None
            self._data.move_to_end(key)
            return self._data[key]

    def __setitem__(self, key: Hashable, value: Any) -> None:
        with self._lock:
            self._data[key] = value
            self._data.move_to_end(key)
            while len(self._data) > self.size:
                self._data.popitem(last=False)

    def __len__(self) -> int:
        return len(self._data)

    def clear(self) -> None:
        """Forget every entry."""
        with self._lock:
            self._data.clear()


#: The memo of the builds outside any ``reuse`` block.
PROCESS_MEMO = ProcessMemo(PROCESS_MEMO_SIZE)


@contextmanager
def reuse(memo: dict[Hashable, Any]) -> Iterator[dict[Hashable, Any]]:
    """Builds inside the block take and store their structural objects in ``memo``.

    Parameters
    ----------
    memo : dict
        Shared by the builds of one structure (e.g. one per worker process and structure).
    """
    token = _MEMO.set(memo)
    try:
        yield memo
    finally:
        _MEMO.reset(token)


def memoized(key: Hashable, make: Callable[[list[str]], T], warns: list[str]) -> T:
    """``make(warns)``, or its stored result (of the :func:`reuse` block, or of the
    process's own memo outside any block).

    Parameters
    ----------
    key : hashable
        Everything ``make`` depends on.
    make : callable
        ``make(warns)`` builds the object and may append warning lines to ``warns``.
    warns : list of str
        The build's warning list. What ``make`` appended is stored with the result and
        appended again when the result is reused; an exception raised by ``make`` is stored
        and raised again after its warnings.

    Returns
    -------
    The object.
    """
    memo = _MEMO.get()
    if memo is None:
        memo = PROCESS_MEMO
    entry = memo.get(key)
    if entry is not None:
        value, added, error = entry
        warns.extend(added)
        if error is not None:
            raise error
        return value
    n = len(warns)
    try:
        value = make(warns)
    except SpecError as exc:  # invalid input: the same inputs fail the same way
        memo[key] = (None, warns[n:], exc)
        raise
    memo[key] = (value, warns[n:], None)
    return value
