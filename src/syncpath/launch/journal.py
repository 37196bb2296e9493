"""A controller node's rows, appended to a file as they are recorded.

A node writes its result file (:mod:`.node_result`) when it ends; a node that is killed
(SIGKILL, a crash of the interpreter) never gets there. The journal keeps what it had
recorded up to then: every output row is appended as one fixed-size record of float64
values, ``(r, row..., eta, eta_dot, v, fallback, msg_age)``, with one unbuffered write, so
that what a killed process wrote is in the file (the kernel keeps it) and at most the last
record is cut short, which :func:`read_journal` drops.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

__all__ = ["RowJournal", "read_journal"]

#: Values of a record besides the row itself: r, eta, eta_dot, v, fallback, msg_age.
_EXTRA = 6


class RowJournal:
    """The append-only journal of one controller node.

    Parameters
    ----------
    path : path
        The file; created, or appended to.
    width : int
        Columns of the agent's block of a trajectory row.
    """

    def __init__(self, path: str | os.PathLike[str], width: int) -> None:
        self.path = Path(path)
        self.width = int(width)
        self._buf = np.empty(self.width + _EXTRA)
        self._fd: int | None = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)

    def append(self, r: int, row: np.ndarray, meas: np.ndarray, v: float, fallback: float,
               msg_age: float) -> None:
        """Append output row r: the agent's block, its (eta, eta_dot), v, fallback, age."""
        if self._fd is None:
            return
        b = self._buf
        b[0] = r
        b[1:1 + self.width] = row
        b[1 + self.width:3 + self.width] = meas
        b[3 + self.width:] = (v, fallback, msg_age)
        os.write(self._fd, b.tobytes())

    def close(self) -> None:
        """Close the file (appending after that does nothing)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def read_journal(path: str | os.PathLike[str], width: int) -> dict[str, np.ndarray]:
    """The rows of a journal, as the arrays of a controller's result.

    Returns
    -------
    dict
        ``rows`` (n, width), ``meas`` (n, 2), ``v``, ``fallback``, ``msg_age`` (n,) and
        ``first_row`` (1,), for the consecutive rows from the first one recorded (empty
        when the file is missing or holds no whole record).
    """
    size = width + _EXTRA
    try:
        raw = Path(path).read_bytes()
    except OSError:
        raw = b""
    n = len(raw) // (8 * size)
    data = np.frombuffer(raw[:n * 8 * size], dtype=np.float64).reshape(n, size)
    if n:  # the consecutive rows from the first (a journal is written in order)
        idx = data[:, 0].astype(np.int64)
        ok = np.flatnonzero(idx != idx[0] + np.arange(n))
        if ok.size:
            data = data[:ok[0]]
    first = int(data[0, 0]) if len(data) else 0
    w = width
    return {"rows": data[:, 1:1 + w].copy(), "meas": data[:, 1 + w:3 + w].copy(),
            "v": data[:, 3 + w].copy(), "fallback": data[:, 4 + w].copy(),
            "msg_age": data[:, 5 + w].copy(), "first_row": np.array([first])}
