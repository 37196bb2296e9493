"""MCAP recording: a log of every message type, read back with mcap_ros2's reader."""

import math
import warnings

import pytest
from mcap.reader import make_reader

from runtime_samples import samples
from syncpath.errors import SpecError
from syncpath.runtime.clock import ManualClock
from syncpath.runtime.mcap_log import McapRecorder
from syncpath.runtime.ros_types import (
    Float64MultiArray,
    JointState,
    Odometry,
    TangentialState,
    Twist,
    full_definition,
    ros_type_name,
)
from syncpath.runtime.transport import InprocBus

with warnings.catch_warnings():  # the module warns that make_reader + DecoderFactory is newer
    warnings.simplefilter("ignore", DeprecationWarning)
    from mcap_ros2.reader import read_ros2_messages

TOPIC_OF = {
    Odometry: "/syncpath/vehicle/odom",
    Twist: "/syncpath/vehicle/cmd_vel",
    JointState: "/syncpath/arm/joint_states",
    Float64MultiArray: "/syncpath/arm/joint_effort",
    TangentialState: "/syncpath/vehicle/tangential",
}


def topic_for(msg):
    return TOPIC_OF.get(type(msg), f"/test/{type(msg).__name__.lower()}")


def same(decoded, msg):
    """A message decoded by mcap_ros2 (attribute objects) has the values of ``msg``."""
    for name in msg.__dataclass_fields__:
        a, b = getattr(decoded, name), getattr(msg, name)
        if hasattr(b, "__dataclass_fields__"):
            same(a, b)
        elif isinstance(b, bytes):
            assert bytes(a) == b, name
        elif isinstance(b, list) and b and hasattr(b[0], "__dataclass_fields__"):
            assert len(a) == len(b), name
            for x, y in zip(a, b, strict=True):
                same(x, y)
        elif isinstance(b, list):
            assert list(a) == b, name
        else:
            assert a == b or (isinstance(b, float) and math.isnan(b) and math.isnan(a)), name


def test_log_of_every_type_reads_back(tmp_path):
    path = tmp_path / "run.mcap"
    msgs = samples()
    clock = ManualClock(0.0)
    with McapRecorder(path, clock=clock) as rec:
        for i, m in enumerate(msgs):
            clock.set(100.0 + i * 0.001)
            rec.write(topic_for(m), m)
        assert not path.exists()  # written under a temporary name until closed
    assert rec.messages == len(msgs)
    assert list(tmp_path.iterdir()) == [path]

    got = list(read_ros2_messages(path))
    assert len(got) == len(msgs)
    for i, (g, m) in enumerate(zip(got, msgs, strict=True)):
        assert g.channel.topic == topic_for(m)
        assert g.channel.message_encoding == "cdr"
        assert g.schema.name == ros_type_name(type(m))
        assert g.schema.encoding == "ros2msg"
        assert g.schema.data.decode() == full_definition(type(m))
        assert g.log_time_ns == round((100.0 + i * 0.001) * 1e9)
        same(g.ros_msg, m)

    with open(path, "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary.statistics.message_count == len(msgs)
        # one schema per type, one channel per topic
        assert len(summary.schemas) == len({type(m) for m in msgs})
        assert len(summary.channels) == len({topic_for(m) for m in msgs})


def test_recording_from_a_transport(tmp_path):
    bus = InprocBus()
    path = tmp_path / "bus.mcap"
    rec = McapRecorder(path, clock=lambda: 5.0)
    rec.subscribe(bus, "/syncpath/arm/joint_states", JointState)
    w = bus.writer("/syncpath/arm/joint_states", JointState)
    for k in range(3):
        w.write(JointState(name=["q1"], position=[0.1 * k]))
    assert rec.poll() == 3
    rec.close()
    rec.close()  # idempotent
    got = [m.ros_msg.position[0] for m in read_ros2_messages(path)]
    assert got == pytest.approx([0.0, 0.1, 0.2])


def test_interrupted_recording_leaves_a_readable_file(tmp_path):
    path = tmp_path / "interrupted.mcap"
    with pytest.raises(KeyboardInterrupt):
        with McapRecorder(path, clock=lambda: 1.0) as rec:
            rec.write("/syncpath/vehicle/cmd_vel", Twist())
            raise KeyboardInterrupt
    assert [m.channel.topic for m in read_ros2_messages(path)] == ["/syncpath/vehicle/cmd_vel"]


def test_recorder_errors(tmp_path):
    existing = tmp_path / "x.mcap"
    existing.write_bytes(b"keep me")
    with pytest.raises(SpecError, match="exists"):
        McapRecorder(existing)
    assert existing.read_bytes() == b"keep me"
    with pytest.raises(SpecError, match="directory does not exist"):
        McapRecorder(tmp_path / "no" / "x.mcap")
    with pytest.raises(SpecError, match="compression 'gzip'"):
        McapRecorder(tmp_path / "y.mcap", compression="gzip")
    rec = McapRecorder(tmp_path / "z.mcap", clock=lambda: 0.0)
    rec.write("/a", Twist())
    with pytest.raises(SpecError, match="carries Twist, got Odometry"):
        rec.write("/a", Odometry())
    with pytest.raises(SpecError, match="unknown message type"):
        rec.write("/b", object())
    rec.close()
    with pytest.raises(SpecError, match="closed"):
        rec.write("/a", Twist())
    with McapRecorder(existing, overwrite=True, clock=lambda: 0.0) as rec2:
        rec2.write("/a", Twist())
    assert len(list(read_ros2_messages(existing))) == 1
