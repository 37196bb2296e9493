"""The Cyclone DDS transport: ROS 2-compatible topics, QoS and peer-loss detection.

:class:`DdsTransport` implements :class:`~syncpath.runtime.transport.Transport` over Eclipse
Cyclone DDS (the ``cyclonedds`` package). ROS 2 topic ``/a/b`` is DDS topic ``rt/a/b``; the
types are those of :mod:`syncpath.runtime.ros_types`.

QoS (what a default ROS 2 publisher offers is reliable, volatile, keep-last 10, no deadline,
automatic liveliness with an infinite lease):

=================  ===============================  =================================
policy             reader requests                  writer offers
=================  ===============================  =================================
reliability        best effort (``reliable=True``   reliable, keep-last ``depth``
                   on request)                      (default 8), max blocking 10 ms
durability         volatile                         volatile
deadline           none                             none
liveliness         automatic, infinite lease        manual by topic, lease <= 200 ms,
                                                    asserted by every write
representation     XCDR1 or XCDR2                   XCDR1
=================  ===============================  =================================

A request is met by any offer at least as strong, so a reader accepts every ROS 2 publisher
(``ros2 topic pub``, robot drivers, sensor-data QoS), and a writer serves every ROS 2
subscription, reliable ones included. Since each writer's lease is short and asserted by
its writes, a reader sees a writer that stops writing (a killed or hung process) as
``lost`` within the lease; writers of automatic liveliness (ROS 2 nodes) are only lost when
their participant's lease (Cyclone's default 10 s) expires.

The configuration (:mod:`syncpath.runtime.dds_config`) is loopback only, no multicast,
unicast discovery on 127.0.0.1, unless another is given.
"""

from __future__ import annotations

import ctypes
import threading
from typing import Any

# The raw take of cyclonedds' C layer returns (bytes, SampleInfo) pairs, so that we decode
# each sample ourselves and one bad sample cannot hide the others (DataReader.take decodes
# the whole batch and raises on the first failure). The raw write takes the sample's bytes:
# we serialize with our codec, which is ten times faster than cyclonedds' serializer and
# gives the same bytes (DataWriter.write serializes, pads to a multiple of 4, then calls it).
from cyclonedds._clayer import ddspy_take, ddspy_write
from cyclonedds.core import (
    DDSException,
    GuardCondition,
    InstanceState,
    Listener,
    Policy,
    Qos,
    ReadCondition,
    SampleState,
    ViewState,
    WaitSet,
)
from cyclonedds.core import Entity as _Entity
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.internal import DDS as _DDS
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from syncpath.errors import SpecError
from syncpath.runtime.clock import Clock, monotonic_clock
from syncpath.runtime.codec import decode, encode, prepare
from syncpath.runtime.dds_config import check_domain_id, cyclone_config
from syncpath.runtime.topics import DEFAULT_NAMESPACE, check_namespace, check_topic, dds_topic_name
from syncpath.runtime.transport import (
    DEFAULT_DEPTH,
    DEFAULT_LEASE,
    EventKind,
    PeerEvent,
    Reader,
    Transport,
    Writer,
    check_depth,
    check_lease,
)

__all__ = ["DdsTransport"]

_MAX_BLOCKING = duration(milliseconds=10)
_ANY_STATE = SampleState.Any | ViewState.Any | InstanceState.Any
_TAKE_BATCH = 256

_assert_liveliness = _DDS._dll_handle.dds_assert_liveliness
_assert_liveliness.restype = ctypes.c_int32
_assert_liveliness.argtypes = [ctypes.c_int32]


def _delete(entity: Any) -> None:
    """Delete a Cyclone entity now (and its children), not when Python collects it."""
    ref = getattr(entity, "_ref", None)
    if ref is not None and ref in _Entity._entities:
        del _Entity._entities[ref]
        entity._delete(ref)


class _DomainRegistry:
    """One Cyclone domain per id and process, shared by the transports that use it."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._domains: dict[int, tuple[Domain, str, int]] = {}

    def acquire(self, domain_id: int, config: str) -> None:
        with self._lock:
            entry = self._domains.get(domain_id)
            if entry is None:
                try:
                    domain = Domain(domain_id, config)
                except DDSException as exc:
                    raise SpecError(
                        f"cannot create DDS domain {domain_id} with the given configuration "
                        f"(Cyclone's reason is in its log, stderr by default): {exc}"
                    ) from None
                self._domains[domain_id] = (domain, config, 1)
                return
            domain, known, n = entry
            if known != config:
                raise SpecError(
                    f"DDS domain {domain_id} is already open in this process with another "
                    "configuration: expected the same configuration for every transport"
                )
            self._domains[domain_id] = (domain, known, n + 1)

    def release(self, domain_id: int) -> None:
        with self._lock:
            domain, config, n = self._domains[domain_id]
            if n > 1:
                self._domains[domain_id] = (domain, config, n - 1)
                return
            del self._domains[domain_id]
            _delete(domain)


_REGISTRY = _DomainRegistry()


def _decode_sample(data: bytes, msg_type: type) -> Any:
    """A received sample: XCDR1 (what ROS 2 sends) by our codec, anything else (XCDR2, which
    our readers accept too) by cyclonedds."""
    if data[:1] == b"\x00" and data[1:2] in (b"\x00", b"\x01"):
        return decode(data, msg_type)
    return msg_type.deserialize(data)


class _DdsWriter(Writer):
    def __init__(self, owner: DdsTransport, topic: str, msg_type: type, writer: DataWriter):
        self.topic = topic
        self.msg_type = msg_type
        self._owner = owner
        self._w: DataWriter | None = writer

    def write(self, msg: Any) -> None:
        self._check_msg(msg)
        if self._w is None:
            raise SpecError(f"writer of {self.topic!r} is closed")
        try:
            data = encode(msg)  # XCDR1, little endian, padded to a multiple of 4
        except SpecError as exc:  # a value that does not fit its type
            raise SpecError(f"{exc} (writing {self.topic!r})") from None
        ret = ddspy_write(self._w._ref, data)
        if ret < 0:
            raise SpecError(f"DDS write on {self.topic!r} failed: {DDSException(ret)}")

    def assert_liveliness(self) -> None:
        if self._w is not None:
            _assert_liveliness(self._w._ref)

    def matched_readers(self) -> int:
        # the matched-status count: the list calls of cyclonedds 11.0.1 raise IndexError
        # when a reader matches between their two internal calls
        if self._w is None:
            return 0
        return int(self._w.get_publication_matched_status().current_count)

    def close(self) -> None:
        if self._w is not None:
            _delete(self._w)
            self._w = None
            self._owner._forget(self)


class _DdsReader(Reader):
    def __init__(
        self, owner: DdsTransport, topic: str, msg_type: type, dds_topic: Topic, qos: Qos
    ) -> None:
        self.topic = topic
        self.msg_type = msg_type
        self._owner = owner
        self._lock = threading.Lock()
        self._events: list[tuple[EventKind, int, int, int, float]] = []
        self._stats = {"malformed": 0, "incompatible_qos": 0, "samples_lost": 0}
        self._idents: dict[int, str] = {}
        participant = owner._participant
        self._guard = GuardCondition(participant)
        listener = Listener(
            on_liveliness_changed=self._on_liveliness,
            on_requested_incompatible_qos=self._on_incompatible,
            on_sample_lost=self._on_sample_lost,
        )
        try:
            self._r: DataReader | None = DataReader(participant, dds_topic, qos, listener=listener)
        except DDSException as exc:
            _delete(self._guard)
            raise SpecError(f"cannot create a DDS reader of {topic!r}: {exc}") from None
        self._cond = ReadCondition(self._r, SampleState.NotRead | ViewState.Any | InstanceState.Any)
        self._waitset = WaitSet(participant)
        self._waitset.attach(self._cond)
        self._waitset.attach(self._guard)

    # listener callbacks: Cyclone's threads; keep them short, touch no entity

    def _on_liveliness(self, _reader: Any, st: Any) -> None:
        if st.not_alive_count_change > 0:
            kind: EventKind = "lost"
        elif st.alive_count_change > 0:
            kind = "alive"
        else:
            kind = "gone"
        now = self._owner.clock()
        with self._lock:  # set the guard under the lock: events() clears both together
            self._events.append(
                (kind, st.last_publication_handle, st.alive_count, st.not_alive_count, now)
            )
            self._guard.set(True)

    def _on_incompatible(self, _reader: Any, _st: Any) -> None:
        with self._lock:
            self._stats["incompatible_qos"] += 1

    def _on_sample_lost(self, _reader: Any, st: Any) -> None:
        with self._lock:
            self._stats["samples_lost"] += max(int(st.total_count_change), 0)

    # the reader's interface

    def _ident(self, handle: int) -> str:
        ident = self._idents.get(handle)
        if ident is None:
            ident = f"handle:{handle & 0xFFFFFFFFFFFFFFFF:016x}"
            try:
                ep = self._r.get_matched_publication_data(handle) if self._r else None
                if ep is not None:
                    ident = str(ep.key)
            except Exception:  # the writer left already: keep the handle as its name
                pass
            self._idents[handle] = ident
        return ident

    def take(self) -> list[Any]:
        if self._r is None:
            return []
        out: list[Any] = []
        while True:
            ret = ddspy_take(self._r._ref, _ANY_STATE, _TAKE_BATCH)
            if isinstance(ret, int):
                raise SpecError(f"DDS take on {self.topic!r} failed: {DDSException(ret)}")
            for data, info in ret:
                if not info.valid_data:  # unregister / dispose notices carry no message
                    continue
                try:
                    out.append(_decode_sample(data, self.msg_type))
                except Exception:  # bytes that are no valid sample of the type
                    with self._lock:
                        self._stats["malformed"] += 1
            if len(ret) < _TAKE_BATCH:
                return out

    def events(self) -> list[PeerEvent]:
        with self._lock:
            raw, self._events = self._events, []
            self._guard.set(False)
        return [
            PeerEvent(self.topic, self._ident(h), kind, t, alive, not_alive)
            for kind, h, alive, not_alive, t in raw
        ]

    def wait(self, timeout: float) -> bool:
        if not isinstance(timeout, int | float) or not timeout >= 0:
            raise SpecError(f"wait timeout {timeout!r}: expected a non-negative number of seconds")
        if self._r is None:
            return False
        with self._lock:
            if self._events:
                return True
        return self._waitset.wait(round(timeout * 1e9)) > 0

    def stats(self) -> dict[str, int]:
        """Counters: ``malformed`` samples dropped, ``incompatible_qos`` offers seen,
        ``samples_lost`` (sequence gaps reported by DDS)."""
        with self._lock:
            return dict(self._stats)

    def matched_writers(self) -> int:
        """How many writers are matched to this reader now (alive or not)."""
        if self._r is None:
            return 0
        return int(self._r.get_subscription_matched_status().current_count)

    def close(self) -> None:
        if self._r is not None:
            for e in (self._cond, self._guard):
                self._waitset.detach(e)
            _delete(self._waitset)
            _delete(self._cond)
            _delete(self._r)
            _delete(self._guard)
            self._r = None
            self._owner._forget(self)


class DdsTransport(Transport):
    """Cyclone DDS transport, ROS 2-compatible (see the module docstring for the QoS).

    Parameters
    ----------
    domain_id : int
        DDS domain (0..232; ROS 2's ``ROS_DOMAIN_ID``, default 0).
    namespace : str
        ROS 2 namespace of the per-agent topics (default ``/syncpath``), for type checks.
    lease : float
        Liveliness lease of the writers (s, at most 0.2, default 0.2).
    writer_depth : int
        History a reliable writer keeps for retransmission (default 8 samples: 8 ms at 1 kHz;
        anything older is superseded anyway).
    reliable_writers : bool
        Offer reliable delivery (default). Best effort writers would not be seen by
        reliable subscriptions such as the defaults of ``ros2 topic echo`` and rviz.
    clock : callable
        Time stamps of :class:`PeerEvent` (s, default monotonic).
    config : str, optional
        A complete Cyclone XML configuration; without it one is generated from
        ``tag``, ``interface``, ``peers``, ``multicast`` and ``max_participants`` by
        :func:`~syncpath.runtime.dds_config.cyclone_config` (loopback, no multicast).
    tag, interface, peers, multicast, max_participants
        Passed to :func:`~syncpath.runtime.dds_config.cyclone_config`.

    Notes
    -----
    All transports of one process on one domain id share one Cyclone domain, so they must
    use the same configuration. Each transport is one DDS participant.
    """

    def __init__(
        self,
        domain_id: int = 0,
        *,
        namespace: str = DEFAULT_NAMESPACE,
        lease: float = DEFAULT_LEASE,
        writer_depth: int = 8,
        reliable_writers: bool = True,
        clock: Clock = monotonic_clock,
        config: str | None = None,
        tag: str | None = None,
        interface: str = "127.0.0.1",
        peers: tuple[str, ...] = ("127.0.0.1",),
        multicast: bool = False,
        max_participants: int = 32,
    ) -> None:
        self.domain_id = check_domain_id(domain_id)
        self.namespace = check_namespace(namespace)
        lease_s = check_lease(lease)
        if lease_s is None:  # pragma: no cover - check_lease returns None only for None
            raise SpecError("DDS writers need a liveliness lease")
        self.lease = lease_s
        self.clock = clock
        self._writer_depth = check_depth(writer_depth)
        self._reliable = bool(reliable_writers)
        if config is None:
            config = cyclone_config(
                interface=interface,
                peers=peers,
                multicast=multicast,
                max_participants=max_participants,
                tag=tag,
            )
        elif not isinstance(config, str) or "<CycloneDDS" not in config:
            raise SpecError("DDS config: expected a Cyclone XML document (<CycloneDDS ...>)")
        self.config = config
        _REGISTRY.acquire(self.domain_id, config)
        try:
            self._participant = DomainParticipant(self.domain_id)
        except DDSException as exc:
            _REGISTRY.release(self.domain_id)
            raise SpecError(f"cannot join DDS domain {self.domain_id}: {exc}") from None
        self._topics: dict[str, Topic] = {}
        self._types: dict[str, type] = {}
        self._endpoints: list[_DdsWriter | _DdsReader] = []
        self._lock = threading.Lock()
        self._closed = False

    # QoS

    def writer_qos(self) -> Qos:
        """The QoS every writer of this transport offers."""
        reliability = (
            Policy.Reliability.Reliable(max_blocking_time=_MAX_BLOCKING)
            if self._reliable
            else Policy.Reliability.BestEffort
        )
        return Qos(
            reliability,
            Policy.Durability.Volatile,
            Policy.History.KeepLast(self._writer_depth),
            Policy.Liveliness.ManualByTopic(lease_duration=round(self.lease * 1e9)),
            Policy.DataRepresentation(use_cdrv0_representation=True),
        )

    @staticmethod
    def reader_qos(depth: int = DEFAULT_DEPTH, reliable: bool = False) -> Qos:
        """The QoS a reader requests: what a default ROS 2 publisher offers, or less."""
        reliability = (
            Policy.Reliability.Reliable(max_blocking_time=_MAX_BLOCKING)
            if reliable
            else Policy.Reliability.BestEffort
        )
        return Qos(
            reliability,
            Policy.Durability.Volatile,
            Policy.History.KeepLast(check_depth(depth)),
            Policy.Liveliness.Automatic(lease_duration=duration(infinite=True)),
            Policy.DataRepresentation(
                use_cdrv0_representation=True, use_xcdrv2_representation=True
            ),
        )

    # endpoints

    def _topic(self, topic: str, msg_type: type) -> Topic:
        if self._closed:
            raise SpecError("the DDS transport is closed")
        check_topic(topic, msg_type, self.namespace)
        known = self._types.setdefault(topic, msg_type)
        if known is not msg_type:
            raise SpecError(
                f"topic {topic!r} carries {known.__name__} on this transport, "
                f"got {msg_type.__name__}"
            )
        t = self._topics.get(topic)
        if t is None:
            try:
                t = Topic(self._participant, dds_topic_name(topic), msg_type)
            except DDSException as exc:
                raise SpecError(f"cannot create DDS topic for {topic!r}: {exc}") from None
            self._topics[topic] = t
        return t

    def writer(self, topic: str, msg_type: type) -> Writer:
        with self._lock:
            t = self._topic(topic, msg_type)
            prepare(msg_type)  # not in the first write's time
            try:
                dw = DataWriter(self._participant, t, self.writer_qos())
            except DDSException as exc:
                raise SpecError(f"cannot create a DDS writer of {topic!r}: {exc}") from None
            w = _DdsWriter(self, topic, msg_type, dw)
            self._endpoints.append(w)
            return w

    def reader(
        self, topic: str, msg_type: type, *, depth: int = DEFAULT_DEPTH, reliable: bool = False
    ) -> Reader:
        """A reader; ``reliable=True`` requests reliable delivery (then only reliable
        publishers match: ours, and ROS 2's default ones, not sensor-data ones)."""
        with self._lock:
            t = self._topic(topic, msg_type)
            prepare(msg_type)  # not in the first sample's time
            r = _DdsReader(self, topic, msg_type, t, self.reader_qos(depth, reliable))
            self._endpoints.append(r)
            return r

    def _forget(self, endpoint: _DdsWriter | _DdsReader) -> None:
        with self._lock:
            if endpoint in self._endpoints:
                self._endpoints.remove(endpoint)

    def close(self) -> None:
        if self._closed:
            return
        for e in list(self._endpoints):
            e.close()
        for t in self._topics.values():
            _delete(t)
        self._topics.clear()
        _delete(self._participant)
        self._closed = True
        _REGISTRY.release(self.domain_id)
