"""The result of a run: signals indexed (signal, time), the summary, and how it ended."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["SimulationError", "SimulationResult"]

from ..errors import SyncpathError


class SimulationError(SyncpathError):
    """The simulation could not be completed (the message says when and why).

    Attributes
    ----------
    result : SimulationResult or None
        What was computed up to the failure (the trajectory up to ``result.t[-1]``).
    """

    def __init__(self, message: str, result: SimulationResult | None = None) -> None:
        super().__init__(message)
        self.result = result


class SimulationResult:
    """Signals of a run, indexed (signal, time).

    Attributes
    ----------
    t : ndarray, shape (n,)
        Output instants (s).
    signals : dict of str to ndarray
        ``"<agent>.<name>"`` columns of CONTRACT.md's trajectory.csv, the edges'
        ``sync.FROM-TO.e1`` / ``.e2`` and, for one edge, ``sync.error``.
    summary : dict
        The summary.json content.
    stats : dict
        Integrator statistics per agent (steps, rejected, events).
    status : int
        0 when the run reached its horizon (see :mod:`syncpath.sim.status`).
    message : str
        Empty, or when and why the run stopped early.
    private : dict of str to ndarray
        Internal signals (unwrapped arc length, closest parameter, tangential inputs).
    """

    def __init__(self, t, signals, summary, stats, system, *, status: int = 0,
                 message: str = "", private: dict[str, np.ndarray] | None = None) -> None:
        self.t = t
        self.signals = signals
        self.summary = summary
        self.stats = stats
        self.system = system
        self.status = int(status)
        self.message = message
        self.private = private or {}

    @property
    def ok(self) -> bool:
        """Whether the run reached its horizon."""
        return self.status == 0

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "t":
            return self.t
        if name in self.signals:
            return self.signals[name]
        return self.private[name]

    @property
    def names(self) -> list[str]:
        return ["t", *self.signals]

    def to_pandas(self):
        """A DataFrame with a column per signal (the trajectory.csv table)."""
        import pandas as pd

        return pd.DataFrame({"t": self.t, **self.signals})

    def to_array(self) -> np.ndarray:
        """Array of shape (n_signals, n_times), in the order of :attr:`names`."""
        return np.vstack([self.t, *self.signals.values()])

    def plot(self, ax: Any = None, signals: list[str] | None = None):
        """Plot signals against time; returns the line handles."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        names = signals or [n for n in self.signals if n.endswith(".xi1")]
        lines = [ax.plot(self.t, self.signals[n], label=n)[0] for n in names]
        ax.set_xlabel("t (s)")
        ax.legend()
        return lines
