"""Cost of serializing the ROS 2 messages, per message (also run by ``make bench``).

    python benchmarks/bench_runtime.py [--calls 2000] [--repeats 7]

For the first message of each type in ``tests/runtime_samples.py`` (a signed
``TangentialState``, an ``Odometry`` with its frames and covariances, a 4-joint
``JointState``, a 4-torque ``Float64MultiArray``, ...), back to back:

* ``before``: cyclonedds' serializer, :func:`syncpath.runtime.wire.to_cdr` and
  :func:`~syncpath.runtime.wire.from_cdr` (what the DDS transport and the bus used);
* ``after``: the plan-driven codec, :func:`syncpath.runtime.codec.encode` and
  :func:`~syncpath.runtime.codec.decode`.

Both give the same bytes (checked here before timing). Each figure is the minimum (and the
median) over ``--repeats`` batches of the mean per call; the batches of the two paths
alternate, so that both see the same load. Results are printed and written to
``out/bench_runtime.json``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from runtime_samples import samples
from syncpath.runtime.codec import decode, encode
from syncpath.runtime.wire import from_cdr, to_cdr


def _batch(fn, arg, calls: int) -> float:
    t0 = time.perf_counter()
    for _ in range(calls):
        fn(*arg)
    return (time.perf_counter() - t0) / calls


def measure(calls: int, repeats: int) -> dict[str, dict[str, float]]:
    """{"TYPE: encode|decode": {"before_us", "after_us", medians, "speedup"}}."""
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
        pairs = {
            "encode": ((to_cdr, (msg,)), (encode, (msg,))),
            "decode": ((from_cdr, (data, cls)), (decode, (data, cls))),
        }
        for what, ((ref, ref_args), (new, new_args)) in pairs.items():
            ref(*ref_args)  # warm: plans are made on first use
            new(*new_args)
            before, after = [], []
            for _ in range(repeats):  # alternate, so both paths see the same load
                before.append(_batch(ref, ref_args, max(calls // 8, 1)))
                after.append(_batch(new, new_args, calls))
            out[f"{cls.__name__}: {what}"] = {
                "before_us": min(before) * 1e6,
                "after_us": min(after) * 1e6,
                "median_before_us": statistics.median(before) * 1e6,
                "median_after_us": statistics.median(after) * 1e6,
                "speedup": min(before) / min(after),
                "bytes": len(data),
            }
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
        print(f"{k:36s} {v['bytes']:5.0f} {v['before_us']:7.1f}us {v['after_us']:7.2f}us "
              f"{v['speedup']:7.1f}x")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_runtime.json").write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
