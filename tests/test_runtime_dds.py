"""Cyclone DDS across OS processes: values, ROS 2 QoS compatibility, peer loss, attacks.

Every test runs its peer (``runtime_dds_peer.py``) as a separate process on a fresh domain
id with a random discovery tag, on loopback only, and ends it by its pid in a ``finally``.
Every loop is bounded in iterations and in time. Peers repeat what they send because the
readers are best effort (as the contract asks); the tests wait for what they need, bounded
by ``DEADLINE``, and assert on values and counts, not on speed, except that a killed peer
must be reported lost within its lease plus a margin (the one timing the contract states).
"""

import math
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from runtime_dds_peer import ROS2_CMD_VEL, TANGENTIAL, topic_for
from runtime_samples import samples
from syncpath.errors import SpecError
from syncpath.runtime.clock import ManualClock
from syncpath.runtime.dds import DdsTransport
from syncpath.runtime.dds_config import (
    cyclone_config,
    discovery_ports,
    free_domain_id,
    random_tag,
)
from syncpath.runtime.ros_types import TangentialState, Twist, time_from_seconds
from syncpath.runtime.security import REJECT_REASONS, ReceiveFilter, sign
from syncpath.runtime.wire import to_cdr

PEER = Path(__file__).with_name("runtime_dds_peer.py")
# Bound on waiting for discovery and data: a peer needs ~1 s to import Python, numpy and
# Cyclone and to be discovered on this 2-core shared machine; 15 s leaves room for load.
DEADLINE = 15.0
LEASE = 0.2  # s, the writers' liveliness lease (the contract's upper bound)
# Margin on top of the lease for reporting a killed writer: Cyclone checks leases on its
# own thread and the listener then needs the GIL; measured 0.19-0.21 s in total (kill to
# event) on an idle machine. 1.3 s more covers a loaded 2-core machine without hiding a
# detection that would rely on the participant's 10 s lease instead.
LOSS_MARGIN = 1.3


@pytest.fixture
def dds():
    """A fresh (domain id, tag): no other test or run on this host shares both."""
    return free_domain_id(), random_tag()


class Peer:
    """A peer process, ended by its pid."""

    def __init__(self, mode: str, domain: int, tag: str, *extra: str) -> None:
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
        self.proc = subprocess.Popen(
            [sys.executable, str(PEER), mode, str(domain), tag, *extra],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            stdin=subprocess.DEVNULL,
            env=env,
        )

    def wait_ready(self) -> None:
        end = time.monotonic() + DEADLINE
        while time.monotonic() < end:
            ready, _, _ = select.select([self.proc.stdout], [], [], 0.1)
            if ready:
                line = self.proc.stdout.readline()
                if line.strip() == b"ready":
                    return
            if self.proc.poll() is not None:
                break
        pytest.fail(f"peer not ready: {self.proc.stderr.read().decode(errors='replace')[-2000:]}")

    def kill(self) -> None:
        if self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGKILL)
        self.proc.wait(timeout=DEADLINE)
        self.proc.stdout.close()
        self.proc.stderr.close()


def collect(readers, until, deadline=DEADLINE, extra=None):
    """take() every reader in turn until ``until(received)`` holds or the deadline passes.

    ``received`` maps each reader's topic to its messages, and ``"reliable"`` to those of
    ``extra`` (a second reader of one of the topics).
    """
    received = {r.topic: [] for r in readers}
    received["reliable"] = []
    end = time.monotonic() + deadline
    for _ in range(100_000):  # bounded in count as well as in time
        if until(received) or time.monotonic() > end:
            break
        readers[0].wait(0.02)
        got = 0
        for r in readers:
            new = r.take()
            received[r.topic] += new
            got += len(new)
        if extra is not None:
            received["reliable"] += extra.take()
        if not got:
            # wait() returns at once while a peer event is pending (the tests read the
            # events afterwards): without this pause the loop spent its 100,000 turns in
            # about a second on a loaded machine, before the 20th message had come
            time.sleep(0.001)
    return received


def test_messages_cross_processes_with_their_values(dds):
    domain, tag = dds
    expected = samples()
    with DdsTransport(domain, tag=tag) as transport:
        readers = {}
        for m in expected:
            t = topic_for(m)
            if t not in readers:
                readers[t] = transport.reader(t, type(m))
        ros2 = transport.reader(ROS2_CMD_VEL, Twist)  # from a default-QoS ROS 2 publisher
        # what a default ROS 2 subscription requests (reliable, keep last 10, volatile,
        # automatic liveliness) is met by our writers too
        odom = "/syncpath/vehicle/odom"
        reliable = transport.reader(odom, readers[odom].msg_type, depth=10, reliable=True)
        peer = Peer("samples", domain, tag)
        try:
            peer.wait_ready()
            want = {t: [m for m in expected if topic_for(m) == t] for t in readers}

            def complete(received):
                return bool(received[ROS2_CMD_VEL] and received["reliable"]) and all(
                    all(m in received[t] for m in ms) for t, ms in want.items()
                )

            received = collect([ros2, *readers.values()], complete, extra=reliable)
        finally:
            peer.kill()
        assert complete(received), {t: len(v) for t, v in received.items()}
        assert all(m in want[odom] for m in received.pop("reliable"))
        for t, got in received.items():  # nothing else arrived, every value intact
            if t == ROS2_CMD_VEL:
                assert all((g.linear.x, g.angular.z) == (0.25, -0.5) for g in got)
            else:
                assert all(g in want[t] for g in got), t
        # the ROS 2 publisher offered reliable + automatic liveliness: our reader matched it
        assert all(r.stats()["incompatible_qos"] == 0 for r in readers.values())
        assert all(r.stats()["malformed"] == 0 for r in readers.values())


def test_killed_writer_is_reported_lost_within_the_lease(dds, record_property):
    domain, tag = dds
    with DdsTransport(domain, tag=tag) as transport:
        reader = transport.reader(TANGENTIAL, TangentialState)
        peer = Peer("stream", domain, tag)
        killed_at = None
        try:
            peer.wait_ready()
            got = collect([reader], lambda rec: len(rec[TANGENTIAL]) >= 20)[TANGENTIAL]
            assert len(got) >= 20 and all(m.sender == "vehicle" for m in got), (
                f"{len(got)} messages in {DEADLINE:g} s, the last seq "
                f"{got[-1].seq if got else None}; the peer's exit status "
                f"{peer.proc.poll()}, {reader.events()}")
            assert [e.kind for e in reader.events()] == ["alive"]
            os.kill(peer.proc.pid, signal.SIGKILL)
            killed_at = transport.clock()
            lost = None
            end = killed_at + LEASE + LOSS_MARGIN + 1.0
            for _ in range(10_000):
                reader.wait(0.01)
                reader.take()  # samples sent before the kill; taken so that wait() blocks
                for e in reader.events():
                    if e.kind == "lost":
                        lost = e
                if lost is not None or transport.clock() > end:
                    break
        finally:
            peer.kill()
        assert lost is not None, "a SIGKILLed writer was not reported lost"
        detection = lost.time - killed_at
        record_property("liveliness_loss_detection_s", round(detection, 4))
        print(f"liveliness loss detected {detection * 1e3:.0f} ms after SIGKILL")
        assert (lost.alive_count, lost.not_alive_count) == (0, 1)
        # the last write was at most 5 ms before the kill, so the lease ends <= LEASE after it
        assert detection <= LEASE + LOSS_MARGIN


def test_foreign_writer_gets_every_message_rejected(dds, tmp_path):
    domain, tag = dds
    key = bytes(range(32, 64))
    attacker_key = bytes(range(64, 96))
    clock = ManualClock(10.0)  # the receiver's (lockstep) time: t = 10 s, k = 10_000 at 1 kHz

    def genuine(k, **fields):
        m = TangentialState(
            stamp=time_from_seconds(k / 1000.0), sender="vehicle", seq=k, eta=0.5, length=2.0
        )
        for name, value in fields.items():
            setattr(m, name, value)
        return sign(key, m)

    accepted_first = genuine(10_000)
    tampered = genuine(10_001)
    tampered.eta = 1.5
    attacks = {
        "bad_tag": [
            TangentialState(stamp=accepted_first.stamp, sender="vehicle", seq=10_001, length=2.0),
            sign(attacker_key, genuine(10_002)),
            tampered,
        ],
        "wrong_sender": [genuine(10_003, sender="arm")],
        "non_finite": [genuine(10_004, eta=math.nan), genuine(10_004, v=math.inf)],
        "replayed": [accepted_first, genuine(9_990)],
        "future": [genuine(10_500)],
        "stale": [genuine(10_006, stamp=time_from_seconds(9.0))],
    }
    path = tmp_path / "attack.hex"
    path.write_text("\n".join(to_cdr(m).hex() for ms in attacks.values() for m in ms))

    f = ReceiveFilter(key, {TANGENTIAL: "vehicle"}, timeout=0.2, clock=clock)
    assert f.accept(TANGENTIAL, accepted_first)  # the genuine message the attacker replays
    with DdsTransport(domain, tag=tag) as transport:
        reader = transport.reader(TANGENTIAL, TangentialState, depth=256)
        peer = Peer("attack", domain, tag, str(path))
        delivered = []
        received = 0
        try:
            peer.wait_ready()
            end = time.monotonic() + DEADLINE
            for _ in range(100_000):
                if all(f.counts[r] > 0 for r in attacks) or time.monotonic() > end:
                    break
                reader.wait(0.02)
                batch = reader.take()
                received += len(batch)
                delivered += f.filter(TANGENTIAL, batch)
        finally:
            peer.kill()
        counts = f.counts
        assert all(counts[r] > 0 for r in attacks), counts
        assert delivered == []  # nothing the attacker sent reached the caller
        assert f.accepted == 1 and f.rejected == received  # every sample counted once
        assert set(counts) == set(REJECT_REASONS) and counts["malformed"] == 0
        assert reader.stats()["malformed"] == 0


def test_writer_close_is_gone_not_lost(dds):
    domain, tag = dds
    with DdsTransport(domain, tag=tag) as a, DdsTransport(domain, tag=tag) as b:
        reader = b.reader(TANGENTIAL, TangentialState)
        writer = a.writer(TANGENTIAL, TangentialState)
        writer.write(TangentialState(sender="vehicle", seq=1, length=1.0))
        kinds = []
        end = time.monotonic() + DEADLINE
        while "alive" not in kinds and time.monotonic() < end:
            reader.wait(0.05)
            kinds += [e.kind for e in reader.events()]
        writer.close()
        while "gone" not in kinds and time.monotonic() < end:
            reader.wait(0.05)
            kinds += [e.kind for e in reader.events()]
        assert kinds == ["alive", "gone"]
        assert reader.take()[0].seq == 1


def test_raw_samples_are_decoded_and_bad_ones_counted(dds):
    """The reader decodes XCDR1 of either byte order with the codec and XCDR2 with cyclonedds,
    and counts a sample that is no valid message as malformed without losing the ones around
    it. (Cyclone's C layer itself refuses to send truncated samples or strings without their
    NUL; invalid UTF-8 is what it lets through.)"""
    from cyclonedds._clayer import ddspy_write
    from cyclonedds.idl._support import Endianness

    from syncpath.runtime.codec import encode

    domain, tag = dds
    msgs = [TangentialState(sender="vehicle", seq=k, eta=0.25 * k, length=1.0) for k in (1, 2, 3)]

    def padded(data):
        return data + bytes(-len(data) % 4)

    raw = [
        encode(msgs[0]),
        encode(msgs[0]).replace(b"vehicle", b"veh\xffcle"),  # not UTF-8
        padded(msgs[1].serialize(endianness=Endianness.Big, use_version_2=False)),
        padded(msgs[2].serialize(use_version_2=True)),  # XCDR2 (header 00 07)
    ]
    assert raw[3][:2] == b"\x00\x07"
    with DdsTransport(domain, tag=tag) as a, DdsTransport(domain, tag=tag) as b:
        reader = b.reader(TANGENTIAL, TangentialState, depth=64, reliable=True)
        writer = a.writer(TANGENTIAL, TangentialState)
        end = time.monotonic() + DEADLINE
        while writer.matched_readers() == 0 and time.monotonic() < end:
            time.sleep(0.01)
        assert writer.matched_readers() == 1
        with pytest.raises(SpecError, match=r"cannot serialize .* field seq: -1 does not fit"):
            writer.write(TangentialState(seq=-1))
        for data in raw:
            assert ddspy_write(writer._w._ref, data) == 0
        got = []
        for _ in range(1000):  # bounded in count and in time
            if (len(got) == 3 and reader.stats()["malformed"] == 1) or time.monotonic() > end:
                break
            reader.wait(0.05)
            got += reader.take()
        assert got == msgs
        assert reader.stats()["malformed"] == 1


def test_configuration():
    xml = cyclone_config(tag="t1")
    assert '<NetworkInterface address="127.0.0.1"/>' in xml
    assert "<AllowMulticast>false</AllowMulticast>" in xml
    assert '<Peer address="127.0.0.1"/>' in xml and "<Tag>t1</Tag>" in xml
    assert "<ParticipantIndex>auto</ParticipantIndex>" in xml
    assert discovery_ports(0, 0) == (7410, 7411) and discovery_ports(1, 2) == (7664, 7665)
    for bad, match in [
        (lambda: cyclone_config(interface="lo"), "expected an IP address"),
        (lambda: cyclone_config(tag="a b"), "discovery tag 'a b'"),
        (lambda: cyclone_config(max_participants=0), "max_participants 0"),
        (lambda: cyclone_config(verbosity="loud"), "verbosity 'loud'"),
        (lambda: DdsTransport(233), "domain id 233"),
        (lambda: DdsTransport(1, lease=0.25), "lease 0.25"),
        (lambda: DdsTransport(1, config="<xml/>"), "expected a Cyclone XML document"),
        # an address that no interface of this host has: Cyclone refuses the configuration
        (lambda: DdsTransport(1, interface="192.0.2.99"), "cannot create DDS domain 1"),
    ]:
        with pytest.raises(SpecError, match=match):
            bad()


def test_config_printer(capsys):
    from syncpath.runtime.dds_config import main

    assert main(["--max-participants", "40"]) == 0
    out = capsys.readouterr().out
    assert "<MaxAutoParticipantIndex>39</MaxAutoParticipantIndex>" in out and "<Tag>" not in out
    assert main(["--interface", "lo"]) == 2
    assert "error: network interface address 'lo'" in capsys.readouterr().err


def test_qos_offered_and_requested(dds):
    domain, tag = dds
    with DdsTransport(domain, tag=tag) as t:
        w = t.writer_qos()
        r = t.reader_qos()
        assert "Reliable" in repr(w) and "ManualByTopic" in repr(w) and "Volatile" in repr(w)
        assert "BestEffort" in repr(r) and "Automatic" in repr(r) and "Volatile" in repr(r)
        with pytest.raises(SpecError, match="carries geometry_msgs/msg/Twist"):
            t.reader("/syncpath/vehicle/cmd_vel", TangentialState)


def test_endpoints_prepare_their_codec_plans(dds, monkeypatch):
    """Making a writer or a reader builds its type's codec plans, so that the first sample
    of a real-time node's first tick does not pay for them."""
    from syncpath.runtime import codec

    for endian in ("<", ">"):
        monkeypatch.setitem(codec._PLANS, endian, {})
    monkeypatch.setattr(codec, "_LE_PLANS", codec._PLANS["<"])
    domain, tag = dds
    with DdsTransport(domain, tag=tag) as a:
        a.writer(TANGENTIAL, TangentialState)
        a.reader(ROS2_CMD_VEL, Twist)
        for endian in ("<", ">"):
            assert {TangentialState, Twist} <= set(codec._PLANS[endian])
