"""Faults of a launch: a controller killed and restarted, a plant that brakes, journals.

The claims: ``--fault`` options are checked before anything starts; a controller node's
rows survive a SIGKILL (its journal); a plant whose controller falls silent for a lease
brakes (a base's speed decays with its time constant, an arm holds its configuration with
exactly the commanded joint acceleration) and takes commands again when they come; and in
a DDS launch under the wall clock the peers of a killed controller see it lost within the
lease, the law falls back, and a restarted controller joins the running launch and the
synchronization error returns to its level before the fault.
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from syncpath.cli import main
from syncpath.errors import SpecError
from syncpath.launch import prepare
from syncpath.launch.faults import parse_faults
from syncpath.launch.journal import RowJournal, read_journal
from syncpath.scenario import bundled

AGENTS = ["vehicle", "arm"]


def _sampled(name: str, tmp_path: Path, t_final: float, rate: float,
             output_dt: float | None = None) -> Path:
    lines = []
    for line in bundled.text(name).splitlines():
        s = line.strip()
        if s.startswith("t_final"):
            line = f"t_final = {t_final!r}"
        elif s.startswith("output_dt") and output_dt is not None:
            line = f"output_dt = {output_dt!r}"
        elif s.startswith("rate ="):
            line = f"rate = {rate!r}"
        lines.append(line)
        if s == "[simulation]":
            lines.append(f"control_rate = {rate!r}")
    path = tmp_path / f"{name}-{rate:g}hz.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


# --------------------------------------------------------------------------- options


def test_faults_are_parsed_and_put_in_time_order():
    got = parse_faults(["restart:arm.controller@25", "kill:arm.controller@20",
                        "kill:vehicle.plant@30.5"], AGENTS, 60.0, transport="dds",
                       clock="wall")
    assert [(f.action, f.node, f.t) for f in got] == [
        ("kill", "arm.controller", 20.0), ("restart", "arm.controller", 25.0),
        ("kill", "vehicle.plant", 30.5)]
    assert parse_faults([], AGENTS, 60.0, transport="inproc", clock="lockstep") == []


@pytest.mark.parametrize(("specs", "words"), [
    (["arm.controller@20"], "ACTION:AGENT.ROLE@T"),
    (["kill:arm@20"], "ACTION:AGENT.ROLE@T"),
    (["stop:arm.controller@20"], "unknown action 'stop'"),
    (["kill:arm.driver@20"], "unknown role 'driver'"),
    (["kill:arm.controller@soon"], "'soon' is not a number"),
    (["kill:arm.controller@-1"], "positive"),
    (["kill:arm.controller@nan"], "positive"),
    (["kill:robot.controller@20"], "no agent 'robot'"),
    (["kill:arm.controller@60"], "before the horizon"),
    (["kill:arm.plant@10", "restart:arm.plant@20"], "only a controller is restarted"),
    (["restart:arm.controller@20"], "not killed before"),
    (["kill:arm.controller@20", "restart:arm.controller@20"], "not killed before"),
    (["kill:arm.controller@20", "kill:arm.controller@30"], "already killed"),
])
def test_bad_faults_name_the_option(specs, words):
    with pytest.raises(SpecError, match="--fault") as info:
        parse_faults(specs, AGENTS, 60.0, transport="dds", clock="wall")
    assert words in str(info.value)


@pytest.mark.parametrize(("transport", "clock"), [("inproc", "wall"), ("dds", "lockstep")])
def test_faults_need_processes_and_real_time(transport, clock):
    with pytest.raises(SpecError, match="--transport dds --clock wall"):
        parse_faults(["kill:arm.controller@1"], AGENTS, 60.0, transport=transport,
                     clock=clock)


@pytest.mark.parametrize(("extra", "words"), [
    (["--fault", "kill:arm.controller@1"], "--clock wall"),
    (["--transport", "dds", "--clock", "wall", "--fault", "kill:nobody.plant@1"],
     "no agent 'nobody'"),
    (["--transport", "dds", "--clock", "wall", "--fault", "kill:arm.controller@99"],
     "before the horizon"),
    (["--transport", "dds", "--clock", "wall", "--fault", "bad"], "ACTION:AGENT.ROLE@T"),
])
def test_bad_fault_on_the_command_line_is_one_error_line(extra, words, tmp_path, capsys,
                                                         monkeypatch):
    monkeypatch.chdir(tmp_path)
    scenario = _sampled("default", tmp_path, 2.0, 100.0)
    assert main(["launch", str(scenario), *extra]) == 2
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and "--fault" in lines[0] and words in lines[0], err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------- journal


def test_journal_keeps_the_rows_written_and_drops_a_cut_record(tmp_path):
    width = 3
    path = tmp_path / "a.rows"
    j = RowJournal(path, width)
    for r in range(5, 9):
        j.append(r, np.arange(width) + 10.0 * r, np.array([r, -r]), 0.5 * r, r % 2, 1e-3 * r)
    j.close()
    j.append(9, np.zeros(width), np.zeros(2), 0.0, 0.0, 0.0)  # after close: nothing
    got = read_journal(path, width)
    assert int(got["first_row"][0]) == 5 and got["rows"].shape == (4, width)
    assert np.array_equal(got["rows"][2], np.arange(width) + 70.0)
    assert np.array_equal(got["meas"][:, 0], [5, 6, 7, 8])
    assert np.array_equal(got["v"], [2.5, 3.0, 3.5, 4.0])
    assert np.array_equal(got["fallback"], [1, 0, 1, 0])
    # a process killed in the middle of a write leaves a cut record: it is dropped
    with open(path, "ab") as f:
        f.write(b"\0" * 20)
    assert read_journal(path, width)["rows"].shape == (4, width)
    assert read_journal(tmp_path / "none.rows", width)["rows"].shape == (0, width)


# --------------------------------------------------------------------------- brakes


def test_arm_brake_commands_a_critically_damped_hold():
    """The arm's brake input gives exactly qdd = -2 w qd - w^2 (q - q_hold), checked with the
    model's numpy configuration jet (an independent path from the compiled kernel)."""
    from syncpath.launch.brake import HOLD_FREQUENCY, Brake

    p = prepare("default")
    agent = p.run.agents[p.plan.agents["arm"].index]
    brake = Brake(agent, base=False)
    x = np.array([1.5, 2.2, -2.6, 0.1, 0.3, -0.2, 0.1, 0.05])
    brake.start(x)
    x2 = x + np.array([0.01, -0.02, 0.0, 0.03, 0.0, 0.0, 0.0, 0.0])
    u = brake.input(x2)
    jet = agent.plant.configuration_jet(x2)
    w = HOLD_FREQUENCY
    want = -2 * w * x2[4:] - w * w * (x2[:4] - x[:4])
    assert np.allclose(jet.qddot(u), want, rtol=0, atol=1e-9)


def _brake_experiment(p, silent):
    """The base's plant under the wall clock at 20 Hz, the test answering every state with
    a command but those of the ticks in ``silent``; returns (result, speeds, turns)."""
    from syncpath.launch.plant_node import PlantNode
    from syncpath.launch.schedule import ThreadGate
    from syncpath.runtime.ros_types import Odometry, Twist, Vector3
    from syncpath.runtime.transport import InprocBus

    ap = p.plan.agents["vehicle"]
    bus = InprocBus(lease=None)
    plant = PlantNode(p.run, p.plan, "vehicle", bus, wall=True, gate=ThreadGate(1))
    states = bus.reader(ap.state_topic, Odometry)
    cmd = bus.writer(ap.command_topic, Twist)
    out: dict = {}
    th = threading.Thread(target=lambda: out.update(result=plant.run()), daemon=True)
    th.start()
    speeds, turns = [], []

    def answer() -> None:
        for msg in states.take():
            k = len(speeds)
            speeds.append(msg.twist.twist.linear.x)
            turns.append(msg.twist.twist.angular.z)
            if k not in silent:
                cmd.write(Twist(linear=Vector3(x=0.3), angular=Vector3(z=0.1)))

    deadline = time.monotonic() + 60.0
    while th.is_alive() and time.monotonic() < deadline:
        if states.wait(0.05):
            answer()
    th.join(timeout=30.0)
    answer()
    return out["result"], speeds, turns


def test_plant_brakes_after_a_silent_lease_and_takes_commands_again(tmp_path):
    """Under the wall clock the base's driver holds the last command through up to a lease
    of silence (misses), then brakes: each braking tick multiplies the speed by
    1 - T / BRAKE_TIME exactly (the held deceleration), with no turning; it takes
    commands again when they come and records the loss as [t_lost, t_back].

    The test's answers must reach the plant by their deadlines (49.7 ms after each state);
    a machine loaded by other tests can delay one past it. The plant's record of when each
    command came (``command_at``) shows that: the experiment is then run once more."""
    from syncpath.launch.brake import BRAKE_TIME

    rate = 20.0
    p = prepare(_sampled("circle-regular", tmp_path, 1.0, rate, output_dt=0.05))
    assert p.plan.n_ticks == 20
    silent = range(5, 15)  # no command for ticks 5..14: > a lease (0.2 s = 4 ticks)
    for _attempt in range(3):
        res, speeds, turns = _brake_experiment(p, silent)
        assert res.status == 0 and res.ticks == 20, res.message
        late = [k for k in range(20) if k not in silent and
                not np.isfinite(res.arrays["command_at"][k])]
        if not late:
            break
    assert not late, f"the test's commands for ticks {late} came after their deadlines"
    T = 1.0 / rate
    # ticks 5, 6, 7 hold the last command (misses); at tick 8 the last command (tick 4) is
    # a lease (4 ticks) old: ticks 8 .. 14 brake; tick 15 applies the new command
    (lost, back), = res.counts["controller_losses"]
    assert (lost, back) == (pytest.approx(8 * T), pytest.approx(15 * T))
    assert res.counts["brake_ticks"] == 7
    assert res.counts["deadline_misses"] == 3
    for k in range(8, 15):
        assert speeds[k + 1] == pytest.approx(speeds[k] * (1 - T / BRAKE_TIME), rel=1e-12)
        assert turns[k + 1] == 0.0
    assert speeds[16] == pytest.approx(0.3, rel=1e-12) and turns[16] == 0.1
    assert np.all(np.isfinite(res.arrays["out_x"])) and res.arrays["out_x"].shape == (21, 4)


# --------------------------------------------------------------------------- a DDS launch


@pytest.mark.timeout(400)
def test_killed_controller_is_seen_lost_and_a_restart_resynchronizes(tmp_path, monkeypatch):
    """The default scenario at 100 Hz over DDS under the wall clock: the arm's controller
    is killed with SIGKILL at 3 s and restarted at 4 s. Its plant and the vehicle's
    controller see it lost within the lease (0.2 s; 0.15 s more is allowed for a loaded
    machine); the vehicle's law falls back while the arm is silent; the arm brakes; the
    restarted controller joins (its first row is recorded after 4 s) and the edge error
    returns from centimetres to the sampled loop's level; every row of the trajectory is
    there (the killed node's from its journal, the gap's from the plant's own record)."""
    pytest.importorskip("cyclonedds")
    monkeypatch.chdir(tmp_path)
    # 22 s: a restarted controller process needs 2.3 s to rejoin on a quiet machine (imports,
    # the scenario's build, loading the compiled kernels, discovery) and up to 9 s when the
    # other test worker runs launches of its own; the edge then settles within 2.5 s
    scenario = _sampled("default", tmp_path, 22.0, 100.0)
    out = tmp_path / "out"
    rc = main(["launch", str(scenario), "--transport", "dds", "--clock", "wall",
               "--out", str(out), "--fault", "kill:arm.controller@3",
               "--fault", "restart:arm.controller@4"])
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    kill, restart = summary["launch"]["faults"]
    assert kill["node"] == "arm.controller" and kill["t"] == 3.0
    for node in ("vehicle.controller", "arm.plant"):
        assert 3.0 <= kill["detected"][node] <= 3.0 + 0.2 + 0.15, kill
    assert 4.0 < restart["rejoined_t"] < 16.0, restart
    nodes = summary["launch"]["nodes"]
    assert nodes["arm.controller"]["ticks"] == 0  # killed: no result file, only a journal
    assert nodes["arm.controller.2"]["status"] == "ok"
    vehicle = summary["agents"]["vehicle"]
    for a in summary["agents"].values():  # the per-tick timing, in ms after a tick's start
        for key in ("state_published", "state_latency", "command_sent", "command_latency"):
            p50, p99, top = (a[f"{key}_{q}_ms"] for q in ("p50", "p99", "max"))
            assert 0.0 <= p50 <= p99 <= top, (key, a)
        # commands come by their deadline, 9.7 ms into the 10 ms tick (a plant that is late
        # itself, on a loaded machine, takes what has come when it looks: later than that)
        assert a["command_latency_p50_ms"] < 9.7, a
    gap = restart["rejoined_t"] - 3.0
    assert vehicle["fallback_time"] >= gap - 0.5
    import pandas as pd

    traj = pd.read_csv(out / "trajectory.csv")
    assert len(traj) == 2201 and np.isfinite(traj["arm.q1"]).all()
    t = traj["t"].to_numpy()
    e = np.abs(traj["sync.vehicle-arm.e1"].to_numpy())
    before = e[(t > 2.0) & (t < 3.0)].max()
    during = e[(t > 3.5) & (t < restart["rejoined_t"])].max()
    after = e[t > max(14.0, restart["rejoined_t"] + 4.0)].max()
    assert during > 1e-2  # the vehicle went on while the arm braked
    assert after < max(10 * before, 1e-5), (before, during, after)
    # the arm's driver braked: at rest, its configuration held, until the restart
    rest = (t > 4.5) & (t < restart["rejoined_t"] - 0.05)
    dq = traj[[f"arm.dq{i}" for i in range(1, 5)]].to_numpy()[rest]
    assert np.abs(dq).max() < 1e-2
