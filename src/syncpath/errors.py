"""Exception types. Every error caused by user input derives from :class:`SpecError`."""

from __future__ import annotations

__all__ = ["CurveError", "SpecError", "SyncpathError"]


class SyncpathError(Exception):
    """Base class of all syncpath errors."""


class SpecError(SyncpathError, ValueError):
    """Invalid user input; the message names the offending key or value.

    Parameters
    ----------
    message : str
        What is wrong and what was expected.
    key : str, optional
        Dotted name of the offending setting (e.g. ``"agents.arm.curve.a"``); when given
        it is prefixed to the message.
    """

    def __init__(self, message: str, key: str | None = None) -> None:
        self.key = key
        super().__init__(f"{key}: {message}" if key else message)


class CurveError(SpecError):
    """A curve fails a geometric requirement (closed, regular, simple, Frenet, ...)."""
