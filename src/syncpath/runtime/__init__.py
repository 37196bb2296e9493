"""Middleware for running every robot as its own process: messages, transports, security, logs.

Modules, one concept each:

* :mod:`~syncpath.runtime.ros_types`: the ROS 2 message types as Cyclone DDS IDL structs,
  their ROS names and ``.msg`` definitions, stamps;
* :mod:`~syncpath.runtime.wire`: CDR bytes of a message as they cross the wire (the
  cyclonedds reference);
* :mod:`~syncpath.runtime.codec` (with :mod:`~syncpath.runtime.codec_plan`): the same
  bytes and messages several times faster, what the transports and the recorder use;
* :mod:`~syncpath.runtime.topics`: the per-agent topic names and types;
* :mod:`~syncpath.runtime.security`: key files, the tag of ``TangentialState``, the
  receive checks;
* :mod:`~syncpath.runtime.clock`: wall and manual (simulated) clocks;
* :mod:`~syncpath.runtime.transport`: the transport interface and the in-process bus;
* :mod:`~syncpath.runtime.dds` and :mod:`~syncpath.runtime.dds_config`: the Cyclone DDS
  transport and its generated configuration;
* :mod:`~syncpath.runtime.mcap_log`: MCAP recording in the form ``ros2 bag`` writes.

The package imports only :mod:`syncpath.errors` from syncpath; no other layer imports it
except the launcher and the nodes. ``syncpath.runtime.dds`` (Cyclone's C library) is loaded
only when a DDS transport is opened.

See ``docs/middleware.md``.
"""

from syncpath.runtime.clock import Clock, ManualClock, monotonic_clock, wall_clock
from syncpath.runtime.mcap_log import McapRecorder
from syncpath.runtime.ros_types import MESSAGE_TYPES, message_type, ros_type_name
from syncpath.runtime.security import (
    REJECT_REASONS,
    ReceiveFilter,
    compute_tag,
    fresh_key,
    load_key,
    sign,
    verify_tag,
    write_key,
)
from syncpath.runtime.topics import DEFAULT_NAMESPACE, TOPIC_KINDS, dds_topic_name, topic_name
from syncpath.runtime.transport import (
    InprocBus,
    PeerEvent,
    Reader,
    Transport,
    Writer,
    open_transport,
)
from syncpath.runtime.wire import from_cdr, to_cdr

__all__ = [
    "DEFAULT_NAMESPACE",
    "MESSAGE_TYPES",
    "REJECT_REASONS",
    "TOPIC_KINDS",
    "Clock",
    "InprocBus",
    "ManualClock",
    "McapRecorder",
    "PeerEvent",
    "Reader",
    "ReceiveFilter",
    "Transport",
    "Writer",
    "compute_tag",
    "dds_topic_name",
    "fresh_key",
    "from_cdr",
    "load_key",
    "message_type",
    "monotonic_clock",
    "open_transport",
    "ros_type_name",
    "sign",
    "to_cdr",
    "topic_name",
    "verify_tag",
    "wall_clock",
    "write_key",
]
