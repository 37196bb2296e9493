"""A foreign process attacks a lockstep DDS launch: nothing changes, every message is counted.

The launch (``syncpath launch --transport dds --clock lockstep``, six node processes) runs
the team-tree scenario sampled at 1 kHz. A foreign process (``launch_attacker.py``) without
the launch's key joins its domain with its discovery tag and publishes forged, tampered,
byte-identical replayed, stale, NaN, wrong-sender and future ``TangentialState`` messages
on ``/syncpath/vehicle/tangential`` while the run is under way (it sees a genuine message
newer than its attack afterwards). The receivers (the controllers of arm and vehicle2) must
count every one of them as rejected, and the run must equal an unattacked one: the
reference is ``syncpath.simulate`` of the same file (what ``syncpath run`` computes), which
a lockstep launch reproduces (to ~1e-13 measured).

Every process is started here, loopback only, on a free domain id with a random tag; every
wait is bounded in time; what still runs at the end is ended by its pid.
"""

import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np

import syncpath
from syncpath.runtime.dds_config import free_domain_id, random_tag
from syncpath.runtime.security import fresh_key, write_key
from syncpath.scenario import bundled
from syncpath.scenario.output import write_trajectory

ATTACKER = Path(__file__).with_name("launch_attacker.py")
KINDS = ("forged", "tampered", "replayed", "stale", "non_finite", "wrong_sender", "future")
ROUNDS = 4  # one message of each kind per round
# Simulated horizon (s): 3000 ticks at 1 kHz. Six nodes on two cores run ~150 ticks per
# wall second after ~15 s of start-up, so the attack (a second or so once the attacker has
# seen 20 genuine messages) lands early in a ~20 s run.
T_FINAL = 3.0
RATE = 1000.0
# Bounds on the waits (not timings that are asserted): the launch takes ~35-45 s here.
LAUNCH_TIMEOUT = 300.0
STOP_GRACE = 30.0
# A lockstep launch reproduces run to ~1e-13 (the same arithmetic in other processes); any
# attack message that reached a law would move the figures by far more: a forged eta 1 mm
# off, held for one 1 ms step, changes the synchronization errors by ~1e-6 m.
TOL = 1e-9
# trajectory.csv holds 12 significant digits (%.12g): two values within TOL may still round
# to neighbours, 5e-12 relative each
CSV_RTOL = 1e-11
# Figures of a launch's summary that a single-process run has no counterpart for.
COUNTERS = {"messages_sent", "messages_rejected", "deadline_misses", "peer_losses",
            "rejected_by_reason"}


def scenario_text() -> str:
    """team-tree with its controllers sampled at 1 kHz (a launch needs a control rate) and a
    short horizon."""
    text = bundled.text("team-tree")
    lines = text.splitlines()
    t_final = [i for i, ln in enumerate(lines) if ln.startswith("t_final = ")]
    section = [i for i, ln in enumerate(lines) if ln.strip() == "[simulation]"]
    assert len(t_final) == 1 and len(section) == 1 and section[0] < t_final[0]
    lines[t_final[0]] = f"t_final = {T_FINAL!r}"
    lines.insert(section[0] + 1, f"control_rate = {RATE!r}")
    return "\n".join(lines) + "\n"


def differences(ref, got, path=""):
    """(path, |difference|) of every number of ``ref`` against ``got``; other values must be
    equal. ``wall_time_s`` is skipped; keys only ``got`` has are not looked at here."""
    if isinstance(ref, dict):
        assert isinstance(got, dict), path
        out = []
        for k, v in ref.items():
            if k == "wall_time_s":
                continue
            assert k in got, f"{path}/{k} missing from the launch's summary"
            out += differences(v, got[k], f"{path}/{k}")
        return out
    if isinstance(ref, list):
        assert isinstance(got, list) and len(got) == len(ref), path
        return [d for i, (a, b) in enumerate(zip(ref, got, strict=True))
                for d in differences(a, b, f"{path}[{i}]")]
    if isinstance(ref, int | float) and not isinstance(ref, bool):
        assert isinstance(got, int | float) and not isinstance(got, bool), path
        if math.isnan(ref) or math.isnan(got):
            assert math.isnan(ref) and math.isnan(got), path
            return [(path, 0.0)]
        return [(path, abs(float(got) - float(ref)))]
    assert got == ref, path
    return []


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """The header and the numbers of a trajectory.csv."""
    with open(path, encoding="utf-8") as f:
        header = f.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def _end(proc: subprocess.Popen, first: int) -> None:
    """End a process started here, by its pid: ``first`` (SIGINT lets the launcher end its
    nodes), then SIGKILL after a grace period."""
    if proc.poll() is None:
        os.kill(proc.pid, first)
        try:
            proc.wait(timeout=STOP_GRACE)
        except subprocess.TimeoutExpired:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(timeout=STOP_GRACE)


def test_foreign_attacker_changes_nothing_and_every_message_is_rejected(tmp_path,
                                                                        record_property):
    scn = tmp_path / "team-tree-1khz.toml"
    scn.write_text(scenario_text())
    key = write_key(tmp_path / "launch.key", fresh_key())
    out = tmp_path / "out"
    domain, tag = free_domain_id(), random_tag()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    launch_log = open(tmp_path / "launch.log", "wb")
    attacker_log = open(tmp_path / "attacker.log", "wb")
    launch = subprocess.Popen(
        [sys.executable, "-m", "syncpath", "launch", str(scn), "--transport", "dds",
         "--clock", "lockstep", "--domain-id", str(domain), "--dds-tag", tag,
         "--key-file", str(key), "--out", str(out)],
        stdin=subprocess.DEVNULL, stdout=launch_log, stderr=subprocess.STDOUT, env=env)
    attacker = subprocess.Popen(
        [sys.executable, str(ATTACKER), str(domain), tag, "--rounds", str(ROUNDS)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=attacker_log, env=env)
    try:
        ref_result = syncpath.simulate(scn)  # while they run
        rc = launch.wait(timeout=LAUNCH_TIMEOUT)
        # closing its stdin tells the attacker that the launch is over
        try:
            report_text, _ = attacker.communicate(timeout=STOP_GRACE)
        except subprocess.TimeoutExpired:  # still waiting for the launch: it saw nothing
            report_text = b""
    finally:
        _end(launch, signal.SIGINT)
        _end(attacker, signal.SIGKILL)
        launch_log.close()
        attacker_log.close()
    log = (tmp_path / "launch.log").read_text(errors="replace")
    lines = report_text.decode().strip().splitlines()
    report = json.loads(lines[-1]) if lines else \
        (tmp_path / "attacker.log").read_text(errors="replace")[-3000:]
    assert rc == 0, (log[-3000:], report)
    assert isinstance(report, dict) and "error" not in report, report
    assert attacker.returncode == 0, report
    assert report["matched_readers"] == 2  # arm's and vehicle2's controllers
    n_ticks = round(T_FINAL * RATE)
    # the attack came during the run: the vehicle sent a message after it was acknowledged
    assert report["genuine_seq_after"] is not None
    assert report["genuine_seq_before"] < report["genuine_seq_after"] < n_ticks, report
    sent = report["sent"]
    assert sent == dict.fromkeys(KINDS, ROUNDS)
    total = sum(sent.values())

    summary = json.loads((out / "summary.json").read_text())
    reference = json.loads(json.dumps(ref_result.summary))
    diffs = differences(reference, summary)
    worst = max(diffs, key=lambda d: d[1])
    record_property("attack_messages", total)
    record_property("max_summary_difference", worst[1])
    print(f"attack messages {total}, max |launch - run| {worst[1]:.3g} at {worst[0]}, "
          f"launch {summary['wall_time_s']:.1f} s, attacker {report}")
    assert len(diffs) >= 15 and worst[1] <= TOL, worst  # 21 figures now
    # and every sample of the trajectory (every state, input and synchronization error)
    write_trajectory(ref_result, tmp_path / "reference.csv")
    header, got = read_csv(out / "trajectory.csv")
    ref_header, ref = read_csv(tmp_path / "reference.csv")
    assert header == ref_header and got.shape == ref.shape and got.shape[0] == 301
    assert np.isfinite(ref).all()
    csv_diff = float(np.max(np.abs(got - ref)))
    record_property("max_trajectory_difference", csv_diff)
    print(f"max |launch - run| over trajectory.csv {csv_diff:.3g}")
    np.testing.assert_allclose(got, ref, rtol=CSV_RTOL, atol=TOL)
    # nothing but the launch's own figures was added to the summary
    assert set(summary) - set(reference) == {"launch"}
    for name, entry in summary["agents"].items():
        assert set(entry) - set(reference["agents"][name]) <= COUNTERS, name
    nodes = summary["launch"]["nodes"]
    assert len(nodes) == 6 and all(n["status"] == "ok" and n["ticks"] == n_ticks
                                   for n in nodes.values()), nodes

    agents = summary["agents"]
    for name in ("vehicle", "arm", "vehicle2"):  # one message per sampling instant
        assert agents[name]["messages_sent"] == n_ticks + 1, name
    # nothing was sent on the topics the root reads (its children's): nothing rejected
    assert agents["vehicle"]["messages_rejected"] == 0
    assert agents["vehicle"].get("rejected_by_reason", {}) == {}
    # each receiver got every attack message once and rejected every one: the replays by
    # their seq (the genuine copy came first; had a replay come first, the genuine copy
    # would be the rejected one: the same count, the same bytes for the law), all others
    # by their tag, the first check (the attacker has no key)
    for name in ("arm", "vehicle2"):
        assert agents[name]["messages_rejected"] == total, (name, agents[name])
        assert agents[name]["rejected_by_reason"] == {
            "bad_tag": total - sent["replayed"], "replayed": sent["replayed"]}, name
        record_property(f"{name}_rejected", agents[name]["messages_rejected"])
    # peer_losses is not compared: a node process that the scheduler holds off for more
    # than its writers' 200 ms lease is reported lost (and alive again) by its readers,
    # with or without an attack, on a loaded 2-core machine; it changes no figure above
    for name in agents:
        record_property(f"{name}_peer_losses", agents[name]["peer_losses"])
