"""The command line of the launch layer: ``syncpath launch``, ``node`` and ``plant``.

:mod:`syncpath.cli` adds these parsers and calls these commands; errors follow its rules
(exit 2 and one ``error:`` line for invalid input, 1 for a valid launch that stopped, with
the outputs written up to the stop).
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import threading
from typing import Any

from ..errors import SpecError

__all__ = ["add_parsers", "cmd_launch", "cmd_node"]


def _common(p: Any, *, node: bool) -> None:
    p.add_argument("scenario", metavar="SCENARIO", help="TOML file or bundled scenario name")
    p.add_argument("--transport", default="dds" if node else "inproc",
                   metavar="inproc|dds" if not node else "dds",
                   help=("transport: dds (Cyclone DDS, ROS 2-compatible)" if node else
                         "transport: inproc (threads of this process, the default) or dds "
                         "(every node its own process over Cyclone DDS)"))
    p.add_argument("--clock", default="lockstep", metavar="lockstep|wall",
                   help="lockstep: simulated time advances tick by tick (deterministic); "
                        "wall: real time at the controllers' rate, late commands counted")
    p.add_argument("--t-final", dest="t_final", default=None, metavar="T",
                   help="horizon in seconds instead of the scenario's simulation.t_final")
    p.add_argument("--namespace", default=None, metavar="NS",
                   help="ROS 2 namespace of the topics (default /syncpath)")
    p.add_argument("--domain-id", dest="domain_id", default=None, metavar="D",
                   help="DDS domain id (default: " + ("0" if node else "a free one") + ")")
    p.add_argument("--dds-tag", dest="dds_tag", default=None, metavar="TAG",
                   help="DDS discovery tag (default: " + ("none" if node else "a random one")
                        + "); nodes see only participants with the same tag")
    p.add_argument("--peer-timeout", dest="peer_timeout", default=None, metavar="S",
                   help="longest wait for a message a node needs, in seconds (default 30)")
    p.add_argument("--start-timeout", dest="start_timeout", default=None, metavar="S",
                   help="longest wait at the start for the peers to appear, in seconds "
                        "(default 60: they may still be loading their kernels)")
    p.add_argument("--rt-priority", dest="rt_priority", default=None, metavar="N",
                   help="with --clock wall: run " + ("the node" if node else "every node")
                        + " under SCHED_FIFO at priority N (1-99; needs CAP_SYS_NICE, e.g. "
                          "root); default 0, normal scheduling")


def add_parsers(sub: Any, default_out: str) -> None:
    """Add ``launch``, ``node`` and ``plant`` to the subcommands ``sub``."""
    la = sub.add_parser(
        "launch", help="run a scenario as one controller node and one plant node per agent",
        description="Run SCENARIO with every robot's controller and plant as separate nodes "
                    "that talk over a transport (inproc, or Cyclone DDS with ROS 2 names and "
                    "types), and write the outputs of syncpath run into DIR. Under "
                    "--clock lockstep the result equals syncpath run of the same scenario "
                    "(with simulation.control_rate set).")
    _common(la, node=False)
    la.add_argument("--out", default=default_out, metavar="DIR",
                    help=f"output directory (default: {default_out}/)")
    la.add_argument("--key-file", dest="key_file", default=None, metavar="F",
                    help="the launch's key (default: a fresh random key for this launch)")
    la.add_argument("--record", default=None, metavar="FILE.mcap",
                    help="write every topic to this MCAP file (ROS 2 message encoding)")
    la.add_argument("--fault", action="append", default=[], metavar="ACTION:AGENT.ROLE@T",
                    help="kill a node at launch time T (s), or restart a killed controller, "
                         "e.g. kill:arm.controller@20 and restart:arm.controller@25 "
                         "(repeatable; needs --transport dds --clock wall)")
    for role, what in (("node", "one controller node"), ("plant", "one plant node")):
        p = sub.add_parser(
            role, help=f"run {what} of a scenario's agent (see syncpath launch)",
            description=f"Run {what} of agent NAME of SCENARIO over DDS, as syncpath launch "
                        "starts it. Exit 0 at the horizon, 1 when it stopped before.")
        _common(p, node=True)
        p.add_argument("--agent", required=True, metavar="NAME", help="the agent")
        if role == "node":
            p.add_argument("--key-file", dest="key_file", default=None, metavar="F",
                           help="the launch's key (needed by an agent in a sync graph)")
            p.add_argument("--start-time", dest="start_time", default=None,
                           help=argparse.SUPPRESS)
            p.add_argument("--journal", default=None, help=argparse.SUPPRESS)
        p.add_argument("--result", default=None, help=argparse.SUPPRESS)
        p.add_argument("--gate", default=None, help=argparse.SUPPRESS)
        p.add_argument("--extra-readers", dest="extra_readers", default="0",
                       help=argparse.SUPPRESS)


def _number(text: str | None, key: str, default: float, *, integer: bool = False,
            minimum: float = 0.0) -> Any:
    if text is None:
        return default
    try:
        value = int(text) if integer else float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= minimum) or (not integer and value <= 0):
        kind = "an integer" if integer else "a positive number"
        raise SpecError(f"expected {kind}" + (f" >= {minimum:g}" if integer else "")
                        + f", got {text!r}", key)
    return value


def _namespace(text: str, check: Any) -> str:
    try:
        return check(text)
    except SpecError as exc:
        raise SpecError(str(exc), "--namespace") from None


def _failed(failure: Any, error: Any) -> int:
    """Report a launch or node that stopped early; 130 when it was interrupted (Ctrl-C,
    SIGTERM), else 1."""
    from ..sim import status as st

    res = getattr(failure, "result", None)
    interrupted = getattr(res, "status", None) == st.INTERRUPTED
    error(f"{failure} (the outputs hold the run up to then)")
    return 130 if interrupted else 1


def _options(args: argparse.Namespace) -> dict[str, Any]:
    from ..runtime.dds_config import check_domain_id
    from ..runtime.topics import DEFAULT_NAMESPACE, check_namespace

    out: dict[str, Any] = {
        "namespace": (DEFAULT_NAMESPACE if args.namespace is None
                      else _namespace(args.namespace, check_namespace)),
        "peer_timeout": _number(args.peer_timeout, "--peer-timeout", 30.0),
        "start_timeout": _number(args.start_timeout, "--start-timeout", 60.0),
        "t_final": _number(args.t_final, "--t-final", None),
        "domain_id": None,
        "dds_tag": args.dds_tag,
        "rt_priority": _number(args.rt_priority, "--rt-priority", 0, integer=True),
    }
    if args.domain_id is not None:
        d = _number(args.domain_id, "--domain-id", 0, integer=True)
        try:
            out["domain_id"] = check_domain_id(d)
        except SpecError as exc:
            raise SpecError(str(exc), "--domain-id") from None
    return out


def cmd_launch(args: argparse.Namespace, warn: Any, error: Any, table: Any) -> int:
    """``syncpath launch``."""
    from ..scenario.output import check_out_dir, write_outputs
    from ..scenario.schema import ScenarioError
    from ..sim.result import SimulationError
    from .faults import parse_faults
    from .launcher import check_options, launch
    from .session import prepare

    opts = _options(args)
    check_options(transport=args.transport, clock=args.clock, key_file=args.key_file,
                  record=args.record, rt_priority=opts["rt_priority"])
    out = check_out_dir(args.out)
    p = prepare(args.scenario, opts["t_final"], opts["namespace"])
    faults = parse_faults(args.fault, list(p.plan.agents), p.plan.n_ticks * p.plan.dt,
                          transport=args.transport, clock=args.clock)
    warn(p.build.warnings + p.notes)
    sc = p.build.scenario
    print(f"launching {sc.name}: {sc.simulation.t_final:g} s, {len(sc.agents)} agent(s), "
          f"{2 * len(sc.agents)} nodes over {args.transport}, {args.clock} clock, controllers "
          f"at {p.control_rate:g} Hz", flush=True)
    if faults:
        print("faults: " + ", ".join(f"{f.action} {f.node} at {f.t:g} s" for f in faults),
              flush=True)
    if args.transport == "dds":
        from ..runtime.dds_config import free_domain_id, random_tag

        if opts["domain_id"] is None:
            opts["domain_id"] = free_domain_id()
        if opts["dds_tag"] is None:
            opts["dds_tag"] = random_tag()
        tag = opts["dds_tag"]
        print(f"dds: domain {opts['domain_id']}, discovery tag {tag or '(none)'}; to see the "
              f"topics from ROS 2: python -m syncpath.runtime.dds_config"
              f"{' --tag ' + tag if tag else ''} > cyclonedds.xml, then "
              f"ROS_DOMAIN_ID={opts['domain_id']} CYCLONEDDS_URI=file://$PWD/cyclonedds.xml",
              flush=True)
    failure = None
    try:
        res = launch(args.scenario, transport=args.transport, clock=args.clock,
                     t_final=opts["t_final"], key_file=args.key_file, record=args.record,
                     namespace=opts["namespace"], domain_id=opts["domain_id"],
                     dds_tag=opts["dds_tag"], peer_timeout=opts["peer_timeout"], prepared=p,
                     faults=args.fault, rt_priority=opts["rt_priority"],
                     start_timeout=opts["start_timeout"])
    except SimulationError as exc:
        if exc.result is None:
            raise
        failure, res = exc, exc.result
    n_known = len(p.build.warnings) + len(p.notes)
    warn(res.warnings[n_known:])
    try:
        files = write_outputs(res, out)
    except OSError as exc:
        raise ScenarioError(f"cannot write the outputs into {out}: {exc.strerror or exc}",
                            "--out") from None
    print(table(res.summary))
    rows = [f"  {n}: sent {a['messages_sent']}, rejected {a['messages_rejected']}, peer losses "
            f"{a['peer_losses']}" for n, a in res.summary["agents"].items()]
    print("messages:\n" + "\n".join(rows))
    for f in res.summary["launch"].get("faults", ()):
        print(f"fault: {_fault_line(f)}")
    n_png = sum(1 for f in files if f.suffix == ".png")
    extra = f" and {args.record}" if args.record else ""
    print(f"wrote {out}/summary.json, {out}/trajectory.csv, {n_png} figures{extra} "
          f"(launched in {res.summary.get('wall_time_s', math.nan):.1f} s)")
    if failure is not None:
        return _failed(failure, error)
    return 0


def cmd_node(args: argparse.Namespace, role: str, error: Any) -> int:
    """``syncpath node`` (role ``controller``) and ``syncpath plant``."""
    from ..runtime.security import load_key
    from ..sim import status as st
    from .launcher import CLOCKS, check_rt_priority, run_node
    from .node_result import write_result
    from .session import prepare

    opts = _options(args)
    if args.transport != "dds":
        raise SpecError(f"expected dds (a node alone talks over DDS; launch runs inproc "
                        f"nodes), got {args.transport!r}", "--transport")
    if args.clock not in CLOCKS:
        raise SpecError(f"expected {' or '.join(CLOCKS)}, got {args.clock!r}", "--clock")
    check_rt_priority(opts["rt_priority"], args.clock)
    if args.result is not None and os.path.lexists(args.result):
        raise SpecError(f"{args.result!r} exists: a node's result never replaces a file",
                        "--result")
    extra = _number(args.extra_readers, "--extra-readers", 0, integer=True)
    start_time = getattr(args, "start_time", None)
    if start_time is not None:
        start_time = _number(start_time, "--start-time", None)
    key = load_key(args.key_file) if getattr(args, "key_file", None) else None
    p = prepare(args.scenario, opts["t_final"], opts["namespace"])
    if args.agent not in p.plan.agents:
        raise SpecError(f"no agent {args.agent!r} in the scenario (agents: "
                        f"{', '.join(p.plan.agents)})", "--agent")
    from ..runtime.dds import DdsTransport

    domain = opts["domain_id"] if opts["domain_id"] is not None else 0
    with DdsTransport(domain, tag=opts["dds_tag"] or None, namespace=opts["namespace"]) as tr:
        gate = None
        if getattr(args, "gate", None):
            from .schedule import DirectoryGate

            gate = DirectoryGate(args.gate)
        res = run_node(p, role, args.agent, tr, key, peer_timeout=opts["peer_timeout"],
                       start_timeout=opts["start_timeout"],
                       extra_readers=extra, clock=args.clock, gate=gate,
                       start_time=start_time, journal=getattr(args, "journal", None),
                       rt_priority=opts["rt_priority"])
        # the loop has ended: a SIGINT now (the launcher stopping its nodes) must not cost
        # the result, written before the transport closes
        main = threading.current_thread() is threading.main_thread()
        before = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
        if args.result:
            write_result(res, args.result)
    if before is not None:
        signal.signal(signal.SIGINT, before)
    if res.status != st.OK:
        error(res.message)
        return 130 if res.status == st.INTERRUPTED else 1
    return 0


def _fault_line(f: dict[str, Any]) -> str:
    """One line of what a fault did (``summary["launch"]["faults"]``)."""
    what = f"{f['action']} {f['node']} at {f['t']:g} s"
    if f.get("detected"):
        what += "; seen lost by " + ", ".join(f"{n} at {t:.3f} s" for n, t in
                                              f["detected"].items())
    if f.get("rejoined_t") is not None:
        what += f"; first row again at {f['rejoined_t']:g} s"
    return what
