"""Wire format: our CDR bytes equal those of an independent serializer (rosbags).

rosbags implements ROS 2's CDR serialization in pure Python from the .msg definitions of its
own ROS 2 type store; TangentialState is registered there from the .msg file we ship. Equal
bytes for messages that exercise every alignment and padding rule show that the IDL types,
field order and XCDR1 layout are those of ROS 2.
"""

import dataclasses

import numpy as np
import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from runtime_samples import samples
from syncpath.errors import SpecError
from syncpath.runtime import ros_types as rt
from syncpath.runtime.wire import CDR_LE_HEADER, from_cdr, to_cdr


@pytest.fixture(scope="module")
def store():
    ts = get_typestore(Stores.ROS2_HUMBLE)
    name = "syncpath/msg/TangentialState"
    ts.register(get_types_from_msg(rt.definition(rt.TangentialState), name))
    return ts


def to_rosbags(store, msg):
    """The same message as a rosbags object, field by field (numpy arrays for numbers)."""
    name = rt.ros_type_name(type(msg))
    cls = store.types[name]
    values = {}
    for f in dataclasses.fields(msg):
        v = getattr(msg, f.name)
        if isinstance(v, rt.IdlStruct):
            v = to_rosbags(store, v)
        elif isinstance(v, bytes):
            v = np.frombuffer(v, dtype=np.uint8)
        elif isinstance(v, list) and v and isinstance(v[0], rt.IdlStruct):
            v = [to_rosbags(store, x) for x in v]
        elif isinstance(v, list) and (not v or isinstance(v[0], float)):
            kind = store.fielddefs[name][1]
            is_str = dict(kind)[f.name][1][0][1][0] == "string"
            v = list(v) if is_str else np.array(v, dtype=np.float64)
        values[f.name] = v
    return cls(**values)


def from_rosbags(msg_type, obj):
    """A rosbags object back into our class."""
    values = {}
    hints = {f.name: f for f in dataclasses.fields(msg_type)}
    for name in hints:
        v = getattr(obj, name)
        sub = (
            getattr(rt, type(v).__name__.split("__")[-1], None)
            if hasattr(v, "__dataclass_fields__")
            else None
        )
        if sub is not None and isinstance(sub, type) and issubclass(sub, rt.IdlStruct):
            v = from_rosbags(sub, v)
        elif isinstance(v, np.ndarray):
            v = v.tobytes() if v.dtype == np.uint8 else [float(x) for x in v]
        elif isinstance(v, list) and v and hasattr(v[0], "__dataclass_fields__"):
            cls = getattr(rt, type(v[0]).__name__.split("__")[-1])
            v = [from_rosbags(cls, x) for x in v]
        values[name] = v
    return msg_type(**values)


CASES = samples()


def test_cases_cover_every_type():
    assert {type(m) for m in CASES} == set(rt.MESSAGE_TYPES.values())


@pytest.mark.parametrize("msg", CASES, ids=lambda m: type(m).__name__)
def test_bytes_equal_rosbags(store, msg):
    ours = to_cdr(msg)
    name = rt.ros_type_name(type(msg))
    theirs = bytes(store.serialize_cdr(to_rosbags(store, msg), name, little_endian=True))
    assert ours[:4] == CDR_LE_HEADER
    # Cyclone pads every sample to a multiple of 4 bytes with zeros; rosbags does not pad.
    # Only a bare Header (a string last) needs it; every type sent on a topic ends aligned.
    pad = -len(theirs) % 4
    assert ours == theirs + bytes(pad)
    if name in (
        "nav_msgs/msg/Odometry",
        "sensor_msgs/msg/JointState",
        "std_msgs/msg/Float64MultiArray",
        "geometry_msgs/msg/Twist",
        "syncpath/msg/TangentialState",
    ):
        assert pad == 0


@pytest.mark.parametrize("msg", CASES, ids=lambda m: type(m).__name__)
def test_round_trips(store, msg):
    data = to_cdr(msg)
    assert from_cdr(data, type(msg)) == msg
    name = rt.ros_type_name(type(msg))
    # rosbags reads our bytes back into the same values
    assert from_rosbags(type(msg), store.deserialize_cdr(data, name)) == msg
    # and we read rosbags' bytes, without our padding, into the same values
    theirs = bytes(store.serialize_cdr(to_rosbags(store, msg), name, little_endian=True))
    assert from_cdr(theirs, type(msg)) == msg


@pytest.mark.parametrize("msg", CASES[:12], ids=lambda m: type(m).__name__)
def test_big_endian_is_read(store, msg):
    name = rt.ros_type_name(type(msg))
    be = bytes(store.serialize_cdr(to_rosbags(store, msg), name, little_endian=False))
    assert be[:2] == b"\x00\x00"  # CDR_BE
    assert from_cdr(be, type(msg)) == msg


def test_definitions_match_ros2(store):
    """Our .msg texts give the fields of rosbags' ROS 2 store, and the classes the same names."""
    for name, cls in rt.MESSAGE_TYPES.items():
        mine = get_types_from_msg(rt.definition(cls), name)[name]
        assert mine == store.fielddefs[name], name
        assert [f.name for f in dataclasses.fields(cls)] == [f[0] for f in mine[1]], name
        assert cls.__idl_typename__ == rt.dds_type_name(name)
        cls.__idl__.populate()
        assert cls.__idl__.keyless, name


def test_full_definition_is_what_ros2_bag_stores(store):
    """Same blocks as rosbags' generator (which follows rosbag2), names with /msg/."""
    for name, cls in rt.MESSAGE_TYPES.items():
        text = rt.full_definition(cls)
        blocks = text.split("=" * 80 + "\n")
        theirs = store.generate_msgdef(name, ros_version=2)[0].split("=" * 80 + "\n")
        assert len(blocks) == len(theirs), name
        mine_names = [b.splitlines()[0] for b in blocks[1:]]
        their_names = [b.splitlines()[0] for b in theirs[1:]]
        # rosbags writes "MSG: pkg/Name", rosbag2 (Iron and later) "MSG: pkg/msg/Name"
        assert mine_names == [n.replace("/", "/msg/", 1) for n in their_names]


def test_unknown_type_and_bad_values():
    class NotAMessage:
        pass

    with pytest.raises(SpecError, match="unknown message type"):
        to_cdr(NotAMessage())
    with pytest.raises(SpecError, match="unknown message type 'std_msgs/msg/String'"):
        rt.message_type("std_msgs/msg/String")
    with pytest.raises(SpecError, match="cannot serialize syncpath/msg/TangentialState"):
        to_cdr(rt.TangentialState(tag=b"short"))
    with pytest.raises(SpecError, match="expected XCDR1"):
        from_cdr(b"\x00\x07\x00\x00" + bytes(8), rt.Time)
    with pytest.raises(SpecError, match="invalid builtin_interfaces/msg/Time"):
        from_cdr(CDR_LE_HEADER + b"\x01\x02", rt.Time)
    with pytest.raises(SpecError, match="expected 'package/msg/Name'"):
        rt.dds_type_name("Odometry")


def test_time_conversions():
    assert rt.time_from_ns(-1_700_000_000) == rt.Time(sec=-2, nanosec=300_000_000)
    assert rt.time_to_ns(rt.time_from_seconds(0.001 * 12345)) == 12_345_000_000
    assert rt.time_to_seconds(rt.Time(3, 250_000_000)) == 3.25
    with pytest.raises(SpecError, match="expected a finite number"):
        rt.time_from_seconds(float("nan"))
    with pytest.raises(SpecError, match="int32"):
        rt.time_from_ns(2**31 * 10**9)
