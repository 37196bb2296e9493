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
"""

from __future__ import annotations

import contextvars
from collections.abc import Callable, Hashable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

from ..errors import SpecError

__all__ = ["memoized", "reuse"]

T = TypeVar("T")

_MEMO: contextvars.ContextVar[dict[Hashable, Any] | None] = contextvars.ContextVar(
    "syncpath_build_memo", default=None)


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
    """``make(warns)``, or its stored result inside :func:`reuse`.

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
        return make(warns)
    if key in memo:
        value, added, error = memo[key]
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
