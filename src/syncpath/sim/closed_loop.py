"""Closed-loop simulation of a single agent (its own path-following loop), for tests.

:func:`simulate_agent` integrates one agent with the compiled integrator between output
instants, recording the state, the normal-form coordinates and the inputs. The tangential
input may be held piecewise constant over the output intervals (``v_held``), which is how
a sampled synchronization law drives an agent.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..agent.definitions import Agent
from ..agent.layout import ControllerState
from . import defaults
from . import status as st
from .integrate import STATUS, integrate, new_stats
from .systems import solo_record

__all__ = ["AgentRun", "simulate_agent"]


class AgentRun:
    """Samples of one agent's run: ``run[name]`` is an array over the output times.

    Names: ``t``, the state names, the input names, ``eta`` (wrapped to [0, L)),
    ``eta_unwrapped``, ``eta_dot``, ``xi<k>``, ``xi<k>_dot``, ``dist``, ``lam``, ``chart``.
    """

    def __init__(self, columns: dict[str, np.ndarray], stats: np.ndarray) -> None:
        self.columns = columns
        self.stats = {"steps": int(stats[0]), "rejected": int(stats[1]), "events": int(stats[2])}

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __contains__(self, name: str) -> bool:
        return name in self.columns


def _record(agent: Agent, x: np.ndarray, par: np.ndarray) -> dict[str, float]:
    row = agent.coordinates(x, par)
    for name, val in zip(agent.state_names, x, strict=True):
        row[name] = float(val)
    row["chart"] = float(agent.chart(par))
    return row


_NO_T = np.zeros(0)
_NO_OUT = np.zeros((0, 1))


def simulate_agent(
    agent: Agent,
    t_final: float,
    output_dt: float = 0.01,
    *,
    rtol: float = defaults.RTOL,
    atol: float = defaults.ATOL,
    v_held: Callable[[float, dict[str, float]], float] | None = None,
    x0: np.ndarray | None = None,
) -> AgentRun:
    """Integrate one agent's closed loop.

    Parameters
    ----------
    agent : Agent
    t_final : float
        Horizon (s).
    output_dt : float
        Output sampling (s); also the hold interval of ``v_held``.
    rtol, atol : float
        Integrator tolerances.
    v_held : callable, optional
        ``v_held(t, coordinates) -> float``: tangential input held over the next output
        interval; when given, the agent's speed regulation is switched off.
    x0 : array_like, optional
        Initial state (default ``agent.x0``).

    Returns
    -------
    AgentRun

    Raises
    ------
    RuntimeError
        If the integration cannot be completed (the message says why).
    """
    n = round(t_final / output_dt)
    ts = np.linspace(0.0, n * output_dt, n + 1)
    x = np.array(agent.x0 if x0 is None else x0, dtype=float)
    par = agent.initial_par(x)
    state = ControllerState(par, agent.has_chart)
    if v_held is not None:
        state.drive_by_sync()
    stats = new_stats(defaults.MAX_STEPS)
    S = solo_record(agent.packed)
    rows = []
    h = 0.0
    row = _record(agent, x, par)
    rows.append(row)
    for i in range(n):
        if v_held is not None:
            state.v_held = float(v_held(ts[i], row))
        h, _, _ = integrate(S, ts[i], ts[i + 1], x, par, rtol, atol, h, stats, _NO_T, _NO_OUT,
                            _NO_OUT, 0)
        if stats[STATUS] != st.OK:
            raise RuntimeError(f"t = {ts[i]:.6g} s: {st.MESSAGES[int(stats[STATUS])]}")
        row = _record(agent, x, par)
        rows.append(row)
    cols = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    cols["t"] = ts
    return AgentRun(cols, stats)
