"""The command line: ``syncpath run | check | scenarios | sweep | launch | node | plant |
reproduce`` (``python -m syncpath``).

Exit status: 0 on success; 2 for invalid input of any kind (a bad or missing file, a TOML
syntax error, a schema violation, a curve, reachability or synchronization problem, an
unknown bundled name, a bad option), with exactly one ``error: ...`` line on stderr
(possibly preceded by ``warning: ...`` lines) and nothing in the output directory touched;
1 for a valid input whose run could not be completed (the outputs are written up to the
stop and the ``error:`` line says when and why) or for an unexpected internal error
(``error: internal error: ...``; the traceback only with ``SYNCPATH_DEBUG=1``). See
``docs/cli.md``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import traceback
import warnings
from collections.abc import Sequence
from typing import Any, NoReturn

__all__ = ["main"]

DEFAULT_OUT = "out"


class _UsageError(Exception):
    """A command-line usage error (reported as one line, exit status 2)."""


class _Parser(argparse.ArgumentParser):
    """An argument parser that raises instead of printing the usage and exiting."""

    def error(self, message: str) -> NoReturn:
        raise _UsageError(message)


def _version() -> str:
    from . import __version__

    return __version__


def _parser() -> _Parser:
    p = _Parser(prog="syncpath",
                description="Synchronized closed-path following: simulate, check and list "
                            "scenarios; reproduce the thesis's experiments.")
    p.add_argument("--version", action="version", version=f"syncpath {_version()}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    run = sub.add_parser(
        "run", help="simulate a scenario and write summary.json, trajectory.csv and figures",
        description="Simulate a scenario (a TOML file or a bundled name; default: the "
                    "bundled 'default') and write DIR/summary.json, DIR/trajectory.csv and "
                    "PNG figures.")
    run.add_argument("scenario", nargs="?", default=None, metavar="SCENARIO",
                     help="TOML file or bundled scenario name (default: default)")
    run.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                     help=f"output directory (default: {DEFAULT_OUT}/)")
    run.add_argument("--t-final", dest="t_final", default=None, metavar="T",
                     help="horizon in seconds instead of the scenario's simulation.t_final")
    check = sub.add_parser(
        "check", help="validate a scenario without simulating",
        description="Validate a scenario: schema, curves, reachability, the start in the "
                    "tube, gains, the synchronization law and its communication pattern. "
                    "Nothing is simulated.")
    check.add_argument("scenario", metavar="SCENARIO", help="TOML file or bundled scenario name")
    check.add_argument("--no-cache", dest="no_cache", action="store_true",
                       help="check again even if this scenario passed this version's checks "
                            "before (a check that passed is remembered by the scenario's text "
                            "and the code's version)")
    sub.add_parser("scenarios", help="list the bundled scenarios",
                   description="List the bundled scenarios with a one-line description.")
    _sweep_parsers(sub)
    from .launch.commands import add_parsers

    add_parsers(sub, DEFAULT_OUT)
    sub.add_parser("reproduce", add_help=False,
                   help="run every experiment of the thesis (chapters 5, 6) and write a report "
                        "(see syncpath reproduce --help)")
    return p


# --------------------------------------------------------------------------- printing


def _line(text: str) -> str:
    return " ".join(str(text).split())


def _error(text: str) -> None:
    print(f"error: {_line(text)}", file=sys.stderr, flush=True)


def _warn(lines: Sequence[str]) -> None:
    for w in lines:
        print(f"warning: {_line(w)}", file=sys.stderr, flush=True)


def _fmt(x: Any, spec: str, none: str = "-") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return none
    return format(x, spec)


def _table(rows: list[tuple[str, ...]]) -> str:
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
                     for r in rows)


def summary_table(summary: dict[str, Any]) -> str:
    """The run summary printed by ``syncpath run`` (per agent, then the sync line)."""
    rows = [("agent", "model", "curve length (m)", "final distance (m)", "settling time (s)")]
    for name, a in summary["agents"].items():
        rows.append((name, str(a.get("model", "")), _fmt(a.get("curve_length"), ".6f"),
                     _fmt(a.get("dist_final"), ".3g"), _fmt(a.get("settling_time"), ".2f")))
    s = summary.get("sync", {"type": "none"})
    kind = s.get("type", "none")
    if kind == "none":
        sync = "sync: none"
    else:
        unit = "m/s" if kind == "velocity" else "m"
        sync = (f"sync: {kind}, final error {_fmt(s.get('error_final'), '.3g')} {unit}, "
                f"max over the last 10% {_fmt(s.get('error_max_tail'), '.3g')} {unit}, "
                f"settling time {_fmt(s.get('settling_time'), '.2f')} s")
    return _table(rows) + "\n" + sync


# --------------------------------------------------------------------------- commands


def _t_final(text: str | None) -> float | None:
    from .scenario.schema import ScenarioError

    if text is None:
        return None
    try:
        t = float(text)
    except ValueError:
        t = math.nan
    if not (math.isfinite(t) and t > 0):
        raise ScenarioError(f"expected a positive number of seconds, got {text!r}", "--t-final")
    return t


def _cmd_run(args: argparse.Namespace) -> int:
    from .scenario import bundled
    from .scenario.build import build, run
    from .scenario.output import check_out_dir, write_outputs
    from .scenario.schema import ScenarioError, load_scenario
    from .sim import compile_ahead
    from .sim import status as st
    from .sim.result import SimulationError

    t_final = _t_final(args.t_final)
    out = check_out_dir(args.out)
    sc = load_scenario(args.scenario or bundled.DEFAULT)
    if t_final is not None:
        sc = sc.with_t_final(t_final)
    # on empty caches, the engine compiles in a second process while the agents are built
    ahead = compile_ahead.start([a.model for a in sc.agents.values()])
    try:
        b = build(sc)
        _warn(b.warnings)
        n_warn = len(b.warnings)
        print(f"running {sc.name}: {sc.simulation.t_final:g} s, {len(sc.agents)} agent(s), "
              f"sync {sc.sync.type}", flush=True)
        if ahead is not None:
            ahead.wait()
        failure = None
        try:
            res = run(b)
        except SimulationError as exc:
            if exc.result is None:
                raise
            failure, res = exc, exc.result
    finally:
        if ahead is not None:
            ahead.stop()
    _warn(res.warnings[n_warn:])
    n_warn = len(res.warnings)
    try:
        files = write_outputs(res, out)
    except OSError as exc:
        raise ScenarioError(f"cannot write the outputs into {out}: {exc.strerror or exc}",
                            "--out") from None
    _warn(res.warnings[n_warn:])  # a figure that could not be drawn
    print(summary_table(res.summary))
    n_png = sum(1 for f in files if f.suffix == ".png")
    print(f"wrote {out}/summary.json, {out}/trajectory.csv and {n_png} figures "
          f"(simulated in {res.summary.get('wall_time_s', math.nan):.1f} s)")
    if failure is not None:
        # a valid input whose run could not be completed: what was computed is written
        _error(f"{failure} (the outputs hold the run up to then)")
        return 130 if res.status == st.INTERRUPTED else 1
    return 0


def _cmd_check(args: argparse.Namespace) -> int:
    from . import check_cache

    text = None if args.no_cache else check_cache.scenario_bytes(args.scenario)
    key = check_cache.check_key(text) if text is not None else None
    known = check_cache.recall(key) if key is not None else None
    if known is not None:  # this very scenario passed this very code's checks before
        _warn(known["warnings"])
        print("\n".join(known["lines"]))
        return 0
    from .scenario.build import build
    from .scenario.schema import load_scenario

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sc = load_scenario(args.scenario)
        b = build(sc)
    for w in caught:  # to main's reporting, as if not caught here
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    lines = _check_report(sc, b)
    _warn(b.warnings)
    print("\n".join(lines))
    if key is not None and not any(issubclass(w.category, UserWarning | RuntimeWarning)
                                   for w in caught):
        check_cache.remember(key, lines, list(b.warnings))
    return 0


def _check_report(sc: Any, b: Any) -> list[str]:
    """The lines ``syncpath check`` prints for a scenario that passed (``sc``, its build
    ``b``)."""
    from .scenario.schema import sampling_rates

    out = []
    s = sc.sync
    out.append(f"ok: {sc.name}: {len(sc.agents)} agent(s), sync {s.type}; every check passed, "
               "nothing simulated")
    for name, info in b.agents.items():
        extra = ", starts in the singular chart" if info.singular_start else ""
        extra += ", self-intersecting curve (tracked projection)" if info.self_intersecting else ""
        out.append(f"  {name}: {info.model}, curve length {info.curve_length:.6f} m, start "
                   f"{info.start_distance:.4g} m from the curve (tube radius "
                   f"{info.tube_radius:.4g} m){extra}")
    if s.type != "none" and s.agents is None:  # a graph of [[sync.edges]]
        _, rate = sampling_rates(sc)
        when = f"sampled at {rate:g} Hz" if rate is not None else "continuous"
        root = f", root {s.leader}" if s.leader else ""
        out.append(f"  sync: {s.type}, {s.topology or 'leader'} graph of {len(s.edges or ())} "
                   f"edge(s){root}, {when}")
        for e in s.edges or ():
            leader_tree = s.type == "position" and s.topology != "leaderless"
            law = f", {e.controller or s.controller} law" if leader_tree else ""
            out.append(f"    {e.from_}-{e.to}{law}")
    elif s.type != "none":
        _, rate = sampling_rates(sc)
        when = f"sampled at {rate:g} Hz" if rate is not None else "continuous"
        if s.type == "position":
            pacer = s.pacer or s.agents[1]
            out.append(f"  sync: position {s.agents[1]} = f({s.agents[0]}), f(s) = "
                       f"{s.constraint}, {s.controller} law, pacer {pacer}, communication "
                       f"{s.communication}, {when}")
        else:
            out.append(f"  sync: velocity of {s.agents[0]} and {s.agents[1]}, {when}")
    sim = sc.simulation
    out.append(f"  output: {sc.output_rows()} rows of trajectory.csv ({sim.t_final:g} s every "
               f"{sim.output_dt:g} s)")
    return out


def _cmd_scenarios(args: argparse.Namespace) -> int:
    from .scenario import bundled

    items = bundled.describe()
    width = max(len(n) for n, _ in items)
    for name, desc in items:
        print(f"{name.ljust(width)}  {desc}".rstrip())
    return 0


# --------------------------------------------------------------------------- sweeps


def _sweep_parsers(sub: Any) -> None:
    sw = sub.add_parser(
        "sweep", help="run a scenario over a grid or random samples of its settings (Dask)",
        description="Run SCENARIO (a TOML file, a bundled scenario or a bundled sweep, see "
                    "syncpath sweeps) for every point of the grid of the --vary ranges, or "
                    "for --random N uniform samples in them, on a local Dask cluster or the "
                    "scheduler at --scheduler. Writes DIR/sweep.parquet (one row per run) "
                    "and heat maps; re-running with the same DIR finishes what is missing.")
    sw.add_argument("scenario", metavar="SCENARIO",
                    help="TOML file, bundled scenario name, or bundled sweep name")
    sw.add_argument("--vary", action="append", default=[], metavar="KEY=START:STOP:N",
                    help="a dotted key of the scenario (e.g. agents.vehicle.initial_state.0, "
                         "sync.alpha) and its range: N grid points from START to STOP "
                         "(repeatable: the grid is the product)")
    sw.add_argument("--random", default=None, metavar="N",
                    help="N uniform random samples in the box of the ranges instead of the "
                         "grid (then give KEY=START:STOP, without N)")
    sw.add_argument("--seed", default=None, metavar="S", help="seed of --random (default 0)")
    sw.add_argument("--out", default=None, metavar="DIR",
                    help=f"output directory (default: {DEFAULT_OUT}/sweep-NAME)")
    sw.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="address of a running Dask scheduler, tcp://HOST:PORT (default: a "
                         "local cluster)")
    sw.add_argument("--workers", default=None, metavar="K",
                    help="worker processes of the local cluster (default: the cores)")
    sub.add_parser("sweeps", help="list the bundled sweeps (studies)",
                   description="List the bundled sweeps with a one-line description.")


def _count(text: str | None, key: str, minimum: int) -> int | None:
    from .errors import SpecError

    if text is None:
        return None
    try:
        n = int(text)
    except ValueError:
        n = minimum - 1
    if n < minimum:
        raise SpecError(f"expected an integer >= {minimum}, got {text!r}", key)
    return n


def _cmd_sweep(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .errors import SpecError
    from .sweep import bundled as studies
    from .sweep.api import SweepInterrupted, sweep

    random = _count(args.random, "--random", 1)
    seed = _count(args.seed, "--seed", 0)
    workers = _count(args.workers, "--workers", 1)
    if seed is not None and random is None:
        raise SpecError("--seed only applies to --random N samples", "--seed")
    kwargs: dict[str, Any] = {}
    if not Path(args.scenario).exists() and args.scenario in studies.names():
        if args.vary or random is not None:
            raise SpecError(f"{args.scenario!r} is a bundled sweep with its own ranges; run it "
                            "without --vary and --random, or sweep a scenario file",
                            "--vary" if args.vary else "--random")
        st = studies.study(args.scenario)
        scenario, name = st["scenario"], args.scenario
        kwargs = {"vary": st["vary"], "random": st["random"], "seed": st["seed"],
                  "extra_figures": st["extra_figures"], "title": st["title"]}
    else:
        from .scenario import bundled
        from .scenario.schema import did_you_mean, load_scenario

        known = [*bundled.names(), *studies.names()]
        if not Path(args.scenario).exists() and args.scenario not in known and not any(
                ch in args.scenario for ch in "/\\") and not args.scenario.endswith(".toml"):
            raise SpecError(f"unknown scenario or sweep {args.scenario!r}: not a file, a bundled "
                            f"scenario or a bundled sweep{did_you_mean(args.scenario, known)} "
                            f"(bundled sweeps: {', '.join(studies.names())}; scenarios: "
                            "syncpath scenarios)")
        if not args.vary:
            raise SpecError("expected at least one --vary KEY=START:STOP:N (or the name of a "
                            "bundled sweep, see syncpath sweeps)", "--vary")

        scenario = args.scenario
        name = load_scenario(scenario).name
        kwargs = {"vary": args.vary, "random": random, "seed": seed or 0}
    safe = "".join(ch if ch.isalnum() or ch in "-_." else "-" for ch in name) or "sweep"
    if args.out is not None and not args.out.strip():
        raise SpecError("expected a directory name, got an empty one (use --out . for the "
                        "current directory)", "--out")
    out = Path(args.out) if args.out is not None else Path(DEFAULT_OUT) / f"sweep-{safe}"
    try:
        df = sweep(scenario, out=out, scheduler=args.scheduler, workers=workers,
                   progress=True, **kwargs)
    except SweepInterrupted as exc:
        _error(f"interrupted after {exc.done} of {exc.total} runs; the finished runs are kept "
               f"in {out}: run the same command again to finish the rest")
        return 130
    n_err = int((df["status"] != "ok").sum())
    if n_err:
        import re

        # group the error lines by their text without the numbers; one example of each
        errors = df.loc[df["status"] != "ok", "error"].fillna("")
        kinds = errors.map(lambda t: re.sub(r"-?\d+(\.\d+)?(e[-+]?\d+)?", "#", t))
        for kind, k in kinds.value_counts().head(3).items():
            print(f"  {k} run(s) failed like: {errors[kinds == kind].iloc[0]}")
        if kinds.nunique() > 3:
            print(f"  ({kinds.nunique()} kinds of errors; the column 'error' has each run's)")
    n_png = len(list(out.glob("*.png")))
    t = df.attrs.get("timing", {}).get("wall_s", math.nan)
    print(f"wrote {out}/sweep.parquet ({len(df)} runs: {len(df) - n_err} ok, {n_err} errors) and "
          f"{n_png} figures in {t:.1f} s")
    return 0


def _cmd_sweeps(args: argparse.Namespace) -> int:
    from .sweep import bundled as studies

    items = studies.describe()
    width = max(len(n) for n, _ in items)
    for name, desc in items:
        print(f"{name.ljust(width)}  {desc}".rstrip())
    return 0


def _cmd_launch(args: argparse.Namespace) -> int:
    from .launch.commands import cmd_launch

    return cmd_launch(args, _warn, _error, summary_table)


def _cmd_node(args: argparse.Namespace) -> int:
    from .launch.commands import cmd_node

    return cmd_node(args, "controller", _error)


def _cmd_plant(args: argparse.Namespace) -> int:
    from .launch.commands import cmd_node

    return cmd_node(args, "plant", _error)


_COMMANDS = {"run": _cmd_run, "check": _cmd_check, "scenarios": _cmd_scenarios,
             "sweep": _cmd_sweep, "sweeps": _cmd_sweeps, "launch": _cmd_launch,
             "node": _cmd_node, "plant": _cmd_plant}


def _user_errors() -> tuple[type[BaseException], ...]:
    from .errors import SpecError

    errs: list[type[BaseException]] = [SpecError]
    if "syncpath.plants.arm4" in sys.modules:
        from .plants.arm4_actuator import ActuatorMapError
        from .plants.arm4_reach import ReachabilityError

        errs += [ReachabilityError, ActuatorMapError]
    return tuple(errs)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 success, 2 invalid input, 1 internal error.
    """
    debug = os.environ.get("SYNCPATH_DEBUG", "") not in ("", "0")
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["reproduce"]:
        return _reproduce(argv[1:], debug)
    try:
        args = _parser().parse_args(argv)
    except _UsageError as exc:
        _error(f"{exc} (see syncpath --help)")
        return 2
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    if args.command is None:
        sub = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
        _error(f"missing command: expected one of {', '.join(sub.choices)} (see syncpath "
               "--help)")
        return 2
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                return _COMMANDS[args.command](args)
            finally:
                _report_warnings(caught)
    except KeyboardInterrupt:
        _error("interrupted")
        return 130
    except Exception as exc:
        if isinstance(exc, _user_errors()):
            _warn(getattr(exc, "warnings", []))
            _error(str(exc))
            return 2
        if debug:
            traceback.print_exc()
        _error(f"internal error: {type(exc).__name__}: {exc}")
        return 1


def _reproduce(argv: list[str], debug: bool) -> int:
    """``syncpath reproduce ...``: delegated to :func:`syncpath.reproduce.main`."""
    try:
        from .reproduce import main as reproduce_main
    except ImportError as exc:
        if debug:
            traceback.print_exc()
        _error(f"internal error: the reproduce command is not available ({exc})")
        return 1
    return int(reproduce_main(argv))


def _report_warnings(caught: list[warnings.WarningMessage]) -> None:
    """Print Python warnings that escaped the checks as single ``warning:`` lines."""
    seen = set()
    for w in caught:
        if not issubclass(w.category, UserWarning | RuntimeWarning):
            continue
        if w.category.__module__.startswith("numba"):
            continue
        text = _line(str(w.message))
        if text not in seen:
            seen.add(text)
            _warn([text])


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
