"""A foreign DDS participant that attacks a running launch, for ``test_launch_attack.py``.

Run as ``python launch_attacker.py DOMAIN TAG [--per-kind N]``. It does not have the
launch's key. It joins the launch's domain with its discovery tag (loopback only: the
default configuration of :class:`DdsTransport`), subscribes to the root's tangential topic
to capture genuine messages, waits until its writer on that topic has matched the launch's
two readers (the controllers of ``arm`` and ``vehicle2``) and it has captured some messages,
then publishes on the topic ``N`` messages of each kind:

* ``forged``: plausible fields, sender ``vehicle``, the current stamp and seq, a random tag;
* ``tampered``: a captured message with ``eta`` changed and its genuine tag kept;
* ``replayed``: captured genuine messages, byte-identical (the only valid tags it has);
* ``stale``: an old stamp and seq (the run's start);
* ``non_finite``: ``eta``, ``v`` or ``eta_dot`` NaN or infinite;
* ``wrong_sender``: another agent's name as sender;
* ``future``: a stamp past the horizon (a lockstep node holds it to its end).

Each message is written once and acknowledged by every reliable reader before the next
(the writer keeps 8 samples; pacing also keeps the readers' queues short). It then waits
for one more genuine message (to show the launch ran on after the attack) and prints one
JSON line on stdout: what it sent and saw. It stays in the domain, asserting its writer's
liveliness, until its stdin is closed (the test closes it when the launch has ended), so
that its leaving is not a peer event of the run. Every wait is bounded in count and time;
it exits by itself after ``MAX_SECONDS``.
"""

import json
import math
import secrets
import select
import sys
import time

MAX_SECONDS = 240.0  # the attacker never outlives a test that forgot it
TOPIC = "/syncpath/vehicle/tangential"
LAUNCH_READERS = 2  # the controllers of arm and vehicle2 read the vehicle's messages
CAPTURE = 20  # genuine messages to see before the attack
MATCH_TIMEOUT = 150.0  # s: the launch's nodes need ~10-20 s to start on a loaded machine
ACK_TIMEOUT = 10.0  # s per message
PACE = 0.01  # s between two attack messages
KINDS = ("forged", "tampered", "replayed", "stale", "non_finite", "wrong_sender", "future")


def _copy(msg, **fields):
    from syncpath.runtime.ros_types import TangentialState, Time

    out = TangentialState(
        stamp=Time(sec=msg.stamp.sec, nanosec=msg.stamp.nanosec), sender=msg.sender,
        seq=msg.seq, eta=msg.eta, eta_dot=msg.eta_dot, v=msg.v, length=msg.length,
        tag=bytes(msg.tag))
    for name, value in fields.items():
        setattr(out, name, value)
    return out


def attack_messages(captured, per_kind: int) -> dict:
    """``per_kind`` messages of each kind of :data:`KINDS`, made from the captured ones."""
    from syncpath.runtime.ros_types import time_from_seconds, time_to_seconds

    last = captured[-1]
    now = time_to_seconds(last.stamp)
    bad = (math.nan, math.inf, -math.inf)
    out: dict[str, list] = {k: [] for k in KINDS}
    for i in range(per_kind):
        rnd = secrets.token_bytes(16)
        out["forged"].append(_copy(last, seq=last.seq + 1 + i, eta=last.eta + 1e-3 * (i + 1),
                                   stamp=time_from_seconds(now + 1e-3 * (i + 1)), tag=rnd))
        out["tampered"].append(_copy(captured[-1 - i % len(captured)], eta=last.eta + 0.1))
        out["replayed"].append(_copy(captured[-1 - i % len(captured)]))
        out["stale"].append(_copy(last, seq=i, stamp=time_from_seconds(1e-3 * i), tag=rnd))
        nan_field = ("eta", "v", "eta_dot")[i % 3]
        out["non_finite"].append(_copy(last, seq=last.seq + 1 + i, tag=rnd,
                                       **{nan_field: bad[i % 3]}))
        out["wrong_sender"].append(_copy(last, sender=("arm", "vehicle2", "intruder")[i % 3],
                                         seq=last.seq + 1 + i, tag=rnd))
        out["future"].append(_copy(last, seq=last.seq + 100_000 + i, tag=rnd,
                                   stamp=time_from_seconds(now + 1000.0 + i)))
    return out


def main(argv: list[str]) -> int:
    from cyclonedds.util import duration

    from syncpath.runtime.dds import DdsTransport
    from syncpath.runtime.ros_types import TangentialState
    from syncpath.runtime.wire import to_cdr

    domain, tag = int(argv[0]), argv[1]
    per_kind = int(argv[argv.index("--per-kind") + 1]) if "--per-kind" in argv else 4
    end = time.monotonic() + MAX_SECONDS
    report: dict = {"sent": dict.fromkeys(KINDS, 0)}
    with DdsTransport(domain, tag=tag) as transport:
        reader = transport.reader(TOPIC, TangentialState, depth=256)
        writer = transport.writer(TOPIC, TangentialState)
        raw = writer._w  # the Cyclone writer, to wait for acknowledgements
        # our writer also matches our own reader (Cyclone matches local endpoints)
        want = LAUNCH_READERS + 1
        captured: list = []
        deadline = min(end, time.monotonic() + MATCH_TIMEOUT)
        for _ in range(1_000_000):
            writer.assert_liveliness()
            reader.wait(0.05)
            captured += reader.take()
            if (writer.matched_readers() >= want and len(captured) >= CAPTURE) \
                    or time.monotonic() > deadline:
                break
        report["matched_readers"] = writer.matched_readers() - 1
        report["captured"] = len(captured)
        if writer.matched_readers() < want or len(captured) < CAPTURE:
            report["error"] = "the launch's readers or messages did not show up"
            print(json.dumps(report), flush=True)
            return 1
        captured = captured[-CAPTURE:]
        report["captured_seq"] = [int(captured[0].seq), int(captured[-1].seq)]
        msgs = attack_messages(captured, per_kind)
        ours = set()
        for kind in KINDS:
            for m in msgs[kind]:
                ours.add(to_cdr(m))
                writer.write(m)
                if not raw.wait_for_acks(duration(seconds=ACK_TIMEOUT)):
                    report["error"] = f"a {kind} message was not acknowledged"
                    print(json.dumps(report), flush=True)
                    return 1
                report["sent"][kind] += 1
                time.sleep(PACE)
        report["total"] = sum(report["sent"].values())
        # the launch ran on after the attack: a genuine message newer than all seen before
        seen = [int(m.seq) for m in reader.take() if to_cdr(m) not in ours]
        newest = max([int(m.seq) for m in captured] + seen)
        after = None
        deadline = min(end, time.monotonic() + 30.0)
        for _ in range(100_000):
            writer.assert_liveliness()
            reader.wait(0.05)
            fresh = [int(m.seq) for m in reader.take() if to_cdr(m) not in ours]
            if fresh and max(fresh) > newest:
                after = max(fresh)
                break
            if time.monotonic() > deadline:
                break
        report["genuine_seq_before"] = newest
        report["genuine_seq_after"] = after
        print(json.dumps(report), flush=True)
        # stay, alive, until the test closes stdin (or the bound passes)
        for _ in range(100_000):
            writer.assert_liveliness()
            reader.take()
            ready, _, _ = select.select([sys.stdin], [], [], 0.05)
            if ready and not sys.stdin.readline():
                break
            if time.monotonic() > end:
                break
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
