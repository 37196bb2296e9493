"""A valid run that cannot be completed stops, says when and why, and keeps what it has.

Exit status 1 (not 2: the input was valid), one ``error:`` line naming the time and the
reason, and trajectory.csv / summary.json written up to the stop (CONTRACT.md; the
simulator's safeguards: step budget, wall-clock budget, leaving the tube).
"""

from __future__ import annotations

import csv
import json

import pytest

import syncpath
from syncpath.cli import main
from syncpath.sim.result import SimulationError


def _scenario(**sim):
    return {
        "name": "stops",
        "simulation": {"t_final": 5.0, "output_dt": 0.01, **sim},
        "agents": {"vehicle": {
            "model": "unicycle", "initial_state": [0.7, 0.0, 1.5707963, 0.1],
            "curve": {"type": "ellipse", "a": 0.6, "b": 0.3}}},
    }


def _toml(path, data):
    lines = ['name = "stops"', "[simulation]"]
    for k, v in data["simulation"].items():
        lines.append(f"{k} = {json.dumps(v)}")
    v = data["agents"]["vehicle"]
    lines += ["[agents.vehicle]", 'model = "unicycle"',
              f"initial_state = {json.dumps(v['initial_state'])}",
              'curve = { type = "ellipse", a = 0.6, b = 0.3 }']
    for k in ("transversal_gains",):
        if k in v:
            lines.append(f"{k} = {json.dumps(v[k])}")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_step_budget_stops_the_run_with_its_trajectory(tmp_path, capsys):
    path = _toml(tmp_path / "s.toml", _scenario(max_steps=20))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len([e for e in err if e.startswith("error:")]) == 1
    assert "max_steps" in err[-1] and "t = " in err[-1] and "Traceback" not in "\n".join(err)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "max_steps" in summary["error"]
    rows = list(csv.reader((out / "trajectory.csv").open()))
    # the rows up to the stop, each complete; fewer than the 501 of the whole run
    assert 2 < len(rows) - 1 < 501
    assert all(len(r) == len(rows[0]) for r in rows)
    t_stop = float(rows[-1][0])
    assert summary["t_final"] == pytest.approx(t_stop)


def test_wall_time_budget_stops_the_run():
    with pytest.raises(SimulationError, match="max_wall_time") as info:
        syncpath.simulate(_scenario(max_wall_time=1e-9, t_final=30.0, control_rate=100.0))
    res = info.value.result
    # one chunk (1 s of simulated time of a sampled loop) is computed before the budget is
    # checked
    assert res.t[-1] == pytest.approx(1.0) and not res.ok


def test_leaving_the_tube_stops_the_run():
    data = _scenario(t_final=10.0)
    # heading out of the ellipse at 1 m/s with weak gains: the offset passes the reach
    # b^2/a = 0.15 m within a fraction of a second
    data["agents"]["vehicle"].update(initial_state=[0.65, 0.0, 0.0, 1.0],
                                     transversal_gains=[-0.01, -0.01])
    with pytest.raises(SimulationError, match="left the tube") as info:
        syncpath.simulate(data)
    res = info.value.result
    assert res.signals["vehicle.dist"][-1] >= 0.15 > res.signals["vehicle.dist"][-2]
    assert 0.0 < res.t[-1] < 1.0


def test_wall_time_budget_is_checked_within_a_second_of_stiff_simulated_time():
    # a continuously coupled team whose vehicle has poles near -1e5 (allowed: 10 s need
    # about 3e5 steps, within max_steps) takes about 3e4 steps per simulated second; a chunk
    # also ends after 20,000 steps, at a tick, so the budget is checked long before 1 s
    vehicle = {"model": "unicycle", "initial_state": [0.7, 0.0, 1.5707963, 0.1],
               "transversal_gains": [-1e10, -2e5],
               "curve": {"type": "ellipse", "a": 0.6, "b": 0.3}}
    arm = {"model": "arm4", "initial_joints": [1.5708, 2.2383, -2.6176, 0.0],
           "curve": {"type": "expression",
                     "components": ["0.4*cos(t)", "0.4*sin(t)", "0.2*cos(t)+0.07"]}}
    data = {"name": "stiff", "simulation": {"t_final": 10.0, "output_dt": 0.01,
                                            "max_wall_time": 1e-3},
            "agents": {"vehicle": vehicle, "arm": arm},
            "sync": {"type": "velocity", "agents": ["vehicle", "arm"]}}
    with pytest.raises(SimulationError, match="max_wall_time") as info:
        syncpath.simulate(data)
    res = info.value.result
    steps = res.stats["vehicle"]["steps"] + res.stats["vehicle"]["rejected"]
    assert 20_000 <= steps < 40_000  # one chunk: the steps of the first ticks past 20,000
    assert 0.0 < res.t[-1] < 0.5 and not res.ok


def test_interrupted_run_writes_its_outputs_and_exits_130(tmp_path):
    """Ctrl-C during ``syncpath run``: the outputs up to the interrupt are written, one
    ``error:`` line says interrupted, and the exit status is 130 as cli.md says (it was 1,
    the status of a run stopped by its own failure)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    path = tmp_path / "long.toml"
    _toml(path, _scenario(t_final=1e6, output_dt=1.0))  # hours of simulation
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "syncpath", "run", str(path), "--out",
                             str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        line = proc.stdout.readline()  # "running ...": built, the integration starts
        assert line.startswith("running "), line + proc.communicate(timeout=60)[1]
        time.sleep(3.0)
        os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)
    assert proc.returncode == 130, err
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and errors[0].endswith(
        "interrupted (the outputs hold the run up to then)"), err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and 0 < summary["t_final"] < 1e6
    assert summary["t_horizon"] == 1e6


def test_a_row_whose_distance_is_not_a_number_is_a_non_finite_loop_not_a_tube_exit():
    """Both drivers (compiled and stepped) name the status of the row that stops a run
    through tube_failure: NaN is the law breaking down, not the output leaving."""
    import numpy as np

    from syncpath.sim import status as st
    from syncpath.sim.loops import first_out_of_tube, tube_failure

    rec = np.zeros((3, 4))
    cols = np.array([1, 3], dtype=np.int64)
    tubes = np.array([0.5, 0.5])
    rec[1, 3] = 0.5
    assert first_out_of_tube(rec, 0, 3, cols, tubes) == 1
    assert tube_failure(rec, 1, cols, tubes, ["a", "b"]) == (st.LEFT_TUBE, "b")
    rec[1, 1] = np.nan
    assert tube_failure(rec, 1, cols, tubes, ["a", "b"]) == (st.NON_FINITE, "a")
