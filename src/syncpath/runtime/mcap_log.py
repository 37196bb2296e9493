"""MCAP logs of the topics, in the form ``ros2 bag`` writes (readable by ROS 2, Foxglove).

:class:`McapRecorder` writes an MCAP file with

* profile ``ros2``;
* one schema per message type: name ``pkg/msg/Name``, encoding ``ros2msg``, data the
  complete concatenated ``.msg`` definition
  (:func:`~syncpath.runtime.ros_types.full_definition`);
* one channel per topic: the ROS 2 topic name (``/syncpath/arm/odom``, not the DDS name),
  message encoding ``cdr``;
* one message record per sample: its CDR bytes (:func:`~syncpath.runtime.codec.encode`,
  the bytes of :func:`~syncpath.runtime.wire.to_cdr`), ``log_time`` = when it was
  recorded and ``publish_time`` = when it was sent (both in nanoseconds since the Unix
  epoch under a wall clock, or of simulated time under a lockstep clock), and a
  per-channel sequence number.

The file is written under a temporary name in the same directory (``.NAME.part``) and
renamed to its name by :meth:`McapRecorder.close`, after the summary and footer are
written and the data is flushed to disk. Use the recorder as a context manager (or close it
in a ``finally``) so that an exception or ``KeyboardInterrupt`` still leaves a complete file;
a process that turns SIGTERM into ``SystemExit`` gets the same. A recorder killed outright
(SIGKILL, power loss) leaves the ``.part`` file: every chunk completed before the kill is in
it, and MCAP's recovery tools (``mcap recover``) can rewrite it into a complete file.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from mcap.writer import CompressionType
from mcap.writer import Writer as _McapWriter

from syncpath.errors import SpecError
from syncpath.runtime.clock import Clock, wall_clock
from syncpath.runtime.codec import encode
from syncpath.runtime.ros_types import NS_PER_S, full_definition, ros_type_name
from syncpath.runtime.topics import ros_topic_name
from syncpath.runtime.transport import DEFAULT_DEPTH, Reader, Transport

__all__ = ["McapRecorder"]

_COMPRESSION = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}


def _library() -> str:
    try:
        from importlib.metadata import version

        return f"syncpath {version('syncpath')}"
    except Exception:  # not installed as a distribution (running from a source tree)
        return "syncpath"


class McapRecorder:
    """Records messages of any topic into one MCAP file (ROS 2 profile).

    Parameters
    ----------
    path : str or path-like
        The MCAP file to write (``.mcap``).
    clock : callable
        Time (s) used as ``log_time`` when none is given: Unix time by default, simulated
        time under lockstep.
    compression : {"zstd", "lz4", "none"}
        Chunk compression (default zstd, which ``ros2 bag`` and Foxglove read).
    chunk_size : int
        Bytes of messages per chunk (default 1 MiB); a killed recorder loses at most the
        last, unfinished chunk.
    overwrite : bool
        Replace an existing file at ``path`` when closing (default: refuse at start).

    Raises
    ------
    SpecError
        If the file exists (without ``overwrite``), its directory does not exist or cannot
        be written, or an option is invalid.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        clock: Clock = wall_clock,
        compression: str = "zstd",
        chunk_size: int = 1024 * 1024,
        overwrite: bool = False,
    ) -> None:
        self.path = Path(path)
        if compression not in _COMPRESSION:
            raise SpecError(f"MCAP compression {compression!r}: expected zstd, lz4 or none")
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1024:
            raise SpecError(f"MCAP chunk size {chunk_size!r}: expected an integer >= 1024 bytes")
        if self.path.exists() and not overwrite:
            raise SpecError(f"record file {str(self.path)!r} exists: expected a new file name")
        if not self.path.parent.is_dir():
            raise SpecError(f"record file {str(self.path)!r}: directory does not exist")
        self._part = self.path.with_name(f".{self.path.name}.{os.getpid()}.part")
        try:
            self._file = open(self._part, "xb")
        except OSError as exc:
            raise SpecError(
                f"record file {str(self.path)!r}: cannot write ({exc.strerror})"
            ) from None
        self._clock = clock
        self._writer = _McapWriter(
            self._file, chunk_size=chunk_size, compression=_COMPRESSION[compression]
        )
        self._writer.start(profile="ros2", library=_library())
        self._schemas: dict[type, int] = {}
        self._channels: dict[str, tuple[int, type]] = {}
        self._sequence: dict[int, int] = {}
        self._readers: list[Reader] = []
        self.messages = 0
        self._closed = False

    # writing

    def _channel(self, topic: str, msg_type: type) -> int:
        entry = self._channels.get(topic)
        if entry is not None:
            channel, known = entry
            if known is not msg_type:
                raise SpecError(
                    f"record topic {topic!r} carries {known.__name__}, got {msg_type.__name__}"
                )
            return channel
        name = ros_type_name(msg_type)
        ros_topic_name(topic)
        schema = self._schemas.get(msg_type)
        if schema is None:
            data = full_definition(msg_type).encode("utf-8")
            schema = self._writer.register_schema(name=name, encoding="ros2msg", data=data)
            self._schemas[msg_type] = schema
        channel = self._writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=schema
        )
        self._channels[topic] = (channel, msg_type)
        self._sequence[channel] = 0
        return channel

    def write(
        self,
        topic: str,
        msg: Any,
        *,
        log_time: float | None = None,
        publish_time: float | None = None,
    ) -> None:
        """Record one message.

        Parameters
        ----------
        topic : str
            ROS 2 topic name.
        msg : IdlStruct
            A message of :mod:`syncpath.runtime.ros_types`.
        log_time, publish_time : float, optional
            Seconds (Unix time, or simulated time); ``log_time`` defaults to the clock,
            ``publish_time`` to ``log_time``.

        Raises
        ------
        SpecError
            If the recorder is closed, the topic name is invalid, the message type unknown
            or different from the topic's earlier messages.
        """
        if self._closed:
            raise SpecError(f"record file {str(self.path)!r} is closed")
        channel = self._channel(topic, type(msg))
        log_s = self._clock() if log_time is None else log_time
        log_ns = round(log_s * NS_PER_S)
        pub_ns = log_ns if publish_time is None else round(publish_time * NS_PER_S)
        seq = self._sequence[channel]
        self._sequence[channel] = seq + 1
        self._writer.add_message(
            channel_id=channel, log_time=log_ns, data=encode(msg), publish_time=pub_ns, sequence=seq
        )
        self.messages += 1

    # recording from a transport

    def subscribe(
        self, transport: Transport, topic: str, msg_type: type, *, depth: int = DEFAULT_DEPTH
    ) -> Reader:
        """Make a reader of ``topic`` whose messages :meth:`poll` records."""
        reader = transport.reader(topic, msg_type, depth=depth)
        self._readers.append(reader)
        return reader

    def record_from(self, reader: Reader) -> Reader:
        """Record what a reader made by the caller receives (one with reliable delivery,
        say); :meth:`poll` takes from it like from the readers of :meth:`subscribe`."""
        self._readers.append(reader)
        return reader

    def poll(self) -> int:
        """Record every message the subscribed readers received; returns how many."""
        n = 0
        for reader in self._readers:
            for msg in reader.take():
                self.write(reader.topic, msg)
                n += 1
        return n

    # closing

    def close(self) -> Path:
        """Finish the file (summary, footer), flush it to disk and give it its name.

        Idempotent. The readers made by :meth:`subscribe` are closed too.

        Returns
        -------
        Path
            The file written.
        """
        if self._closed:
            return self.path
        self._closed = True
        for reader in self._readers:
            reader.close()
        try:
            self._writer.finish()
            self._file.flush()
            os.fsync(self._file.fileno())
        finally:
            self._file.close()
        os.replace(self._part, self.path)
        return self.path

    def __enter__(self) -> McapRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
