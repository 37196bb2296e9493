"""The plant node: the stand-in for one robot's driver.

It integrates the agent's plant model under the command it last received (held over the
tick, as a driver holds a set point) and publishes what the robot publishes: odometry for a
base, joint states for an arm (:mod:`.robot_io`). Under ``--clock lockstep`` it advances
from tick k to k + 1 only when the command of tick k has come, so simulated time moves in
step with its controller. A plant of the scenario that lives in an external engine
(``engine = "mujoco"``) is advanced by that engine; the others by the same compiled
integrator that ``syncpath run`` uses, carrying its step size from tick to tick.

Under ``--clock wall`` the plant is a driver that outlives its controller: a controller
that goes away, or falls silent for a lease, is a *controller loss*; the plant then brakes
(:mod:`.brake`) and takes commands again when a controller (the same one, or one restarted)
sends them. The plant also keeps its own state and the input it applied at every output
instant, so that the rows of an instant no controller recorded (a controller that was
killed) are still known.
"""

from __future__ import annotations

import math
import time
from contextlib import ExitStack
from typing import Any

import numpy as np

from ..runtime.ros_types import Float64MultiArray, JointState, Odometry, Twist
from ..runtime.transport import DEFAULT_LEASE, InprocBus, Transport
from ..sim import status as st
from ..sim.integrate import ACCEPTED, BUDGET, REJECTED, STATUS, integrate, new_stats
from ..sim.systems import held_record
from . import robot_io as rio
from .brake import Brake
from .inbox import Inbox, NodeStoppedError, raise_if_stopped, stopped_result, wait_matched
from .node_result import NodeResult
from .plan import LaunchPlan
from .schedule import (
    START_MARGIN,
    WallSchedule,
    enter_wall_loop,
    latency_figures,
    realtime_counts,
    sleep_until,
)

__all__ = ["PlantNode", "reader_for"]

#: Integrator steps one tick may take under the wall clock (a diverging or very stiff loop
#: would otherwise hold the plant far beyond its period).
WALL_TICK_STEPS = 5000
#: Longest wait (s) of a plant started alone for a live controller before its tick 0.
_LONE_START_WAIT = 5.0
_NONE_T = np.zeros(0)
_NONE_OUT = np.zeros((0, 1))


def reader_for(transport: Transport, topic: str, msg_type: type, depth: int = 64) -> Any:
    """A node's reader: reliable on DDS. A lockstep run may lose nothing; and under either
    clock the writers' liveliness (manual by topic) reaches a reader only through the
    heartbeats a reliable writer sends to reliable readers: a best-effort reader would see
    a writer alive only once it writes, and a lost one only by its silence."""
    if isinstance(transport, InprocBus):
        return transport.reader(topic, msg_type, depth=depth)
    return transport.reader(topic, msg_type, depth=depth, reliable=True)


class PlantNode:
    """One robot's driver under a lockstep clock.

    Parameters
    ----------
    run : _Run
        The prepared stepped run of the scenario (its agents, tolerances, ticks).
    plan : LaunchPlan
    name : str
        The agent.
    transport : Transport
    peer_timeout : float
        Longest wait (s) for a command.
    extra_readers : int
        Readers of the state topic besides the controller (a recorder).
    wall : bool
        Keep real time (else lockstep).
    gate : ThreadGate or DirectoryGate, optional
        Wall clock: the launch's start gate.
    rt_priority : int
        ``SCHED_FIFO`` priority of the wall-clock loop; 0 keeps normal scheduling.
    start_timeout : float
        Longest wait (s) at the start for the peers' endpoints to match (and at the start
        gate).
    stop : threading.Event, optional
        Set by an in-process launch to stop this node (it ends as on SIGINT).
    started : threading.Event, optional
        Set by this node once its first tick is done.
    """

    role = "plant"

    def __init__(self, run: Any, plan: LaunchPlan, name: str, transport: Transport, *,
                 peer_timeout: float = 30.0, extra_readers: int = 0, wall: bool = False,
                 gate: Any = None, rt_priority: int = 0, start_timeout: float = 60.0,
                 stop: Any = None, started: Any = None) -> None:
        self.plan = plan
        self.start_timeout = float(start_timeout)
        self.stop = stop
        self.started = started
        self.wall = bool(wall)
        self.gate = gate
        self.inproc = isinstance(transport, InprocBus)
        self.rt_priority = int(rt_priority)  # SCHED_FIFO priority of the loop; 0: normal
        self.realtime_error: str | None = None
        self.ap = plan.agents[name]
        self.agent = run.agents[self.ap.index]
        self.rtol, self.atol = run.rtol, run.atol
        self.x = np.array(self.agent.x0, dtype=float)
        self.external = getattr(self.agent, "external_plant", None)
        if self.external is not None:
            self.external.reset(self.x)
        self.Sh = held_record(self.agent.packed)
        self.max_steps = int(run.max_steps)
        self.stats = new_stats(run.max_steps)
        self.h = 0.0
        self.u = np.zeros(self.agent.n_inputs)
        self.peer_timeout = float(peer_timeout)
        self.extra_readers = int(extra_readers)
        base = self.ap.model == "unicycle"
        self.writer = transport.writer(self.ap.state_topic, Odometry if base else JointState)
        self.inbox = Inbox(reader_for(transport, self.ap.command_topic,
                                      Twist if base else Float64MultiArray),
                           self._alive)
        n = len(self.x) // 2
        self.joint_names = list(self.agent.state_names[:n])
        self.ticks = 0
        self.misses = 0
        self.late_wakeups = 0
        # wall clock: the driver's side of a lost controller
        self.brake = Brake(self.agent, base)
        self.braking = False
        self.brake_ticks = 0
        # ticks of silence after which the controller is lost: a lease, rounded up
        self.lease_ticks = max(1, math.ceil(DEFAULT_LEASE / plan.dt - 1e-9))
        self.last_command = -1  # tick of the last command taken
        self.losses: list[list[float]] = []  # [t_lost, t_back or nan] (s, simulated time)
        n_out = plan.n_out
        self.out_x = np.full((n_out, len(self.x)), np.nan)
        self.out_u = np.full((n_out, self.agent.n_inputs), np.nan)
        # wall clock: when each tick's command came (s after the tick's start; nan: none)
        self.command_at = np.full(plan.n_ticks, np.nan)
        self.published_at = np.full(plan.n_ticks, np.nan)  # when its state had gone out

    def _alive(self) -> None:
        """Between the slices of a wait: stop if asked to, else assert the liveliness."""
        raise_if_stopped(self.stop)
        self.writer.assert_liveliness()

    def _publish(self, stamp: float) -> None:
        if self.ap.model == "unicycle":
            self.writer.write(rio.odometry(self.x, self.u[1], stamp))
        else:
            self.writer.write(rio.joint_state(self.x, self.u, self.joint_names, stamp))

    def _decode(self, msg: Any) -> np.ndarray:
        if self.ap.model == "unicycle":
            return rio.unicycle_input(msg, self.x, self.plan.dt)
        return rio.arm_input(msg, self.agent.n_inputs)

    def _command(self, t: float) -> np.ndarray:
        def ready() -> bool:
            if not self.inbox.queue and self.inbox.left():
                raise NodeStoppedError(f"the controller of {self.ap.name} went away at "
                                       f"t = {t:.6g} s")
            return bool(self.inbox.queue)

        self.inbox.wait_until(ready, self.peer_timeout, f"command of t = {t:.6g} s")
        return self._decode(self.inbox.queue.popleft())

    def _advance(self, t0: float, t1: float) -> None:
        if self.external is not None:
            self.external.advance(self.u, t0, t1)
            x = np.array(self.external.state(), dtype=float)
            if not np.all(np.isfinite(x)):
                self.stats[STATUS] = st.NON_FINITE
                return
            self.x = x
            return
        if self.wall:  # real time: one tick may not take more than a bounded effort
            used = int(self.stats[ACCEPTED] + self.stats[REJECTED])
            self.stats[BUDGET] = min(self.max_steps, used + WALL_TICK_STEPS)
        self.h, _, _ = integrate(self.Sh, t0, t1, self.x, self.u.copy(), self.rtol, self.atol,
                                 self.h, self.stats, _NONE_T, _NONE_OUT, _NONE_OUT, 0)

    def _warm_up(self) -> None:
        """Run the integrator once on copies, so that loading its machine code (a fraction
        of a second on the first call) does not fall into tick 0 of a real-time run."""
        if self.external is not None:
            return
        x, stats = self.x.copy(), new_stats(self.max_steps)
        integrate(self.Sh, 0.0, self.plan.dt, x, self.u.copy(), self.rtol, self.atol, 0.0,
                  stats, _NONE_T, _NONE_OUT, _NONE_OUT, 0)

    def _wall_command(self, k: int, sched: WallSchedule) -> None:
        """The newest command that came by the deadline of tick k; else hold the last one
        (a miss), or brake once no command has come for a lease."""
        inbox = self.inbox
        deadline = sched.command_deadline(k)
        inbox.wait_until(lambda: bool(inbox.queue), max(deadline - time.time(), 0.0),
                         "command", quiet=True)
        t = k * self.plan.dt
        if inbox.queue:
            self.command_at[k] = time.time() - sched.start(k)
            msg = inbox.queue[-1]
            inbox.queue.clear()
            self.u = self._decode(msg)
            self.last_command = k
            if self.braking:  # a controller is back
                self.braking = False
                self.losses[-1][1] = t
            return
        silent = k - max(self.last_command, 0)  # ticks since the last command
        if not self.braking and (inbox.left() or silent >= self.lease_ticks):
            self.braking = True  # the controller is lost: a driver stops its robot
            self.brake.start(self.x)
            self.losses.append([t, float("nan")])
        if self.braking:
            self.brake_ticks += 1
            self.u = self.brake.input(self.x)
        else:
            self.misses += 1  # the driver holds the last command

    def run(self) -> NodeResult:
        """Publish, take the command, integrate, tick by tick to the horizon."""
        res = NodeResult(self.role, self.ap.name)
        plan = self.plan
        clocks = None
        sched = None
        stack = ExitStack()
        gcs = None
        try:
            if self.wall:  # before the writer first asserts its liveliness: a collection
                self._warm_up()  # longer than a lease would count as a loss at the peers
                gcs, self.realtime_error = enter_wall_loop(
                    stack, self.rt_priority, whole_process=not self.inproc)
            wait_matched([(self.writer, 1 + self.extra_readers), (self.inbox.reader, 1)],
                         self.start_timeout, self._alive)
            if self.wall:  # a reader's first take costs about 1 ms: not in tick 0 (what
                self.inbox.drain()  # it finds is dropped at tick 0, as every early command)
            self.writer.assert_liveliness()
            if self.wall:
                if self.gate is not None:  # the launch's common start
                    t0 = self.gate.wait(self.ap.name, self.start_timeout,
                                        self._alive)
                else:  # a plant alone starts once a controller is ready (its command
                    # writer asserts its liveliness only after its warm-up), or after
                    # _LONE_START_WAIT at most (a robot does not wait for its controller)
                    if not self.inproc:
                        self.inbox.wait_until(lambda: self.inbox.alive > 0, _LONE_START_WAIT,
                                              "", quiet=True)
                    t0 = time.time() + START_MARGIN
                sched = WallSchedule(t0, plan.dt)
            clocks = (time.monotonic(), time.thread_time())
            for k in range(plan.n_ticks + 1):
                raise_if_stopped(self.stop)
                t = k * plan.dt
                if k == plan.n_ticks and k % plan.per_out == 0:
                    self.out_x[k // plan.per_out] = self.x
                    self.out_u[k // plan.per_out] = self.u
                if sched is None:
                    self._publish(t)
                else:
                    if k == 0:  # the start margin is longer than a lease: stay alive
                        while sched.start(0) - time.time() > 0.05:
                            time.sleep(0.04)
                            self.writer.assert_liveliness()
                    if sleep_until(sched.start(k)) > 0.5 * plan.dt:
                        self.late_wakeups += 1
                    self.inbox.drain()
                    self.inbox.queue.clear()  # commands of earlier ticks, come too late
                    self._publish(sched.start(k))
                    if k < plan.n_ticks:
                        self.published_at[k] = time.time() - sched.start(k)
                if k == plan.n_ticks:
                    break
                if sched is None:
                    self.u = self._command(t)
                else:
                    self._wall_command(k, sched)
                if k % plan.per_out == 0:
                    self.out_x[k // plan.per_out] = self.x
                    self.out_u[k // plan.per_out] = self.u
                self._advance(t, t + plan.dt)
                if self.stats[STATUS] != st.OK:
                    res.status = int(self.stats[STATUS])
                    why = st.MESSAGES[res.status]
                    if self.wall and res.status == st.MAX_STEPS and \
                            self.stats[BUDGET] < self.max_steps:
                        why = (f"one tick needed more than {WALL_TICK_STEPS} integrator steps "
                               "(the closed loop is diverging or too stiff for real time)")
                    res.message = f"the plant of {self.ap.name} stopped at t = {t:.6g} s: {why}"
                    break
                self.ticks = k + 1
                if self.started is not None and not self.started.is_set():
                    self.started.set()  # its first tick is done
                if gcs is not None:  # the tick's state is out, its integration done
                    gcs.collect()
        except NodeStoppedError as exc:
            res.status, res.message = stopped_result(self.stop, exc)
        except KeyboardInterrupt:
            res.status, res.message = st.INTERRUPTED, "interrupted"
        finally:
            stack.close()
        res.ticks = self.ticks
        res.arrays = {"stats": np.array(self.stats), "x": self.x.copy(), "out_x": self.out_x,
                      "out_u": self.out_u}
        res.counts = {"peer_losses": self.inbox.losses, "deadline_misses": self.misses,
                      "late_wakeups": self.late_wakeups, "brake_ticks": self.brake_ticks,
                      "controller_losses": [[a, None if b != b else b] for a, b in self.losses],
                      "peer_events": [] if sched is None else
                      [[self.inbox.topic, kind, round(when - sched.t0, 6)]
                       for kind, when in self.inbox.events],
                      "samples_lost": int(self.inbox.reader.stats().get("samples_lost", 0))}
        if clocks is not None:
            res.counts["loop_wall_s"] = time.monotonic() - clocks[0]
            res.counts["loop_cpu_s"] = time.thread_time() - clocks[1]
        res.counts.update(realtime_counts(self.wall, self.rt_priority, self.realtime_error))
        if sched is not None:
            res.counts.update(latency_figures("command_latency", self.command_at[:self.ticks]))
            res.counts.update(latency_figures("state_published",
                                              self.published_at[:self.ticks]))
            res.arrays.update(command_at=self.command_at[:self.ticks],
                              published_at=self.published_at[:self.ticks])
        return res
