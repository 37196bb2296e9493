"""A simulated network between the agents of a graph: delay, jitter, loss, outages.

Every edge carries messages both ways (two *links*). At every sampling instant each agent
sends its message ``(seq, stamp, eta, eta_dot, v)`` on each of its links; a link loses it
with probability ``loss``, or delivers it ``delay + U(0, jitter)`` seconds later. Nothing is
sent by or delivered to an agent during one of its outages ``[from, to)``. A receiver keeps
the newest message of each neighbour (by stamp: a late message older than the one held is
ignored) and an older one at least a *baseline* before it (for the estimators' mean
acceleration, see :func:`deliver`), ages them at its own sampling instants, treats a neighbour
whose newest message is older than ``timeout`` as stale, and estimates the others
(:mod:`.estimate`). The draws come from one splitmix64 stream per link seeded from ``seed``:
the same seed gives the same run, bit for bit, on every machine.

The compiled side reaches everything through the *network record* (a tuple of integers
and addresses, :class:`NetworkTables`); the sampled loop of :mod:`syncpath.sim.loops`
calls :func:`deliver`, :func:`view_of` and :func:`send`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numba import carray, njit

from ..errors import SpecError
from ..kernel_types import address, as_fptr, as_iptr, as_uptr
from . import tables as tb
from .estimate import ESTIMATORS, estimate

__all__ = ["NO_NETWORK", "NetworkSpec", "NetworkTables", "Outage", "complete", "deliver", "send",
           "view_of"]

# ---- link table, int64 columns
L_SRC = 0
L_DST = 1
L_EDGE = 2
L_ESTIMATOR = 3
L_HEAD = 4  # index of the oldest pending message
L_COUNT = 5  # pending messages
L_HAS = 6  # the receiver holds a message of this link
L_HAS_PREV = 7
L_SENT = 8
L_LOST = 9
N_LI = 10
# ---- link table, float64 columns
LF_DELAY = 0
LF_JITTER = 1
LF_LOSS = 2
LF_TIMEOUT = 3
LF_BASELINE = 4  # shortest interval (s) over which the mean acceleration is taken
LF_NEWEST = 5  # N_M fields
LF_PREV = 5 + tb.N_M  # N_M fields: the base of the mean acceleration
LF_CAND = 5 + 2 * tb.N_M  # N_M fields: the next base
N_LF = 5 + 3 * tb.N_M
# ---- outages, float64 columns: agent, from, to, edge (-1: every edge of the agent)
O_AGENT, O_FROM, O_TO, O_EDGE = 0, 1, 2, 3
N_O = 4


@dataclass(frozen=True)
class Outage:
    """Nothing from or to ``agent`` in ``[start, stop)`` (s); on every edge, or one."""

    agent: str
    start: float
    stop: float
    key: str = "network.outages[0]"


@dataclass(frozen=True)
class NetworkSpec:
    """The network's settings (CONTRACT.md ``[network]``); per-edge overrides in ``edges``.

    Parameters
    ----------
    delay, jitter : float
        One-way delay and the width of its uniform spread (s).
    loss : float
        Probability that a message is lost, in [0, 1].
    seed : int
    timeout : float
        Age (s) beyond which a neighbour's newest message makes it stale.
    estimator : {"hold", "extrapolate"}
    outages : tuple of Outage
    edges : dict of int to NetworkSpec
        Overrides of the settings of edge k (its outages apply to that edge only).
    """

    delay: float = 0.0
    jitter: float = 0.0
    loss: float = 0.0
    seed: int = 0
    timeout: float = 0.2
    estimator: str = "hold"
    outages: tuple[Outage, ...] = ()
    edges: dict[int, NetworkSpec] = field(default_factory=dict)
    key: str = "network"

    @property
    def impaired(self) -> bool:
        """Whether any message can be late, lost or cut off."""
        parts = [self, *self.edges.values()]
        return any(p.delay > 0 or p.jitter > 0 or p.loss > 0 or p.outages for p in parts)


def _check(spec: NetworkSpec) -> None:
    for name, ok, expect in (
        ("delay", math.isfinite(spec.delay) and spec.delay >= 0, "a number >= 0 (s)"),
        ("jitter", math.isfinite(spec.jitter) and spec.jitter >= 0, "a number >= 0 (s)"),
        ("loss", 0.0 <= spec.loss <= 1.0, "a probability in [0, 1]"),
        ("timeout", spec.timeout > 0, "a positive number (s)"),
        ("estimator", spec.estimator in ESTIMATORS, '"hold" or "extrapolate"'),
    ):
        if not ok:
            raise SpecError(f"expected {expect}, got {getattr(spec, name)!r}",
                            f"{spec.key}.{name}")
    for o in spec.outages:
        if not (math.isfinite(o.start) and math.isfinite(o.stop) and o.start < o.stop):
            raise SpecError(f"expected from < to (s), got from = {o.start!r}, to = {o.stop!r}",
                            o.key)


class NetworkTables:
    """The compiled network of a graph: links, pending messages, what receivers hold.

    Parameters
    ----------
    spec : NetworkSpec
    graph : SyncGraph
    period : float
        The laws' period (s): messages are sent at this rate.

    Attributes
    ----------
    record : tuple
        The network record the compiled loop takes.
    links : list of (str, str)
        (sender, receiver) of every link.
    """

    def __init__(self, spec: NetworkSpec, graph, period: float) -> None:
        _check(spec)
        for e, sub in spec.edges.items():
            _check(sub)
            if not 0 <= e < len(graph.spec.edges):
                raise SpecError(f"no edge {e}", sub.key)
        names = graph.names
        for o in [*spec.outages, *(o for s in spec.edges.values() for o in s.outages)]:
            if o.agent not in names:
                raise SpecError(f"unknown agent {o.agent!r} (agents of the graph: "
                                f"{', '.join(names)})", f"{o.key}.agent")
        self.spec = spec
        self.period = float(period)
        links: list[tuple[int, int, int]] = []
        for k, e in enumerate(graph.spec.edges):
            a, b = graph.index[e.frm], graph.index[e.to]
            links += [(a, b, k), (b, a, k)]
        n = len(links)
        li = np.zeros((max(n, 1), N_LI), dtype=np.int64)
        lf = np.zeros((max(n, 1), N_LF))
        cap = 2
        for r, (a, b, k) in enumerate(links):
            p = spec.edges.get(k, spec)
            li[r, L_SRC], li[r, L_DST], li[r, L_EDGE] = a, b, k
            li[r, L_ESTIMATOR] = ESTIMATORS[p.estimator]
            lf[r, LF_DELAY], lf[r, LF_JITTER] = p.delay, p.jitter
            lf[r, LF_LOSS], lf[r, LF_TIMEOUT] = p.loss, p.timeout
            lf[r, LF_BASELINE] = baseline(p, self.period)
            cap = max(cap, math.ceil((p.delay + p.jitter) / self.period) + 3)
        rows = []
        for o in spec.outages:
            rows.append((graph.index[o.agent], o.start, o.stop, -1.0))
        for k, sub in spec.edges.items():
            for o in sub.outages:
                rows.append((graph.index[o.agent], o.start, o.stop, float(k)))
        self.outages = np.array(rows or [(-1.0, 0.0, 0.0, -1.0)], dtype=float).reshape(-1, N_O)
        self.n_outages = len(rows)
        self.cap = int(cap)
        self.li = li
        self.lf = lf
        self.pend_t = np.zeros(max(n, 1) * self.cap)
        self.pend_msg = np.zeros(max(n, 1) * self.cap * tb.N_M)
        self.rng = _seeds(spec.seed, max(n, 1))
        self.links = [(names[a], names[b]) for a, b, _ in links]
        self.record = (1, n, self.cap, address(li), address(lf), address(self.pend_t),
                       address(self.pend_msg), address(self.rng), address(self.outages),
                       self.n_outages, float(self.period))

    def reset(self) -> None:
        """Empty the links for a new run (the same seed: the same draws again)."""
        self.li[:, L_HEAD:] = 0
        self.lf[:, LF_NEWEST:] = 0.0
        self.rng[:] = _seeds(self.spec.seed, self.rng.shape[0])

    def counts(self, names: Sequence[str]) -> dict[str, tuple[int, int]]:
        """(messages sent, messages lost) per sender, over its links."""
        out = dict.fromkeys(names, (0, 0))
        for r, (a, _) in enumerate(self.links):
            s, lost = out[a]
            out[a] = (s + int(self.li[r, L_SENT]), lost + int(self.li[r, L_LOST]))
        return out


#: The mean acceleration of a sender is taken over at least this many periods of the laws.
BASELINE_PERIODS = 10


def baseline(spec: NetworkSpec, period: float) -> float:
    """Shortest interval (s) over which a receiver takes a sender's mean acceleration.

    At least :data:`BASELINE_PERIODS` periods, so that an input that flips sign from sample
    to sample (the finite-time law near its synchronized set) is averaged out, and at least
    the longest delay, so that the averaging interval is as long as the advance it serves:
    a velocity jitter of ``dv`` then moves the estimate by about ``dv`` times the age.
    """
    return max(BASELINE_PERIODS * period, spec.delay + spec.jitter)


def _seeds(seed: int, n: int) -> np.ndarray:
    """One splitmix64 state per link, from the seed (deterministic)."""
    mask = (1 << 64) - 1
    out = np.empty(n, dtype=np.uint64)
    for r in range(n):
        z = (int(seed) * 0x9E3779B97F4A7C15 + (r + 1) * 0xBF58476D1CE4E5B9) & mask
        out[r] = np.uint64(z)
    return out


_NO_I = np.zeros((1, N_LI), dtype=np.int64)
_NO_F = np.zeros((1, N_LF))
_NO_P = np.zeros(2 * tb.N_M)
_NO_R = np.zeros(1, dtype=np.uint64)
_NO_O = np.zeros((1, N_O))
#: The network record of ideal communication (no links: every message arrives at once).
NO_NETWORK = (0, 0, 2, address(_NO_I), address(_NO_F), address(_NO_P), address(_NO_P),
              address(_NO_R), address(_NO_O), 0, 1.0)


# --------------------------------------------------------------------------- compiled side


@njit(cache=True, inline="always")
def _uniform(rng, r):
    """The next uniform number in [0, 1) of link r's splitmix64 stream."""
    rng[r] += np.uint64(0x9E3779B97F4A7C15)
    z = rng[r]
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return np.float64(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, inline="always")
def _tables(NET):
    n = max(NET[1], 1)
    cap = NET[2]
    li = carray(as_iptr(NET[3]), (n, N_LI))
    lf = carray(as_fptr(NET[4]), (n, N_LF))
    pt = carray(as_fptr(NET[5]), (n * cap,))
    pm = carray(as_fptr(NET[6]), (n * cap, tb.N_M))
    return li, lf, pt, pm


@njit(cache=True, inline="always")
def _cut(NET, agent, edge, t):
    """Whether agent is in an outage at t (on every edge, or on this one)."""
    if NET[9] == 0:
        return False
    o = carray(as_fptr(NET[8]), (NET[9], N_O))
    for i in range(NET[9]):
        if int(o[i, O_AGENT]) == agent and o[i, O_FROM] <= t < o[i, O_TO]:
            if o[i, O_EDGE] < 0.0 or int(o[i, O_EDGE]) == edge:
                return True
    return False


@njit(cache=True)
def send(NET, a, row, t):
    """Put agent a's message ``row`` (sent at t) on each of its links (or lose it)."""
    li, lf, pt, pm = _tables(NET)
    rng = carray(as_uptr(NET[7]), (max(NET[1], 1),))
    cap = NET[2]
    for r in range(NET[1]):
        if li[r, L_SRC] != a:
            continue
        li[r, L_SENT] += 1
        # the draws are made whether or not an outage cuts the message, so that an outage
        # does not shift the randomness of the rest of the run
        u_loss = _uniform(rng, r)
        u_delay = _uniform(rng, r)
        at = t + lf[r, LF_DELAY] + lf[r, LF_JITTER] * u_delay
        edge = li[r, L_EDGE]
        if (u_loss < lf[r, LF_LOSS] or _cut(NET, a, edge, t)
                or _cut(NET, li[r, L_DST], edge, at)):
            li[r, L_LOST] += 1
            continue
        if li[r, L_COUNT] == cap:  # full (cannot happen with the capacity chosen): oldest out
            li[r, L_HEAD] = (li[r, L_HEAD] + 1) % cap
            li[r, L_COUNT] -= 1
        slot = (li[r, L_HEAD] + li[r, L_COUNT]) % cap
        pt[r * cap + slot] = at
        for f in range(tb.N_M):
            pm[r * cap + slot, f] = row[f]
        li[r, L_COUNT] += 1


@njit(cache=True)
def complete(NET, a, seq, v):
    """Set the input of agent a's message ``seq`` wherever it is: in flight, or already held
    by a receiver (delivered at once)."""
    li, lf, _, pm = _tables(NET)
    cap = NET[2]
    for r in range(NET[1]):
        if li[r, L_SRC] != a:
            continue
        for c in range(li[r, L_COUNT]):
            slot = (li[r, L_HEAD] + c) % cap
            if pm[r * cap + slot, tb.M_SEQ] == seq:
                pm[r * cap + slot, tb.M_V] = v
        if li[r, L_HAS] and lf[r, LF_NEWEST + tb.M_SEQ] == seq:
            lf[r, LF_NEWEST + tb.M_V] = v


@njit(cache=True, inline="always")
def _rebase(li, lf, r, stamp):
    """Keep the base of link r's mean acceleration between one and two baselines old.

    The first message is base and candidate; afterwards a newest message at least one
    baseline ``W`` younger than the candidate makes the candidate the base and itself the
    candidate. Base to newest then spans between ``W`` and ``2 W`` (plus a period).
    """
    if li[r, L_HAS] == 0 or stamp - lf[r, LF_CAND + tb.M_STAMP] >= lf[r, LF_BASELINE]:
        if li[r, L_HAS]:
            for f in range(tb.N_M):
                lf[r, LF_PREV + f] = lf[r, LF_CAND + f]
            li[r, L_HAS_PREV] = 1
        for f in range(tb.N_M):
            lf[r, LF_CAND + f] = lf[r, LF_NEWEST + f]


@njit(cache=True)
def deliver(NET, b, t):
    """Hand agent b every message of its links due by t (the newest by stamp is kept)."""
    li, lf, pt, pm = _tables(NET)
    cap = NET[2]
    for r in range(NET[1]):
        if li[r, L_DST] != b:
            continue
        keep = 0
        n = li[r, L_COUNT]
        head = li[r, L_HEAD]
        for c in range(n):
            slot = (head + c) % cap
            if pt[r * cap + slot] <= t:
                stamp = pm[r * cap + slot, tb.M_STAMP]
                if li[r, L_HAS] == 0 or stamp > lf[r, LF_NEWEST + tb.M_STAMP]:
                    for f in range(tb.N_M):
                        lf[r, LF_NEWEST + f] = pm[r * cap + slot, f]
                    _rebase(li, lf, r, stamp)
                    li[r, L_HAS] = 1
            else:  # still in flight: keep, in order
                dst = (head + keep) % cap
                if dst != slot:
                    pt[r * cap + dst] = pt[r * cap + slot]
                    for f in range(tb.N_M):
                        pm[r * cap + dst, f] = pm[r * cap + slot, f]
                keep += 1
        li[r, L_COUNT] = keep


@njit(cache=True)
def view_of(NET, b, t, view, fresh):
    """Agent b's view of its neighbours at t: estimated rows and fresh flags (set for its
    neighbours only). Returns the age of the oldest of its neighbours' newest messages (s),
    stale ones included, NaN while one has sent nothing yet."""
    li, lf, _, _ = _tables(NET)
    worst = 0.0
    row = np.empty(tb.N_M)
    for r in range(NET[1]):
        if li[r, L_DST] != b:
            continue
        a = li[r, L_SRC]
        if li[r, L_HAS] == 0:
            fresh[a] = 0
            worst = np.nan
            continue
        age = estimate(li[r, L_ESTIMATOR], lf[r, LF_NEWEST : LF_NEWEST + tb.N_M],
                       lf[r, LF_PREV : LF_PREV + tb.N_M], li[r, L_HAS_PREV] == 1, t, NET[10],
                       row)
        worst = max(worst, age)
        if age > lf[r, LF_TIMEOUT]:
            fresh[a] = 0
            continue
        fresh[a] = 1
        for f in range(tb.N_M):
            view[a, f] = row[f]
    return worst
