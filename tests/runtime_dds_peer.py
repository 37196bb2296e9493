"""A DDS peer for the multi-process tests, run as ``python runtime_dds_peer.py MODE DOMAIN TAG``.

Modes (every one bounded: it stops by itself after ``MAX_SECONDS``):

* ``samples``: writes the messages of ``runtime_samples.samples()`` on their topics through a
  :class:`DdsTransport`, and a Twist through a raw Cyclone writer with the QoS of a default
  ROS 2 publisher (what ``ros2 topic pub`` offers), over and over, every 20 ms;
* ``stream``: writes a TangentialState on ``/syncpath/vehicle/tangential`` every 5 ms;
* ``attack``: reads CDR samples (hex, one a line) from the file given as 4th argument and
  writes them on ``/syncpath/vehicle/tangential`` over and over, every 20 ms.

The peer prints ``ready`` once its writers exist. Best-effort readers may miss a sample, so
the peers repeat; the tests wait (bounded) until they have what they need, then kill the
peer by its pid.
"""

import sys
import time
from pathlib import Path

MAX_SECONDS = 30.0  # a peer never outlives a test that forgot it
TANGENTIAL = "/syncpath/vehicle/tangential"
ROS2_CMD_VEL = "/syncpath/ros/cmd_vel"


def topic_for(msg) -> str:
    from syncpath.runtime.ros_types import (
        Float64MultiArray,
        JointState,
        Odometry,
        TangentialState,
        Twist,
    )

    return {
        Odometry: "/syncpath/vehicle/odom",
        Twist: "/syncpath/vehicle/cmd_vel",
        JointState: "/syncpath/arm/joint_states",
        Float64MultiArray: "/syncpath/arm/joint_effort",
        TangentialState: TANGENTIAL,
    }.get(type(msg), f"/test/{type(msg).__name__.lower()}")


def ros2_default_writer(transport, topic, msg_type):
    """A raw Cyclone writer with a default ROS 2 publisher's QoS (reliable, keep last 10,
    volatile, automatic liveliness, infinite lease)."""
    from cyclonedds.core import Policy, Qos
    from cyclonedds.pub import DataWriter
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    from syncpath.runtime.topics import dds_topic_name

    qos = Qos(
        Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)),
        Policy.Durability.Volatile,
        Policy.History.KeepLast(10),
        Policy.Liveliness.Automatic(lease_duration=duration(infinite=True)),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )
    t = Topic(transport._participant, dds_topic_name(topic), msg_type)
    return DataWriter(transport._participant, t, qos)


def main(argv: list[str]) -> int:
    from syncpath.runtime.dds import DdsTransport
    from syncpath.runtime.ros_types import TangentialState, Twist, Vector3
    from syncpath.runtime.wire import from_cdr

    mode, domain, tag = argv[0], int(argv[1]), argv[2]
    end = time.monotonic() + MAX_SECONDS
    with DdsTransport(domain, tag=tag) as transport:
        if mode == "samples":
            from runtime_samples import samples

            msgs = samples()
            writers = {}
            for m in msgs:
                topic = topic_for(m)
                if topic not in writers:
                    writers[topic] = transport.writer(topic, type(m))
            raw = ros2_default_writer(transport, ROS2_CMD_VEL, Twist)
            print("ready", flush=True)
            while time.monotonic() < end:
                for m in msgs:
                    writers[topic_for(m)].write(m)
                raw.write(Twist(linear=Vector3(x=0.25), angular=Vector3(z=-0.5)))
                time.sleep(0.02)
        elif mode == "stream":
            w = transport.writer(TANGENTIAL, TangentialState)
            print("ready", flush=True)
            k = 0
            while time.monotonic() < end:
                k += 1
                w.write(TangentialState(sender="vehicle", seq=k, eta=0.001 * k, length=1.0))
                time.sleep(0.005)
        elif mode == "attack":
            lines = Path(argv[3]).read_text().split()
            msgs = [from_cdr(bytes.fromhex(x), TangentialState) for x in lines]
            w = transport.writer(TANGENTIAL, TangentialState)
            print("ready", flush=True)
            while time.monotonic() < end:
                for m in msgs:
                    w.write(m)
                time.sleep(0.02)
        else:
            print(f"unknown mode {mode!r}", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
