"""A synchronization graph ready for the compiled laws: constraints, phases, roles, tables.

:class:`SyncGraph` takes a :class:`~syncpath.sync.topology.GraphSpec` and the lengths of the
agents' curves, checks what needs the curves (each position constraint is a circle map the
follower can enforce; each phase map is monotone), assigns every agent its role and fills
the tables of :mod:`.tables` that :func:`~syncpath.sync.laws.node_input` reads.
"""

from __future__ import annotations

import math
import sys
import warnings as _warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager

import numpy as np

from ..control.constraints import Constraint
from ..errors import SpecError
from ..kernel_types import address
from . import tables as tb
from .topology import (
    DEFAULT_PHASE,
    GraphSpec,
    check_topology,
    spanning_order,
)

__all__ = ["SyncGraph"]

#: Finite values this close to the float64 range next to non-finite ones mean an overflow
#: (a pole leaves moderate values beside it on the grid).
_NEAR_OVERFLOW = 1e-8 * sys.float_info.max

_LAWS = {"linear": 0, "finite-time": 1}
_COMM = {"full": tb.COMM_FULL, "input": tb.COMM_INPUT, "none": tb.COMM_NONE}


class SyncGraph:
    """The compiled description of a synchronization graph.

    Parameters
    ----------
    spec : GraphSpec
    names : sequence of str
        Every agent of the scenario, in order; the graph's members (the agents its edges
        name) keep this order and are numbered 0, 1, ... in the compiled tables.
    lengths : mapping of str to float
        Curve length of each agent (m).

    Attributes
    ----------
    spec : GraphSpec
    names : list of str
        The members, in the scenario's order.
    edge_names : list of str
        ``FROM-TO`` per edge.
    roles : ndarray of int
        Role of each agent (:mod:`.tables` ``ROLE_*``).
    order : ndarray of int
        Members in the order their laws are evaluated at a sampling instant (a parent
        before its children), so that a follower uses its parent's input of the same
        instant.
    constraints : list of Constraint or None
        Position constraint per edge (leader trees).
    phases : dict of str to Constraint
        Phase map per agent (leaderless position).
    warnings : list of str
        What the checks found (a constraint that is not a circle map); the caller's list
        when given.
    make_constraint : callable, optional
        ``make_constraint(text, L1, L2, key, warnings) -> Constraint`` instead of the
        constructor (a sweep reuses compiled constraints through it).
    record : tuple
        The graph record ``G`` of :mod:`.tables`.
    """

    def __init__(self, spec: GraphSpec, names: Sequence[str], lengths: Mapping[str, float],
                 *, warnings: list[str] | None = None,
                 make_constraint: Callable[..., Constraint] | None = None) -> None:
        check_topology(spec, names)
        self.spec = spec
        members = set(spec.members)
        self.names = [a for a in names if a in members]
        # warnings go to the caller's list as they are found (kept when a later check fails)
        self.warnings: list[str] = [] if warnings is None else warnings
        self._make_constraint = make_constraint
        index = {n: k for k, n in enumerate(self.names)}
        n, m = len(self.names), len(spec.edges)
        self.index = index
        self.edge_names = [e.name for e in spec.edges]
        ai = np.zeros((n, tb.N_AI), dtype=np.int64)
        af = np.zeros((n, tb.N_AF))
        ei = np.zeros((max(m, 1), tb.N_EI), dtype=np.int64)
        ef = np.zeros((max(m, 1), tb.N_EF))
        ai[:, tb.A_PARENT] = -1
        ai[:, tb.A_PARENT_EDGE] = -1
        for k, name in enumerate(self.names):
            af[k, tb.AF_LENGTH] = float(lengths[name])
            af[k, tb.AF_PACER_SPEED] = spec.pacer_speed
            af[k, tb.AF_PACER_GAIN] = spec.pacer_gain
            af[k, tb.AF_PACER_COUPLING] = spec.pacer_coupling
            af[k, tb.AF_PHASE_RATE] = math.nan if spec.phase_rate is None else spec.phase_rate
        incident: list[list[int]] = [[] for _ in range(n)]
        self.constraints: list[Constraint | None] = []
        kind = spec.kind
        leaderless = spec.topology == "leaderless"
        for k, e in enumerate(spec.edges):
            a, b = index[e.frm], index[e.to]
            incident[a].append(k)
            incident[b].append(k)
            ei[k, tb.E_FROM], ei[k, tb.E_TO] = a, b
            ei[k, tb.E_LAW] = _LAWS[e.controller]
            ei[k, tb.E_COMM] = _COMM[e.communication]
            ef[k, tb.EF_K1], ef[k, tb.EF_K2] = e.error_gains
            ef[k, tb.EF_ALPHA] = e.alpha
            ef[k, tb.EF_OFFSET] = e.offset
            ef[k, tb.EF_L_FROM] = float(lengths[e.frm])
            ef[k, tb.EF_L_TO] = float(lengths[e.to])
            ef[k, tb.EF_GAIN_FROM], ef[k, tb.EF_GAIN_TO] = e.gains
            if kind == "velocity":
                ei[k, tb.E_KIND] = tb.KIND_VELOCITY
                self.constraints.append(None)
            elif leaderless:
                ei[k, tb.E_KIND] = tb.KIND_PHASE
                self.constraints.append(None)
            else:
                ei[k, tb.E_KIND] = tb.KIND_POSITION
                con = self._constraint(e, lengths)
                self.constraints.append(con)
                ei[k, tb.E_CONSTRAINT_ADDR] = con.address
        flat: list[int] = []
        for k in range(n):
            ai[k, tb.A_INC_START] = len(flat)
            ai[k, tb.A_INC_COUNT] = len(incident[k])
            flat += incident[k]
        members = self.names
        if spec.topology == "leader":
            assert spec.leader is not None
            tree = spanning_order(spec.leader, spec.edges)
            order = [index[a] for a, _ in tree]
            ai[index[spec.leader], tb.A_ROLE] = tb.ROLE_ROOT
            for a, e in tree[1:]:
                assert e is not None
                k = index[a]
                ai[k, tb.A_ROLE] = tb.ROLE_FOLLOWER
                parent = e.frm if e.to == a else e.to
                ai[k, tb.A_PARENT] = index[parent]
                ai[k, tb.A_PARENT_EDGE] = spec.edges.index(e)
                ai[k, tb.A_SIDE] = tb.SIDE_TO if e.to == a else tb.SIDE_FROM
                if kind == "position":
                    self._check_follower(e, a, self.constraints[spec.edges.index(e)])
        else:
            order = [index[a] for a in members]
            role = tb.ROLE_PHASE if kind == "position" else tb.ROLE_CONSENSUS
            for a in members:
                ai[index[a], tb.A_ROLE] = role
        self.phases: dict[str, Constraint] = {}
        if leaderless and kind == "position":
            for a in members:
                pm = self._phase_map(a, spec.phases.get(a, DEFAULT_PHASE), lengths[a])
                self.phases[a] = pm
                ai[index[a], tb.A_PHASE_ADDR] = pm.address
        self.roles = ai[:, tb.A_ROLE].copy()
        self.order = np.array(order, dtype=np.int64)
        self._arrays = (ai, af, ei, ef, np.array(flat or [0], dtype=np.int64), self.order)
        self.record = (
            int(n),
            int(m),
            address(ai),
            address(af),
            address(ei),
            address(ef),
            address(self._arrays[4]),
            address(self.order),
            len(order),
        )

    # ---- checks that need the curves ---------------------------------------------------

    def _constraint(self, e, lengths: Mapping[str, float]) -> Constraint:
        key = f"{e.key}.constraint"
        L1, L2 = float(lengths[e.frm]), float(lengths[e.to])
        if self._make_constraint is not None:
            with _explained(e.constraint, L1, L2, key):
                return self._make_constraint(e.constraint, L1, L2, key, self.warnings)
        with _warnings.catch_warnings(record=True) as caught, \
                _explained(e.constraint, L1, L2, key):
            _warnings.simplefilter("always")
            con = Constraint(e.constraint, L1, L2, key=key)
        for w in caught:
            msg = " ".join(str(w.message).split())
            if msg not in self.warnings:
                self.warnings.append(msg)
        return con

    def _check_follower(self, e, follower: str, con: Constraint | None) -> None:
        """The follower must be able to enforce its edge with what it receives."""
        assert con is not None
        pair = e.key == "sync"  # the one-edge form [sync] agents = [a, b]: name its keys
        # the error's key names the edge (sync.edges[1].communication): say which agents
        label = "" if pair else f"on the edge {e.frm} -> {e.to}, "
        if e.communication == "none":
            if follower != e.to:
                if pair:
                    raise SpecError(
                        "with communication 'none' the constrained (second) agent holds its "
                        "position and only the first agent can pace; make the first agent "
                        "the pacer", "sync.pacer")
                raise SpecError(
                    f"{label}with communication \"none\" the follower holds its speed, so "
                    f"it must be the edge's `to` (the constrained side), got {follower!r} as "
                    "`from`; choose the leader so that the follower is `to`",
                    f"{e.key}.communication")
            if not (con.linear and abs(con.slope_min) <= 1e-12 and abs(con.slope_max) <= 1e-12):
                raise SpecError(
                    f"{label}communication 'none' is feasible only for a constant "
                    f"constraint (f' = 0, Prop. 5.3.6 (i)); {con.text!r} has f' in "
                    f"[{con.slope_min:.4g}, {con.slope_max:.4g}]", f"{e.key}.communication")
        elif e.communication == "input":
            if not (con.linear and abs(con.slope_min) > 1e-12):
                raise SpecError(
                    f"{label}communication 'input' is feasible only when f' is a non-zero "
                    f"constant (Prop. 5.3.6 (ii)); {con.text!r} is not linear with non-zero "
                    "slope", f"{e.key}.communication")
        vanishes = con.slope_min <= 0.0 <= con.slope_max
        if follower == e.frm and e.communication != "none" and vanishes:
            if pair:
                raise SpecError(
                    f"with the second agent as pacer the first divides by f'(s), but f' of "
                    f"{con.text!r} vanishes on [0, L1] (f' in [{con.slope_min:.4g}, "
                    f"{con.slope_max:.4g}]); make the first agent the pacer", "sync.pacer")
            raise SpecError(
                f"{label}the follower {follower!r} is the edge's `from`, so it divides by "
                f"f'(s), but f' of {con.text!r} vanishes on [0, L1] (f' in "
                f"[{con.slope_min:.4g}, {con.slope_max:.4g}]); make {follower!r} the parent "
                "(another leader)", f"{e.key}.constraint")

    def _phase_map(self, name: str, text: str, length: float) -> Constraint:
        key = f"agents.{name}.phase"
        with _warnings.catch_warnings(record=True), \
                _explained(text, float(length), 1.0, key, ("s", "L")):
            _warnings.simplefilter("always")
            pm = Constraint(text, float(length), 1.0, key=key, variables=("s", "L"))
        if not pm.is_circle_map or pm.winding == 0:
            raise SpecError(f"{text!r} is not a circle map of the curve onto R mod 1 (expected "
                            f"phase(s + L) = phase(s) + k with a whole k != 0 and L-periodic "
                            f"derivatives; phase(L) - phase(0) = {pm.winding} after rounding)",
                            key)
        if pm.slope_min <= 0.0 <= pm.slope_max:
            raise SpecError(f"{text!r}: its derivative vanishes on [0, L] (in [{pm.slope_min:.4g},"
                            f" {pm.slope_max:.4g}] 1/m); the agent divides by it", key)
        return pm

    # ---- conveniences -------------------------------------------------------------------

    @property
    def rate(self) -> float | None:
        """The laws' sampling rate (Hz), None for continuous laws."""
        return self.spec.effective_rate

    def parent(self, i: int) -> int:
        """The index of agent i's parent in a leader tree (whose input its law reads), or -1."""
        if self.roles[i] != tb.ROLE_FOLLOWER:
            return -1
        return int(self._arrays[0][i, tb.A_PARENT])

    def pacer_coupling(self, i: int) -> float:
        """The root's gain on its neighbours' position errors (0 for other agents)."""
        if self.roles[i] != tb.ROLE_ROOT:
            return 0.0
        return float(self._arrays[1][i, tb.AF_PACER_COUPLING])

    def neighbours(self, i: int) -> list[int]:
        """Agents joined to agent i by an edge."""
        out = []
        for e in self.spec.edges:
            a, b = self.index[e.frm], self.index[e.to]
            if a == i:
                out.append(b)
            elif b == i:
                out.append(a)
        return out


# --------------------------------------------------------------------------- messages


@contextmanager
def _explained(text: str, L1: float, L2: float, key: str,
               variables: tuple[str, ...] = ("s", "L1", "L2")) -> Iterator[None]:
    """Errors of a constraint (or phase map) named once by ``key``, and an overflow said
    as one: the constraint's own check calls ``1e308*s`` "not continuous" when its values
    leave float64 on [0, L1]."""
    try:
        yield
    except SpecError as exc:
        message = _overflow(text, L1, L2, variables)
        if message is not None:
            raise SpecError(message, key) from None
        body = str(exc)
        if exc.key is None and body.startswith(f"{key}: "):  # the tape's errors (key in text)
            raise SpecError(body[len(key) + 2:], key) from None
        raise


def _overflow(text: str, L1: float, L2: float, variables: tuple[str, ...]) -> str | None:
    """Why the constraint ``text`` overflows float64 on [0, L1], or None if it does not."""
    import sympy as sp

    from ..geometry.expression_limits import N_CONSTRAINT_CHECK
    from ..geometry.expressions import parse_expression
    from ..geometry.tape import build_tape
    from ..geometry.tape_interpreter import tape_values

    names = list(variables)
    lengths = dict(zip(names[1:], (L1, L2), strict=False))
    with_lengths = ", ".join(f"{n} = {v:.6g}" for n, v in lengths.items())
    domain = f"[0, {names[1]}] = [0, {L1:.6g}]"
    s = sp.Symbol("s", real=True)
    try:
        expr = parse_expression(text, names, symbols={"s": s})
        expr = expr.subs({sp.Symbol(n, real=True): v for n, v in lengths.items()})
        for a in sorted(expr.atoms(sp.Number), key=abs, reverse=True):
            try:
                big = not math.isfinite(float(a))
            except (OverflowError, TypeError, ValueError):
                big = True
            if big:
                return (f"{text!r} overflows float64 with {with_lengths}: it has the constant "
                        f"{sp.Float(a, 4)!s} (|x| > 1.8e308); expected f(s), f'(s) and f''(s) "
                        f"finite on {domain}")
        tape = build_tape([expr], [s])
    except SpecError:
        return None
    grid = np.linspace(0.0, L1, N_CONSTRAINT_CHECK)
    with np.errstate(all="ignore"):
        vals = tape_values(tape, grid, 2)[0]  # (3, n): f, f', f''
    finite = np.isfinite(vals)
    if finite.all():
        return None  # a pole between the grid points, found by interval arithmetic
    i = int(np.argmax(~finite.all(axis=0)))
    k = int(np.argmax(~finite[:, i]))
    # the exact value there (SymPy's floats have no exponent limit): a real number means
    # that f^(k) is defined at s but float64 cannot hold it or an intermediate result;
    # a pole or a restricted domain (log(s) at 0) gives zoo, oo, nan or a complex number
    try:
        exact = (sp.diff(expr, s, k) if k else expr).evalf(20, subs={s: sp.Float(grid[i])})
        real = bool(exact.is_real and exact.is_finite and exact.is_number)
    except Exception:  # a failed evaluation only means "not known"
        real = False
    near = vals[k, max(i - 1, 0):i + 2]
    if not real and not (np.abs(near[np.isfinite(near)]) >= _NEAR_OVERFLOW).any():
        return None  # "not continuous" is right
    what = ("f(s)", "f'(s)", "f''(s)")[k]
    if real and abs(exact) <= sys.float_info.max:
        why = f"its value is {float(exact):.6g}, but an intermediate result exceeds 1.8e308"
    elif real:
        why = f"|{what}| = {sp.Float(abs(exact), 4)!s}, above the largest float64 1.797e+308"
    else:
        why = "|x| > 1.8e308"
    return (f"{text!r} overflows float64 at s = {grid[i]:.6g} in {domain}: {what} is not "
            f"finite ({why}); expected f(s), f'(s) and f''(s) finite on {domain} (smaller "
            "coefficients)")
