"""The fast codec gives the bytes of cyclonedds and rosbags, and what from_cdr reads back.

References: ``to_cdr`` / ``from_cdr`` (cyclonedds' serializer), rosbags' independent CDR
serializer (from ROS 2's .msg definitions), and cyclonedds' big-endian serializer. Equality
is exact, byte for byte; decoded messages are compared field by field with floats compared
by their bit patterns (so NaN equals NaN and -0.0 differs from 0.0) and the types of the
containers (list, bytes) checked too.
"""

import dataclasses
import math
import random
import struct
import typing

import numpy as np
import pytest
from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types as t
from cyclonedds.idl._support import Endianness
from cyclonedds.idl.annotations import appendable
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from runtime_samples import samples
from syncpath.errors import SpecError
from syncpath.runtime import codec
from syncpath.runtime import ros_types as rt
from syncpath.runtime.codec import decode, encode, prepare
from syncpath.runtime.wire import from_cdr, to_cdr
from test_runtime_wire import to_rosbags

CASES = samples()
TYPES = list(rt.MESSAGE_TYPES.values())
N_RANDOM = 300  # random messages per type


@pytest.fixture(scope="module")
def store():
    ts = get_typestore(Stores.ROS2_HUMBLE)
    name = "syncpath/msg/TangentialState"
    ts.register(get_types_from_msg(rt.definition(rt.TangentialState), name))
    return ts


def rosbags_bytes(store, msg, little_endian=True):
    name = rt.ros_type_name(type(msg))
    return bytes(store.serialize_cdr(to_rosbags(store, msg), name, little_endian=little_endian))


def same(a, b) -> bool:
    """Equal values of equal types; floats equal when their bits are."""
    if type(a) is not type(b):
        return False
    if isinstance(a, float):
        return struct.pack("<d", a) == struct.pack("<d", b)
    if isinstance(a, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, IdlStruct):
        return all(same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    return a == b


# --- the fixed cases: every type and every alignment rule --------------------------------------


def test_cases_cover_every_type():
    assert {type(m) for m in CASES} == set(TYPES)


@pytest.mark.parametrize("msg", CASES, ids=lambda m: type(m).__name__)
def test_bytes_equal_cyclonedds_and_rosbags(store, msg):
    ours = encode(msg)
    theirs = rosbags_bytes(store, msg)  # rosbags does not pad to 4; Cyclone does
    assert ours == to_cdr(msg) == theirs + bytes(-len(theirs) % 4)


@pytest.mark.parametrize("msg", CASES, ids=lambda m: type(m).__name__)
def test_decode_round_trips(store, msg):
    data = encode(msg)
    back = decode(data, type(msg))
    assert back == msg and same(back, from_cdr(data, type(msg)))
    assert back is not msg
    assert decode(rosbags_bytes(store, msg), type(msg)) == msg  # without the padding
    be = rosbags_bytes(store, msg, little_endian=False)
    assert be[:2] == b"\x00\x00"  # CDR_BE
    assert same(decode(be, type(msg)), from_cdr(be, type(msg)))
    assert decode(be, type(msg)) == msg
    assert decode(bytearray(data), type(msg)) == decode(memoryview(data), type(msg)) == msg


@pytest.mark.parametrize("msg", CASES, ids=lambda m: type(m).__name__)
def test_every_truncation_is_refused(store, msg):
    data = encode(msg)
    end = len(rosbags_bytes(store, msg))  # where the last field ends, before the padding
    for k in range(end):
        with pytest.raises(SpecError, match=f"{rt.ros_type_name(type(msg))} sample"):
            decode(data[:k], type(msg))
    for k in range(end, len(data) + 1):  # the padding is optional
        assert decode(data[:k], type(msg)) == msg


# --- random messages ---------------------------------------------------------------------------

INT_LIMITS = {
    "int8": (-(2**7), 2**7 - 1), "uint8": (0, 2**8 - 1), "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1), "int32": (-(2**31), 2**31 - 1), "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1), "uint64": (0, 2**64 - 1),
}
SPECIAL_FLOATS = [0.0, -0.0, math.inf, -math.inf, math.nan, 5e-324, -1.7976931348623157e308,
                  2.2250738585072014e-308, 1e-300, 0.1]
ALPHABET = "abcXYZ019_ /é漢🤖\x00\t"


def random_float(rng: random.Random) -> float:
    r = rng.random()
    if r < 0.3:
        return rng.choice(SPECIAL_FLOATS)
    if r < 0.5:  # any bit pattern (NaN payloads included)
        return struct.unpack("<d", rng.getrandbits(64).to_bytes(8, "little"))[0]
    return rng.gauss(0.0, 10.0 ** rng.randint(-12, 12))


def random_int(rng: random.Random, name: str) -> int:
    lo, hi = INT_LIMITS[name]
    return rng.choice([lo, hi, 0, lo + 1, hi - 1, rng.randint(lo, hi)])


def random_str(rng: random.Random) -> str:
    n = rng.choice([0, 0, 1, 2, 3, 4, 5, 7, 8, 9, 16, 31])
    return "".join(rng.choice(ALPHABET) for _ in range(n))


def random_value(rng: random.Random, hint):
    """A random value of an annotation, drawn without the codec's own plan."""
    if hint is str:
        return random_str(rng)
    if isinstance(hint, type) and issubclass(hint, IdlStruct):
        return random_message(rng, hint)
    meta = typing.get_args(hint)[1]
    if meta == "float64":
        return random_float(rng)
    if isinstance(meta, str):
        return random_int(rng, meta)
    if isinstance(meta, t.array):
        if meta.subtype == t.uint8:
            return bytes(rng.getrandbits(8) for _ in range(meta.length))
        return [random_value(rng, meta.subtype) for _ in range(meta.length)]
    assert isinstance(meta, t.sequence)
    return [random_value(rng, meta.subtype) for _ in range(rng.randint(0, 5))]


def random_message(rng: random.Random, cls):
    hints = typing.get_type_hints(cls, include_extras=True)
    return cls(**{f.name: random_value(rng, hints[f.name]) for f in dataclasses.fields(cls)})


@pytest.mark.parametrize("cls", TYPES, ids=lambda c: c.__name__)
def test_random_messages_equal_cyclonedds(cls):
    rng = random.Random(f"codec {cls.__name__}")  # seeded: the same messages every run
    for _ in range(N_RANDOM):
        msg = random_message(rng, cls)
        data = encode(msg)
        assert data == to_cdr(msg), msg
        back = decode(data, cls)
        assert same(back, from_cdr(data, cls)) and same(back, msg), msg
        be = msg.serialize(endianness=Endianness.Big, use_version_2=False)
        assert same(decode(be, cls), msg), msg


# --- bad bytes ----------------------------------------------------------------------------------


@pytest.mark.parametrize("cls", TYPES, ids=lambda c: c.__name__)
def test_random_bytes_give_spec_error_or_a_message(cls):
    """Random bodies, and valid samples with bytes changed: a SpecError or a message that
    from_cdr reads the same, never another exception (nor a hang: counts are checked
    against the bytes left before anything is read or allocated)."""
    rng = random.Random(f"fuzz {cls.__name__}")
    valid = [encode(m) for m in CASES if type(m) is cls]
    valid += [encode(random_message(rng, cls)) for _ in range(20)]
    decoded = 0
    for i in range(400):
        if i % 2:
            body = bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 120)))
            data = rng.choice([b"\x00\x01\x00\x00", b"\x00\x00\x00\x00"]) + body
        else:
            data = bytearray(rng.choice(valid))
            for _ in range(rng.randint(1, 3)):
                p = rng.randrange(4, len(data))
                data[p] = rng.choice([0, 0xFF, rng.getrandbits(8)])
            data = bytes(data)
        try:
            got = decode(data, cls)
        except SpecError:
            continue
        decoded += 1
        assert type(got) is cls and same(got, from_cdr(data, cls))
    assert decoded > 0  # some changed samples are still valid (a changed float, say)


def le(*fields: bytes) -> bytes:
    return b"\x00\x01\x00\x00" + b"".join(fields)


def u32(n: int) -> bytes:
    return struct.pack("<I", n)


@pytest.mark.parametrize(
    ("data", "cls", "match"),
    [
        (b"", rt.Time, "0 bytes: expected at least a 4-byte header"),
        (b"\x00\x07\x00\x00" + bytes(8), rt.Time, "representation 0x0007: expected XCDR1"),
        (b"\x01\x01\x00\x00" + bytes(8), rt.Time, "representation 0x0101: expected XCDR1"),
        (le(b"\x01\x02"), rt.Time, "field sec, nanosec: the sample ends at byte 6: truncated"),
        # a string's length counts its NUL: 0 is no string
        (le(bytes(8), u32(0)), rt.Header, "field frame_id: string length 0"),
        (le(bytes(8), u32(3), b"abc"), rt.Header, "frame_id: string at byte 16 does not end"),
        (le(bytes(8), u32(9), b"abc\x00"), rt.Header, "frame_id: string of 9 bytes at byte 16"),
        (le(bytes(8), u32(3), b"\xff\xfe\x00"), rt.Header, "frame_id: string is not UTF-8"),
        # counts far beyond the bytes left are refused before any allocation or loop
        (le(bytes(8), u32(1), b"\x00" + bytes(3), u32(0xFFFFFFFF)), rt.JointState,
         "field name: count 4294967295 at byte 20 does not fit in the 0 bytes left"),
        (le(bytes(8), u32(1), b"\x00" + bytes(3), u32(0), u32(0x10000000), bytes(8)),
         rt.JointState, "field position: count 268435456"),
        (le(u32(0xFFFFFFFF)), rt.MultiArrayLayout, "field dim: count 4294967295"),
        (le(u32(1), u32(6), b"abcde\x00", bytes(2), u32(1)), rt.MultiArrayLayout,
         r"field dim\[0\]\.size, stride: the sample ends at byte 24: truncated"),
        (le(bytes(8), u32(1), b"\x00", bytes(3), bytes(40), bytes(15)), rt.TangentialState,
         r"field tag: 16 bytes at byte 60 run past the end \(75 bytes\)"),
    ],
)
def test_malformed_samples_name_the_field(data, cls, match):
    with pytest.raises(SpecError, match=match):
        decode(data, cls)


# --- bad values ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("msg", "match"),
    [
        (rt.TangentialState(tag=b"x" * 17), "field tag: expected 16 elements, got 17"),
        (rt.TangentialState(tag=b"short"), "field tag: expected 16 elements, got 5"),
        (rt.TangentialState(tag="x" * 16), "field tag: 'xxxxxxxxxxxxxxxx' does not fit"),
        (rt.TangentialState(seq=-1), r"field seq: -1 does not fit: expected an integer in \[0, "
         "4294967295]"),
        (rt.Time(sec=2**31), "field sec: 2147483648 does not fit"),
        (rt.Time(sec=1.5), "field sec: 1.5 does not fit: required argument is not an integer"),
        (rt.TangentialState(sender="\ud800"), "field sender: .* surrogates not allowed"),
        (rt.TangentialState(eta="1"), "field eta: '1' does not fit"),
        (rt.Odometry(child_frame_id=3), "field child_frame_id: 3 does not fit"),
        (rt.Header(stamp=None), "field stamp.sec: AttributeError"),
        (rt.PoseWithCovariance(covariance=[0.0] * 35),
         "field covariance: expected 36 elements, got 35"),
        (rt.JointState(name=["q1", b"q2"]), r"field name\[1\]: b'q2' does not fit"),
        (rt.JointState(effort=[0.0, None]), r"field effort\[1\]: None does not fit"),
        (rt.Float64MultiArray(layout=rt.MultiArrayLayout(dim=[rt.MultiArrayDimension(size=-2)])),
         r"field layout\.dim\[0\]\.size: -2 does not fit"),
        (rt.MultiArrayLayout(dim=5), "field dim: 5 does not fit"),
    ],
)
def test_values_that_do_not_fit_are_refused_like_to_cdr(msg, match):
    name = rt.ros_type_name(type(msg))
    with pytest.raises(SpecError, match=f"cannot serialize {name}: {match}"):
        encode(msg)
    with pytest.raises(SpecError, match=f"cannot serialize {name}"):
        to_cdr(msg)


def test_what_encode_accepts_beyond_lists():
    # to_cdr accepts these too, with the same bytes
    ts = rt.TangentialState(sender="a", tag=list(range(16)))
    assert encode(ts) == to_cdr(ts) == encode(rt.TangentialState(sender="a", tag=bytes(range(16))))
    js = rt.JointState(name=("a", "b"), position=(1, 2.5))
    assert encode(js) == to_cdr(js)
    # a numpy array as a sequence: cyclonedds refuses it (its truth value is ambiguous),
    # the codec gives the bytes of the same list
    arr = rt.JointState(position=np.array([0.5, -1.0, 2.0]))
    assert encode(arr) == to_cdr(rt.JointState(position=[0.5, -1.0, 2.0]))


def test_unknown_types_and_unsupported_fields():
    class NotAMessage:
        pass

    with pytest.raises(SpecError, match="unknown message type"):
        encode(NotAMessage())
    with pytest.raises(SpecError, match="unknown message type"):
        decode(encode(rt.Time()), NotAMessage)
    with pytest.raises(SpecError, match="unknown message type"):
        decode(encode(rt.Time()), [])  # unhashable
    from syncpath.runtime import codec_plan

    @appendable
    @dataclasses.dataclass
    class Appendable(IdlStruct, typename="test::Appendable"):
        x: t.int32 = 0

    @dataclasses.dataclass
    class Bounded(IdlStruct, typename="test::Bounded"):
        x: t.sequence[t.int32, 3] = dataclasses.field(default_factory=list)

    # only final structs without bounds are planned (XCDR1 of the others differs)
    with pytest.raises(TypeError, match="Appendable is not final"):
        codec_plan.plan_for(Appendable)
    with pytest.raises(TypeError, match=r"Bounded\.x: type .* is not supported"):
        codec_plan.plan_for(Bounded)


def test_prepare_builds_both_plans_once_and_refuses_unknown_types(monkeypatch):
    """``prepare`` builds a type's plans for both byte orders up front (the transports
    call it when they make an endpoint, so that no first message pays for them); a
    prepared type is not planned again, and the bytes are the same."""
    for endian in ("<", ">"):
        monkeypatch.setitem(codec._PLANS, endian, {})
    monkeypatch.setattr(codec, "_LE_PLANS", codec._PLANS["<"])
    built = []
    real = codec.plan_for
    monkeypatch.setattr(codec, "plan_for", lambda cls, e: built.append((cls, e)) or real(cls, e))
    prepare(rt.Odometry)
    assert sorted(e for _, e in built) == ["<", ">"]
    msg = next(m for m in samples() if type(m) is rt.Odometry)
    data = encode(msg)
    assert decode(data, rt.Odometry) == msg and data == to_cdr(msg)
    prepare(rt.Odometry)
    assert len(built) == 2  # nothing planned again

    class NotAMessage:
        pass

    with pytest.raises(SpecError):
        prepare(NotAMessage)
