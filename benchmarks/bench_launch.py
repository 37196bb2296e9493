"""Real time over DDS (``syncpath launch --clock wall``): deadlines, message ages, CPU.

``python benchmarks/bench_launch.py [--rate HZ] [--t-final T] [--transport dds|inproc]
[--rt-priority N]``.
The bundled ``default`` scenario (the vehicle and the 4-DOF arm, finite-time edge) with
``simulation.control_rate`` and the laws' rate set to ``--rate``, launched twice: under the
wall clock (four processes over Cyclone DDS on this host, real time at the rate) and under
the lockstep clock (the reference, in-process). Reported per agent: the plant's deadline
misses (ticks without a new command by the end of the tick less the plant's integration
reserve), the controller's late cycles (commands sent after that deadline), states it
skipped, waits for a neighbour that timed out, the age of the accepted tangential messages
(p50, p99, max), when each step of a tick happened after its start (p50, p99), CPU time
per node over the loop; and the largest difference of any trajectory column and of every
summary figure against the lockstep run, and of the path and synchronization errors.

With ``--fault KILL RESTART`` it measures the fault of the issue instead: the arm's
controller killed with SIGKILL at KILL s and restarted at RESTART s (``--fault`` of
``syncpath launch``), beside a run without the fault: when each peer saw it lost, when the
restarted controller recorded its first row, the vehicle's fallback time, and the edge
error at 40 s and over the last third of the run in both runs.

Results go to stdout and, as JSON, to ``out/bench_launch.json`` (``out/bench_launch_fault.json``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _scenario(rate: float, t_final: float, directory: Path) -> Path:
    from syncpath.scenario import bundled

    lines = []
    for line in bundled.text("default").splitlines():
        s = line.strip()
        if s.startswith("t_final"):
            line = f"t_final = {t_final!r}"
        elif s.startswith("rate ="):
            line = f"rate = {rate!r}"
        lines.append(line)
        if s == "[simulation]":
            lines.append(f"control_rate = {rate!r}")
    path = directory / f"default-{rate:g}hz.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _pq(a: dict, key: str) -> str:
    nan = float("nan")
    return f"{a.get(key + '_p50_ms') or nan:.2f} / {a.get(key + '_p99_ms') or nan:.2f}"


def _flat(d: dict, prefix: str = "") -> dict[str, float]:
    out: dict[str, float] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        elif isinstance(v, int | float) and not isinstance(v, bool):
            out[f"{prefix}{k}"] = float(v)
    return out


def _steal_s() -> float:
    """CPU time the hypervisor took from this machine so far (s, all CPUs; nan off Linux)."""
    try:
        with open("/proc/stat") as f:
            fields = f.readline().split()
        return int(fields[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return float("nan")


def measure(rate: float, t_final: float, transport: str, rt_priority: int = 0) -> dict:
    from syncpath.launch import launch
    from syncpath.sim.result import SimulationError

    with tempfile.TemporaryDirectory() as tmp:
        path = _scenario(rate, t_final, Path(tmp))
        start, steal = time.perf_counter(), _steal_s()
        try:
            wall = launch(str(path), transport=transport, clock="wall",
                          rt_priority=rt_priority)
            error = ""
        except SimulationError as exc:
            wall, error = exc.result, str(exc)
        elapsed, steal = time.perf_counter() - start, _steal_s() - steal
        ref = launch(str(path), transport="inproc", clock="lockstep")
    agents = {}
    keys = ("deadline_misses", "late_cycles", "states_skipped", "neighbour_misses",
            "late_wakeups", "msg_age_p50_ms", "msg_age_p99_ms", "msg_age_max_ms",
            "messages_sent", "messages_rejected", "state_published_p50_ms",
            "state_published_p99_ms", "state_latency_p50_ms", "state_latency_p99_ms",
            "command_sent_p50_ms", "command_sent_p99_ms", "command_latency_p50_ms",
            "command_latency_p99_ms", "command_latency_max_ms")
    for name, a in wall.summary["agents"].items():
        agents[name] = {k: a.get(k) for k in keys}
    nodes = {k: {"cpu_s": v.get("loop_cpu_s"), "loop_s": v.get("loop_wall_s"),
                 "rt_priority": v.get("rt_priority", 0)}
             for k, v in wall.summary["launch"]["nodes"].items()}
    rows = min(len(wall.t), len(ref.t))
    t = np.asarray(ref.t[:rows])

    def largest(keys, t_from=0.0):
        m = t >= t_from
        if not m.any():  # the wall-clock run stopped before t_from
            return float("nan"), ""
        return max((float(np.nanmax(np.abs(wall.signals[k][:rows][m] - ref.signals[k][:rows][m]))),
                    k) for k in keys)

    diff, diff_key = largest(list(ref.signals))
    # the comparison: the path errors (each agent's distance to its curve) and the
    # synchronization errors, over the run and after the first 10 s; the position error e1
    # apart, as the velocity error e2 of a sampled finite-time law chatters (docs/sync.md)
    paths = [k for k in ref.signals if k.endswith(".dist")]
    syncs = [k for k in ref.signals if k.startswith("sync.")]
    e1s = [k for k in syncs if k.endswith(".e1")]
    errors = {f"{what}_{span}": largest(keys, t_from)[0]
              for what, keys in (("path_error_diff", paths), ("sync_error_diff", syncs),
                                 ("sync_e1_diff", e1s))
              for span, t_from in (("all", 0.0), ("after_10s", 10.0)) if keys}
    a, b = _flat(wall.summary), _flat(ref.summary)
    skip = ("wall_time_s", "messages_", "deadline", "late", "skipped", "misses", "msg_age",
            "peer_losses", "launch.")
    figs = [k for k in b if k in a and not any(s in k for s in skip)]
    fig_diff = max(abs(a[k] - b[k]) for k in figs) if figs else float("nan")
    return {"rate_hz": rate, "t_final_s": t_final, "transport": transport,
            "rt_priority": rt_priority, "launch_wall_s": elapsed, "steal_s": steal,
            "error": error, "agents": agents, "nodes": nodes,
            "max_signal_diff_vs_lockstep": diff, "max_signal_diff_column": diff_key,
            "max_summary_diff_vs_lockstep": fig_diff, **errors}


def measure_fault(rate: float, t_final: float, kill: float, restart: float,
                  rt_priority: int = 0) -> dict:
    """The kill-and-restart experiment (and the same launch without the fault)."""
    from syncpath.launch import launch
    from syncpath.sim.result import SimulationError

    out: dict = {"rate_hz": rate, "t_final_s": t_final, "kill_s": kill, "restart_s": restart,
                 "rt_priority": rt_priority}
    with tempfile.TemporaryDirectory() as tmp:
        path = _scenario(rate, t_final, Path(tmp))
        for label, faults in (("fault", [f"kill:arm.controller@{kill!r}",
                                         f"restart:arm.controller@{restart!r}"]),
                              ("no_fault", [])):
            try:
                res = launch(str(path), transport="dds", clock="wall", faults=faults,
                             rt_priority=rt_priority)
                error = ""
            except SimulationError as exc:
                res, error = exc.result, str(exc)
            t = np.asarray(res.t)
            e = np.abs(np.asarray(res.signals["sync.vehicle-arm.e1"]))
            tail = t >= 2.0 * t_final / 3.0
            at40 = float(e[np.argmin(np.abs(t - 40.0))]) if t[-1] >= 40.0 else None
            v = res.summary["agents"]["vehicle"]
            out[label] = {
                "error": error, "rows": len(t), "edge_error_at_40s": at40,
                "edge_error_max_last_third": float(e[tail].max()) if tail.any() else None,
                "rows_above_1e-6_last_third": float((e[tail] > 1e-6).mean())
                if tail.any() else None,
                "edge_error_final": float(e[-1]),
                "vehicle_fallback_time_s": v.get("fallback_time"),
                "deadline_misses": {n: a.get("deadline_misses")
                                    for n, a in res.summary["agents"].items()},
                "faults": res.summary["launch"].get("faults")}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, action="append", default=None,
                    help="control rate in Hz (repeatable; default 200 and 1000)")
    ap.add_argument("--t-final", type=float, default=60.0)
    ap.add_argument("--transport", default="dds", choices=("dds", "inproc"))
    ap.add_argument("--rt-priority", type=int, default=0, metavar="N",
                    help="run the nodes under SCHED_FIFO at priority N (launch --rt-priority)")
    ap.add_argument("--fault", type=float, nargs=2, default=None, metavar=("KILL", "RESTART"),
                    help="kill the arm's controller at KILL s and restart it at RESTART s")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(Path(__file__).parent))
    from run_all import machine

    if args.fault is not None:
        r = measure_fault((args.rate or [200.0])[0], args.t_final, *args.fault,
                          rt_priority=args.rt_priority)
        print(json.dumps(r, indent=1))
        out = Path("out")
        out.mkdir(exist_ok=True)
        (out / "bench_launch_fault.json").write_text(json.dumps({"machine": machine(),
                                                                 "result": r}, indent=2))
        return 0

    results = [measure(r, args.t_final, args.transport, args.rt_priority)
               for r in (args.rate or [200.0, 1000.0])]
    for r in results:
        rt = f", SCHED_FIFO {r['rt_priority']}" if r["rt_priority"] else ""
        print(f"\n{r['rate_hz']:g} Hz, {r['t_final_s']:g} s over {r['transport']}{rt}: launch "
              f"{r['launch_wall_s']:.1f} s wall, {r['steal_s']:.2f} s of CPU stolen by the "
              f"hypervisor{'; ' + r['error'] if r['error'] else ''}")
        for name, a in r["agents"].items():
            print(f"  {name}: deadline misses {a['deadline_misses']}, late cycles "
                  f"{a['late_cycles']}, skipped {a['states_skipped']}, neighbour waits "
                  f"timed out {a['neighbour_misses']}, message age p50 "
                  f"{a['msg_age_p50_ms'] or float('nan'):.2f} ms p99 "
                  f"{a['msg_age_p99_ms'] or float('nan'):.2f} ms max "
                  f"{a['msg_age_max_ms'] or float('nan'):.2f} ms")
            print("    after the tick's start (p50 / p99 ms): state published "
                  f"{_pq(a, 'state_published')}, at the controller {_pq(a, 'state_latency')}, "
                  f"command sent {_pq(a, 'command_sent')}, at the plant "
                  f"{_pq(a, 'command_latency')} (max "
                  f"{a.get('command_latency_max_ms') or float('nan'):.2f})")
        for name, n in r["nodes"].items():
            prio = f" (SCHED_FIFO {n['rt_priority']})" if n["rt_priority"] else ""
            print(f"  {name}: CPU {n['cpu_s']:.2f} s over {n['loop_s']:.1f} s{prio}")
        print(f"  largest difference from the lockstep run: trajectory "
              f"{r['max_signal_diff_vs_lockstep']:.3g} ({r['max_signal_diff_column']}), "
              f"summary {r['max_summary_diff_vs_lockstep']:.3g}")
        for what in ("path_error_diff", "sync_error_diff", "sync_e1_diff"):
            if f"{what}_all" in r:
                print(f"  {what.replace('_', ' ')}: {r[f'{what}_all']:.3g} over the run, "
                      f"{r[f'{what}_after_10s']:.3g} after 10 s")
    out = Path("out")
    out.mkdir(exist_ok=True)
    (out / "bench_launch.json").write_text(json.dumps({"machine": machine(),
                                                       "results": results}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
