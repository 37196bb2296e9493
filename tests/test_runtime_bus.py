"""The in-process bus: delivery, order, copies, liveliness by lease, errors; topic names."""

import threading

import pytest

from runtime_samples import samples
from syncpath.errors import SpecError
from syncpath.runtime.clock import ManualClock
from syncpath.runtime.ros_types import JointState, Odometry, TangentialState, Twist
from syncpath.runtime.topics import (
    TOPIC_KINDS,
    check_namespace,
    dds_topic_name,
    split_topic,
    topic_name,
)
from syncpath.runtime.transport import InprocBus, open_transport

TAN = "/syncpath/vehicle/tangential"


def test_topic_names():
    assert topic_name("vehicle", "tangential") == TAN
    assert dds_topic_name(TAN) == "rt/syncpath/vehicle/tangential"
    assert topic_name("arm", "odom", namespace="/lab/team1/") == "/lab/team1/arm/odom"
    assert topic_name("arm", "odom", namespace="/") == "/arm/odom"
    assert split_topic("/syncpath/arm/joint_states") == ("arm", "joint_states")
    assert split_topic("/syncpath/arm/other") is None
    assert split_topic("/elsewhere/arm/odom") is None
    assert set(TOPIC_KINDS) == {"odom", "cmd_vel", "joint_states", "joint_effort", "tangential"}
    assert check_namespace("/syncpath") == "/syncpath"


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: topic_name("my-robot", "odom"), "agent name 'my-robot'"),
        (lambda: topic_name("2arm", "odom"), "agent name '2arm'"),
        (lambda: topic_name("a__b", "odom"), "agent name 'a__b'"),
        (lambda: topic_name("arm", "pose"), "topic kind 'pose'"),
        (lambda: topic_name("arm", "odom", namespace="syncpath"), "absolute ROS 2 namespace"),
        (lambda: dds_topic_name("syncpath/arm"), "absolute ROS 2 topic"),
        (lambda: dds_topic_name("/syncpath/arm/"), "absolute ROS 2 topic"),
    ],
)
def test_topic_name_errors(call, match):
    with pytest.raises(SpecError, match=match):
        call()


def test_delivery_in_write_order_to_every_reader():
    bus = InprocBus()
    r1 = bus.reader(TAN, TangentialState)
    w = bus.writer(TAN, TangentialState)
    r2 = bus.reader(TAN, TangentialState)
    msgs = [TangentialState(sender="vehicle", seq=k, eta=0.1 * k) for k in range(5)]
    for m in msgs:
        w.write(m)
    assert r1.take() == msgs and r2.take() == msgs
    assert r1.take() == []  # taken once
    other = bus.reader("/syncpath/arm/tangential", TangentialState)
    w.write(msgs[0])
    assert other.take() == []  # topics are separate


def test_every_type_through_cdr_copies():
    bus = InprocBus(copy_messages="cdr")
    for i, m in enumerate(samples()):
        topic = f"/test/t{i}"
        r = bus.reader(topic, type(m))
        bus.writer(topic, type(m)).write(m)
        (got,) = r.take()
        assert got == m and got is not m


def test_copy_modes():
    for mode, same in (("none", True), ("deep", False)):
        bus = InprocBus(copy_messages=mode)
        r = bus.reader("/syncpath/v/cmd_vel", Twist)
        m = Twist()
        bus.writer("/syncpath/v/cmd_vel", Twist).write(m)
        assert (r.take()[0] is m) is same


def test_depth_drops_oldest():
    bus = InprocBus()
    r = bus.reader(TAN, TangentialState, depth=3)
    w = bus.writer(TAN, TangentialState)
    for k in range(5):
        w.write(TangentialState(seq=k))
    assert [m.seq for m in r.take()] == [2, 3, 4]
    assert r.stats() == {"malformed": 0, "incompatible_qos": 0, "samples_lost": 2}


def test_liveliness_by_lease_on_manual_clock():
    clock = ManualClock(0.0)
    bus = InprocBus(clock=clock, lease=0.2)
    r = bus.reader(TAN, TangentialState)
    w = bus.writer(TAN, TangentialState)
    (ev,) = r.events()
    assert (ev.kind, ev.alive_count, ev.not_alive_count, ev.time) == ("alive", 1, 0, 0.0)
    for k in range(1, 100):  # writing every ms keeps it alive
        clock.set(k * 1e-3)
        w.write(TangentialState(seq=k))
    assert r.events() == []
    clock.set(0.099 + 0.2)  # exactly one lease after the last write: still alive
    assert r.events() == []
    clock.set(0.099 + 0.2 + 1e-6)
    (ev,) = r.events()
    assert (ev.kind, ev.writer, ev.alive_count, ev.not_alive_count) == ("lost", w.ident, 0, 1)
    assert r.wait(0.0)  # the event was pending; now it is taken
    w.assert_liveliness()  # resumes without data
    assert [e.kind for e in r.events()] == ["alive"]
    late = bus.reader(TAN, TangentialState)  # a reader made later sees the writer at once
    assert [e.kind for e in late.events()] == ["alive"]
    w.close()
    assert [e.kind for e in r.events()] == ["gone"]
    with pytest.raises(SpecError, match="closed"):
        w.write(TangentialState())


def test_wait_wakes_on_write_from_another_thread():
    bus = InprocBus(lease=None)
    r = bus.reader(TAN, TangentialState)
    r.events()
    assert not r.wait(0.0)
    w = bus.writer(TAN, TangentialState)
    r.events()
    t = threading.Timer(0.05, lambda: w.write(TangentialState(seq=7)))
    t.start()
    try:
        assert r.wait(5.0)  # bounded: returns at the write, 50 ms in
        assert [m.seq for m in r.take()] == [7]
    finally:
        t.cancel()
        t.join()


def test_type_errors():
    bus = InprocBus()
    with pytest.raises(SpecError, match="carries nav_msgs/msg/Odometry, got a writer or reader of"):
        bus.writer("/syncpath/arm/odom", Twist)
    w = bus.writer("/custom/topic", JointState)
    with pytest.raises(SpecError, match="carries JointState on this bus, got Odometry"):
        bus.reader("/custom/topic", Odometry)
    with pytest.raises(SpecError, match="carries JointState, got Odometry"):
        w.write(Odometry())
    with pytest.raises(SpecError, match="unknown message type"):
        bus.reader("/custom/other", dict)
    with pytest.raises(SpecError, match="reader depth 0"):
        bus.reader(TAN, TangentialState, depth=0)
    with pytest.raises(SpecError, match=r"lease 0\.5"):
        InprocBus(lease=0.5)
    with pytest.raises(SpecError, match="transport 'zmq'"):
        open_transport("zmq")
    bus.close()
    with pytest.raises(SpecError, match="closed"):
        bus.writer(TAN, TangentialState)
