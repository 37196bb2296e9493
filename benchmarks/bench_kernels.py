"""Cost of the compiled kernels per evaluation, inside compiled code (also run by ``make bench``).

    python benchmarks/bench_kernels.py [--calls 200000] [--repeats 7]

For the vehicle on the thesis ellipse (the base of the study ``ellipse-roa``) and for the
default scenario's vehicle and 4-DOF arm, after the kernels are loaded:

* ``control``: one evaluation of the control law (projection tracked from the hint, path
  jet, normal form, feedback), through the agent's control callback;
* ``rhs``: one closed-loop right-hand side (the law and the plant's dynamics), what every
  Runge-Kutta stage costs;
* ``row``: one output row (the law at the row's state, the hint kept, and the row
  written), what every output instant of a run costs.

The loops run in compiled code (no Python dispatch) and move the state by 1e-9 per call,
so the projection's Newton iteration starts one step from its answer, as it does between
consecutive stages. Each figure is the minimum (and the median) over ``--repeats`` batches
of the mean per call. Results are printed and written to ``out/bench_kernels.json``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

from syncpath.agent import records as pk
from syncpath.agent.kernels import control, record_row
from syncpath.sim.systems import solo_record, system_rhs


@njit(cache=False)
def _control_loop(r, x, par, n):
    u = np.empty(np.int64(r[pk.N_U]))
    z = np.empty(np.int64(r[pk.N_Z]))
    zd = np.empty(np.int64(r[pk.N_Z]))
    info = np.empty(np.int64(r[pk.N_INFO]))
    s = 0.0
    for _ in range(n):
        x[0] += 1e-9
        control(r, x, par, u, z, zd, info)
        s += u[0]
    return s


@njit(cache=False)
def _rhs_loop(S, x, par, n):
    xd = np.empty(x.shape[0])
    s = 0.0
    for _ in range(n):
        x[0] += 1e-9
        system_rhs(S, 0.0, x, par, xd)
        s += xd[0]
    return s


@njit(cache=False)
def _row_loop(r, x, par, row, n):
    _control_loop(r, x, par, 1)  # a tracked hint, as inside a run (a row keeps the hint)
    for _ in range(n):
        x[0] += 1e-9
        record_row(r, x, par, row)
    return row[0]


def _agents() -> dict[str, object]:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_sweep import base_scenario
    from syncpath.scenario.build import build
    from syncpath.scenario.schema import validate_scenario

    ellipse = build(validate_scenario(base_scenario(20.0))).system.agents[0]
    default = build("default").system.agents
    return {"vehicle on the ellipse (0.6, 0.3)": ellipse,
            "default vehicle": default[0], "default arm (4 joints)": default[1]}


def _timed(fn, calls: int, repeats: int) -> tuple[float, float]:
    fn(10)  # compile
    per = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(calls)
        per.append((time.perf_counter() - t0) / calls)
    return min(per), statistics.median(per)


def measure(calls: int, repeats: int) -> dict[str, dict[str, float]]:
    """{"AGENT: what": {"ns": min, "median_ns": median}}."""
    out: dict[str, dict[str, float]] = {}
    for name, a in _agents().items():
        r = a.packed
        S = solo_record(r)
        x0 = np.array(a.x0, dtype=float)
        row = np.empty(len(a.state_names) + a.n_inputs + 2 * a.n_z + a.n_info + 1)
        cases = {
            "control": lambda n, a=a, r=r, x0=x0: _control_loop(r, x0.copy(), a.initial_par(x0), n),
            "rhs": lambda n, a=a, S=S, x0=x0: _rhs_loop(S, x0.copy(), a.initial_par(x0), n),
            "row": lambda n, a=a, r=r, x0=x0, row=row: _row_loop(r, x0.copy(), a.initial_par(x0),
                                                                row, n),
        }
        for what, fn in cases.items():
            lo, med = _timed(fn, calls, repeats)
            out[f"{name}: {what}"] = {"ns": lo * 1e9, "median_ns": med * 1e9}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--out", default="out")
    args = ap.parse_args()
    res = measure(args.calls, args.repeats)
    for k, v in res.items():
        print(f"{k:55s} {v['ns']:8.0f} ns (median {v['median_ns']:.0f})")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_kernels.json").write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
