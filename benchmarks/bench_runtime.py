"""Cost of serializing the ROS 2 messages, per message (also run by ``make bench``).

    python benchmarks/bench_runtime.py [--calls 2000] [--repeats 7]

For the first message of each type in ``tests/runtime_samples.py`` (a signed
``TangentialState``, an ``Odometry`` with its frames and covariances, a 4-joint
``JointState``, a 4-torque ``Float64MultiArray``, ...), back to back:

* ``before``: cyclonedds' serializer, :func:`syncpath.runtime.wire.to_cdr` and
  :func:`~syncpath.runtime.wire.from_cdr` (what the DDS transport and the bus used);
* ``after``: the plan-driven codec, :func:`syncpath.runtime.codec.encode` and
  :func:`~syncpath.runtime.codec.decode`.

Both give the same bytes (checked here before timing). For the ``JointState`` a third
path, an encoder and a decoder written by hand for that one type (no plan, no loop over
ops), shows how much of the codec's time is the plan's and how much is CPython's per-field
work. Each figure is the minimum (and the median) over ``--repeats`` batches of the mean per
call; the batches of the paths alternate, so that all see the same load. Results are
printed and written to ``out/bench_runtime.json``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import struct

from runtime_samples import samples
from syncpath.runtime import ros_types as rt
from syncpath.runtime.codec import decode, encode
from syncpath.runtime.wire import from_cdr, to_cdr

_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<iI")


def hand_encode_joint_state(m: rt.JointState) -> bytes:
    """The bytes of a JointState, by hand (the reference of what the plan costs)."""
    buf = bytearray(b"\x00\x01\x00\x00")
    buf += _STAMP.pack(m.header.stamp.sec, m.header.stamp.nanosec)
    s = m.header.frame_id.encode()
    buf += _U32.pack(len(s) + 1)
    buf += s
    buf.append(0)
    buf += bytes(-len(buf) & 3)
    buf += _U32.pack(len(m.name))
    for name in m.name:
        s = name.encode()
        buf += bytes(-len(buf) & 3)
        buf += _U32.pack(len(s) + 1)
        buf += s
        buf.append(0)
    for v in (m.position, m.velocity, m.effort):
        buf += bytes(-len(buf) & 3)
        buf += _U32.pack(len(v))
        if v:
            buf += bytes((4 - len(buf)) & 7)
            buf += struct.pack(f"<{len(v)}d", *v)
    buf += bytes(-len(buf) & 3)
    return bytes(buf)


def hand_decode_joint_state(data: bytes) -> rt.JointState:
    """A JointState from its bytes, by hand (little endian; no checks beyond struct's)."""
    sec, nanosec = _STAMP.unpack_from(data, 4)
    (n,) = _U32.unpack_from(data, 12)
    frame = data[16 : 15 + n].decode()
    pos = 16 + n
    pos += -pos & 3
    (count,) = _U32.unpack_from(data, pos)
    pos += 4
    names = []
    for _ in range(count):
        pos += -pos & 3
        (n,) = _U32.unpack_from(data, pos)
        pos += 4
        names.append(data[pos : pos + n - 1].decode())
        pos += n
    seqs = []
    for _ in range(3):
        pos += -pos & 3
        (count,) = _U32.unpack_from(data, pos)
        pos += 4
        if count:
            pos += (4 - pos) & 7
            seqs.append(list(struct.unpack_from(f"<{count}d", data, pos)))
            pos += 8 * count
        else:
            seqs.append([])
    return rt.JointState(rt.Header(rt.Time(sec, nanosec), frame), names, *seqs)


def _batch(fn, arg, calls: int) -> float:
    t0 = time.perf_counter()
    for _ in range(calls):
        fn(*arg)
    return (time.perf_counter() - t0) / calls


def measure(calls: int, repeats: int) -> dict[str, dict[str, float]]:
    """{"TYPE: encode|decode": {"before_us", "after_us", medians, "speedup", "bytes"}}; for
    the JointState also "hand_us" and "median_hand_us"."""
    out: dict[str, dict[str, float]] = {}
    seen = set()
    for msg in samples():
        cls = type(msg)
        if cls in seen:
            continue
        seen.add(cls)
        data = to_cdr(msg)
        if encode(msg) != data or decode(data, cls) != msg:
            raise SystemExit(f"{cls.__name__}: the codec does not give to_cdr's bytes")
        hand = cls is rt.JointState
        if hand and (hand_encode_joint_state(msg) != data or hand_decode_joint_state(data) != msg):
            raise SystemExit("the hand-written JointState codec is wrong")
        paths = {
            "encode": ((to_cdr, (msg,)), (encode, (msg,)), (hand_encode_joint_state, (msg,))),
            "decode": ((from_cdr, (data, cls)), (decode, (data, cls)),
                       (hand_decode_joint_state, (data,))),
        }
        for what, ((ref, ref_args), (new, new_args), (own, own_args)) in paths.items():
            ref(*ref_args)  # warm: plans are made on first use
            new(*new_args)
            before, after, by_hand = [], [], []
            for _ in range(repeats):  # alternate, so all paths see the same load
                before.append(_batch(ref, ref_args, max(calls // 8, 1)))
                after.append(_batch(new, new_args, calls))
                if hand:
                    by_hand.append(_batch(own, own_args, calls))
            fig = {
                "before_us": min(before) * 1e6,
                "after_us": min(after) * 1e6,
                "median_before_us": statistics.median(before) * 1e6,
                "median_after_us": statistics.median(after) * 1e6,
                "speedup": min(before) / min(after),
                "bytes": len(data),
            }
            if hand:
                fig["hand_us"] = min(by_hand) * 1e6
                fig["median_hand_us"] = statistics.median(by_hand) * 1e6
            out[f"{cls.__name__}: {what}"] = fig
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=2000, help="calls per batch of the codec "
                    "(cyclonedds' path: an eighth of it)")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--out", default="out")
    args = ap.parse_args()
    res = measure(args.calls, args.repeats)
    print(f"{'message: operation':36s} {'bytes':>5s} {'before':>9s} {'after':>9s} {'speed-up':>8s}")
    for k, v in res.items():
        hand = f"   (by hand: {v['hand_us']:.2f}us)" if "hand_us" in v else ""
        print(f"{k:36s} {v['bytes']:5.0f} {v['before_us']:7.1f}us {v['after_us']:7.2f}us "
              f"{v['speedup']:7.1f}x{hand}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_runtime.json").write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
