"""Key files, the tag of TangentialState and the receive checks."""

import hashlib
import hmac
import math
import os
import struct

import pytest

from syncpath.errors import SpecError
from syncpath.runtime.clock import ManualClock
from syncpath.runtime.ros_types import TangentialState, Time, time_from_seconds
from syncpath.runtime.security import (
    KEY_MIN_BYTES,
    REJECT_REASONS,
    ReceiveFilter,
    compute_tag,
    fresh_key,
    load_key,
    sign,
    tag_layout,
    verify_tag,
    write_key,
)

KEY = bytes.fromhex("8f" * 7 + "0123456789abcdef" * 3 + "42")  # 32 bytes
OTHER_KEY = bytes(32)
TOPIC = "/syncpath/vehicle/tangential"
RATE = 1000.0  # Hz
TIMEOUT = 0.2  # s


def message(k: int, *, key: bytes = KEY, sender: str = "vehicle", **fields) -> TangentialState:
    """The message of sampling instant k (t = k / RATE), signed with ``key``."""
    m = TangentialState(
        stamp=time_from_seconds(k / RATE),
        sender=sender,
        seq=k,
        eta=0.001 * k,
        eta_dot=0.1,
        v=-0.05,
        length=2.906534,
    )
    for name, value in fields.items():
        setattr(m, name, value)
    return sign(key, m)


def make_filter(clock) -> ReceiveFilter:
    return ReceiveFilter(KEY, {TOPIC: "vehicle"}, timeout=TIMEOUT, clock=clock)


# --- key files --------------------------------------------------------------------------------


def test_load_key_hex_with_whitespace(tmp_path):
    p = tmp_path / "key.hex"
    p.write_text(KEY.hex()[:40] + "\n  " + KEY.hex()[40:].upper() + "\n")
    assert load_key(p) == KEY


def test_write_then_load(tmp_path):
    key = fresh_key()
    assert len(key) == KEY_MIN_BYTES and key != fresh_key()
    p = write_key(tmp_path / "k", key)
    assert load_key(p) == key
    assert (os.stat(p).st_mode & 0o777) == 0o600
    with pytest.raises(SpecError, match="exists already"):
        write_key(p, key)
    with pytest.raises(SpecError, match="at least 32"):
        write_key(tmp_path / "short", b"x" * 31)


@pytest.mark.parametrize(
    ("content", "match"),
    [
        (b"", "is empty"),
        (b" \n\t\n", "is empty"),
        (b"ab" * 31 + b"\n", "holds 31 bytes of key: expected at least 32"),
        (b"abc" + b"0" * 62, "65 hex digits, expected an even number"),
        (b"zz" + b"0" * 64, "found 'z', expected hexadecimal"),
        (bytes(range(256)) * 2, "found byte 0x00"),
        (b"0" * 70_000, "larger than 64 KiB"),
    ],
)
def test_load_key_rejects(tmp_path, content, match):
    p = tmp_path / "bad.key"
    p.write_bytes(content)
    with pytest.raises(SpecError, match=match) as err:
        load_key(p)
    assert str(p) in str(err.value)  # the message names the file


def test_load_key_unreadable(tmp_path):
    missing = tmp_path / "missing.key"
    with pytest.raises(SpecError, match=r"missing\.key.*cannot read"):
        load_key(missing)
    with pytest.raises(SpecError, match="cannot read"):
        load_key(tmp_path)  # a directory


# --- tag --------------------------------------------------------------------------------------


def test_tag_layout_is_the_documented_one():
    m = message(1234, sender="bras_é")
    s = "bras_é".encode()
    expected = (
        b"syncpath.TangentialState.v1"
        + struct.pack("<iII", m.stamp.sec, m.stamp.nanosec, len(s))
        + s
        + struct.pack("<Idddd", m.seq, m.eta, m.eta_dot, m.v, m.length)
    )
    assert tag_layout(m) == expected
    assert len(expected) == 75 + len(s)
    assert m.tag == hmac.new(KEY, expected, hashlib.sha256).digest()[:16]
    assert verify_tag(KEY, m) and not verify_tag(OTHER_KEY, m)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("stamp", Time(1, 2)),
        ("sender", "vehicle "),
        ("seq", 1235),
        ("eta", 1.2340000000000002),
        ("eta_dot", -0.1),
        ("v", 0.0),
        ("length", 2.9),
    ],
)
def test_every_field_is_authenticated(field, value):
    m = message(1234)
    setattr(m, field, value)
    assert not verify_tag(KEY, m)


def test_tag_of_wrong_size_does_not_verify():
    m = message(5)
    m.tag = m.tag[:15]
    assert not verify_tag(KEY, m)
    assert compute_tag(KEY, message(5)) == message(5).tag


# --- receive filter ---------------------------------------------------------------------------


def test_good_stream_is_accepted_with_lockstep_clock():
    clock = ManualClock()
    f = make_filter(clock)
    got = []
    for k in range(1, 501):
        clock.set(k / RATE)  # lockstep: the receiver is at the sender's instant exactly
        got += f.filter(TOPIC, [message(k)])
    assert [m.seq for m in got] == list(range(1, 501))
    assert f.accepted == 500 and f.rejected == 0 and f.last_seq("vehicle") == 500


def test_late_messages_within_timeout_and_gaps_are_accepted():
    clock = ManualClock(10.0)
    f = make_filter(clock)
    # seq may jump (lost messages, a restarted sender); a message 0.2 s old is still fresh
    assert f.accept(TOPIC, message(9_800))
    assert f.accept(TOPIC, message(9_990))
    assert f.accept(TOPIC, message(10_005))  # 5 ms ahead: within the 10 ms tolerance


def test_each_attack_is_rejected_and_counted():
    clock = ManualClock(10.0)  # receiver at t = 10 s; good messages are k = 10_000
    f = make_filter(clock)
    good = message(10_000)
    assert f.accept(TOPIC, good)
    forged = message(10_001)
    forged.eta = 0.5  # changed after signing
    nan = message(10_002, eta=math.nan)
    inf = message(10_002, v=-math.inf)
    attacks = {
        "bad_tag": [
            forged,
            message(10_001, key=OTHER_KEY),  # signed with another key
            TangentialState(stamp=good.stamp, sender="vehicle", seq=10_001, length=1.0),
        ],
        "wrong_sender": [message(10_001, sender="arm")],
        "non_finite": [nan, inf, message(10_002, length=math.inf)],
        "malformed": [message(10_002, length=0.0), message(10_002, length=-1.0)],
        "replayed": [good, message(9_999)],
        "future": [message(10_011)],  # 11 ms ahead of the receiver
        # a new seq, but stamped 201 ms before the receiver's time (delayed in transit)
        "stale": [message(10_003, stamp=time_from_seconds(9.799))],
    }
    for reason, msgs in attacks.items():
        before = f.counts
        assert f.filter(TOPIC, msgs) == [], reason
        after = f.counts
        assert after[reason] - before[reason] == len(msgs), reason
        assert sum(after.values()) - sum(before.values()) == len(msgs), reason
    assert set(f.counts) == set(REJECT_REASONS)
    assert f.rejected == sum(len(v) for v in attacks.values())
    assert f.accepted == 1 and f.last_seq("vehicle") == 10_000
    # none of the rejections changed the state: the next genuine message passes
    assert f.accept(TOPIC, message(10_001))


def test_malformed_nanoseconds():
    clock = ManualClock(1.0)
    f = make_filter(clock)
    m = message(1000)
    m.stamp = Time(0, 1_000_000_000)
    sign(KEY, m)
    assert f.check(TOPIC, m) == "malformed"


def test_wall_clock_default_and_restart_keeps_seq_increasing():
    import time

    f = ReceiveFilter(KEY, {TOPIC: "vehicle"}, timeout=1.0)
    # under a wall clock the stamp is Unix time and seq counts instants from the launch's
    # time origin t0 (a uint32 at 1 kHz lasts 49.7 days, not since 1970)
    t0 = time.time() - 5.0
    k = 5000

    def wall_message(k):
        return message(k, stamp=time_from_seconds(t0 + k / RATE))

    assert f.accept(TOPIC, wall_message(k))
    # the sender restarts; its seq is the index of the instant, so it still increases
    assert f.accept(TOPIC, wall_message(k + 1))
    assert f.check(TOPIC, wall_message(k)) == "replayed"


def test_filter_configuration_errors():
    with pytest.raises(SpecError, match="at least 32"):
        ReceiveFilter(b"short", {TOPIC: "vehicle"}, timeout=0.2)
    with pytest.raises(SpecError, match="receive timeout 0"):
        ReceiveFilter(KEY, {TOPIC: "vehicle"}, timeout=0)
    with pytest.raises(SpecError, match="future tolerance"):
        ReceiveFilter(KEY, {TOPIC: "vehicle"}, timeout=0.2, future_tolerance=-1)
    f = ReceiveFilter(KEY, {TOPIC: "vehicle"}, timeout=0.2)
    with pytest.raises(SpecError, match="no sender expected on topic '/syncpath/arm/tangential'"):
        f.check("/syncpath/arm/tangential", message(1))


def test_a_fifo_as_key_file_is_refused_without_waiting_for_a_writer(tmp_path):
    fifo = tmp_path / "key.fifo"
    os.mkfifo(fifo)
    with pytest.raises(SpecError, match="not a regular file"):
        load_key(fifo)  # opened without blocking: returns at once
