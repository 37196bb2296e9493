"""Benchmarks of the public calls (``make bench``).

Measures, through the public Python API, after compilation (numba's cache is warmed by a
first call whose time is reported separately):

* ``Curve.closest`` for 100,000 points in the tube of the ellipse (a, b) = (0.6, 0.3), and
  for one point; the same for an expression curve and a waypoint curve;
* one full control evaluation (projection, path jet, feedback transform, laws) of the
  unicycle and of the 4-DOF arm (``Agent.control``), and of the normal forms'
  ``feedback``;
* the default scenario: 60 s simulated, rtol 1e-10, synchronization law sampled at 1 kHz;
* :mod:`bench_kernels`: the control law, the closed-loop right-hand side and an output row
  per evaluation inside compiled code;
* :mod:`bench_launch`: ``syncpath launch --clock wall`` over DDS, 2 agents at 200 Hz (60 s)
  and 1 kHz (20 s): deadline misses, message ages, CPU per node, difference from lockstep;
* :mod:`bench_team`: the unit circle at output_dt 0.001 against a sympy + solve_ivp
  DOP853 script of the same experiment, and wall time against the number of agents;
* :mod:`bench_runtime`: serializing each ROS 2 message type, cyclonedds' serializer
  against the plan-driven codec (needs the ``dds`` extra; skipped without it).

Each figure is the minimum over repeats of the mean over a batch (the minimum is the
least disturbed by other load on the machine); the median is printed as well. Results go
to stdout as a table and to ``out/bench.json``.
"""

from __future__ import annotations

import json
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np


def machine() -> dict[str, str]:
    info = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cores": str(os.cpu_count()),
    }
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                info["cpu"] = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba

    info["numba"] = numba.__version__
    info["numpy"] = np.__version__
    return info


def timed(fn, *, batch: int, repeats: int = 7) -> tuple[float, float]:
    """(min, median) seconds per call over ``repeats`` batches of ``batch`` calls."""
    per = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(batch):
            fn()
        per.append((time.perf_counter() - t0) / batch)
    return min(per), statistics.median(per)


def tube_points(c, n: int, fraction: float, rng) -> np.ndarray:
    reach = c.check(allow_self_intersection=True).reach
    lam = rng.uniform(0.0, c.period, n)
    F = c.frame(lam)
    d = rng.normal(size=(n, c.p - 1))
    d /= np.linalg.norm(d, axis=1)[:, None]
    r = fraction * reach * rng.uniform(0.0, 1.0, n) ** (1.0 / (c.p - 1))
    return c(lam) + np.einsum("nck,nk->nc", F[:, :, 1:], d * r[:, None])


def bench_closest(results: dict) -> None:
    import syncpath

    rng = np.random.default_rng(0)
    specs = {
        "ellipse": {"type": "ellipse", "a": 0.6, "b": 0.3},
        "expression (3D limacon)": {
            "type": "expression",
            "components": [
                "(0.2 + 0.05*cos(t))*cos(t)",
                "(0.2 + 0.05*cos(t))*sin(t) + 0.6",
                "(0.25 + 0.1*cos(t))*cos(t)",
            ],
        },
        "waypoints (2D, 6 points)": {
            "type": "waypoints",
            "points": [
                [1.0, 0.0],
                [0.4, 0.9],
                [-0.6, 0.7],
                [-0.9, -0.3],
                [-0.1, -0.8],
                [0.7, -0.6],
            ],
        },
    }
    for name, spec in specs.items():
        t0 = time.perf_counter()
        c = syncpath.curve(spec)
        Y = tube_points(c, 100_000, 0.9, rng)
        c.closest(Y[:10])
        c.closest(Y[0])
        warm = time.perf_counter() - t0
        many = timed(lambda c=c, Y=Y: c.closest(Y), batch=3)
        y = Y[0].copy()
        one = timed(lambda c=c, y=y: c.closest(y), batch=20_000)
        results[f"closest, 100k points, {name}"] = {
            "ms": many[0] * 1e3,
            "median_ms": many[1] * 1e3,
            "setup_s": warm,
        }
        results[f"closest, 1 point, {name}"] = {"us": one[0] * 1e6, "median_us": one[1] * 1e6}


def bench_control(results: dict) -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    import syncpath
    from syncpath.agent.definitions import EulerLagrangeAgent, UnicycleAgent
    from syncpath.plants.arm4 import Arm4

    cv = syncpath.curve({"type": "ellipse", "a": 0.6, "b": 0.3})
    ca = syncpath.curve(
        {"type": "expression", "components": ["0.4*cos(t)", "0.4*sin(t)", "0.2*cos(t) + 0.07"]}
    )
    veh = UnicycleAgent("vehicle", cv, np.array([0.65, 0.05, 1.7, 0.15]))
    arm = Arm4()
    y = ca(1.0) + np.array([0.01, 0.02, -0.01])
    q = arm.inverse_kinematics(y, q4=0.0)
    xa = np.concatenate([q, [0.05, -0.02, 0.03, 0.01]])
    ag = EulerLagrangeAgent("arm", ca, xa, plant=arm, extra_joints=[3])
    for name, agent, x in (("unicycle", veh, veh.x0.copy()), ("arm4", ag, xa)):
        par = agent.initial_par()
        agent.control(x, par)
        t = timed(lambda agent=agent, x=x, par=par: agent.control(x, par), batch=20_000)
        results[f"control evaluation, {name} (Agent.control)"] = {
            "us": t[0] * 1e6,
            "median_us": t[1] * 1e6,
        }
    nf = veh.nf
    x = veh.x0.copy()
    nf.feedback(x, 0.1, -0.2)
    t = timed(lambda: nf.feedback(x, 0.1, -0.2), batch=20_000)
    results["feedback, unicycle (UnicycleNormalForm.feedback)"] = {
        "us": t[0] * 1e6,
        "median_us": t[1] * 1e6,
    }
    nfa = ag.nf
    v = np.array([0.1, -0.2, 0.3, 0.0])
    nfa.feedback(xa, v)
    t = timed(lambda: nfa.feedback(xa, v), batch=20_000)
    results["feedback, arm4 (EulerLagrangeNormalForm.feedback)"] = {
        "us": t[0] * 1e6,
        "median_us": t[1] * 1e6,
    }


def bench_default_scenario(results: dict) -> None:
    import syncpath

    t0 = time.perf_counter()
    sc = syncpath.load_scenario("default")
    res = syncpath.simulate(sc, t_final=1.0)
    warm = time.perf_counter() - t0
    walls = []
    for _ in range(3):
        res = syncpath.simulate(sc)
        walls.append(res.summary["wall_time_s"])
    results["default scenario, 60 s simulated (simulate wall)"] = {
        "s": min(walls),
        "median_s": statistics.median(walls),
        "first_call_s": warm,
        "t_final": res.summary["t_final"],
    }


def _fresh_process(args: list[str], env: dict) -> tuple[float, float]:
    """Wall time (s) and peak resident memory (MB) of ``python -m syncpath ARGS``."""
    import subprocess

    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "syncpath", *args], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise RuntimeError(f"syncpath {' '.join(args)} exited {proc.returncode}")
    return wall, usage.ru_maxrss / 1024.0  # Linux: kB


def bench_check(results: dict, repeats: int = 3) -> None:
    """``syncpath check default`` in a fresh process (issue target: <= 1 s, <= 150 MB):
    checked in full (``--no-cache``, warm compilation caches) and remembered."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "SYNCPATH_CHECK_CACHE": tmp}
        full = [_fresh_process(["check", "default", "--no-cache"], env) for _ in range(repeats)]
        _fresh_process(["check", "default"], env)  # remembers it
        hit = [_fresh_process(["check", "default"], env) for _ in range(repeats)]
    for label, runs in (("checked in full", full), ("remembered", hit)):
        results[f"syncpath check default, fresh process, {label}"] = {
            "s": min(w for w, _ in runs), "median_s": statistics.median(w for w, _ in runs),
            "peak_MB": max(m for _, m in runs)}


def bench_cold_run(results: dict) -> None:
    """``syncpath run default`` on empty compilation caches (issue target: <= 30 s), with
    the engine compiled in a second process (the default) and without it."""
    import tempfile

    for mode in ("on", "off"):
        with tempfile.TemporaryDirectory() as tmp:
            env = {k: v for k, v in os.environ.items()
                   if k not in ("NUMBA_CACHE_DIR", "SYNCPATH_CODEGEN_DIR")}
            env.update(XDG_CACHE_HOME=tmp, SYNCPATH_COMPILE_AHEAD=mode)
            wall, peak = _fresh_process(["run", "default", "--out", f"{tmp}/out"], env)
        results[f"syncpath run default, empty caches, compile ahead {mode}"] = {
            "s": wall, "peak_MB (main process)": peak}


def main() -> int:
    results: dict = {}
    bench_closest(results)
    bench_control(results)
    try:
        bench_default_scenario(results)
    except Exception as exc:  # the scenario layer may be absent in a partial checkout
        results["default scenario"] = {"error": repr(exc)}
    bench_check(results)
    bench_cold_run(results)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_kernels
    import bench_team

    for name, fig in bench_kernels.measure(calls=200_000, repeats=7).items():
        results[f"compiled kernel, {name}"] = fig
    bench_team.bench_circle(results, repeats=bench_team.CIRCLE_PAIRS)
    bench_team.bench_growth(results, repeats=3, t_final=20.0)
    import bench_launch

    may_rt = os.geteuid() == 0  # SCHED_FIFO (launch --rt-priority) needs CAP_SYS_NICE
    runs = [(200.0, 60.0, 0), (1000.0, 20.0, 0)] + ([(200.0, 60.0, 10)] if may_rt else [])
    for rate, t_final, prio in runs:
        r = bench_launch.measure(rate, t_final, "dds", prio)
        fig: dict = {"launch wall s": r["launch_wall_s"], "steal s": r["steal_s"],
                     "max diff vs lockstep": r["max_signal_diff_vs_lockstep"]}
        for k in ("path_error_diff_all", "sync_error_diff_all", "sync_e1_diff_all",
                  "path_error_diff_after_10s", "sync_error_diff_after_10s"):
            if k in r:
                fig[k.replace("_", " ")] = r[k]
        for name, a in r["agents"].items():
            for k in ("deadline_misses", "late_cycles", "msg_age_p50_ms", "msg_age_p99_ms",
                      "command_latency_p50_ms", "command_latency_p99_ms"):
                fig[f"{name} {k}"] = a[k]
        for name, n in r["nodes"].items():
            fig[f"{name} CPU s"] = n["cpu_s"]
        rt = f", --rt-priority {prio}" if prio else ""
        results[f"launch --clock wall over dds, {rate:g} Hz, {t_final:g} s{rt}"] = fig
    try:
        import bench_runtime
    except ImportError as exc:  # the dds extra (cyclonedds) is not installed
        results["runtime codec"] = {"error": repr(exc)}
    else:
        for name, fig in bench_runtime.measure(calls=2000, repeats=7).items():
            results[f"runtime codec, {name}"] = fig
    out = {"machine": machine(), "results": results}
    Path("out").mkdir(exist_ok=True)
    Path("out/bench.json").write_text(json.dumps(out, indent=2))
    print(f"machine: {out['machine']}")
    for name, r in results.items():
        figs = ", ".join(
            f"{k} = {v:.4g}" if isinstance(v, float) and math.isfinite(v) else f"{k} = {v}"
            for k, v in r.items()
        )
        print(f"{name:60s} {figs}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
