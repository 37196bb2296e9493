"""What an agent learns of a neighbour: one tangential message per sampling instant.

A message is ``{sender, seq, stamp, eta, eta_dot, v}`` (CONTRACT.md part 2): the sender's
arc length and speed along its own curve at the sampling instant ``stamp`` and the
tangential input it applies from then on. ``seq`` numbers the sampling instants
(``stamp = seq / rate`` from the start of the run), so it keeps increasing across a restart
of the sender. On the wire (:mod:`syncpath.runtime`) the message also carries the length of
the sender's curve and an authentication tag; ``eta`` is sent wrapped into ``[0, length)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import tables as tb

__all__ = ["TangentialMessage"]


@dataclass(frozen=True)
class TangentialMessage:
    """One agent's tangential state at one sampling instant.

    Attributes
    ----------
    sender : str
    seq : int
        Index of the sampling instant.
    stamp : float
        Time it was sent (s).
    eta : float
        Arc length along the sender's curve (m).
    eta_dot : float
        Its rate (m/s).
    v : float
        The sender's tangential input from ``stamp`` on (m/s^2).
    length : float
        Length of the sender's curve (m).
    """

    sender: str
    seq: int
    stamp: float
    eta: float
    eta_dot: float
    v: float
    length: float = math.nan

    def as_row(self) -> np.ndarray:
        """The message as a row of the compiled view (:mod:`.tables` ``M_*``)."""
        row = np.empty(tb.N_M)
        row[tb.M_SEQ] = self.seq
        row[tb.M_STAMP] = self.stamp
        row[tb.M_ETA] = self.eta
        row[tb.M_ETA_DOT] = self.eta_dot
        row[tb.M_V] = self.v
        return row

    @property
    def finite(self) -> bool:
        """Whether every number is finite (a receiver drops the message otherwise)."""
        return all(math.isfinite(x) for x in (self.stamp, self.eta, self.eta_dot, self.v))
