"""A foreign DDS participant that attacks a running launch, for ``test_launch_attack.py``.

Run as ``python launch_attacker.py DOMAIN TAG [--rounds N]``. It does not have the launch's
key. It joins the launch's domain with its discovery tag (loopback only: the default
configuration of :class:`DdsTransport`), subscribes to the root's tangential topic to
capture genuine messages, waits until its writer on that topic has matched the launch's two
readers (the controllers of ``arm`` and ``vehicle2``) and it has captured some messages,
then publishes on the topic ``N`` rounds of one message of each kind, each made from the
newest genuine message it has seen:

* ``forged``: plausible fields, sender ``vehicle``, the next stamp and seq, a random tag;
* ``tampered``: the genuine message with ``eta`` changed and its genuine tag kept;
* ``replayed``: a genuine message, byte-identical (the only valid tags it has): the newest
  (which a receiver may not have yet) and the oldest captured, in turn;
* ``stale``: an old stamp and seq (the run's start);
* ``non_finite``: ``eta``, ``v`` or ``eta_dot`` NaN or infinite;
* ``wrong_sender``: another agent's name as sender;
* ``future``: a stamp past the horizon (a lockstep node holds it to its end).

Each message is written once and acknowledged by every reliable reader before the next
(the writer keeps 8 samples, the readers 64: pacing loses none). It then waits for one more
genuine message (to show the launch ran on after the attack) and prints one JSON line on
stdout: what it sent and saw. A thread asserts its writer's liveliness every 20 ms from its
creation on, and it stays in the domain until its stdin is closed (the test closes it when
the launch has ended), so that neither silence nor leaving makes it a peer event of the run.
Every wait is bounded in count and time; it exits by itself after ``MAX_SECONDS``.
"""

import json
import math
import secrets
import select
import sys
import threading
import time

MAX_SECONDS = 240.0  # the attacker never outlives a test that forgot it
TOPIC = "/syncpath/vehicle/tangential"
LAUNCH_READERS = 2  # the controllers of arm and vehicle2 read the vehicle's messages
CAPTURE = 20  # genuine messages to see before the attack
MATCH_TIMEOUT = 150.0  # s: the launch's nodes need ~10-20 s to start on a loaded machine
ACK_TIMEOUT = 10.0  # s per message
PACE = 0.01  # s between two attack messages
LIVELINESS_PERIOD = 0.02  # s; the lease of a DdsTransport writer is 0.2 s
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


def attack_round(genuine: list, i: int) -> dict:
    """Round ``i``: one message of each kind of :data:`KINDS` from the genuine messages seen
    (oldest first)."""
    from syncpath.runtime.ros_types import time_from_seconds, time_to_seconds

    last = genuine[-1]
    now = time_to_seconds(last.stamp)
    rnd = secrets.token_bytes(16)  # what a forger without the key can put in the tag
    bad = (math.nan, math.inf, -math.inf)[i % 3]
    return {
        "forged": _copy(last, seq=last.seq + 1, eta=last.eta + 1e-3, tag=rnd,
                        stamp=time_from_seconds(now + 1e-3)),
        "tampered": _copy(last, eta=last.eta + 0.1),
        "replayed": _copy(genuine[-1] if i % 2 == 0 else genuine[0]),
        "stale": _copy(last, seq=i, stamp=time_from_seconds(1e-3 * i), tag=rnd),
        "non_finite": _copy(last, seq=last.seq + 1, tag=rnd,
                            **{("eta", "v", "eta_dot")[i % 3]: bad}),
        "wrong_sender": _copy(last, sender=("arm", "vehicle2", "intruder")[i % 3],
                              seq=last.seq + 1, tag=rnd),
        "future": _copy(last, seq=last.seq + 100_000 + i, tag=rnd,
                        stamp=time_from_seconds(now + 1000.0 + i)),
    }


def matched_readers(raw) -> int:
    """How many readers a Cyclone writer matches now. (Cyclone's Python
    ``get_matched_subscriptions`` may raise IndexError when a reader matches between its
    two calls, as during a launch's discovery; the status has the count in one call.)"""
    return int(raw.get_publication_matched_status().current_count)


def wait(reader) -> None:
    """Wait up to 50 ms for data. The writers' liveliness events are read and dropped
    first: left pending, they would make every wait return at once (a busy loop that runs
    through its count bound before the launch's nodes are up)."""
    reader.events()
    reader.wait(0.05)


def keep_alive(writer, stop: threading.Event, end: float) -> None:
    """Assert the writer's liveliness until ``stop`` is set (or ``end``)."""
    while not stop.wait(LIVELINESS_PERIOD) and time.monotonic() < end:
        writer.assert_liveliness()


def attack(reader, writer, end: float, rounds: int) -> tuple[int, dict]:
    """Capture, wait for the launch's readers, attack; returns (exit status, report)."""
    from cyclonedds.util import duration

    from syncpath.runtime.wire import to_cdr

    report: dict = {"sent": dict.fromkeys(KINDS, 0)}
    raw = writer._w  # the Cyclone writer, to wait for acknowledgements
    ours: set[bytes] = set()  # our own reader gets our messages too: these are not genuine
    genuine: list = []

    def capture() -> None:
        # the vehicle's messages come in order; a replay (byte-identical to an older one)
        # coming back through our own reader is left out by its seq
        for m in reader.take():
            if to_cdr(m) not in ours and (not genuine or m.seq > genuine[-1].seq):
                genuine.append(m)

    # our writer also matches our own reader (Cyclone matches local endpoints)
    want = LAUNCH_READERS + 1
    deadline = min(end, time.monotonic() + MATCH_TIMEOUT)
    for _ in range(100_000):
        wait(reader)
        capture()
        if (matched_readers(raw) >= want and len(genuine) >= CAPTURE) \
                or time.monotonic() > deadline:
            break
    report["matched_readers"] = matched_readers(raw) - 1
    report["captured"] = len(genuine)
    if matched_readers(raw) < want or len(genuine) < CAPTURE:
        report["error"] = "the launch's readers or messages did not show up"
        return 1, report
    report["first_genuine_seq"] = int(genuine[0].seq)
    for i in range(rounds):
        capture()
        for kind, m in attack_round(genuine, i).items():
            if kind != "replayed":
                ours.add(to_cdr(m))
            writer.write(m)
            if not raw.wait_for_acks(duration(seconds=ACK_TIMEOUT)):
                report["error"] = f"a {kind} message was not acknowledged"
                return 1, report
            report["sent"][kind] += 1
            if kind == "replayed":
                report.setdefault("replayed_seq", []).append(int(m.seq))
            time.sleep(PACE)
    report["total"] = sum(report["sent"].values())
    # the launch ran on after the attack: a genuine message newer than all seen before
    capture()
    newest = int(genuine[-1].seq)
    report["genuine_seq_before"] = newest
    report["genuine_seq_after"] = None
    deadline = min(end, time.monotonic() + 30.0)
    for _ in range(100_000):
        wait(reader)
        capture()
        if genuine[-1].seq > newest:
            report["genuine_seq_after"] = int(genuine[-1].seq)
            break
        if time.monotonic() > deadline:
            break
    return 0, report


def main(argv: list[str]) -> int:
    from syncpath.runtime.dds import DdsTransport
    from syncpath.runtime.ros_types import TangentialState

    domain, tag = int(argv[0]), argv[1]
    rounds = int(argv[argv.index("--rounds") + 1]) if "--rounds" in argv else 4
    end = time.monotonic() + MAX_SECONDS
    stop = threading.Event()
    with DdsTransport(domain, tag=tag) as transport:
        reader = transport.reader(TOPIC, TangentialState, depth=256)
        writer = transport.writer(TOPIC, TangentialState)
        alive = threading.Thread(target=keep_alive, args=(writer, stop, end), daemon=True)
        alive.start()
        try:
            rc, report = attack(reader, writer, end, rounds)
            print(json.dumps(report), flush=True)
            # stay until the test closes stdin (or the bound passes)
            for _ in range(100_000):
                ready, _, _ = select.select([sys.stdin], [], [], 0.05)
                if (ready and not sys.stdin.readline()) or time.monotonic() > end:
                    break
        finally:
            stop.set()
            alive.join(timeout=1.0)
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
