"""Sweeps on Dask: rows equal ``syncpath run``, an external cluster gives the same table, and
a sweep interrupted by SIGINT finishes the rest on the next run with the same table.

Every process is started here, bound to 127.0.0.1, and ended by its process id; every wait
is bounded in time. The sweep (tests/sweep_helpers.py) is 200 random starts in the tube of the
thesis ellipse, 20 s each (the acceptance sweep's 10,000 runs are benchmarks/bench_sweep.py).
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from sweep_helpers import SEED, VARY, ellipse_data, free_port, toml_text
from syncpath.cli import main
from syncpath.sweep.api import sweep
from syncpath.sweep.batch import flatten_summary
from syncpath.sweep.keys import apply

N = 200
VARY_ARGS = [a for v in VARY for a in ("--vary", v)]
#: Bound on any wait of these tests (s): worker processes load numba's caches first, and on a
#: fresh checkout they compile the kernels (minutes on a shared 2-core machine).
WAIT = 900

pytestmark = pytest.mark.timeout(3 * WAIT)


@pytest.fixture(scope="module")
def base_file(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("base") / "ellipse.toml"
    p.write_text(toml_text(ellipse_data()), encoding="utf-8")
    return p


@pytest.fixture(scope="module")
def reference(tmp_path_factory, base_file):
    """The sweep, uninterrupted, on a local cluster of 2 worker processes.

    Made once per test session: under pytest-xdist the workers share it through a folder
    of the session's temporary root, under a file lock.
    """
    import fcntl

    import pandas as pd

    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # the session's folder, shared by the xdist workers
    out = root / "sweep-reference"
    with open(root / "sweep-reference.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (out / "sweep.parquet").exists():
            sweep(base_file, VARY, random=N, seed=SEED, out=out, workers=2)
    return out, pd.read_parquet(out / "sweep.parquet")


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "syncpath", "sweep", *args]


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _end(proc: subprocess.Popen) -> None:
    """End a process started here, by its id: SIGTERM, then SIGKILL after 30 s."""
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGTERM)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(30)


def test_the_table(reference):
    out, df = reference
    assert len(df) == N and list(df["run"]) == list(range(N))
    assert list(df.columns[:7]) == ["run", "agents.vehicle.initial_state.0",
                                    "agents.vehicle.initial_state.2",
                                    "agents.vehicle.initial_state.3", "status", "error",
                                    "warnings"]
    assert {"t_final", "vehicle.dist_final", "vehicle.settling_time",
            "vehicle.chart_switches", "vehicle.wheel_speed_peak"} <= set(df.columns)
    assert set(df["status"]) <= {"ok", "error"}
    ok = df[df["status"] == "ok"]
    # the starts lie in the tube (|offset| <= 0.14 m < reach 0.15 m); a run whose vehicle
    # then overshoots out of it stops there (the normal form holds only inside) and is an
    # error row saying so; the rest run to the end
    bad = df[df["status"] == "error"]
    assert all("left the tube" in e for e in bad["error"])
    assert len(ok) >= 0.8 * N
    # most starts converge to the ellipse (the region of attraction is most of the tube)
    assert (ok["vehicle.dist_final"] < 1e-3).mean() > 0.5
    assert (out / "sweep.parquet").is_file()
    assert sorted(p.name for p in out.glob("heatmap-*.png")) == [
        "heatmap-vehicle.dist_final.png", "heatmap-vehicle.settling_time.png"]


def test_rows_equal_syncpath_run_alone(reference, base_file, tmp_path, capsys):
    """20 runs, each written as a scenario file and run by ``syncpath run``: every summary
    figure is the same float (bit for bit; NaN = no settling time)."""
    from syncpath.scenario.schema import load_scenario
    from syncpath.sweep.keys import plain_tables, scenario_data

    _, df = reference
    data = scenario_data(base_file)
    base = plain_tables(load_scenario(data).model_dump())
    keys = list(df.columns[1:4])
    for i in range(0, N, N // 20):
        row = df.iloc[i]
        scen = apply(data, base, {k: float(row[k]) for k in keys})
        f = tmp_path / f"run{i}.toml"
        f.write_text(toml_text(scen), encoding="utf-8")
        out = tmp_path / f"out{i}"
        rc = main(["run", str(f), "--out", str(out)])
        capsys.readouterr()
        if row["status"] != "ok":
            # a valid run that stopped (it left the tube): exit status 1, outputs written
            assert rc == 1
            assert json.loads((out / "summary.json").read_text())["error"] == row["error"]
            continue
        assert rc == 0
        alone = flatten_summary(json.loads((out / "summary.json").read_text()))
        for k, v in alone.items():
            got = float(row[k])
            assert (math.isnan(v) and math.isnan(got)) or got == v, (i, k, got, v)


def test_external_scheduler_and_two_workers_give_the_same_table(reference, base_file,
                                                                 tmp_path):
    import distributed

    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1",
                               "--port", str(port), "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=_env())]
    try:
        for _ in range(2):
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "dask", "worker", address, "--host", "127.0.0.1",
                 "--nthreads", "1", "--nworkers", "1", "--no-nanny", "--no-dashboard"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=_env(),
                cwd=tmp_path))
        with distributed.Client(address, timeout=120) as c:
            c.wait_for_workers(2, timeout=WAIT)
        out = tmp_path / "external"
        proc = subprocess.run(_cli(str(base_file), *VARY_ARGS,
                                   "--random", str(N), "--seed", str(SEED), "--out", str(out),
                                   "--scheduler", address),
                              capture_output=True, text=True, timeout=WAIT, env=_env())
        assert proc.returncode == 0, proc.stderr
        _, df = reference
        n_ok = int((df["status"] == "ok").sum())
        assert f"wrote {out}/sweep.parquet ({N} runs: {n_ok} ok, {N - n_ok} errors)" in proc.stdout
    finally:
        for p in reversed(procs):
            _end(p)
    ref_out, _ = reference
    assert pq.read_table(out / "sweep.parquet").equals(pq.read_table(ref_out / "sweep.parquet"))


def test_sigint_half_way_then_the_rest_gives_the_same_table(reference, base_file, tmp_path):
    out = tmp_path / "interrupted"
    argv = _cli(str(base_file), *VARY_ARGS, "--random", str(N),
                "--seed", str(SEED), "--out", str(out), "--workers", "2")
    parts = out / ".sweep" / "parts"
    n_chunks = math.ceil(N / 4)  # chunk_size_for(200) = 4
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=_env())
    try:
        deadline = time.monotonic() + WAIT
        while time.monotonic() < deadline and proc.poll() is None:
            if parts.is_dir() and len(list(parts.glob("*.json"))) >= 5:
                break
            time.sleep(0.05)
        assert proc.poll() is None, "the sweep ended before it could be interrupted"
        os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        _end(proc)
    assert proc.returncode == 130
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and errors[0].startswith("error: interrupted after ")
    assert "run the same command again to finish the rest" in errors[0]
    done = {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in parts.glob("*.json")}
    assert 5 <= len(done) < n_chunks
    assert not (out / "sweep.parquet").exists()
    # the rest only: the finished parts are kept as they are and counted as done
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=WAIT, env=_env())
    assert proc.returncode == 0, proc.stderr
    n_done = sum(len(json.loads(b)) for _, b in done.values())
    assert f"sweep: {n_done} of {N} runs already done, resuming" in proc.stderr
    for name, (mtime, data) in done.items():
        assert (parts / name).stat().st_mtime_ns == mtime and (parts / name).read_bytes() == data
    ref_out, _ = reference
    assert pq.read_table(out / "sweep.parquet").equals(pq.read_table(ref_out / "sweep.parquet"))
    # and once more: everything is done, nothing runs, the same table
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=WAIT, env=_env())
    assert proc.returncode == 0 and f"sweep: {N} of {N} runs already done" in proc.stderr
    assert pq.read_table(out / "sweep.parquet").equals(pq.read_table(ref_out / "sweep.parquet"))


def _worker_settings(_: int) -> tuple[object, bool, object]:
    import dask
    import distributed

    worker = distributed.get_worker()
    return (dask.config.get("distributed.worker.profile.enabled"),
            "profile" in worker.periodic_callbacks, os.environ.get("MALLOC_TRIM_THRESHOLD_"))


def test_local_workers_run_without_the_profiler_and_the_trim_threshold():
    """The two Dask defaults that cost a sweep about a fifth of its time are off in the
    local cluster's workers, and the parent's environment is left alone."""
    from syncpath.sweep.runner import client

    before = os.environ.get("MALLOC_TRIM_THRESHOLD_")
    with client(workers=1) as c:
        settings = c.gather(c.map(_worker_settings, range(2), pure=False), errors="raise")
    assert settings == [(False, False, None)] * 2
    assert os.environ.get("MALLOC_TRIM_THRESHOLD_") == before
