"""Benchmark of URDF arms (standalone: ``python benchmarks/bench_urdf.py``).

Measures, after compilation (numba's on-disk cache is warmed by a first call):

* one full control evaluation of the Panda (7 joints, 4 held) through the public call
  ``agent.control(x, par)``: projection onto its curve, path jet, output and
  configuration jets (RNEA, CRBA, Cholesky, Jacobian and Jdot dq), feedback transform;
* the same evaluation inside compiled code (no Python dispatch);
* the compiled rigid-body kernels alone (output jet, configuration jet, dynamics) for the
  Panda, the UR5 and the thesis arm as URDF, and Pinocchio's ``crba`` + ``rnea`` +
  frame Jacobian for comparison.

Each figure is the minimum and the median over repeated batches of the mean per call (the
minimum is the least disturbed by other load on the machine). Needs the extras ``urdf`` and
``robots`` (example-robot-data).
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


#: CPU seconds (time.process_time) of the last timed() call, per call: (min, median).
CPU: list[tuple[float, float]] = []


def timed(fn, *, batch: int, repeats: int = 9) -> tuple[float, float]:
    """(min, median) wall seconds per call over ``repeats`` batches of ``batch`` calls.

    The process's CPU time per call is appended to :data:`CPU` (it excludes the time the
    process waits for a core, so it is less disturbed by other load on a shared machine).
    """
    per, cpu = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        c0 = time.process_time()
        for _ in range(batch):
            fn()
        cpu.append((time.process_time() - c0) / batch)
        per.append((time.perf_counter() - t0) / batch)
    CPU.append((min(cpu), statistics.median(cpu)))
    return min(per), statistics.median(per)


def _panda_agent():
    from syncpath.scenario.build import build

    return build("panda").system.agents[1]


def build_default_arm():
    """The default scenario's 4-DOF arm (symbolic model), for comparison."""
    from syncpath.scenario.build import build

    return build("default").system.agents[1]


def main() -> int:
    import numba

    from syncpath.agent import kernels as ak
    from syncpath.plants import rigid_body as rb
    from syncpath.plants.urdf import ROBOTS, find_robot, load_urdf

    rows: list[tuple[str, float, float]] = []
    agent = _panda_agent()
    x = agent.x0.copy()
    par = agent.initial_par()
    agent.control(x, par)
    lo, med = timed(lambda: agent.control(x, par), batch=2000)
    rows.append(("Panda agent.control(x, par) from Python", lo, med))
    ref = build_default_arm()
    xr, pr = ref.x0.copy(), ref.initial_par()
    ref.control(xr, pr)
    lo, med = timed(lambda: ref.control(xr, pr), batch=2000)
    rows.append(("for comparison: Arm4 (symbolic) agent.control from Python", lo, med))

    @numba.njit
    def control_loop(r, x, par, n):
        N = x.shape[0] // 2
        u, z, zd, info = np.empty(N), np.empty(N), np.empty(N), np.empty(2)
        for _ in range(n):
            x[0] += 1e-12
            ak.control(r, x, par, u, z, zd, info)
        return u[0]

    xc = x.copy()
    control_loop(agent.packed, xc, par, 1)
    n = 2000
    lo, med = timed(lambda: control_loop(agent.packed, xc, par, n), batch=1)
    rows.append(("Panda agent_control inside compiled code", lo / n, med / n))

    @numba.njit
    def jets(x, p, n, which):
        N = x.shape[0] // 2
        y, yd, a, b = np.empty(3), np.empty(3), np.empty(3), np.empty((3, N))
        aq, bq, xd, u = np.empty(N), np.empty((N, N)), np.empty(2 * N), np.zeros(N)
        for _ in range(n):
            x[0] += 1e-12
            if which == 0:
                rb.output_jet(x, p, y, yd, a, b)
            elif which == 1:
                rb.config_jet(x, p, aq, bq)
            else:
                rb.dynamics(x, u, p, xd)
        return x[0]

    arms = {r: load_urdf(find_robot(r), ROBOTS[r][1], list(ROBOTS[r][2]), ROBOTS[r][3])
            for r in ("panda", "ur5")}
    arms["arm4 (URDF)"] = load_urdf(ROOT / "tests" / "data" / "arm4.urdf", "tool",
                                    ["q1", "q2", "q3", "q4"])
    for name, arm in arms.items():
        xa = np.concatenate([np.clip(np.zeros(arm.n_dof), arm.lower, arm.upper),
                             0.1 * np.ones(arm.n_dof)])
        for which, label in enumerate(("output jet", "configuration jet", "dynamics")):
            jets(xa, arm.params_array, 1, which)
            lo, med = timed(lambda xa=xa, arm=arm, which=which:
                            jets(xa, arm.params_array, n, which), batch=1)
            rows.append((f"{name} {label} kernel", lo / n, med / n))
    import pinocchio as pin

    panda = arms["panda"]
    model = panda.pinocchio_model
    data = model.createData()
    q = pin.neutral(model)
    v = 0.1 * np.ones(model.nv)
    fid = model.getFrameId(panda.end_effector)

    def pin_terms():
        pin.crba(model, data, q)
        pin.rnea(model, data, q, v, np.zeros(model.nv))
        pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    pin_terms()
    lo, med = timed(pin_terms, batch=2000)
    rows.append(("Panda Pinocchio crba + rnea + frame Jacobian (Python calls)", lo, med))

    width = max(len(r[0]) for r in rows)
    print(f"{'benchmark':{width}}  {'min (us)':>9}  {'median (us)':>11}  {'cpu min':>8}  "
          f"{'cpu median':>10}")
    scale = [1.0] * len(rows)
    for i, (label, _, _) in enumerate(rows):
        if "inside compiled" in label or "kernel" in label:
            scale[i] = 1.0 / n
    table = {}
    for (label, lo, med), (clo, cmed), k in zip(rows, CPU, scale, strict=True):
        print(f"{label:{width}}  {lo * 1e6:9.2f}  {med * 1e6:11.2f}  {clo * k * 1e6:8.2f}  "
              f"{cmed * k * 1e6:10.2f}")
        table[label] = {"min_us": lo * 1e6, "median_us": med * 1e6,
                        "cpu_min_us": clo * k * 1e6, "cpu_median_us": cmed * k * 1e6}
    with open("/proc/loadavg") as fh:
        print(f"load average: {fh.read().split()[0]} on {__import__('os').cpu_count()} cores")
    out = ROOT / "out"
    out.mkdir(exist_ok=True)
    (out / "bench_urdf.json").write_text(json.dumps(table, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
