"""``syncpath launch``: one controller node and one plant node per agent, and their outcome.

Two transports (:mod:`syncpath.runtime.transport`):

* ``inproc`` (the default, no middleware): the nodes run as threads of this process on an
  in-process bus that hands every reader the message's CDR bytes decoded again, exactly
  what a DDS reader gets;
* ``dds``: every node is its own OS process (``syncpath node`` / ``syncpath plant``), on a
  Cyclone DDS domain of its own (a free domain id and a random discovery tag unless given),
  loopback only. The launcher starts them, watches them by process id, stops the others
  when one fails, and ends what it started.

Either way the nodes' results are joined into the outputs of ``syncpath run``
(:func:`~.session.assemble`); ``--record`` writes every topic to an MCAP file. A DDS launch
under the wall clock can also kill a node and restart it (:mod:`.faults`): the launcher
does both by process id at the given times, and joins the rows of every incarnation.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from ..errors import SpecError
from ..runtime.topics import DEFAULT_NAMESPACE, TOPIC_KINDS
from ..sim import status as st
from .faults import Fault, parse_faults
from .journal import read_journal
from .node_result import NodeResult, read_result
from .schedule import RT_PRIORITY_MAX
from .session import Prepared, assemble, load_kernels, prepare, row_width

__all__ = ["CLOCKS", "TRANSPORTS", "check_options", "check_rt_priority", "launch", "run_node"]

TRANSPORTS = ("inproc", "dds")
CLOCKS = ("lockstep", "wall")
#: Seconds a node gets to start (import, build, discovery) beyond the run's own budget.
_START_BUDGET = 120.0
#: Seconds the other nodes get to write their results after one failed.
_STOP_GRACE = 10.0
#: Depth of the recorder's readers (messages it may fall behind by).
_RECORD_DEPTH = 8192


def _topics(p: Prepared) -> list[tuple[str, type]]:
    out = []
    for ap in p.plan.agents.values():
        for topic in (ap.state_topic, ap.command_topic):
            out.append((topic, TOPIC_KINDS[topic.rsplit("/", 1)[1]]))
        if ap.readers_of_tangential:
            out.append((ap.tangential_topic, TOPIC_KINDS["tangential"]))
    return out


def run_node(p: Prepared, role: str, name: str, transport: Any, key: bytes | None, *,
             peer_timeout: float = 30.0, extra_readers: int = 0, clock: str = "lockstep",
             gate: Any = None, start_time: float | None = None,
             journal: Any = None, rt_priority: int = 0, start_timeout: float = 60.0,
             stop: Any = None, started: Any = None) -> NodeResult:
    """Run one node of a prepared launch to its end and return its result (the keywords
    are those of :class:`~.controller_node.ControllerNode` and
    :class:`~.plant_node.PlantNode`)."""
    from .controller_node import ControllerNode
    from .plant_node import PlantNode

    if name not in p.plan.agents:
        raise SpecError(f"no agent {name!r} in the scenario (agents: "
                        f"{', '.join(p.plan.agents)})", "--agent")
    if role == "plant":
        node: Any = PlantNode(p.run, p.plan, name, transport, peer_timeout=peer_timeout,
                              extra_readers=extra_readers, wall=clock == "wall", gate=gate,
                              rt_priority=rt_priority, start_timeout=start_timeout, stop=stop,
                              started=started)
    else:
        if key is None and p.plan.agents[name].readers_of_tangential:
            raise SpecError("a controller in a synchronization graph signs its messages: "
                            "give the launch's key file", "--key-file")
        node = ControllerNode(p.run, p.plan, name, transport, key or bytes(32),
                              peer_timeout=peer_timeout, extra_readers=extra_readers,
                              wall=clock == "wall", start_time=start_time, journal=journal,
                              gate=gate, rt_priority=rt_priority, start_timeout=start_timeout,
                              stop=stop, started=started)
    return node.run()


def _recorder(path: str | os.PathLike[str] | None, transport: Any, p: Prepared) -> Any:
    if path is None:
        return None
    from ..runtime.mcap_log import McapRecorder
    from .plant_node import reader_for

    rec = McapRecorder(path)
    for topic, msg_type in _topics(p):  # reliable on DDS: the log misses nothing
        rec.record_from(reader_for(transport, topic, msg_type, depth=_RECORD_DEPTH))
    return rec


def _launch_inproc(p: Prepared, key: bytes, record: Any, peer_timeout: float,
                   clock: str, rt_priority: int = 0,
                   start_timeout: float = 60.0,
                   on_started: Callable[[], None] | None = None
                   ) -> tuple[list[NodeResult], int | None]:
    """The nodes as threads of this process; returns their results and why the launch
    stopped them (None: it did not; ``INTERRUPTED`` on Ctrl-C, ``WALL_TIME`` when
    ``simulation.max_wall_time`` was spent, counted from the moment every node has done
    its first tick, as a run's budget excludes its build). ``on_started`` is called then.
    """
    from ..runtime.transport import InprocBus
    from .schedule import ThreadGate

    bus = InprocBus(lease=None, copy_messages="cdr", namespace=p.plan.namespace)
    rec = _recorder(record, bus, p)
    extra = 1 if rec is not None else 0
    results: dict[tuple[str, str], NodeResult] = {}
    # the start gate waits for every node: controllers warm up and freeze their heaps too
    gate = ThreadGate(2 * len(p.plan.agents)) if clock == "wall" else None

    stop = threading.Event()
    started = {(role, name): threading.Event()
               for name in p.plan.agents for role in ("plant", "controller")}

    # A node's end is its own event, not its thread's liveness: on Python 3.11, a Ctrl-C that
    # interrupts Thread.join can mark the joined thread as stopped while it still runs (the
    # bpo-45274 fix in _wait_for_tstate_lock releases the lock the running thread holds), and
    # the launch then read that node's result before it was written ("no result").
    done = {(role, name): threading.Event()
            for name in p.plan.agents for role in ("plant", "controller")}

    def work(role: str, name: str) -> None:
        try:
            _work(role, name)
        finally:
            done[(role, name)].set()

    def _work(role: str, name: str) -> None:
        try:
            results[(role, name)] = run_node(p, role, name, bus, key, peer_timeout=peer_timeout,
                                             extra_readers=extra, clock=clock, gate=gate,
                                             rt_priority=rt_priority,
                                             start_timeout=start_timeout, stop=stop,
                                             started=started[(role, name)])
        except Exception as exc:  # a node's own failure: reported as its result
            results[(role, name)] = NodeResult(role, name, st.NODE_STOPPED,
                                               f"{type(exc).__name__}: {exc}")
        if results[(role, name)].status != st.OK:
            stop.set()  # the others stop at once (over DDS the launcher sends them SIGINT)

    threads = [threading.Thread(target=work, args=(role, name), daemon=True,
                                name=f"{name}-{role}")
               for name in p.plan.agents for role in ("plant", "controller")]
    stopped = None
    budget = float(p.build.scenario.simulation.max_wall_time)
    deadline = None
    try:
        try:
            for th in threads:
                th.start()
            while not all(ev.is_set() for ev in done.values()):
                if rec is not None:
                    rec.poll()
                for ev in done.values():
                    ev.wait(timeout=0.01)
                if deadline is None and all(ev.is_set() or done[k].is_set()
                                            for k, ev in started.items()):
                    deadline = time.monotonic() + budget
                    if on_started is not None:
                        on_started()
                if stopped is None and deadline is not None and time.monotonic() > deadline:
                    stopped = st.WALL_TIME
                    stop.set()
        except KeyboardInterrupt:  # the nodes stop at their next tick or wait slice
            stopped = st.INTERRUPTED
            stop.set()
            end = time.monotonic() + _STOP_GRACE
            for ev in done.values():
                ev.wait(timeout=max(0.0, end - time.monotonic()))
    finally:
        if rec is not None:
            rec.poll()
            rec.close()
        bus.close()
        if clock == "wall":
            import gc

            gc.unfreeze()  # the wall-clock nodes froze this process's heap (freeze_heap)
    return [results.get((role, name), NodeResult(role, name, st.NODE_STOPPED, "no result"))
            for name in p.plan.agents for role in ("plant", "controller")], stopped


class _Child:
    """A node process started by the launcher (ended only by its pid).

    ``incarnation`` counts the starts of the node (2 and up: restarted by a fault);
    a controller appends its rows to a journal, so that killed it still leaves them.
    """

    def __init__(self, role: str, name: str, cmd: list[str], workdir: Path,
                 incarnation: int = 1, width: int = 0) -> None:
        self.role, self.name = role, name
        self.cmd = cmd
        self.workdir = workdir
        self.incarnation = incarnation
        self.width = width
        suffix = "" if incarnation == 1 else f".{incarnation}"
        stem = f"{name}.{role}{suffix}"
        self.result = workdir / f"{stem}.npz"
        self.log_path = workdir / f"{stem}.log"
        self.journal = workdir / f"{stem}.rows" if role == "controller" else None
        extra = ["--result", str(self.result)]
        if self.journal is not None:
            extra += ["--journal", str(self.journal)]
        self.killed_at: float | None = None  # launch time (s) of a fault's SIGKILL
        #: killed by the launcher as it stopped (a second Ctrl-C, or the grace spent)
        self.ended_by_launcher = False
        self._log = open(self.log_path, "wb")
        self.proc = subprocess.Popen([*cmd, *extra], stdin=subprocess.DEVNULL,
                                     stdout=self._log, stderr=subprocess.STDOUT,
                                     start_new_session=True,
                                     env={**os.environ, "PYTHONUNBUFFERED": "1"})
        self.pid = self.proc.pid

    def restarted(self, start_time: float) -> _Child:
        """A new process of this node, started into the running launch (tick 0 at
        ``start_time``, Unix time)."""
        return _Child(self.role, self.name, [*self.cmd, "--start-time", repr(start_time)],
                      self.workdir, self.incarnation + 1, self.width)

    def signal(self, sig: int) -> None:
        if self.proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, sig)

    def last_error(self) -> str:
        if not self._log.closed:
            self._log.flush()
        try:
            lines = self.log_path.read_text(errors="replace").splitlines()
        except OSError:
            return ""
        errs = [ln[len("error: "):] for ln in lines if ln.startswith("error: ")]
        return errs[-1] if errs else (lines[-1] if lines else "")

    def outcome(self) -> NodeResult:
        self._log.close()
        rc = self.proc.returncode
        if self.killed_at is not None:  # killed by a fault: what its journal kept
            arrays = read_journal(self.journal, self.width) if self.journal is not None else {}
            res = NodeResult(self.role, self.name, st.OK,
                             f"killed by a fault at t = {self.killed_at:g} s",
                             arrays=arrays, counts={"killed_at": self.killed_at,
                                                    "incarnation": self.incarnation})
            return res
        if self.result.exists():
            res = read_result(self.result)
            if rc not in (0, 1) and res.status == st.OK:
                res.status, res.message = st.NODE_STOPPED, f"exit status {rc}"
            res.counts["incarnation"] = self.incarnation
            return res
        if self.ended_by_launcher and self.journal is not None:
            # stopped before it could write its result: the rows its journal kept
            return NodeResult(self.role, self.name, st.INTERRUPTED,
                              "killed by the launcher as it stopped",
                              arrays=read_journal(self.journal, self.width),
                              counts={"incarnation": self.incarnation})
        why = self.last_error() or "no output"
        if rc is not None and rc < 0:
            why = f"killed by signal {-rc}"
        return NodeResult(self.role, self.name, st.NODE_STOPPED,
                          f"the {self.role} node of {self.name} left no result ({why})")


def _scenario_argument(source: Any) -> str:
    if isinstance(source, str | os.PathLike):
        return os.fspath(source)
    raise SpecError("a DDS launch starts its nodes as processes: give the scenario as a file "
                    "or a bundled name", "scenario")


def _launch_dds(p: Prepared, source: Any, key_file: str | None, record: Any,
                peer_timeout: float, domain_id: int | None, dds_tag: str | None,
                t_final: float | None, clock: str,
                faults: list[Fault] | tuple[Fault, ...] = (),
                rt_priority: int = 0,
                start_timeout: float = 60.0) -> tuple[list[NodeResult], int | None]:
    """The nodes as processes over Cyclone DDS; returns their results and why the launch
    stopped them (as :func:`_launch_inproc`)."""
    from ..runtime.dds_config import check_tag, free_domain_id, random_tag
    from ..runtime.security import fresh_key, write_key

    if dds_tag is not None:  # checked before any process starts (each would refuse it)
        try:
            check_tag(dds_tag)
        except SpecError as exc:
            raise SpecError(str(exc), "--dds-tag") from None
    scenario = _scenario_argument(source)
    load_kernels(p)  # compiled once here, loaded by every node process
    domain = free_domain_id() if domain_id is None else domain_id
    tag = random_tag() if dds_tag is None else dds_tag
    # the nodes' start (imports, kernels, matching within start_timeout) is not the run's
    budget = (float(p.build.scenario.simulation.max_wall_time)
              + max(_START_BUDGET, start_timeout + _STOP_GRACE))
    with tempfile.TemporaryDirectory(prefix="syncpath-launch-") as tmp:
        workdir = Path(tmp)
        if key_file is None:
            key_file = str(write_key(workdir / "launch.key", fresh_key()))
        transport = None
        rec = None
        if record is not None:
            from ..runtime.dds import DdsTransport

            transport = DdsTransport(domain, tag=tag or None, namespace=p.plan.namespace)
            rec = _recorder(record, transport, p)
        base = [sys.executable, "-m", "syncpath"]
        gate = workdir / "gate"
        gate.mkdir()
        common = ["--transport", "dds", "--clock", clock, "--domain-id", str(domain),
                  "--dds-tag", tag,
                  "--namespace", p.plan.namespace, "--peer-timeout", repr(peer_timeout),
                  "--start-timeout", repr(start_timeout),
                  "--extra-readers", "1" if rec is not None else "0"]
        if t_final is not None:
            common += ["--t-final", repr(t_final)]
        if rt_priority:
            common += ["--rt-priority", str(rt_priority)]
        children: list[_Child] = []
        stopped = None
        with _terminate_as_interrupt():  # SIGTERM, SIGHUP: as Ctrl-C
            try:
                for name in p.plan.agents:
                    wall = ["--gate", str(gate)] if clock == "wall" else []
                    children.append(_Child("plant", name, [*base, "plant", scenario, "--agent",
                                                           name, *common, *wall], workdir))
                    children.append(_Child("controller", name,
                                           [*base, "node", scenario, "--agent", name, "--key-file",
                                            key_file, *common, *wall], workdir,
                                           width=row_width(p, name)))
                stopped = _supervise(
                    children, rec, budget,
                    (gate, [*p.plan.agents, *(f"{n}.controller" for n in p.plan.agents)])
                    if clock == "wall" else None, faults)
            except KeyboardInterrupt:
                stopped = st.INTERRUPTED
                # a second Ctrl-C ends the grace: the nodes still stopping are killed below
                # and the launch writes what their journals kept
                with contextlib.suppress(KeyboardInterrupt):
                    for c in children:
                        c.signal(signal.SIGINT)
                    _wait_all(children, _STOP_GRACE)
            finally:
                for c in children:  # whatever is still running now is ended
                    if c.proc.poll() is None:
                        c.ended_by_launcher = True
                        c.signal(signal.SIGKILL)
                for c in children:
                    c.proc.wait()
                if rec is not None:
                    rec.poll()
                    rec.close()
                if transport is not None:
                    transport.close()
        return [c.outcome() for c in children], stopped


@contextlib.contextmanager
def _terminate_as_interrupt() -> Iterator[None]:
    """SIGTERM and SIGHUP end a launch as Ctrl-C does, so that its children are stopped:
    they run in sessions of their own, where a signal to the launcher (``kill``, an
    expiring ``timeout``, a closed terminal) does not reach them."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    old = {sig: signal.signal(sig, interrupt) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


def _wait_all(children: list[_Child], seconds: float) -> None:
    deadline = time.monotonic() + seconds
    for c in children:
        with contextlib.suppress(subprocess.TimeoutExpired):
            c.proc.wait(timeout=max(0.0, deadline - time.monotonic()))


def _inject(children: list[_Child], faults: list[Fault], t0: float) -> list[Fault]:
    """Apply the faults that are due at this wall time (tick 0 at t0); return the rest."""
    now = time.time() - t0
    while faults and faults[0].t <= now:
        f = faults.pop(0)
        live = [c for c in children if c.name == f.agent and c.role == f.role]
        child = live[-1]
        if f.action == "kill":
            child.killed_at = f.t
            child.signal(signal.SIGKILL)
        else:
            children.append(child.restarted(t0))
    return faults


def _supervise(children: list[_Child], rec: Any, budget: float,
               gate: tuple[Path, list[str]] | None,
               faults: list[Fault] | tuple[Fault, ...] = ()) -> int | None:
    """Wait for every child; when one fails, give the others a grace period, then stop.
    Under the wall clock, open the plants' start gate once they are all ready, and then
    inject the faults when they are due (``children`` grows by the restarted nodes).
    Returns ``WALL_TIME`` when the budget ran out and the children were stopped, else
    None."""
    deadline = time.monotonic() + budget
    failed_at = None
    pending = list(faults)
    t0: float | None = None
    while True:
        if gate is not None and all((gate[0] / f"ready.{n}").exists() for n in gate[1]):
            from .schedule import DirectoryGate

            t0 = DirectoryGate.open(gate[0], gate[1], 0.0, lambda: True)
            gate = None
        if t0 is not None and pending and failed_at is None:
            pending = _inject(children, pending, t0)
        if rec is not None:
            rec.poll()
        codes = [c.proc.poll() for c in children]
        if all(rc is not None for rc in codes):
            return None
        now = time.monotonic()
        codes = [None if c.killed_at is not None else rc for c, rc in zip(children, codes,
                                                                          strict=True)]
        if failed_at is None and any(rc not in (None, 0) for rc in codes):
            failed_at = now
            for c, rc in zip(children, codes, strict=True):
                if rc is None:
                    c.signal(signal.SIGINT)  # writes its result and exits
        if failed_at is not None and now - failed_at > _STOP_GRACE:
            return None
        if now > deadline:
            for c in children:
                c.signal(signal.SIGINT)
            _wait_all(children, _STOP_GRACE)
            return st.WALL_TIME
        time.sleep(0.01)


def check_options(*, transport: str, clock: str, key_file: str | None = None,
                  record: str | os.PathLike[str] | None = None,
                  rt_priority: int = 0) -> bytes | None:
    """Check a launch's options before anything is built or started.

    Returns
    -------
    bytes or None
        The key read from ``key_file`` (None without one).

    Raises
    ------
    SpecError
        Naming the option: an unknown transport or clock, a key file that cannot be read,
        a record file that exists (it is never overwritten) or has no directory, a
        real-time priority out of 0-99 or without the wall clock.
    """
    from ..runtime.security import load_key

    if transport not in TRANSPORTS:
        raise SpecError(f"expected one of {', '.join(TRANSPORTS)}, got {transport!r}",
                        "--transport")
    if clock not in CLOCKS:
        raise SpecError(f"expected {' or '.join(CLOCKS)}, got {clock!r}", "--clock")
    check_rt_priority(rt_priority, clock)
    key = None
    if key_file is not None:
        try:
            key = load_key(key_file)
        except SpecError as exc:
            raise SpecError(str(exc), "--key-file") from None
    if record is not None:
        rp = Path(record)
        if rp.exists():
            raise SpecError(f"{str(rp)!r} exists: expected a new file name", "--record")
        if not rp.parent.is_dir():
            raise SpecError(f"{str(rp)!r}: the directory does not exist", "--record")
    return key


def check_rt_priority(rt_priority: Any, clock: str) -> int:
    """The ``SCHED_FIFO`` priority of a launch's nodes: 0 (normal scheduling) or 1-99, for
    the wall clock only (SpecError naming ``--rt-priority`` otherwise)."""
    if isinstance(rt_priority, bool) or not isinstance(rt_priority, int) or \
            not 0 <= rt_priority <= RT_PRIORITY_MAX:
        raise SpecError(f"expected an integer from 0 (normal scheduling) to {RT_PRIORITY_MAX}, "
                        f"got {rt_priority!r}", "--rt-priority")
    if rt_priority and clock != "wall":
        raise SpecError("a real-time priority is for --clock wall (a lockstep launch does not "
                        "keep time)", "--rt-priority")
    return rt_priority


def launch(source: Any, *, transport: str = "inproc", clock: str = "lockstep",
           t_final: float | None = None, key_file: str | None = None,
           record: str | os.PathLike[str] | None = None, namespace: str = DEFAULT_NAMESPACE,
           domain_id: int | None = None, dds_tag: str | None = None,
           peer_timeout: float = 30.0, prepared: Prepared | None = None,
           faults: list[str] | tuple[str, ...] = (), rt_priority: int = 0,
           start_timeout: float = 60.0) -> Any:
    """Run a scenario as one controller node and one plant node per agent.

    Parameters
    ----------
    source : str, os.PathLike, Mapping or Scenario
        The scenario (a file or a bundled name for ``transport="dds"``).
    transport : {"inproc", "dds"}
    clock : {"lockstep", "wall"}
        ``lockstep``: simulated time advanced tick by tick (deterministic; equals
        ``syncpath run`` with the same ``simulation.control_rate``). ``wall``: the plants
        keep real time at the control rate; a command that misses its deadline is counted
        and the plant holds the previous one.
    t_final : float, optional
        Horizon (s) instead of the scenario's.
    key_file : str, optional
        The launch's key (:func:`syncpath.runtime.security.load_key`); default: a fresh
        random key.
    record : path, optional
        Write every topic to this MCAP file (must not exist).
    namespace : str
        ROS 2 namespace of the topics.
    domain_id, dds_tag : optional
        DDS domain and discovery tag (default: a free domain and a random tag).
    peer_timeout : float
        Longest wait of a node for a message it needs (s).
    start_timeout : float
        Longest wait of a node at the start for its peers (s): they may still be starting.
    prepared : Prepared, optional
        The result of :func:`~.session.prepare` for ``source``, when already made.
    faults : sequence of str
        ``ACTION:AGENT.ROLE@T`` (:mod:`.faults`): kill a node at launch time T (s), restart
        a controller. Needs ``transport="dds"`` and ``clock="wall"``.
    rt_priority : int
        ``SCHED_FIFO`` priority (1-99) of every node's loop under the wall clock
        (:func:`~.schedule.enter_realtime`); 0, the default, keeps normal scheduling. A node
        that may not have it runs normally and the launch warns; ``summary["launch"]
        ["nodes"][NODE]["rt_priority"]`` is what each had.

    Returns
    -------
    SimulationResult
        As :func:`syncpath.simulate`, with ``summary["launch"]`` and per agent
        ``messages_sent``, ``messages_rejected``, ``deadline_misses``, ``peer_losses``.

    Raises
    ------
    SimulationError
        When a node stopped before the horizon (``.result`` holds what was recorded), or
        when the launch stopped its nodes: on Ctrl-C or SIGTERM (``.result.status`` is
        ``INTERRUPTED``) or once ``simulation.max_wall_time`` was spent (``WALL_TIME``; a
        DDS launch allows its nodes 120 s more to start).
    KeyboardInterrupt
        When interrupted before any node recorded a row.
    """
    from ..runtime.security import fresh_key
    from ..sim.result import SimulationError

    key = check_options(transport=transport, clock=clock, key_file=key_file, record=record,
                        rt_priority=rt_priority)
    p = prepared if prepared is not None else prepare(source, t_final, namespace)
    plan = parse_faults(list(faults), list(p.plan.agents), p.plan.n_ticks * p.plan.dt,
                        transport=transport, clock=clock)
    start = time.perf_counter()
    if transport == "inproc":
        results, stopped = _launch_inproc(p, key or fresh_key(), record, peer_timeout, clock,
                                          rt_priority, start_timeout)
    else:
        results, stopped = _launch_dds(p, source, key_file, record, peer_timeout, domain_id,
                                       dds_tag, t_final, clock, plan, rt_priority,
                                       start_timeout)
    wall = time.perf_counter() - start
    res = assemble(p, results, wall, transport=transport, clock=clock, faults=plan,
                   stopped=stopped)
    if not res.ok:
        raise SimulationError(res.message, res)
    return res
