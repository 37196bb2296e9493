"""The transport interface the nodes use, and the in-process bus that implements it.

A :class:`Transport` makes writers and readers of (topic, message type):

* :meth:`Writer.write` publishes a message; every write also asserts the writer's
  liveliness (:meth:`Writer.assert_liveliness` does so without data, e.g. while a lockstep
  node waits for its peers);
* :meth:`Reader.take` returns every message received since the last call, oldest first;
  :meth:`Reader.wait` blocks until there is a message or a peer event, or a timeout;
* :meth:`Reader.events` returns the :class:`PeerEvent` s of the writers matched to the
  reader: ``alive`` (a writer appeared, or resumed after a loss), ``lost`` (its liveliness
  lease expired: the peer died or hung) and ``gone`` (it was closed, or it left the
  domain).

Topic names are ROS 2 names (``/syncpath/arm/tangential``); a per-agent topic must carry the
contract's type (:func:`~syncpath.runtime.topics.check_topic`). :func:`open_transport`
makes either the in-process bus (``"inproc"``, this module) or the Cyclone DDS transport
(``"dds"``, :mod:`syncpath.runtime.dds`).

The in-process bus (:class:`InprocBus`) needs no middleware and delivers deterministically:
a write reaches the queues of every reader of the topic before it returns, readers in the
order they were created. Its liveliness uses the bus's clock: a writer that has not written
(or asserted) for longer than ``lease`` seconds is reported ``lost`` at the next call of any
reader's ``take``, ``wait`` or ``events``, so a lockstep run sees the same events every time.
"""

from __future__ import annotations

import abc
import copy
import itertools
import math
import threading
from collections import deque
from dataclasses import dataclass
from typing import Any, Literal

from syncpath.errors import SpecError
from syncpath.runtime.clock import Clock, monotonic_clock
from syncpath.runtime.codec import decode, encode
from syncpath.runtime.topics import DEFAULT_NAMESPACE, check_namespace, check_topic

__all__ = [
    "DEFAULT_DEPTH",
    "DEFAULT_LEASE",
    "InprocBus",
    "PeerEvent",
    "Reader",
    "Transport",
    "Writer",
    "open_transport",
]

#: Liveliness lease of every writer (s): the contract's upper bound.
DEFAULT_LEASE = 0.2
#: Messages a reader keeps before the oldest is dropped.
DEFAULT_DEPTH = 64

EventKind = Literal["alive", "lost", "gone"]


@dataclass(frozen=True)
class PeerEvent:
    """A change in the liveliness of a writer matched to a reader.

    Attributes
    ----------
    topic : str
        The reader's ROS 2 topic.
    writer : str
        An identifier of the remote writer, stable while it exists (DDS: its GUID).
    kind : {"alive", "lost", "gone"}
        ``alive``: the writer appeared or resumed; ``lost``: its lease expired without a
        write (the peer died or hangs); ``gone``: it was closed or left.
    time : float
        When the reader observed it, on the transport's clock (s).
    alive_count, not_alive_count : int
        How many matched writers are alive / not alive after the change.
    """

    topic: str
    writer: str
    kind: EventKind
    time: float
    alive_count: int
    not_alive_count: int


def check_lease(lease: float | None, upper: float | None = DEFAULT_LEASE) -> float | None:
    """Validate a liveliness lease (s): positive, finite, at most ``upper``; None = none."""
    if lease is None:
        return None
    if isinstance(lease, bool) or not isinstance(lease, int | float) or not math.isfinite(lease):
        raise SpecError(f"liveliness lease {lease!r}: expected a positive number of seconds")
    if lease <= 0 or (upper is not None and lease > upper):
        bound = f" at most {upper}" if upper is not None else ""
        raise SpecError(f"liveliness lease {lease!r} s: expected a positive number{bound}")
    return float(lease)


def check_depth(depth: int) -> int:
    """Validate a reader's queue depth (an integer >= 1)."""
    if isinstance(depth, bool) or not isinstance(depth, int) or depth < 1:
        raise SpecError(f"reader depth {depth!r}: expected an integer >= 1")
    return depth


class Writer(abc.ABC):
    """Publishes messages of one type on one topic."""

    topic: str
    msg_type: type

    @abc.abstractmethod
    def write(self, msg: Any) -> None:
        """Publish ``msg`` (an instance of :attr:`msg_type`); asserts liveliness."""

    @abc.abstractmethod
    def assert_liveliness(self) -> None:
        """Tell the readers that this writer is alive, without sending data."""

    @abc.abstractmethod
    def close(self) -> None:
        """Stop publishing; readers see the writer ``gone``. Idempotent."""

    @abc.abstractmethod
    def matched_readers(self) -> int:
        """How many readers this writer reaches now (a write before they match is lost)."""

    def _check_msg(self, msg: Any) -> None:
        if type(msg) is not self.msg_type:
            raise SpecError(
                f"writer of {self.topic!r} carries {self.msg_type.__name__}, "
                f"got {type(msg).__name__}"
            )

    def __enter__(self) -> Writer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Reader(abc.ABC):
    """Receives messages of one type on one topic."""

    topic: str
    msg_type: type

    @abc.abstractmethod
    def take(self) -> list[Any]:
        """Every message received since the last call, oldest first (may be empty)."""

    @abc.abstractmethod
    def wait(self, timeout: float) -> bool:
        """Block until a message or a peer event is pending, at most ``timeout`` s of wall time.

        Returns
        -------
        bool
            True if something is pending (``take`` or ``events`` has something), False on
            timeout.
        """

    @abc.abstractmethod
    def events(self) -> list[PeerEvent]:
        """Liveliness changes of the matched writers since the last call, oldest first."""

    @abc.abstractmethod
    def close(self) -> None:
        """Stop receiving. Idempotent."""

    def stats(self) -> dict[str, int]:
        """Counters of messages that never reached :meth:`take`.

        ``malformed`` (undecodable samples), ``incompatible_qos`` (publishers whose QoS
        cannot match), ``samples_lost`` (DDS: gaps in a writer's sequence; in-process:
        messages pushed out of a full queue).
        """
        return {"malformed": 0, "incompatible_qos": 0, "samples_lost": 0}

    def __enter__(self) -> Reader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Transport(abc.ABC):
    """Makes writers and readers; owns the middleware resources they use."""

    namespace: str

    @abc.abstractmethod
    def writer(self, topic: str, msg_type: type) -> Writer:
        """A writer of ``msg_type`` on ROS 2 topic ``topic``."""

    @abc.abstractmethod
    def reader(self, topic: str, msg_type: type, *, depth: int = DEFAULT_DEPTH) -> Reader:
        """A reader of ``msg_type`` on ROS 2 topic ``topic`` keeping up to ``depth`` messages."""

    @abc.abstractmethod
    def close(self) -> None:
        """Close every writer and reader made by this transport. Idempotent."""

    def __enter__(self) -> Transport:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --- the in-process bus -----------------------------------------------------------------------


class _InprocWriter(Writer):
    def __init__(self, bus: InprocBus, topic: str, msg_type: type, ident: str) -> None:
        self.topic = topic
        self.msg_type = msg_type
        self.ident = ident
        self._bus = bus
        self.last_assert = bus.clock()
        self.alive = True
        self.closed = False

    def write(self, msg: Any) -> None:
        self._check_msg(msg)
        if self.closed:
            raise SpecError(f"writer of {self.topic!r} is closed")
        self._bus._publish(self, msg)

    def assert_liveliness(self) -> None:
        if not self.closed:
            self._bus._assert(self)

    def close(self) -> None:
        if not self.closed:
            self._bus._remove_writer(self)

    def matched_readers(self) -> int:
        with self._bus._cond:
            return 0 if self.closed else len(self._bus._readers.get(self.topic, []))


class _InprocReader(Reader):
    def __init__(self, bus: InprocBus, topic: str, msg_type: type, depth: int) -> None:
        self.topic = topic
        self.msg_type = msg_type
        self._bus = bus
        self._samples: deque[Any] = deque(maxlen=depth)
        self._events: list[PeerEvent] = []
        self.closed = False
        self.dropped = 0  # messages pushed out of a full queue

    def _push(self, msg: Any) -> None:
        if len(self._samples) == self._samples.maxlen:
            self.dropped += 1
        self._samples.append(msg)

    def take(self) -> list[Any]:
        with self._bus._cond:
            self._bus._check_leases()
            out = list(self._samples)
            self._samples.clear()
            return out

    def events(self) -> list[PeerEvent]:
        with self._bus._cond:
            self._bus._check_leases()
            out, self._events = self._events, []
            return out

    def wait(self, timeout: float) -> bool:
        if not isinstance(timeout, int | float) or not timeout >= 0:
            raise SpecError(f"wait timeout {timeout!r}: expected a non-negative number of seconds")
        with self._bus._cond:

            def ready() -> bool:
                self._bus._check_leases()
                return bool(self._samples or self._events)

            return self._bus._cond.wait_for(ready, timeout=timeout)

    def stats(self) -> dict[str, int]:
        with self._bus._cond:
            return {"malformed": 0, "incompatible_qos": 0, "samples_lost": self.dropped}

    def matched_writers(self) -> int:
        """How many writers of the topic are on the bus now (alive or not)."""
        with self._bus._cond:
            return 0 if self.closed else len(self._bus._writers.get(self.topic, []))

    def close(self) -> None:
        if not self.closed:
            self._bus._remove_reader(self)


class InprocBus(Transport):
    """In-process transport: deterministic delivery, liveliness by lease on a given clock.

    Parameters
    ----------
    clock : callable
        Time (s) for liveliness leases and event times: a
        :class:`~syncpath.runtime.clock.ManualClock` under lockstep, the monotonic clock
        otherwise (default).
    lease : float or None
        Liveliness lease of every writer (s, at most 0.2); None disables ``lost`` events.
    copy_messages : {"none", "deep", "cdr"}
        What a reader receives: ``none`` (default, fastest) the object that was written (the
        writer must not change it afterwards); ``deep`` a deep copy; ``cdr`` the message
        serialized and deserialized, exactly what a DDS reader would get.
    namespace : str
        ROS 2 namespace of the per-agent topics (default ``/syncpath``), for type checks.

    Notes
    -----
    Thread-safe: nodes may run as threads on one bus; :meth:`Reader.wait` wakes on writes
    from other threads.
    """

    def __init__(
        self,
        *,
        clock: Clock = monotonic_clock,
        lease: float | None = DEFAULT_LEASE,
        copy_messages: str = "none",
        namespace: str = DEFAULT_NAMESPACE,
    ) -> None:
        if copy_messages not in ("none", "deep", "cdr"):
            raise SpecError(f"copy_messages {copy_messages!r}: expected 'none', 'deep' or 'cdr'")
        self.clock = clock
        self.lease = check_lease(lease)
        self.namespace = check_namespace(namespace)
        self._copy = copy_messages
        self._cond = threading.Condition(threading.RLock())
        self._types: dict[str, type] = {}
        self._writers: dict[str, list[_InprocWriter]] = {}
        self._readers: dict[str, list[_InprocReader]] = {}
        self._ids = itertools.count(1)
        self._closed = False

    # construction

    def _register(self, topic: str, msg_type: type) -> None:
        if self._closed:
            raise SpecError("the in-process bus is closed")
        check_topic(topic, msg_type, self.namespace)
        known = self._types.setdefault(topic, msg_type)
        if known is not msg_type:
            raise SpecError(
                f"topic {topic!r} carries {known.__name__} on this bus, got {msg_type.__name__}"
            )

    def writer(self, topic: str, msg_type: type) -> Writer:
        with self._cond:
            self._register(topic, msg_type)
            w = _InprocWriter(self, topic, msg_type, f"inproc:{next(self._ids)}")
            self._writers.setdefault(topic, []).append(w)
            self._emit(w, "alive")
            return w

    def reader(self, topic: str, msg_type: type, *, depth: int = DEFAULT_DEPTH) -> Reader:
        with self._cond:
            self._register(topic, msg_type)
            r = _InprocReader(self, topic, msg_type, check_depth(depth))
            self._readers.setdefault(topic, []).append(r)
            now = self.clock()
            writers = self._writers.get(topic, [])
            for i, w in enumerate(writers):  # the writers matched before the reader existed
                alive = sum(x.alive for x in writers[: i + 1])
                r._events.append(PeerEvent(topic, w.ident, "alive", now, alive, 0))
                if not w.alive:
                    r._events.append(PeerEvent(topic, w.ident, "lost", now, alive - 1, 1))
            return r

    def close(self) -> None:
        with self._cond:
            for ws in list(self._writers.values()):
                for w in list(ws):
                    w.close()
            for rs in list(self._readers.values()):
                for r in list(rs):
                    r.close()
            self._closed = True

    # delivery and liveliness (called with the lock held or taking it)

    def _deliver_copy(self, msg: Any) -> Any:
        if self._copy == "deep":
            return copy.deepcopy(msg)
        if self._copy == "cdr":
            return decode(encode(msg), type(msg))
        return msg

    def _publish(self, w: _InprocWriter, msg: Any) -> None:
        with self._cond:
            self._assert(w)
            for r in self._readers.get(w.topic, []):
                r._push(self._deliver_copy(msg))
            self._cond.notify_all()

    def _assert(self, w: _InprocWriter) -> None:
        with self._cond:
            w.last_assert = self.clock()
            if not w.alive:
                w.alive = True
                self._emit(w, "alive")

    def _counts(self, topic: str) -> tuple[int, int]:
        ws = self._writers.get(topic, [])
        alive = sum(w.alive for w in ws)
        return alive, len(ws) - alive

    def _emit(self, w: _InprocWriter, kind: EventKind) -> None:
        alive, not_alive = self._counts(w.topic)
        ev = PeerEvent(w.topic, w.ident, kind, self.clock(), alive, not_alive)
        for r in self._readers.get(w.topic, []):
            r._events.append(ev)
        self._cond.notify_all()

    def _check_leases(self) -> None:
        if self.lease is None:
            return
        # in whole nanoseconds, so that a lockstep clock at k / rate decides exactly
        now_ns = round(self.clock() * 1e9)
        lease_ns = round(self.lease * 1e9)
        for ws in self._writers.values():
            for w in ws:
                if w.alive and now_ns - round(w.last_assert * 1e9) > lease_ns:
                    w.alive = False
                    self._emit(w, "lost")

    def _remove_writer(self, w: _InprocWriter) -> None:
        with self._cond:
            w.closed = True
            self._writers[w.topic].remove(w)
            alive, not_alive = self._counts(w.topic)
            ev = PeerEvent(w.topic, w.ident, "gone", self.clock(), alive, not_alive)
            for r in self._readers.get(w.topic, []):
                r._events.append(ev)
            self._cond.notify_all()

    def _remove_reader(self, r: _InprocReader) -> None:
        with self._cond:
            r.closed = True
            self._readers[r.topic].remove(r)


def open_transport(kind: str, **options: Any) -> Transport:
    """Make a transport by name: ``"inproc"`` (:class:`InprocBus`) or ``"dds"``.

    Parameters
    ----------
    kind : {"inproc", "dds"}
        ``dds`` is :class:`syncpath.runtime.dds.DdsTransport` (needs the ``cyclonedds``
        package, the ``dds`` extra).
    **options
        Keyword arguments of the transport's constructor.

    Raises
    ------
    SpecError
        On an unknown kind, or when ``dds`` is asked for and Cyclone DDS is not installed.
    """
    if kind == "inproc":
        return InprocBus(**options)
    if kind == "dds":
        from syncpath.runtime.dds import DdsTransport

        return DdsTransport(**options)
    raise SpecError(f"transport {kind!r}: expected 'inproc' or 'dds'")
