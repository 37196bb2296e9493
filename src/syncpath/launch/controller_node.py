"""The controller node: one robot's path-following controller and synchronization law.

It runs the very objects :mod:`syncpath.sim.stepped` steps in one process, a
:class:`~syncpath.agent.controller.PathFollowingController` and, in a graph, a
:class:`~syncpath.sync.node.SyncNode`, on what comes over the transport: its plant's state
(odometry or joint states), its neighbours' signed ``TangentialState`` messages (only those
that pass :class:`~syncpath.runtime.security.ReceiveFilter` reach the law; the others are
counted by reason). It sends the plant's command and its own message. The order of one
sampling instant is in :mod:`.plan`.

It also keeps the rows of ``trajectory.csv`` for its agent (the launcher joins them), so
the outputs of a launch are those of ``syncpath run``; with a journal (:mod:`.journal`) it
appends each row to a file as it goes, so that a node killed mid-run leaves its rows.

Under the wall clock a controller may be started into a running launch (a restart): it is
given the launch's tick 0, takes up the schedule at the tick of the first state it sees,
starts its controller from that state (a global projection onto the curve, as at t = 0),
and its neighbours' messages resume its law. A neighbour that goes away is then only a
silent one: its messages go stale and the law falls back (:class:`~syncpath.sync.node.
SyncNode`), until it comes back.
"""

from __future__ import annotations

import time
from contextlib import ExitStack
from typing import Any

import numpy as np

from ..agent.kernels import record_row
from ..runtime.clock import ManualClock, wall_clock
from ..runtime.ros_types import (
    Float64MultiArray,
    JointState,
    Odometry,
    TangentialState,
    Twist,
    time_from_seconds,
    time_to_ns,
    time_to_seconds,
)
from ..runtime.security import ReceiveFilter, sign
from ..runtime.transport import DEFAULT_LEASE, InprocBus, Transport
from ..sim import status as st
from ..sync.messages import TangentialMessage
from ..sync.node import SyncNode
from . import robot_io as rio
from .inbox import (
    Inbox,
    NodeStoppedError,
    NodeTimeoutError,
    raise_if_stopped,
    stopped_result,
    wait_matched,
)
from .journal import RowJournal
from .node_result import NodeResult
from .plan import LaunchPlan
from .plant_node import reader_for
from .schedule import (
    NEIGHBOUR_DEADLINE,
    NEIGHBOUR_DEADLINE_RT,
    WallSchedule,
    enter_wall_loop,
    latency_figures,
    realtime_counts,
)
from .session import warm_sync_node

__all__ = ["ControllerNode"]

#: How far ahead of a receiver's wall clock a stamp may be (s): processes of one host.
_WALL_FUTURE = 0.01
#: Messages a neighbour's reader keeps between two takes: a flood of foreign messages
#: must not push out the genuine ones before the receive checks see them.
_TANGENTIAL_DEPTH = 1024
#: Messages a node keeps that are not due yet (of an instant it has not reached); beyond,
#: the oldest is checked at once (and rejected as from the future).
_MAX_PENDING = 4096


def _wrap(eta: float, length: float) -> float:
    e = eta % length
    return 0.0 if e >= length else e


class ControllerNode:
    """One robot's controller under a lockstep clock.

    Parameters
    ----------
    run : _Run
        The prepared stepped run of the scenario.
    plan : LaunchPlan
    name : str
        The agent.
    transport : Transport
    key : bytes
        The launch's key: signs this node's messages, checks the neighbours'.
    peer_timeout : float
        Longest wait (s) for the plant's state or a neighbour's message.
    extra_readers : int
        Readers of this node's topics besides the launch's nodes (a recorder).
    wall : bool
        Run under the wall clock (else lockstep).
    start_time : float, optional
        Wall clock: the launch's tick 0 (Unix time, s), given to a controller that is
        (re)started into a running launch; default: from the plant's first state.
    journal : path, optional
        Append every output row to this file as it is recorded (:mod:`.journal`).
    gate : ThreadGate or DirectoryGate, optional
        Wall clock: the launch's start gate, passed once this node is ready (its kernels
        warmed up), so that tick 0 does not find it still starting (a restart passes none).
    rt_priority : int
        ``SCHED_FIFO`` priority of the wall-clock loop; 0 keeps normal scheduling.
    start_timeout : float
        Longest wait (s) at the start for the peers' endpoints to match (and at the wall
        clock's start gate): peers may still be importing and loading their kernels.
    stop : threading.Event, optional
        Set by an in-process launch to stop this node (it ends as on SIGINT).
    started : threading.Event, optional
        Set by this node once its first tick is done.
    """

    role = "controller"

    def __init__(self, run: Any, plan: LaunchPlan, name: str, transport: Transport,
                 key: bytes, *, peer_timeout: float = 30.0, extra_readers: int = 0,
                 wall: bool = False, start_time: float | None = None,
                 journal: Any = None, gate: Any = None, rt_priority: int = 0,
                 start_timeout: float = 60.0, stop: Any = None,
                 started: Any = None) -> None:
        self.plan = plan
        self.start_timeout = float(start_timeout)
        self.stop = stop
        self.started = started
        self.wall = bool(wall)
        if start_time is not None and not self.wall:
            raise ValueError("a start time is for a wall-clock launch")
        self.start_time = None if start_time is None else float(start_time)
        self.gate = gate
        self.inproc = isinstance(transport, InprocBus)
        self.rt_priority = int(rt_priority)  # SCHED_FIFO priority of the loop; 0: normal
        self.realtime_error: str | None = None
        self.sched: WallSchedule | None = None  # the wall clock's, from the first state
        self.ap = ap = plan.agents[name]
        self.agent = run.agents[ap.index]
        self.key = key
        self.peer_timeout = float(peer_timeout)
        self.extra_readers = int(extra_readers)
        self.ctl = self.agent.controller(self.agent.x0)
        graph = run.system.graph
        self.member = graph is not None and name in graph.names
        # the receivers' time: simulated under lockstep, Unix time under the wall clock
        self.clock = wall_clock if self.wall else ManualClock(0.0)
        base = ap.model == "unicycle"
        # a restarted base takes its first heading as it is (the plant's may have turned)
        heading = None if self.start_time is not None else float(self.agent.x0[2])
        self.decode = rio.OdometryDecoder(heading) if base else None
        self.cmd = transport.writer(ap.command_topic, Twist if base else Float64MultiArray)
        self.writers = [self.cmd]
        self.state_in = Inbox(reader_for(transport, ap.state_topic,
                                         Odometry if base else JointState), self._alive)
        self.tan_out = None
        self.inboxes: dict[str, Inbox] = {}
        self.sync: SyncNode | None = None
        if self.member:
            self.ctl.drive_by_sync()
            if self.wall:
                # real time: a neighbour silent for longer than the timeout is stale and the
                # law falls back (the scenario's [network] timeout, else the lease, 0.2 s); a
                # message older than the instant (one that missed its wait) is advanced to
                # the instant by its age (the scenario's [network] estimator, else
                # "extrapolate": held as it is, a message one tick old puts an error of
                # eta_dot T, 1e-3 m at 200 Hz, into the edge for a tick)
                net = run.system.network
                self.sync = SyncNode(graph, name,
                                     timeout=net.timeout if net is not None else DEFAULT_LEASE,
                                     estimator=net.estimator if net is not None else "extrapolate")
            else:
                self.sync = SyncNode(graph, name)
            self.tan_out = transport.writer(ap.tangential_topic, TangentialState)
            self.writers.append(self.tan_out)
            for j in ap.neighbours:
                self.inboxes[j] = Inbox(reader_for(transport, plan.agents[j].tangential_topic,
                                                   TangentialState, depth=_TANGENTIAL_DEPTH),
                                        self._alive)
            horizon = plan.n_ticks * plan.dt + 1.0
            self.filter = ReceiveFilter(
                key, {plan.agents[j].tangential_topic: j for j in ap.neighbours},
                timeout=horizon, clock=self.clock,
                future_tolerance=_WALL_FUTURE if self.wall else 0.0)
        lay = run.layout
        i = ap.index
        end = lay.starts[i + 1] if i + 1 < len(lay.starts) else lay.edges
        self.width = end - lay.starts[i]
        n_out = plan.n_out
        self.rows = np.full((n_out, self.width), np.nan)
        self.meas = np.full((n_out, 2), np.nan)
        self.v = np.full(n_out, np.nan)
        self.fallback_col = np.zeros(n_out)
        self.msg_age = np.zeros(n_out)
        self.n_rows = 0
        self.sent = 0
        self.fallback = 0.0
        self.fallback_instants = 0  # sampling instants at which the law fell back
        self.ticks = 0
        self.ages: list[float] = []  # wall clock: age (s) of every accepted message
        self.late = 0  # wall clock: commands sent after the plant's deadline
        self.skipped = 0  # wall clock: states never used (a newer one had come)
        # wall clock, per tick (s after its start; nan: not reached): the state taken, the
        # command sent
        self.state_at = np.full(plan.n_ticks + 1, np.nan)
        self.sent_at = np.full(plan.n_ticks + 1, np.nan)
        self._unjournaled: list[int] = []  # rows recorded, their journal write deferred
        self.neighbour_misses = 0  # wall clock: messages of the instant not there in time
        self.stops = 0  # wall clock: stop commands sent to a plant silent for a lease
        self.last_u: np.ndarray | None = None
        self.first_tick: int | None = None  # the tick this node started at
        self.t0: float | None = None  # wall clock: Unix time of tick 0
        self.journal = None if journal is None else RowJournal(journal, self.width)

    # ------------------------------------------------------------------ transport

    def _alive(self) -> None:
        raise_if_stopped(self.stop)
        for w in self.writers:
            w.assert_liveliness()

    def _state(self, t: float) -> np.ndarray:
        self._state_wait(t)
        return self._decode_state(self.state_in.queue.popleft())

    def _wall_state(self, k_last: int,
                    sched: WallSchedule | None) -> tuple[int, np.ndarray, WallSchedule]:
        """The newest state under the wall clock, its tick, and the schedule (from the
        stamp of tick 0)."""
        inbox = self.state_in
        t = (k_last + 1) * self.plan.dt
        for _ in range(_MAX_PENDING):  # states of ticks already done are dropped
            self._state_wait(t)
            msgs = list(inbox.queue)
            inbox.queue.clear()
            newer = []
            for msg in msgs:
                stamp = time_to_seconds(msg.header.stamp)
                if sched is None:
                    real_time = self.rt_priority > 0 and self.realtime_error is None
                    sched = WallSchedule(self.start_time if self.start_time is not None
                                         else stamp, self.plan.dt,
                                         NEIGHBOUR_DEADLINE_RT if real_time
                                         else NEIGHBOUR_DEADLINE)
                    self.sched = sched
                k = sched.tick_of(stamp)
                if k > k_last and k <= self.plan.n_ticks:
                    newer.append((k, msg))
            if newer:
                break
        else:
            raise NodeStoppedError(f"the plant of {self.ap.name} repeats the states of ticks "
                                   f"up to {k_last}")
        if self.first_tick is None:
            # (re)started: begin at the newest state, from a projection of that state
            self.first_tick = newer[0][0] if self.start_time is None else newer[-1][0]
            self.t0 = sched.t0
            if self.start_time is not None:
                newer = newer[-1:]
                x = self._decode_state(newer[0][1])
                self.ctl = self.agent.controller(x)
                if self.member:
                    self.ctl.drive_by_sync()
                return newer[0][0], x, sched
        # behind by more than a tick: the older states are only recorded (in order, so that
        # the heading unwraps), the newest is the one the controller acts on
        for k, msg in newer[:-1]:
            x = self._decode_state(msg)
            if k % self.plan.per_out == 0:
                self._record(k // self.plan.per_out, x)
        k, msg = newer[-1]
        return k, self._decode_state(msg), sched

    def _warm_up(self) -> None:
        """Run the law once on a throw-away controller and node, so that loading their
        machine code does not fall into tick 0 of a real-time run."""
        ctl = self.agent.controller(self.agent.x0)
        x = np.array(self.agent.x0, dtype=float)
        m = ctl.measure(x)
        ctl.step(0.0, x)
        record_row(self.agent.packed, x, ctl.par, np.empty(self.width))
        if self.sync is not None:
            net = self.sync
            warm_sync_node(SyncNode(net.graph, self.ap.name, timeout=net.timeout,
                                    estimator=net.estimator), m.eta, m.eta_dot)
            sign(self.key, TangentialState(sender=self.ap.name, length=1.0))

    def _decode_state(self, msg: Any) -> np.ndarray:
        if self.decode is not None:
            return self.decode(msg)
        return rio.joint_state_to_x(msg, self.agent.n_inputs)

    def _state_wait(self, t: float) -> None:
        inbox = self.state_in

        def ready() -> bool:
            if not inbox.queue and inbox.left():
                raise NodeStoppedError(f"the plant of {self.ap.name} went away at t = {t:.6g} s")
            return bool(inbox.queue)

        try:
            if self.wall and self.ticks > 0 and not inbox.wait_until(
                    ready, DEFAULT_LEASE, "", quiet=True):
                # real time: a plant silent for a lease is lost; command it to stop (zero
                # speed, or the torques held) while waiting for it to come back
                self._send_stop()
            inbox.wait_until(ready, self.peer_timeout, f"state of t = {t:.6g} s")
        except NodeTimeoutError:
            lost = f" (its liveliness was lost {inbox.losses} time(s))" if inbox.losses else ""
            raise NodeTimeoutError(f"the plant of {self.ap.name} sent no state of t = {t:.6g} s "
                                   f"within {self.peer_timeout:g} s{lost}") from None

    def _send_stop(self) -> None:
        """The command that stops the plant: zero speed and turn rate for a base, the
        torques last sent for an arm (its driver holds them)."""
        self.stops += 1
        if self.ap.model == "unicycle":
            self.cmd.write(Twist())
        elif self.last_u is not None:
            self.cmd.write(rio.arm_command(self.last_u))

    def _send_command(self, x: np.ndarray, u: np.ndarray) -> None:
        self.last_u = u
        if self.ap.model == "unicycle":
            self.cmd.write(rio.twist_command(x, u, self.plan.dt))
        else:
            self.cmd.write(rio.arm_command(u))

    def _publish(self, inst: int, t: float, eta: float, eta_dot: float, v: float) -> None:
        L = float(self.agent.length)
        msg = TangentialState(stamp=time_from_seconds(t), sender=self.ap.name, seq=inst,
                              eta=_wrap(eta, L), eta_dot=float(eta_dot), v=float(v), length=L)
        self.tan_out.write(sign(self.key, msg))
        self.sent += 1

    def _deliver(self, final: bool = False) -> None:
        """Check the neighbours' messages that are due (stamped at or before now) and hand
        the accepted ones to the law; ``final`` checks every message left."""
        now_ns = round(self.clock() * 1e9)
        for inbox in self.inboxes.values():
            inbox.drain()
            keep = []
            for msg in inbox.queue:
                # under the wall clock every message is checked when it comes
                due = final or self.wall or not isinstance(msg, TangentialState) or \
                    time_to_ns(msg.stamp) <= now_ns
                if not due and len(keep) < _MAX_PENDING:
                    keep.append(msg)
                    continue
                if self.filter.check(inbox.topic, msg) is None and not final:
                    stamp = time_to_seconds(msg.stamp)
                    if self.wall:
                        self.ages.append(time.time() - stamp)
                        if self.sched is not None:  # the law's time: since tick 0
                            stamp = self.sched.launch_time(stamp)
                    self.sync.receive(TangentialMessage(
                        msg.sender, int(msg.seq), stamp, msg.eta, msg.eta_dot, msg.v,
                        msg.length))
            inbox.queue.clear()
            inbox.queue.extend(keep)

    def _wait_neighbour(self, j: str, target: int, t: float, until: float | None) -> None:
        if target < 0:
            return
        inbox = self.inboxes[j]

        def ready() -> bool:
            self._deliver()
            last = self.filter.last_seq(j)
            if last is not None and last >= target:
                return True
            if inbox.left() and not inbox.queue:
                if self.wall:  # real time: a neighbour gone is a silent one (its messages
                    return True  # go stale, the law falls back) until it comes back
                raise NodeStoppedError(f"neighbour {j} of {self.ap.name} went away at "
                                       f"t = {t:.6g} s")
            return False

        if until is None:
            inbox.wait_until(ready, self.peer_timeout, f"message {target} of {j} (t = {t:.6g} s)")
        elif not inbox.wait_until(ready, max(until - time.time(), 0.0), "", quiet=True):
            self.neighbour_misses += 1  # the law uses the newest it has

    # ------------------------------------------------------------------ one instant

    def _sample(self, k: int, t: float, x: np.ndarray, sched: WallSchedule | None) -> None:
        m = self.ctl.measure(x)
        inst = self.plan.instant(k)
        stamp = t if sched is None else sched.start(k)
        if self.ap.early:
            self._publish(inst, stamp, m.eta, m.eta_dot, self.ctl.state.v_held)
        until = None if sched is None else sched.neighbour_deadline(k)
        # lockstep: every neighbour, for exactness and to bound the drift; wall clock: the
        # ones the law reads (time itself keeps the nodes together)
        for j in self.ap.neighbours if sched is None else self.ap.reads:
            self._wait_neighbour(j, inst - self.ap.wait_lag[j], t, until)
        self._deliver()
        if sched is None:
            v = self.sync.step(m.eta, m.eta_dot)
        else:  # the messages aged to now, in time since tick 0 (held as they are by
            # SyncNode's "hold"); a message of this instant has age 0
            v = self.sync.step(m.eta, m.eta_dot, sched.launch_time(stamp))
        self.fallback = float(self.sync.fallback)
        self.fallback_instants += int(self.sync.fallback)
        self.ctl.state.v_held = v
        if not self.ap.early:
            self._publish(inst, stamp, m.eta, m.eta_dot, v)

    def _record(self, r: int, x: np.ndarray) -> None:
        row = np.empty(self.width)
        record_row(self.agent.packed, x, self.ctl.par, row)
        self.rows[r] = row
        if self.member:
            hint = self.ctl.state.lam_hint
            m = self.ctl.measure(x)
            self.ctl.state.lam_hint = hint
            self.meas[r] = (m.eta, m.eta_dot)
            self.v[r] = self.ctl.state.v_held
            self.fallback_col[r] = self.fallback
        self.n_rows = r + 1
        if self.journal is not None:
            self._unjournaled.append(r)
            if not self.wall:
                self._write_journal()

    def _write_journal(self) -> None:
        """Append the rows recorded since the last call to the journal (under the wall
        clock after the tick's command has gone: a file write is no part of the cycle)."""
        for r in self._unjournaled:
            self.journal.append(r, self.rows[r], self.meas[r], self.v[r], self.fallback_col[r],
                                self.msg_age[r])
        self._unjournaled.clear()

    def run(self) -> NodeResult:
        """Measure, synchronize, record and command, tick by tick to the horizon."""
        res = NodeResult(self.role, self.ap.name)
        plan = self.plan
        clocks = None
        stack = ExitStack()
        gcs = None
        try:
            ends = [(self.cmd, 1), (self.state_in.reader, 1)]
            if self.tan_out is not None:
                ends.append((self.tan_out, self.ap.readers_of_tangential + self.extra_readers))
            ends += [(ib.reader, 1) for ib in self.inboxes.values()]
            if self.wall:  # before the writers first assert their liveliness: a collection
                self._warm_up()  # longer than a lease would count as a loss at the peers
                gcs, self.realtime_error = enter_wall_loop(
                    stack, self.rt_priority, whole_process=not self.inproc)
            wait_matched(ends, self.start_timeout, self._alive)
            if self.wall:  # a reader's first take costs about 1 ms: not in tick 0
                for ib in (self.state_in, *self.inboxes.values()):
                    ib.drain()
            self._alive()  # ready: the first assertion (a lone plant starts on it)
            if self.wall:
                if self.gate is not None and self.start_time is None:
                    self.gate.wait(f"{self.ap.name}.controller", self.start_timeout,
                                   self._alive)
            clocks = (time.monotonic(), time.thread_time())
            sched: WallSchedule | None = None
            k_last = -1
            for step in range(plan.n_ticks + 1):
                raise_if_stopped(self.stop)
                if self.wall:
                    k, x, sched = self._wall_state(k_last, sched)
                    if k_last < 0:
                        k_last = k - 1  # a restart begins where the launch is
                    self.skipped += k - k_last - 1
                    k_last = k
                    self.state_at[k] = time.time() - sched.start(k)
                else:
                    k = step
                    self.clock.set(k * plan.dt)
                    x = self._state(k * plan.dt)
                t = k * plan.dt
                if self.member and plan.is_sync_tick(k):
                    self._sample(k, t, x, sched)
                if k % plan.per_out == 0:
                    self._record(k // plan.per_out, x)
                if k == plan.n_ticks:
                    self.ticks = k
                    break
                u = self.ctl.step(t, x)
                if not np.all(np.isfinite(u)):
                    res.status = st.NON_FINITE
                    res.message = (f"the controller of {self.ap.name} computed a non-finite "
                                   f"input at t = {t:.6g} s")
                    break
                self._send_command(x, u)
                if sched is not None:
                    now = time.time()
                    self.sent_at[k] = now - sched.start(k)
                    if now > sched.command_deadline(k):
                        self.late += 1
                    if self._unjournaled:
                        self._write_journal()
                    if gcs is not None:  # the command has gone: the slack of the tick
                        gcs.collect()
                self.ticks = k + 1
                if self.started is not None and not self.started.is_set():
                    self.started.set()  # its first tick is done
        except NodeStoppedError as exc:
            res.status, res.message = stopped_result(self.stop, exc)
        except KeyboardInterrupt:
            res.status, res.message = st.INTERRUPTED, "interrupted"
        finally:
            stack.close()
        if self.member:
            self._deliver(final=True)  # count what came and was never due
        res.ticks = self.ticks
        n = self.n_rows
        r0 = 0 if self.first_tick is None else min(-(-self.first_tick // plan.per_out), n)
        res.counts = self.counts()
        if clocks is not None:
            res.counts["loop_wall_s"] = time.monotonic() - clocks[0]
            res.counts["loop_cpu_s"] = time.thread_time() - clocks[1]
        res.counts.update(realtime_counts(self.wall, self.rt_priority, self.realtime_error))
        res.arrays = {"rows": self.rows[r0:n], "meas": self.meas[r0:n], "v": self.v[r0:n],
                      "fallback": self.fallback_col[r0:n], "msg_age": self.msg_age[r0:n],
                      "first_row": np.array([r0])}
        if self.journal is not None:
            self._write_journal()
            self.journal.close()
        if self.wall:
            res.counts.update(latency_figures("state_latency", self.state_at))
            res.counts.update(latency_figures("command_sent", self.sent_at))
            res.arrays.update(state_at=self.state_at, sent_at=self.sent_at)
        return res

    def counts(self) -> dict[str, Any]:
        """The node's message counters (summary.json's per-agent figures)."""
        inboxes = [self.state_in, *self.inboxes.values()]
        malformed = sum(int(ib.reader.stats().get("malformed", 0)) for ib in inboxes)
        rejected = (self.filter.rejected if self.member else 0) + malformed
        out: dict[str, Any] = {
            "messages_sent": self.sent,
            "messages_rejected": rejected,
            "peer_losses": sum(ib.losses for ib in inboxes),
            "deadline_misses": 0,
        }
        if self.wall and self.t0 is not None:  # when each peer was lost or went (sim. time)
            out["peer_events"] = [[ib.topic, kind, round(when - self.t0, 6)]
                                  for ib in inboxes for kind, when in ib.events]
        if self.wall:
            out.update(late_cycles=self.late, states_skipped=self.skipped, stops=self.stops,
                       neighbour_misses=self.neighbour_misses,
                       fallback_time=self.fallback_instants * self.plan.per_sync * self.plan.dt)
            if self.ages:
                a = np.array(self.ages) * 1e3
                out.update(msg_age_p50_ms=float(np.percentile(a, 50)),
                           msg_age_p99_ms=float(np.percentile(a, 99)),
                           msg_age_max_ms=float(a.max()))
        if self.member:
            reasons = self.filter.counts
            if malformed:
                reasons["undecodable"] = malformed
            out["rejected_by_reason"] = {k: v for k, v in reasons.items() if v}
            out["messages_accepted"] = self.filter.accepted
        return out
