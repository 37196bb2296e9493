"""How a launch and its nodes stop: signals, Ctrl-C, the wall-time budget, the start-up
wait of a node alone, and the options that bound them."""

from __future__ import annotations

import _thread
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from syncpath.cli import main
from syncpath.launch import launch, prepare
from syncpath.launch.launcher import _terminate_as_interrupt
from syncpath.scenario import bundled
from syncpath.sim import status as st
from syncpath.sim.result import SimulationError


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_sigterm_and_sighup_end_a_launch_as_ctrl_c_does(sig):
    """The DDS launcher's children run in sessions of their own: a SIGTERM (kill, an
    expiring timeout) or a SIGHUP to the launcher must take the Ctrl-C path that stops
    them (they were left running to the horizon as orphans). Inside the context both
    signals raise KeyboardInterrupt; the previous handlers are back after it."""
    before = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP)}
    with pytest.raises(KeyboardInterrupt), _terminate_as_interrupt():
        os.kill(os.getpid(), sig)  # the handler runs as soon as kill returns
    assert {s: signal.getsignal(s) for s in before} == before


# --------------------------------------------------------------------------- stopping a launch


def _scenario(tmp_path: Path, t_final: float, extra: str = "") -> Path:
    """team-tree with its controllers sampled at 1 kHz, cut to ``t_final`` (s), with
    ``extra`` lines added to its [simulation] table."""
    lines = []
    for line in bundled.text("team-tree").splitlines():
        if line.strip().startswith("t_final"):
            line = f"t_final = {t_final!r}"
        lines.append(line)
        if line.strip() == "[simulation]":
            lines += ["control_rate = 1000.0", extra]
    path = tmp_path / "team-tree-long.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_inproc_launch_stops_at_max_wall_time(tmp_path):
    """``simulation.max_wall_time`` bounds an in-process launch as it bounds a run (it was
    ignored): the nodes stop, the result holds the rows up to then and says why, and the
    stop line names the horizon (it named the stop time twice)."""
    path = _scenario(tmp_path, 600.0, "max_wall_time = 2.0")  # from every node's first tick
    p = prepare(str(path))
    t0 = time.monotonic()
    with pytest.raises(SimulationError) as info:
        launch(str(path), prepared=p)
    took = time.monotonic() - t0
    res = info.value.result
    assert res is not None and res.status == st.WALL_TIME
    assert "simulation.max_wall_time" in str(info.value)
    assert "(of 600 s)" in str(info.value)
    assert 0.0 < res.t[-1] < 600.0
    # the budget, plus a tick and a wait slice of each node: far below the 600 s horizon
    assert took < 2.0 + 60.0


def test_inproc_launch_interrupted_keeps_its_rows(tmp_path):
    """Ctrl-C during an in-process launch stops its node threads (they ran on), and the
    launch returns what they recorded, marked interrupted (exit 130 on the command line).
    The interrupt comes 0.5 s after every node has done its first tick."""
    from syncpath.launch.launcher import _launch_inproc
    from syncpath.launch.session import assemble

    path = _scenario(tmp_path, 600.0)
    p = prepare(str(path))
    timers: list[threading.Timer] = []

    def soon() -> None:
        timers.append(threading.Timer(0.5, _thread.interrupt_main))
        timers[0].start()

    try:
        results, stopped = _launch_inproc(p, bytes(32), None, 30.0, "lockstep",
                                          on_started=soon)
    finally:
        for t in timers:
            t.cancel()
    assert timers and stopped == st.INTERRUPTED
    assert {r.status for r in results} == {st.INTERRUPTED}, \
        [(r.role, r.agent, r.status, r.message) for r in results]
    res = assemble(p, results, 1.0, transport="inproc", clock="lockstep", stopped=stopped)
    assert res.status == st.INTERRUPTED and "interrupted" in res.message
    assert "(of 600 s)" in res.message
    assert 0.0 < res.t[-1] < 600.0
    assert not any(th.name.endswith(("-plant", "-controller")) and th.is_alive()
                   for th in threading.enumerate())


def test_interrupted_launch_or_run_exits_130():
    """cli.md: an interrupted run or launch exits 130 (after writing its outputs); a stop
    for any other reason 1."""
    from syncpath.launch.commands import _failed

    class StoppedError(Exception):
        def __init__(self, status):
            super().__init__("the run stopped")
            self.result = SimpleNamespace(status=status)

    said: list[str] = []
    assert _failed(StoppedError(st.INTERRUPTED), said.append) == 130
    assert _failed(StoppedError(st.WALL_TIME), said.append) == 1
    assert _failed(StoppedError(st.NODE_STOPPED), said.append) == 1
    assert said == ["the run stopped (the outputs hold the run up to then)"] * 3


def _cli(args: list[str], **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "syncpath", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def _interrupted_dds_launch(tmp_path, interrupts: int) -> tuple[Path, Path]:
    """A DDS launch of a long scenario, sent ``interrupts`` SIGINTs 50 ms apart once every
    controller has journaled rows; checks what every interrupted launch must do (exit 130,
    one ``error:`` line, no traceback, a failed summary). Returns (--out, the launch's
    TMPDIR)."""
    path = _scenario(tmp_path, 600.0)
    launch(str(path), t_final=0.01)  # kernels compiled into the shared cache first
    work = tmp_path / "tmp"
    work.mkdir()
    out = tmp_path / "out"
    proc = _cli(["launch", str(path), "--transport", "dds", "--out", str(out)],
                env={**os.environ, "TMPDIR": str(work)})
    try:
        deadline = time.monotonic() + 180.0
        while time.monotonic() < deadline and proc.poll() is None:
            journals = list(work.glob("syncpath-launch-*/*.controller.rows"))
            if journals and all(j.stat().st_size > 0 for j in journals):
                break
            time.sleep(0.2)
        assert proc.poll() is None, proc.communicate()[1]
        time.sleep(1.0)
        for k in range(interrupts):
            if k:
                time.sleep(0.05)
            os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)
    assert proc.returncode == 130, err
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and "interrupted" in errors[0], err
    assert "Traceback" not in err
    assert json.loads((out / "summary.json").read_text())["status"] == "failed"
    return out, work


def test_dds_launch_interrupted_writes_its_outputs_and_exits_130(tmp_path):
    """SIGINT to a DDS launch whose nodes have recorded rows: the nodes stop, the outputs
    hold the rows up to then, one ``error:`` line says interrupted, exit 130 (it was 1),
    and the launcher's directory (keys, results) is gone."""
    _, work = _interrupted_dds_launch(tmp_path, 1)
    assert not list(work.glob("syncpath-launch-*"))


def test_dds_launch_interrupted_twice_still_writes_its_outputs(tmp_path):
    """A second SIGINT while the nodes stop (50 ms after the first) ends the launcher's
    grace: it kills the nodes still running, and the outputs hold the rows their journals
    kept (before, the second interrupt left no outputs at all). Exit 130, one ``error:``
    line, the launcher's directory gone."""
    out, work = _interrupted_dds_launch(tmp_path, 2)
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert len(rows) > 2  # the header and rows up to the interrupt
    assert not list(work.glob("syncpath-launch-*"))


def test_lone_plant_waits_start_timeout_for_its_controller(tmp_path):
    """A plant started alone waits ``--start-timeout`` for its peers (it waited at least
    60 s whatever it was given) and then says what did not match, exit 1."""
    from syncpath.runtime.dds_config import free_domain_id, random_tag

    path = _scenario(tmp_path, 1.0)
    launch(str(path), t_final=0.01)
    proc = _cli(["plant", str(path), "--agent", "arm", "--domain-id", str(free_domain_id()),
                 "--dds-tag", random_tag(), "--start-timeout", "1"])
    try:
        _, err = proc.communicate(timeout=50)  # imports, then 1 s; 60 s would time out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)
    assert proc.returncode == 1, err
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and "within 1 s" in errors[0], err


@pytest.mark.parametrize(("args", "key"), [
    (["launch", "team-tree", "--namespace", ""], "--namespace"),
    (["launch", "team-tree", "--start-timeout", "0"], "--start-timeout"),
    (["node", "team-tree", "--agent", "arm", "--start-timeout", "soon"], "--start-timeout"),
])
def test_bad_stop_options_are_one_error_line(args, key, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and key in lines[0], err


def test_node_result_never_replaces_a_file(tmp_path, capsys):
    mine = tmp_path / "mine.npz"
    mine.write_bytes(b"mine")
    assert main(["plant", "team-tree", "--agent", "arm", "--result", str(mine)]) == 2
    err = capsys.readouterr().err
    assert "--result" in err and "exists" in err
    assert mine.read_bytes() == b"mine"


def test_inproc_node_failure_stops_the_others_and_names_itself(tmp_path, monkeypatch):
    """When a node of an in-process launch fails on its own, the others stop at once (they
    waited for it up to --peer-timeout) and the launch names that failure, not the
    launcher's budget that ran out meanwhile (it said "reached simulation.max_wall_time")."""
    from syncpath.launch import plant_node
    from syncpath.sim.integrate import STATUS

    path = _scenario(tmp_path, 600.0, "max_wall_time = 2.0")
    p = prepare(str(path))
    advance = plant_node.PlantNode._advance

    def failing(self, t0, t1):
        advance(self, t0, t1)
        if self.ap.name == "arm" and t0 >= 0.5:
            self.stats[STATUS] = st.NON_FINITE

    monkeypatch.setattr(plant_node.PlantNode, "_advance", failing)
    t0 = time.monotonic()
    with pytest.raises(SimulationError) as info:
        launch(str(path), prepared=p, peer_timeout=30.0)
    assert time.monotonic() - t0 < 25.0  # not the 30 s peer timeout
    res = info.value.result
    assert res.status == st.NON_FINITE, str(info.value)
    assert "arm, plant node" in str(info.value)
    assert abs(res.t[-1] - 0.5) < 0.02


def test_a_peer_gone_after_the_launch_stopped_its_nodes_is_the_launchs_stop():
    """An in-process launch stops its nodes one after the other: a node that finds its
    peer gone once the stop is set was stopped by the launch (a race the interrupted
    launch above lost under load, reporting the second node as a failed peer)."""
    import threading

    from syncpath.launch.inbox import NodeStoppedError, stopped_result

    exc = NodeStoppedError("the plant of v went away at t = 0.5 s")
    stop = threading.Event()
    assert stopped_result(stop, exc) == (st.NODE_STOPPED, str(exc))
    assert stopped_result(None, exc) == (st.NODE_STOPPED, str(exc))
    stop.set()
    assert stopped_result(stop, exc) == (st.INTERRUPTED, "interrupted")
