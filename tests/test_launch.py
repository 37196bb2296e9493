"""``syncpath launch``: every robot's controller and plant as nodes, under a lockstep clock.

The correctness claim: a lockstep launch computes what ``syncpath run`` computes for the same
scenario with ``simulation.control_rate`` set (the controllers sampled and held), on either
transport. The nodes exchange the plant's state as ROS 2 messages (float64 positions and
speeds, the heading as a quaternion), so the launch's numbers differ from the run's only by
the rounding of the heading's round trip through the quaternion (about 1e-16 rad per tick),
which the closed loop carries along without growth: 1e-13 is measured on the scenarios here;
the tests use the contract's 1e-9.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import syncpath
from syncpath.cli import main
from syncpath.launch import launch, prepare
from syncpath.launch import robot_io as rio
from syncpath.scenario import bundled

#: The contract's tolerance of a lockstep launch against ``syncpath run``.
TOL = 1e-9


def _flat(d: dict, prefix: str = "") -> dict[str, float]:
    out: dict[str, float] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        elif isinstance(v, int | float) and not isinstance(v, bool):
            out[f"{prefix}{k}"] = float(v)
    return out


def _sampled(name: str, tmp_path: Path, t_final: float, rate: float = 1000.0,
             output_dt: float | None = None) -> Path:
    """A bundled scenario with its controllers sampled at ``rate`` (Hz), cut to t_final."""
    text = bundled.text(name)
    lines = []
    for line in text.splitlines():
        if line.strip().startswith("t_final"):
            line = f"t_final = {t_final!r}"
        if line.strip().startswith("output_dt") and output_dt is not None:
            line = f"output_dt = {output_dt!r}"
        lines.append(line)
        if line.strip() == "[simulation]":
            lines.append(f"control_rate = {rate!r}")
    path = tmp_path / f"{name}-sampled.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert tomllib.loads(path.read_text())["simulation"]["control_rate"] == rate
    return path


def _assert_same_figures(launched: dict, ran: dict) -> None:
    a, b = _flat(launched), _flat(ran)
    skip = ("wall_time_s", "messages_", "deadline_misses", "peer_losses", "launch.")
    keys = [k for k in b if not any(s in k for s in skip)]
    assert keys and all(k in a for k in keys), sorted(set(keys) - set(a))
    worst = max(abs(a[k] - b[k]) for k in keys)
    assert worst <= TOL, [(k, a[k], b[k]) for k in keys if abs(a[k] - b[k]) > TOL]
    # the figures that are None in the run (e.g. not settled yet) are None in the launch
    for agent, fig in ran["agents"].items():
        for k, v in fig.items():
            if v is None:
                assert launched["agents"][agent][k] is None, (agent, k)


# --------------------------------------------------------------------------- plan


def test_plan_of_a_leader_tree(tmp_path):
    p = prepare(_sampled("team-tree", tmp_path, 1.0))
    plan = p.plan
    assert plan.order[0] == "vehicle" and set(plan.order) == {"vehicle", "arm", "vehicle2"}
    assert plan.dt == pytest.approx(1e-3) and plan.per_sync == 1 and plan.per_out == 10
    root, arm, v2 = plan.agents["vehicle"], plan.agents["arm"], plan.agents["vehicle2"]
    # the root's input is read by its followers: it sends after its step; they before theirs
    assert not root.early and arm.early and v2.early
    assert root.wait_lag == {"arm": 0, "vehicle2": 0}
    assert arm.wait_lag == {"vehicle": 0} and v2.wait_lag == {"vehicle": 0}
    assert plan.delayed_reads == ()
    # the root regulates its speed with a coupling to its followers (pacer_coupling 1.0 by
    # default): it reads their state; each follower reads its parent
    assert root.reads == ("arm", "vehicle2")
    assert arm.reads == ("vehicle",) and v2.reads == ("vehicle",)
    assert root.state_topic == "/syncpath/vehicle/odom"
    assert root.command_topic == "/syncpath/vehicle/cmd_vel"
    assert arm.state_topic == "/syncpath/arm/joint_states"
    assert arm.command_topic == "/syncpath/arm/joint_effort"
    assert arm.tangential_topic == "/syncpath/arm/tangential"
    assert plan.is_sync_tick(0) and plan.is_sync_tick(plan.n_ticks)
    assert plan.instant(7) == 7


def test_plan_of_a_chain_with_pacer_coupling_names_the_late_read(tmp_path):
    # a -> b -> c: b is a parent and comes after a; a root with pacer coupling reads b's
    # state, which b sends only after its own step (which waits for a): one instant old
    sc = {
        "name": "chain",
        "simulation": {"t_final": 0.1, "output_dt": 0.01, "control_rate": 1000.0},
        "agents": {n: {"model": "unicycle", "initial_state": [0.7, 0.0, 1.5707963, 0.1],
                       "curve": {"type": "ellipse", "a": 0.6, "b": 0.3}}
                   for n in ("a", "b", "c")},
        "sync": {"type": "position", "topology": "leader", "leader": "a", "rate": 1000.0,
                 "pacer_coupling": 0.5,
                 "edges": [{"from": "a", "to": "b", "constraint": "s"},
                           {"from": "b", "to": "c", "constraint": "s"}]},
    }
    p = prepare(sc)
    assert p.plan.agents["a"].wait_lag == {"b": 1}
    assert p.plan.agents["b"].wait_lag == {"a": 0, "c": 0}
    assert p.plan.delayed_reads == (("a", "b"),)
    assert any("pacer_coupling" in n for n in p.notes)


def test_a_launch_needs_a_control_rate():
    with pytest.raises(syncpath.SpecError, match=r"simulation\.control_rate"):
        prepare("circle-regular")
    # without control_rate the laws' rate is used, and the user is told
    p = prepare("team-tree")
    assert p.control_rate == 1000.0 and p.rate_source == "sync.rate"
    assert any("simulation.control_rate is not set" in n for n in p.notes)


# --------------------------------------------------------------------------- messages


def test_odometry_round_trip_unwraps_the_heading():
    dec = rio.OdometryDecoder(heading=0.0)
    # through several turns both ways, less than half a turn between two messages (at 1 kHz
    # a base would turn at 3000 rad/s to break that): the decoded heading follows the
    # integrator's
    for theta in [0.1, 3.0, 3.3, 6.2, 9.0, 12.1, 9.5, 6.5, 3.6, 0.7, -2.2, -5.0, -7.9]:
        x = np.array([1.5, -0.25, theta, 0.12])
        got = dec(rio.odometry(x, 0.3, 1.25))
        # the quaternion's half angle through sin/cos/atan2: a few ulp of the angle
        assert got[2] == pytest.approx(theta, abs=8 * math.ulp(abs(theta) + 1))
        assert got[0] == 1.5 and got[1] == -0.25 and got[3] == 0.12


def test_twist_applies_the_held_acceleration():
    x = np.array([0.0, 0.0, 0.0, 0.1])
    u = np.array([-0.37, 0.8])
    cmd = rio.twist_command(x, u, 1e-3)
    assert cmd.angular.z == 0.8
    back = rio.unicycle_input(cmd, x, 1e-3)
    # (x4 + u1 T - x4) / T loses the bits of u1 T below x4's ulp: |x4| eps / T
    assert back[0] == pytest.approx(u[0], abs=0.1 * 2.3e-16 / 1e-3 * 4)
    assert back[1] == u[1]


def test_bad_robot_messages_are_named():
    js = rio.joint_state(np.zeros(8), np.zeros(4), [f"q{i}" for i in range(4)], 0.0)
    with pytest.raises(syncpath.SpecError, match="expected 3 of each"):
        rio.joint_state_to_x(js, 3)
    js.position[1] = math.nan
    with pytest.raises(syncpath.SpecError, match="non-finite"):
        rio.joint_state_to_x(js, 4)
    with pytest.raises(syncpath.SpecError, match="expected 4"):
        rio.arm_input(rio.arm_command(np.zeros(3)), 4)
    odo = rio.odometry(np.array([0.0, 0.0, 0.0, math.inf]), 0.0, 0.0)
    with pytest.raises(syncpath.SpecError, match="non-finite"):
        rio.OdometryDecoder()(odo)


# --------------------------------------------------------------------------- in-process


@pytest.mark.parametrize("name", ["team-tree", "default"])
def test_inproc_lockstep_equals_run(name, tmp_path):
    path = _sampled(name, tmp_path, 1.0)
    ran = syncpath.simulate(path)
    res = launch(path, transport="inproc")
    _assert_same_figures(res.summary, ran.summary)
    for k, col in ran.signals.items():
        np.testing.assert_allclose(res.signals[k], col, rtol=0, atol=TOL, err_msg=k)
    s = res.summary
    assert s["launch"] == {**s["launch"], "transport": "inproc", "clock": "lockstep",
                           "control_rate": 1000.0}
    members = ran.system.graph.names
    for agent in members:
        a = s["agents"][agent]
        assert a["messages_sent"] == 1001  # one message per sampling instant, 0 .. 1 s
        assert a["messages_rejected"] == 0 and a["peer_losses"] == 0
        assert a["deadline_misses"] == 0


def test_launch_records_every_topic_to_mcap(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    path = _sampled("default", tmp_path, 0.2)
    log = tmp_path / "launch.mcap"
    res = launch(path, transport="inproc", record=log)
    counts: dict[str, int] = {}
    last: dict[str, object] = {}
    with open(log, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, channel, _message, ros_msg in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            last[channel.topic] = ros_msg
    ticks = 200
    assert counts["/syncpath/vehicle/odom"] == ticks + 1
    assert counts["/syncpath/vehicle/cmd_vel"] == ticks
    assert counts["/syncpath/arm/joint_states"] == ticks + 1
    assert counts["/syncpath/arm/joint_effort"] == ticks
    for agent in ("vehicle", "arm"):
        assert counts[f"/syncpath/{agent}/tangential"] == res.summary["agents"][agent][
            "messages_sent"] == ticks + 1
    # the last odometry is the plant's final state, as the trajectory has it
    odo = last["/syncpath/vehicle/odom"]
    assert odo.pose.pose.position.x == res.signals["vehicle.x1"][-1]
    assert odo.twist.twist.linear.x == res.signals["vehicle.x4"][-1]
    assert len(last["/syncpath/arm/joint_states"].position) == 4


# --------------------------------------------------------------------------- DDS processes


def _cli(args: list[str], timeout: float = 240.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "syncpath", *args], capture_output=True,
                          text=True, timeout=timeout)


@pytest.mark.parametrize("name", ["team-tree", "default"])
def test_dds_lockstep_launch_equals_run(name, tmp_path):
    path = _sampled(name, tmp_path, 0.5)
    out = tmp_path / "out"
    log = tmp_path / "launch.mcap"
    proc = _cli(["launch", str(path), "--transport", "dds", "--out", str(out), "--record",
                 str(log)])
    assert proc.returncode == 0, proc.stderr
    assert "error:" not in proc.stderr
    launched = json.loads((out / "summary.json").read_text())
    ran = syncpath.simulate(path)
    _assert_same_figures(launched, ran.summary)
    assert launched["launch"]["transport"] == "dds"
    assert len(launched["launch"]["nodes"]) == 2 * len(ran.summary["agents"])
    for node in launched["launch"]["nodes"].values():
        assert node["status"] == "ok" and node["ticks"] == 500
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert len(rows) == 1 + 51
    # the launcher's recorder, a DDS participant of its own, saw every message: the nodes
    # wait for its readers before they start
    from mcap.reader import make_reader

    counts: dict[str, int] = {}
    with open(log, "rb") as f:
        for _schema, channel, _message in make_reader(f).iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    for agent, a in launched["agents"].items():
        kinds = ("odom", "cmd_vel") if a["model"] == "unicycle" else ("joint_states",
                                                                       "joint_effort")
        assert counts[f"/syncpath/{agent}/{kinds[0]}"] == 501
        assert counts[f"/syncpath/{agent}/{kinds[1]}"] == 500
        assert counts[f"/syncpath/{agent}/tangential"] == a["messages_sent"] == 501


def _node_and_plant(tmp_path: Path, clock: str, rate: float, wait: int):
    """Start ``syncpath plant`` and ``syncpath node`` for the vehicle of circle-regular on a
    fresh domain, let them run until ``wait`` commands went out, kill the plant; return
    what the node said, its result, and the commands a third process saw on the plant's
    topic."""
    import time

    from syncpath.launch.node_result import read_result
    from syncpath.runtime.dds import DdsTransport
    from syncpath.runtime.dds_config import free_domain_id, random_tag
    from syncpath.runtime.ros_types import Twist

    path = _sampled("circle-regular", tmp_path, 30.0, rate=rate, output_dt=0.01)
    # the nodes' kernels compiled (or loaded) once here, into the cache the processes share:
    # with an empty cache a process compiling for a minute would outlast the peer timeout
    launch(str(path), t_final=0.05)
    domain, tag = free_domain_id(), random_tag()
    common = ["--domain-id", str(domain), "--dds-tag", tag, "--agent", "vehicle",
              "--peer-timeout", "10", "--clock", clock]
    result = tmp_path / "node.npz"
    seen: list = []
    with DdsTransport(domain, tag=tag) as tr:
        cmds = tr.reader("/syncpath/vehicle/cmd_vel", Twist, depth=4096, reliable=True)
        plant = subprocess.Popen([sys.executable, "-m", "syncpath", "plant", str(path),
                                  *common], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 text=True)
        node = subprocess.Popen([sys.executable, "-m", "syncpath", "node", str(path), *common,
                                 "--result", str(result)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            # once the pair has run for ``wait`` commands (30 s of simulated time is far
            # more), the plant is killed mid-run: the node sees its writer gone or its
            # state stop
            t_end = time.monotonic() + 120.0
            while len(seen) < wait and time.monotonic() < t_end and node.poll() is None:
                if cmds.wait(0.1):
                    seen.extend(cmds.take())
                    cmds.events()  # pending events would make wait() return at once
            if node.poll() is not None or len(seen) < wait:  # say why, with the node's words
                plant.kill()
                pytest.fail(f"{len(seen)} commands, node exit {node.poll()}: "
                            f"{node.communicate(timeout=60)[1][-2000:]}")
            n_before = len(seen)
            plant.kill()
            plant.wait(timeout=30)
            _, err = node.communicate(timeout=60)
            seen.extend(cmds.take())
        finally:
            for p in (plant, node):
                if p.poll() is None:
                    p.kill()
                    p.wait(timeout=30)
    return node.returncode, err, read_result(result), seen, n_before


def test_node_alone_reports_its_lost_plant(tmp_path):
    """A controller whose plant process is killed stops, says when and why, exits 1 and
    writes its result; the plant started alone with ``syncpath plant`` is ended by pid."""
    rc, err, res, _, _ = _node_and_plant(tmp_path, "lockstep", 1000.0, 300)
    assert rc == 1, err
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and "plant of vehicle" in errors[0], err
    assert res.status != 0 and 0 < res.ticks < 30_000
    # ticks 0 .. ticks - 1 were done, each recorded before its command: every 10th a row
    assert res.arrays["rows"].shape[0] == (res.ticks - 1) // 10 + 1


def test_wall_clock_node_stops_a_lost_plant(tmp_path):
    """Under the wall clock a controller whose plant is silent for a lease (0.2 s) sends it
    one stop command (zero speed and turn rate) before it gives up on it."""
    rc, err, res, seen, n_before = _node_and_plant(tmp_path, "wall", 100.0, 150)
    assert rc == 1, err
    assert "plant of vehicle" in err
    assert res.counts["stops"] == 1
    assert n_before >= 150  # it ran in real time, a command per 10 ms tick
    last = seen[-1]
    assert (last.linear.x, last.angular.z) == (0.0, 0.0)
    # a command per state acted on (a state that came late behind a newer one is skipped,
    # as on a loaded machine), and the stop
    assert len(seen) == res.counts["stops"] + res.ticks - res.counts["states_skipped"]


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(("args", "words"), [
    (["launch", "circle-regular"], "simulation.control_rate"),
    (["launch", "team-tree", "--transport", "zmq"], "--transport"),
    (["launch", "team-tree", "--clock", "sundial"], "--clock"),
    (["launch", "team-tree", "--peer-timeout", "-1"], "--peer-timeout"),
    (["launch", "team-tree", "--t-final", "0"], "--t-final"),
    (["launch", "team-tree", "--domain-id", "999"], "--domain-id"),
    (["launch", "team-tree", "--clock", "wall", "--rt-priority", "100"], "--rt-priority"),
    (["launch", "team-tree", "--clock", "wall", "--rt-priority", "high"], "--rt-priority"),
    (["launch", "team-tree", "--clock", "wall", "--rt-priority", "-3"], "--rt-priority"),
    (["launch", "team-tree", "--rt-priority", "10"], "--rt-priority"),  # lockstep
    (["plant", "team-tree", "--agent", "arm", "--rt-priority", "10"], "--rt-priority"),
    (["launch", "team-tree", "--namespace", "bad name"], "namespace"),
    (["launch", "team-tree", "--key-file", "no-such.key"], "no-such.key"),
    (["launch", "no-such-scenario"], "no-such-scenario"),
    (["node", "team-tree", "--agent", "nobody"], "--agent"),
    (["node", "team-tree", "--agent", "arm"], "--key-file"),
    (["node", "team-tree", "--agent", "arm", "--transport", "inproc"], "--transport"),
    (["plant", "team-tree", "--agent", "arm", "--extra-readers", "x"], "--extra-readers"),
])
def test_bad_launch_input_is_one_error_line(args, words, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and words in lines[0], err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_record_file_that_exists_is_kept(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    log = tmp_path / "old.mcap"
    log.write_bytes(b"mine")
    assert main(["launch", str(_sampled("default", tmp_path, 0.1)), "--record",
                 str(log)]) == 2
    assert "--record" in capsys.readouterr().err
    assert log.read_bytes() == b"mine"


# --------------------------------------------------------------------------- wall clock


def test_wall_clock_plant_holds_the_last_command_through_a_missed_deadline(tmp_path):
    """Under the wall clock a plant applies the newest command that came by its deadline
    (the end of the tick less its integration reserve); a tick without one is a deadline
    miss and the last command is held. The test plays the controller at 10 Hz and answers
    every state but that of tick 3, each answer with a turn rate of its own, so that the
    states show which command each tick applied. (A busy machine may delay an answer past
    its deadline too: the test then checks that miss as well.)"""
    import threading
    import time

    from syncpath.launch.plant_node import PlantNode
    from syncpath.launch.schedule import ThreadGate
    from syncpath.runtime.ros_types import Odometry, Twist, Vector3
    from syncpath.runtime.transport import InprocBus

    p = prepare(_sampled("circle-regular", tmp_path, 1.0, rate=10.0, output_dt=0.1))
    assert p.plan.n_ticks == 10
    ap = p.plan.agents["vehicle"]
    bus = InprocBus(lease=None)
    plant = PlantNode(p.run, p.plan, "vehicle", bus, wall=True, gate=ThreadGate(1))
    states = bus.reader(ap.state_topic, Odometry)
    cmd = bus.writer(ap.command_topic, Twist)
    out: dict = {}
    th = threading.Thread(target=lambda: out.update(result=plant.run()), daemon=True)
    th.start()
    turn_rates, stamps = [], []
    deadline = time.monotonic() + 60.0
    def answer() -> None:
        for msg in states.take():
            k = len(turn_rates)
            turn_rates.append(msg.twist.twist.angular.z)
            stamps.append(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
            if k != 3:
                cmd.write(Twist(linear=Vector3(x=0.1), angular=Vector3(z=0.01 * (k + 1))))

    while th.is_alive() and time.monotonic() < deadline:
        if states.wait(0.05):
            answer()
    th.join(timeout=30.0)
    answer()  # the last state, published just before the plant's thread ended
    res = out["result"]
    assert res.status == 0 and res.ticks == 10, res.message
    assert len(turn_rates) == 11
    # the state of tick k + 1 shows the turn rate applied over tick k: the same as tick k's
    # exactly when tick k missed its command and held the last one
    held = [k for k in range(10) if turn_rates[k + 1] == turn_rates[k]]
    assert 3 in held, turn_rates
    assert res.counts["deadline_misses"] == len(held), turn_rates
    applied = [k for k in range(10) if k not in held]
    for k in applied:  # every other tick applied its own answer
        assert turn_rates[k + 1] == pytest.approx(0.01 * (k + 1)), (k, turn_rates)
    # ticks start every 100 ms of wall time (stamps are the ticks' start times)
    assert np.allclose(np.diff(stamps), 0.1, atol=1e-6)


@pytest.mark.timeout(300)
def test_rt_priority_runs_every_node_process_under_sched_fifo(tmp_path):
    """``rt_priority`` reaches every node process of a DDS launch, which reports the
    priority its loop ran at (or, where the user may not use SCHED_FIFO, 0 and a warning
    naming the node)."""
    pytest.importorskip("cyclonedds")
    import resource


    res = launch(str(_sampled("default", tmp_path, 1.0, 100.0)), transport="dds",
                 clock="wall", rt_priority=10)
    nodes = res.summary["launch"]["nodes"]
    assert set(nodes) == {f"{a}.{r}" for a in ("vehicle", "arm")
                          for r in ("plant", "controller")}
    permitted = os.geteuid() == 0 or resource.getrlimit(resource.RLIMIT_RTPRIO)[0] >= 10
    for name, n in nodes.items():
        assert n["status"] == "ok" and n["rt_priority"] == (10 if permitted else 0), n
        warned = [w for w in res.warnings if w.startswith(f"--rt-priority: {name} ")]
        assert len(warned) == (0 if permitted else 1), res.warnings


def test_rt_priority_refused_runs_normally_and_warns(tmp_path, monkeypatch):
    """A node that may not have its real-time priority runs on with normal scheduling;
    the launch warns once per node, naming it and the reason."""
    from syncpath.launch import schedule

    monkeypatch.setattr(schedule, "enter_realtime",
                        lambda priority, whole_process: f"refused {priority} {whole_process}")
    res = launch(_sampled("default", tmp_path, 0.2, 100.0), transport="inproc", clock="wall",
                 rt_priority=5)
    nodes = res.summary["launch"]["nodes"]
    assert all(n["status"] == "ok" and n["rt_priority"] == 0 for n in nodes.values()), nodes
    warned = sorted(w for w in res.warnings if w.startswith("--rt-priority:"))
    # nodes that are threads of one process switch only their own thread
    assert warned == sorted(f"--rt-priority: {n} ran with normal scheduling: refused 5 False"
                            for n in nodes), warned


def test_wall_clock_without_a_miss_computes_what_lockstep_computes(tmp_path):
    """Under the wall clock, a launch in which no deadline was missed, no state skipped and
    no wait for a neighbour ran out uses the data of the same instants as the lockstep
    launch, so it computes the same numbers: every trajectory column is equal. (The ages of
    the neighbours' messages of the current instant are exactly 0: their Unix-time stamps,
    2.4e-7 s apart near 1.8e9 s, are taken as the ticks' starts; before, the extrapolation
    of a neighbour by such an age moved the inputs by up to 1e-3.) The controllers and the
    laws at 50 Hz, so that a miss is unlikely even on a loaded machine; a run with one is
    not a run this test is about."""
    path = _sampled("default", tmp_path, 1.5, 50.0, output_dt=0.02)
    text = path.read_text()
    assert "rate = 1000.0" in text
    path.write_text(text.replace("rate = 1000.0", "rate = 50.0"))
    wall = launch(path, transport="inproc", clock="wall")
    agents = wall.summary["agents"].values()
    if any(a["deadline_misses"] or a["states_skipped"] or a["neighbour_misses"]
           or a["late_cycles"] for a in agents):
        pytest.skip("the machine missed a 20 ms tick: " + ", ".join(
            f"{n}: {a['deadline_misses']} misses, {a['neighbour_misses']} waits ran out"
            for n, a in wall.summary["agents"].items()))
    ref = launch(path, transport="inproc", clock="lockstep")
    assert len(wall.t) == len(ref.t) == 76
    for k, v in ref.signals.items():
        np.testing.assert_array_equal(np.asarray(wall.signals[k]), np.asarray(v), err_msg=k)
