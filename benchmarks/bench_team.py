"""Speed of the simulator (team issue, "Speed"): against a reference script, and against N.

``python benchmarks/bench_team.py [--repeats K] [--circle-pairs M] [--t-final T]`` (also
part of ``benchmarks/run_all.py``). Two measurements, each the minimum (and median) of K runs
(M interleaved pairs for the circle) after one warm-up run (numba's kernels are compiled or
loaded from its cache in the warm-up and excluded):

1. **Unit circle against a reference-style script.** The bundled ``circle-regular``
   scenario (thesis 5.2: the dynamic unicycle on the unit circle, implicit function
   ``x^2 + y^2 - 1``, transversal PD law with gains (-1, -1), tangential law
   ``v = -(eta2 - 0.2)``) at ``output_dt = 0.001`` over 60 s, through
   ``syncpath.simulate``, against the script a control engineer would write: the normal form
   derived with sympy (outputs ``s(x) = x1^2 + x2^2 - 1`` and ``eta = atan2(x2, x1)``, their
   Lie derivatives, the decoupling matrix and drift), lambdified to numpy, integrated by
   ``scipy.integrate.solve_ivp(method="DOP853", dense_output=True)`` with the scenario's
   rtol and atol, and evaluated (state and normal-form coordinates) on the same 1 ms output
   grid. The sympy derivation and lambdification are timed separately (a script pays them
   on every run; syncpath's analogue, compiling the kernels, is excluded).
2. **Wall time against N.** The 2-agent ``default`` scenario (60 s, finite-time law sampled
   at 1 kHz) against chains of N = 2, 4, ..., 10 heterogeneous agents (vehicles on three
   different curves alternating with 4-DOF arms on two), rooted at the first vehicle,
   finite-time edges, laws sampled at 1 kHz, same horizon and tolerances.

Results go to stdout and, as JSON, to ``out/bench_team.json``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import statistics
import time
from pathlib import Path

import numpy as np

T_FINAL = 60.0
OUTPUT_DT = 0.001
#: Interleaved pairs of the circle: a pair takes about 70 ms, and on a shared 2-core machine
#: the minimum of 15 pairs still moved the ratio by 30 % from run to run (2.85-3.73), that of
#: 30 by 1 % (3.79, 3.82).
CIRCLE_PAIRS = 30


def _min_median(fn, repeats: int) -> tuple[float, float, object]:
    walls, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t0)
    return min(walls), statistics.median(walls), out


# --------------------------------------------------------------------- 1. reference script

def reference_circle(t_final: float, output_dt: float, rtol: float, atol: float):
    """The reference-style script: sympy normal form + solve_ivp DOP853 with dense output.

    Returns
    -------
    derive : callable
        ``derive() -> rhs, coords``: the sympy derivation and lambdification.
    run : callable
        ``run(rhs, coords) -> (t, X, Z)``: integration and evaluation on the output grid;
        X is the state (4, n), Z the normal-form coordinates (xi1, xi2, eta1, eta2) (4, n).
    """
    import sympy as sp
    from scipy.integrate import solve_ivp

    x0 = np.array([1.2, 0.0, 0.7853982, 0.1])  # circle-regular's initial state
    K1 = K2 = -1.0
    speed, speed_gain = 0.2, 1.0

    def derive():
        x1, x2, x3, x4 = X = sp.symbols("x1:5", real=True)
        f = sp.Matrix([x4 * sp.cos(x3), x4 * sp.sin(x3), 0, 0])
        g = sp.Matrix([[0, 0], [0, 0], [0, 1], [1, 0]])  # u = (u1, u2): x4' = u1, x3' = u2
        xv = sp.Matrix(X)

        def lie(h, vec):
            return (sp.Matrix([h]).jacobian(xv) * vec)[0]

        h = [x1**2 + x2**2 - 1, sp.atan2(x2, x1)]  # transversal s(x); tangential arc length
        Lf = [sp.simplify(lie(hi, f)) for hi in h]
        Lf2 = sp.Matrix([sp.simplify(lie(l, f)) for l in Lf])
        D = sp.Matrix([[sp.simplify(lie(l, g[:, j])) for j in range(2)] for l in Lf])
        v = sp.symbols("v1:3")
        # u = D^-1 (v - Lf^2 h) through the adjugate: det D = 2 x4 (regular for x4 != 0);
        # an LU solve would divide by D[0, 0] = 2 (x1 cos x3 + x2 sin x3), which vanishes
        # whenever the vehicle heads along the circle
        det = sp.simplify(D.det())
        u = D.adjugate() * (sp.Matrix(v) - Lf2) / det
        xdot = f + g * u
        rhs_v = sp.lambdify([X, v], list(xdot), "numpy", cse=True)
        coords = sp.lambdify([X], [h[0], Lf[0], h[1], Lf[1]], "numpy", cse=True)

        def rhs(_t, x):
            xi1, xi2, _eta1, eta2 = coords(x)
            vt = K1 * xi1 + K2 * xi2
            vp = -speed_gain * (eta2 - speed)
            return rhs_v(x, (vt, vp))

        return rhs, coords

    def run(rhs, coords):
        n = round(t_final / output_dt)
        t = np.linspace(0.0, t_final, n + 1)
        sol = solve_ivp(rhs, (0.0, t_final), x0, method="DOP853", dense_output=True,
                        rtol=rtol, atol=atol)
        X = sol.sol(t)
        Z = np.array(coords(X))
        Z[2] = np.unwrap(Z[2])
        return t, X, Z, sol

    return derive, run


def bench_circle(results: dict, repeats: int, t_final: float = T_FINAL) -> None:
    import syncpath
    from syncpath.scenario import bundled
    from syncpath.sim import rows

    src = bundled.read("circle-regular")
    src["simulation"]["output_dt"] = OUTPUT_DT
    src["simulation"]["t_final"] = t_final
    rtol = float(src["simulation"].get("rtol", 1e-10))
    atol = float(src["simulation"].get("atol", 1e-12))
    t0 = time.perf_counter()
    syncpath.simulate(src)  # warm-up: kernels compiled or loaded from numba's cache
    first = time.perf_counter() - t0

    derive, run = reference_circle(t_final, OUTPUT_DT, rtol, atol)
    d_min, d_med, (rhs, coords) = _min_median(derive, 1)  # tens of seconds: once
    run(rhs, coords)  # warm-up (imports, first calls)

    # interleaved, so that both see the same phases of a shared machine: the ratio of
    # the minima, and the median of the ratios of the pairs
    def one_thread():
        saved = rows.row_threads
        rows.row_threads = lambda: 1
        try:
            return syncpath.simulate(src)
        finally:
            rows.row_threads = saved

    sp_w, one_w, ref_w = [], [], []
    res = sol = t = X = None
    for _ in range(repeats):
        w, res = _min_median(lambda: syncpath.simulate(src), 1)[::2]
        sp_w.append(w)
        one_w.append(_min_median(one_thread, 1)[0])
        w, (t, X, _, sol) = _min_median(lambda: run(rhs, coords), 1)[::2]
        ref_w.append(w)
    sp_min, sp_med = min(sp_w), statistics.median(sp_w)
    r_min, r_med = min(ref_w), statistics.median(ref_w)
    pair = statistics.median(r / s for r, s in zip(ref_w, sp_w, strict=True))
    pair_one = statistics.median(r / s for r, s in zip(ref_w, one_w, strict=True))

    # the two compute the same experiment: compare the state at the end
    xs = np.array([res[f"vehicle.x{i}"][-1] for i in range(1, 5)])
    results["circle output_dt 0.001: syncpath.simulate"] = {
        "s": sp_min, "median_s": sp_med, "first_call_s": first, "samples": int(res.t.size),
        "steps": _steps(res)}
    results["circle output_dt 0.001: reference sympy + solve_ivp DOP853 (integrate + grid)"] = {
        "s": r_min, "median_s": r_med, "rhs_evaluations": int(sol.nfev),
        "samples": int(t.size)}
    results["circle output_dt 0.001: reference sympy derivation + lambdify"] = {
        "s": d_min, "median_s": d_med}
    results["circle output_dt 0.001: syncpath.simulate, rows on one thread"] = {
        "s": min(one_w), "median_s": statistics.median(one_w)}
    results["circle output_dt 0.001: ratios"] = {
        "reference/syncpath (integration only)": r_min / sp_min,
        "median of the interleaved pairs' ratios": pair,
        "the same, syncpath's rows on one thread": pair_one,
        "reference/syncpath (with sympy derivation)": (r_min + d_min) / sp_min,
        "target": 3.0,
        "final state max |difference|": float(np.max(np.abs(xs - X[:, -1]))),
    }


def _steps(res) -> int | str:
    st = getattr(res, "stats", None) or {}
    try:
        return int(sum(v.get("steps", 0) for v in st.values() if isinstance(v, dict)))
    except (TypeError, AttributeError):
        return "n/a"


# ------------------------------------------------------------------------ 2. growth in N

def _vehicle(curve: dict, x0: list[float]) -> dict:
    return {"model": "unicycle", "initial_state": x0, "transversal_gains": [-2.0, -3.0],
            "curve": curve}


def _shift(curve: dict, dx: float) -> dict:
    c = dict(curve)
    cx, cy = c.get("center", [0.0, 0.0])
    c["center"] = [cx + dx, cy]
    return c


# three vehicles (an ellipse, a circle, another ellipse) and two arms (tests/test_teams.py)
VEHICLES = [
    ({"type": "ellipse", "a": 0.6, "b": 0.3}, [0.7, 0.0, 1.5707963, 0.1]),
    ({"type": "circle", "radius": 0.5, "center": [2.0, 0.0]}, [2.0, 0.55, 3.1, 0.12]),
    ({"type": "ellipse", "a": 0.8, "b": 0.5, "center": [-1.0, 1.0]}, [-1.0, 1.45, 3.3, 0.15]),
]
ARMS = [
    {"model": "arm4", "initial_joints": [1.5708, 2.2383, -2.6176, 0.0],
     "curve": {"type": "expression",
               "components": ["0.4*cos(t)", "0.4*sin(t)", "0.2*cos(t)+0.07"]}},
    {"model": "arm4", "initial_position": [0.25, 0.6, 0.36],
     "curve": {"type": "expression",
               "components": ["(0.2 + 0.05*cos(t))*cos(t)",
                              "(0.2 + 0.05*cos(t))*sin(t) + 0.6",
                              "(0.25 + 0.1*cos(t))*cos(t)"]}},
]


def chain(n: int, t_final: float) -> dict:
    """A chain v1 -> a1 -> v2 -> a2 -> ... of n agents, finite-time edges at 1 kHz."""
    agents: dict[str, dict] = {}
    for k in range(n):
        j = k // 2
        if k % 2 == 0:
            curve, x0 = VEHICLES[j % 3]
            dx = 6.0 * (j // 3)  # further vehicles on the same curves, elsewhere
            agents[f"v{j + 1}"] = _vehicle(_shift(curve, dx) if dx else curve,
                                           [x0[0] + dx, *x0[1:]])
        else:
            agents[f"a{j + 1}"] = ARMS[j % 2]
    names = list(agents)
    edges = [{"from": a, "to": b} for a, b in itertools.pairwise(names)]
    return {"name": f"chain-{n}",
            "simulation": {"t_final": t_final, "output_dt": 0.01, "rtol": 1e-10, "atol": 1e-12},
            "agents": agents,
            "sync": {"type": "position", "topology": "leader", "leader": "v1",
                     "controller": "finite-time", "alpha": 0.5, "error_gains": [-2.0, -3.0],
                     "rate": 1000.0, "edges": edges}}


def bench_growth(results: dict, repeats: int, t_final: float = T_FINAL,
                 sizes: tuple[int, ...] = (2, 4, 6, 8, 10)) -> None:
    import syncpath

    default = syncpath.load_scenario("default").with_t_final(t_final)
    syncpath.simulate(default, t_final=1.0)
    d_min, d_med, _ = _min_median(lambda: syncpath.simulate(default), repeats)
    results["default scenario (2 agents, 1 kHz)"] = {"s": d_min, "median_s": d_med,
                                                     "t_final": t_final}
    walls = {}
    for n in sizes:
        data = chain(n, t_final)
        # warm-up (compiles this team's kernels); a short horizon through the dict, as
        # simulate(..., t_final=) re-validates a dump that spells the edges' "from" as
        # "from_" and is rejected (Scenario.with_t_final dumps without by_alias)
        syncpath.simulate(chain(n, 1.0))
        w_min, w_med, res = _min_median(lambda data=data: syncpath.simulate(data), repeats)
        walls[n] = w_min
        s = res.summary
        results[f"chain of {n} agents (1 kHz, finite-time)"] = {
            "s": w_min, "median_s": w_med, "per_agent_s": w_min / n,
            "vs default": w_min / d_min,
            "dist_final_max": max(a["dist_final"] for a in s["agents"].values()),
            "edge_error_final_max": max(abs(e["error_final"])
                                        for e in s["sync"]["edges"].values()),
        }
    if 10 in walls:
        results["10 agents vs default"] = {"ratio": walls[10] / d_min, "target": 6.0}
    if 2 in walls and len(walls) > 1:
        results["growth"] = {f"N={n} / N=2": w / walls[2] for n, w in walls.items()}


def machine() -> dict[str, str]:
    import os
    import platform

    import numba
    import scipy
    import sympy

    info = {"python": platform.python_version(), "numpy": np.__version__,
            "numba": numba.__version__, "scipy": scipy.__version__, "sympy": sympy.__version__,
            "cores": str(os.cpu_count())}
    try:
        info["load_average"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        pass
    return info


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=5, help="runs of each team size")
    p.add_argument("--circle-pairs", type=int, default=CIRCLE_PAIRS,
                   help="interleaved syncpath / reference pairs of the circle")
    p.add_argument("--t-final", type=float, default=T_FINAL, help="horizon of the circle (s)")
    p.add_argument("--growth-t-final", type=float, default=T_FINAL,
                   help="horizon of the default scenario and the chains (s)")
    p.add_argument("--only", choices=["circle", "growth"])
    args = p.parse_args(argv)
    results: dict = {}
    before = machine()
    if args.only in (None, "circle"):
        bench_circle(results, args.circle_pairs, args.t_final)
    if args.only in (None, "growth"):
        bench_growth(results, args.repeats, args.growth_t_final)
    out = {"machine": before, "t_final": args.t_final, "growth_t_final": args.growth_t_final,
           "load_average_after": machine().get("load_average"),
           "repeats": args.repeats, "circle_pairs": args.circle_pairs, "results": results}
    Path("out").mkdir(exist_ok=True)
    Path("out/bench_team.json").write_text(json.dumps(out, indent=2))
    print(f"machine: {out['machine']}, load after: {out['load_average_after']}")
    for name, r in results.items():
        figs = ", ".join(
            f"{k} = {v:.4g}" if isinstance(v, float) and math.isfinite(v) else f"{k} = {v}"
            for k, v in r.items())
        print(f"{name:70s} {figs}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
