"""Benchmark of ``syncpath sweep``: N random starts in the tube of the thesis ellipse.

    python benchmarks/bench_sweep.py [--runs 10000] [--workers 2] [--out DIR]

The scenario is the base of the bundled study ``ellipse-roa`` (the vehicle alone on the
ellipse (0.6, 0.3), the section-5.2 laws and gains) with 20 s simulated per run; the starts
are uniform in offset (x1 in [0.46, 0.74] m, i.e. within 0.14 m of the ellipse where its
tube is narrowest), heading in [-pi, pi] and speed in [0, 0.3] m/s. Two parts:

1. **Where the time of one run goes**, in this process after the kernels are loaded, over
   ``--sample`` runs: validation of the scenario, its build alone (curve, checks, agents),
   its build with the structure reused (what a sweep does), and the simulation, alone (median
   and mean) and of all ``--sample`` runs in batched compiled calls (mean; what a sweep does).
2. **The whole sweep on Dask** (a local cluster of ``--workers`` processes), from nothing:
   the wall time, the cluster's start, and the workers' time summed over all tasks (validate,
   build, simulate), from the table's ``attrs["timing"]``.

Results are printed and written to ``DIR/bench_sweep.json`` (default ``out/``). The sweep's
own output goes to a temporary directory (removed).
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

VARY = ["agents.vehicle.initial_state.0=0.46:0.74",
        "agents.vehicle.initial_state.2=-3.1415927:3.1415927",
        "agents.vehicle.initial_state.3=0:0.3"]


def base_scenario(t_final: float) -> dict:
    from syncpath.sweep.bundled import study

    data = copy.deepcopy(study("ellipse-roa")["scenario"])
    data["simulation"]["t_final"] = t_final
    return data


def per_run(sample: int, t_final: float, seed: int) -> dict[str, float]:
    """Median seconds per run of each phase, in this process."""
    from syncpath.scenario.build import build, run, run_many
    from syncpath.scenario.reuse import reuse
    from syncpath.scenario.schema import validate_scenario
    from syncpath.sweep.api import plan
    from syncpath.sweep.keys import apply

    p = plan(base_scenario(t_final), VARY, random=sample, seed=seed)
    datas = [apply(p["data"], p["base"], dict(zip(p["keys"], v, strict=True)))
             for v in p["points"]]
    run(build(validate_scenario(datas[0])))  # load the kernels
    phases: dict[str, list[float]] = {"validate": [], "build": [], "build_reused": [],
                                      "simulate": []}
    memo: dict = {}
    builds = []
    for d in datas:
        t0 = time.perf_counter()
        sc = validate_scenario(d)
        t1 = time.perf_counter()
        build(sc)
        t2 = time.perf_counter()
        with reuse(memo):
            b = build(sc)
        builds.append(b)
        t3 = time.perf_counter()
        try:
            run(b)
        except Exception:  # a run that breaks down counts as simulated
            pass
        t4 = time.perf_counter()
        phases["validate"].append(t1 - t0)
        phases["build"].append(t2 - t1)
        phases["build_reused"].append(t3 - t2)
        phases["simulate"].append(t4 - t3)
    out = {k: statistics.median(v) for k, v in phases.items()}
    out["simulate_mean"] = statistics.fmean(phases["simulate"])
    t0 = time.perf_counter()
    run_many(builds)  # what a sweep's worker does: one batched compiled call
    out["simulate_batched"] = (time.perf_counter() - t0) / len(builds)
    return out


def whole(runs: int, workers: int, t_final: float, seed: int) -> dict[str, float]:
    from syncpath.sweep import sweep

    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        t0 = time.perf_counter()
        df = sweep(base_scenario(t_final), VARY, random=runs, seed=seed,
                   out=Path(tmp) / "sweep", workers=workers, progress=True)
        wall = time.perf_counter() - t0
    timing = dict(df.attrs["timing"])
    timing["wall_s"] = wall
    timing["ok"] = float((df["status"] == "ok").sum())
    timing["errors"] = float((df["status"] != "ok").sum())
    return timing


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--sample", type=int, default=40, help="runs of the per-run breakdown")
    ap.add_argument("--t-final", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="out")
    args = ap.parse_args()
    info = {"python": platform.python_version(), "cores": os.cpu_count(),
            "machine": platform.machine(), "runs": args.runs, "workers": args.workers,
            "t_final_s": args.t_final}
    print(f"per-run breakdown over {args.sample} runs (this process, kernels loaded):",
          flush=True)
    pr = per_run(args.sample, args.t_final, args.seed)
    for k, v in pr.items():
        print(f"  {k:16s} {1e3 * v:9.2f} ms" + (" (mean)" if k.endswith(("batched", "mean")) else
                                                  " (median)"))
    print(f"sweep of {args.runs} runs on {args.workers} local worker processes:", flush=True)
    wh = whole(args.runs, args.workers, args.t_final, args.seed)
    n = max(wh.get("runs", 0.0), 1.0)
    print(f"  wall {wh['wall_s']:.1f} s ({wh['ok']:.0f} ok, {wh['errors']:.0f} errors); "
          f"cluster start {wh.get('cluster_start_s', 0.0):.1f} s")
    print("  workers' time summed over the tasks: "
          + ", ".join(f"{k[:-2]} {wh.get(k, 0.0):.1f} s ({1e3 * wh.get(k, 0.0) / n:.2f} ms/run)"
                      for k in ("validate_s", "build_s", "simulate_s", "total_s")))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_sweep.json").write_text(json.dumps(
        {"machine": info, "per_run_s": pr, "sweep": wh}, indent=1))
    print(f"wrote {out / 'bench_sweep.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
