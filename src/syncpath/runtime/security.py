"""Message authentication of ``TangentialState`` and the checks a receiver applies.

**Key.** A launch shares one secret key among its nodes: :func:`fresh_key` makes a random
one per launch, or :func:`load_key` reads it from a *key file*: hexadecimal text, at least
64 hex digits (32 bytes of key), upper or lower case; ASCII whitespace anywhere (a trailing
newline, line breaks) is ignored, nothing else is allowed. Create one with
``python -c "import secrets; print(secrets.token_hex(32))" > key.hex`` and keep it private
(``chmod 600``), or with :func:`write_key`. Hex text was chosen over raw bytes because an
editor or ``echo`` that adds a newline to a raw key file changes the key without a sign.

**Tag.** ``tag`` = the first 16 bytes of HMAC-SHA256(key, layout) where *layout* is the
concatenation of (little endian, no padding):

==============  =====  ========================================================
field           bytes  encoding
==============  =====  ========================================================
context         27     the ASCII text ``syncpath.TangentialState.v1``
stamp.sec       4      int32
stamp.nanosec   4      uint32
len(sender)     4      uint32, the number of UTF-8 bytes of ``sender``
sender          n      UTF-8, no terminating NUL
seq             4      uint32
eta             8      IEEE 754 binary64
eta_dot         8      IEEE 754 binary64
v               8      IEEE 754 binary64
length          8      IEEE 754 binary64
==============  =====  ========================================================

(75 + n bytes; Python: ``b"syncpath.TangentialState.v1" + struct.pack("<iII", sec,
nanosec, n) + sender + struct.pack("<Idddd", seq, eta, eta_dot, v, length)``.)

**Receive checks.** :class:`ReceiveFilter` accepts a message only if all of these hold, in
this order, and counts each rejection under the first reason that applies:

1. ``bad_tag``: the tag verifies with the key (forged, tampered, other key);
2. ``wrong_sender``: ``sender`` is the agent that owns the topic;
3. ``non_finite``: ``eta``, ``eta_dot``, ``v`` and ``length`` are finite;
4. ``malformed``: ``stamp.nanosec < 10^9`` and ``length > 0``;
5. ``replayed``: ``seq`` is greater than the last accepted ``seq`` of that sender;
6. ``future``: the stamp is at most ``future_tolerance`` ahead of the receiver's clock;
7. ``stale``: the stamp is at most ``timeout`` behind the receiver's clock.
"""

from __future__ import annotations

import functools
import hashlib
import hmac
import math
import os
import secrets
import stat
import struct
from collections.abc import Iterable, Mapping
from pathlib import Path

from syncpath.errors import SpecError
from syncpath.runtime.clock import Clock, wall_clock
from syncpath.runtime.ros_types import NS_PER_S, TAG_SIZE, TangentialState, time_to_ns

__all__ = [
    "KEY_MIN_BYTES",
    "REJECT_REASONS",
    "ReceiveFilter",
    "compute_tag",
    "fresh_key",
    "load_key",
    "sign",
    "tag_layout",
    "verify_tag",
    "write_key",
]

#: Minimum key size (bytes): the output size of SHA-256.
KEY_MIN_BYTES = 32
_KEY_FILE_MAX_BYTES = 64 * 1024
_CONTEXT = b"syncpath.TangentialState.v1"
_HEAD = struct.Struct("<iII")
_TAIL = struct.Struct("<Idddd")

#: Rejection reasons of :class:`ReceiveFilter`, in the order they are checked.
REJECT_REASONS = (
    "bad_tag",
    "wrong_sender",
    "non_finite",
    "malformed",
    "replayed",
    "future",
    "stale",
)


# --- keys -------------------------------------------------------------------------------------


def _check_key(key: object) -> bytes:
    if not isinstance(key, bytes | bytearray):
        raise SpecError(f"key of type {type(key).__name__}: expected bytes")
    if len(key) < KEY_MIN_BYTES:
        raise SpecError(f"key of {len(key)} bytes: expected at least {KEY_MIN_BYTES}")
    return bytes(key)


def fresh_key() -> bytes:
    """A new random key of 32 bytes from the operating system's CSPRNG (one per launch)."""
    return secrets.token_bytes(KEY_MIN_BYTES)


def load_key(path: str | os.PathLike[str]) -> bytes:
    """Read a key file: hex text of at least 64 digits (32 bytes), whitespace ignored.

    Parameters
    ----------
    path : str or path-like
        The key file.

    Returns
    -------
    bytes
        The key (at least 32 bytes).

    Raises
    ------
    SpecError
        If the file cannot be read, is empty, larger than 64 KiB, holds anything other than
        hex digits and whitespace, an odd number of digits, or fewer than 32 bytes of key.
        The message names the file.
    """
    p = Path(path)
    try:
        # opened without blocking and refused unless a regular file: a FIFO would wait for
        # a writer for ever, a device could be read without end
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                raise SpecError(f"key file {str(p)!r}: not a regular file")
            raw = f.read(_KEY_FILE_MAX_BYTES + 1)
    except OSError as exc:
        raise SpecError(f"key file {str(p)!r}: cannot read it ({exc.strerror or exc})") from None
    if len(raw) > _KEY_FILE_MAX_BYTES:
        raise SpecError(f"key file {str(p)!r}: larger than 64 KiB, expected a short hex text")
    digits = b"".join(raw.split())  # bytes.split() splits on ASCII whitespace
    if not digits:
        raise SpecError(
            f"key file {str(p)!r} is empty: expected at least {2 * KEY_MIN_BYTES} hex digits "
            f"({KEY_MIN_BYTES} bytes)"
        )
    bad = next((c for c in digits if chr(c) not in "0123456789abcdefABCDEF"), None)
    if bad is not None:
        shown = repr(chr(bad)) if 32 <= bad < 127 else f"byte 0x{bad:02x}"
        raise SpecError(
            f"key file {str(p)!r}: found {shown}, expected hexadecimal text (digits 0-9, a-f) "
            "and whitespace only"
        )
    if len(digits) % 2:
        raise SpecError(f"key file {str(p)!r}: {len(digits)} hex digits, expected an even number")
    key = bytes.fromhex(digits.decode("ascii"))
    if len(key) < KEY_MIN_BYTES:
        raise SpecError(
            f"key file {str(p)!r} holds {len(key)} bytes of key: expected at least "
            f"{KEY_MIN_BYTES} ({2 * KEY_MIN_BYTES} hex digits)"
        )
    return key


def write_key(path: str | os.PathLike[str], key: bytes) -> Path:
    """Write ``key`` as a key file (hex text and a newline), readable by its owner only.

    The file must not exist yet (it is created exclusively, mode 0600).

    Raises
    ------
    SpecError
        If the key is shorter than 32 bytes, the file exists or cannot be created.
    """
    key = _check_key(key)
    p = Path(path)
    try:
        fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        raise SpecError(f"key file {str(p)!r} exists already: expected a new file name") from None
    except OSError as exc:
        raise SpecError(f"key file {str(p)!r}: cannot create it ({exc.strerror or exc})") from None
    with os.fdopen(fd, "w", encoding="ascii") as f:
        f.write(key.hex() + "\n")
    return p


# --- tags -------------------------------------------------------------------------------------


def tag_layout(msg: TangentialState) -> bytes:
    """The canonical bytes the tag authenticates (every field but ``tag``; see the module).

    Raises
    ------
    SpecError
        If a field does not fit its wire type (e.g. ``seq`` outside uint32).
    """
    sender = msg.sender.encode("utf-8")
    try:
        head = _HEAD.pack(msg.stamp.sec, msg.stamp.nanosec, len(sender))
        tail = _TAIL.pack(msg.seq, msg.eta, msg.eta_dot, msg.v, msg.length)
    except struct.error as exc:
        raise SpecError(
            f"TangentialState from {msg.sender!r}: field out of range ({exc})"
        ) from None
    return _CONTEXT + head + sender + tail


@functools.lru_cache(maxsize=8)
def _keyed_mac(key: bytes) -> hmac.HMAC:
    """HMAC-SHA256 state after the key (copied per message: saves hashing the key pads)."""
    return hmac.new(_check_key(key), digestmod=hashlib.sha256)


def compute_tag(key: bytes, msg: TangentialState) -> bytes:
    """The 16-byte tag of ``msg`` under ``key``: HMAC-SHA256 of :func:`tag_layout`, truncated."""
    mac = _keyed_mac(bytes(_check_key(key))).copy()
    mac.update(tag_layout(msg))
    return mac.digest()[:TAG_SIZE]


def sign(key: bytes, msg: TangentialState) -> TangentialState:
    """Set ``msg.tag`` to its tag under ``key`` and return ``msg`` (for chaining)."""
    msg.tag = compute_tag(key, msg)
    return msg


def verify_tag(key: bytes, msg: TangentialState) -> bool:
    """Whether ``msg.tag`` is its tag under ``key`` (constant-time comparison)."""
    tag = msg.tag
    if not isinstance(tag, bytes | bytearray) or len(tag) != TAG_SIZE:
        return False
    try:
        expected = compute_tag(key, msg)
    except SpecError:
        return False
    return hmac.compare_digest(expected, bytes(tag))


# --- receive checks ---------------------------------------------------------------------------


class ReceiveFilter:
    """The checks a controller applies to every ``TangentialState`` it receives.

    Parameters
    ----------
    key : bytes
        The launch's key (at least 32 bytes).
    senders : mapping of str to str
        Topic -> the one agent allowed to send on it, e.g.
        ``{"/syncpath/vehicle/tangential": "vehicle"}``.
    timeout : float
        Messages whose stamp is older than this, by the receiver's clock, are ``stale``
        (s, > 0; the scenario's ``[network] timeout``).
    clock : callable, optional
        Returns the receiver's time (s) in the time base of the stamps: simulated time
        under a lockstep clock, Unix time under a wall clock (default :func:`wall_clock`).
    future_tolerance : float
        How far ahead of the receiver's clock a stamp may be (s, >= 0). The default, 10 ms
        (ten periods at 1 kHz), covers the reading of the clock after the sender's on one
        host and the synchronization error of hosts kept in step by NTP/PTP on one LAN. A
        lockstep receiver's clock shows the sender's instant exactly, so 0 works there.

    Notes
    -----
    The reasons and their order are in the module docstring and :data:`REJECT_REASONS`. Only
    accepted messages change the state (the last ``seq`` per sender); a rejected one never
    reaches the caller of :meth:`filter` and leaves no trace other than its count.
    ``seq`` is a uint32: at 1 kHz it wraps after 49.7 days, after which a sender's messages
    are ``replayed`` until the receiver restarts.
    """

    def __init__(
        self,
        key: bytes,
        senders: Mapping[str, str],
        *,
        timeout: float,
        clock: Clock = wall_clock,
        future_tolerance: float = 0.01,
    ) -> None:
        self._key = _check_key(key)
        if not isinstance(timeout, int | float) or not math.isfinite(timeout) or timeout <= 0:
            raise SpecError(f"receive timeout {timeout!r}: expected a positive number of seconds")
        if (
            not isinstance(future_tolerance, int | float)
            or not math.isfinite(future_tolerance)
            or future_tolerance < 0
        ):
            raise SpecError(
                f"future tolerance {future_tolerance!r}: expected a non-negative number of seconds"
            )
        self._senders = dict(senders)
        for topic, sender in self._senders.items():
            if not isinstance(sender, str) or not sender:
                raise SpecError(f"expected sender of topic {topic!r}: {sender!r} is not a name")
        self._timeout_ns = round(timeout * NS_PER_S)
        self._future_ns = round(future_tolerance * NS_PER_S)
        self._clock = clock
        self._last_seq: dict[str, int] = {}
        self._counts = dict.fromkeys(REJECT_REASONS, 0)
        self._accepted = 0

    def check(self, topic: str, msg: TangentialState) -> str | None:
        """Check one message; update the state if it is accepted.

        Returns
        -------
        str or None
            None if accepted, otherwise the rejection reason (which is counted).

        Raises
        ------
        SpecError
            If no sender is expected on ``topic`` (a wiring error of the node).
        """
        reason = self._reason(topic, msg)
        if reason is None:
            self._last_seq[msg.sender] = msg.seq
            self._accepted += 1
        else:
            self._counts[reason] += 1
        return reason

    def accept(self, topic: str, msg: TangentialState) -> bool:
        """:meth:`check` as a yes/no answer."""
        return self.check(topic, msg) is None

    def filter(self, topic: str, msgs: Iterable[TangentialState]) -> list[TangentialState]:
        """The accepted messages of ``msgs``, in order (each one checked as it comes)."""
        return [m for m in msgs if self.check(topic, m) is None]

    def _reason(self, topic: str, msg: TangentialState) -> str | None:
        try:
            expected = self._senders[topic]
        except KeyError:
            raise SpecError(
                f"receive filter: no sender expected on topic {topic!r} "
                f"(known: {', '.join(sorted(self._senders)) or 'none'})"
            ) from None
        if not isinstance(msg, TangentialState):
            raise SpecError(f"receive filter: expected a TangentialState, got {type(msg).__name__}")
        if not verify_tag(self._key, msg):
            return "bad_tag"
        if msg.sender != expected:
            return "wrong_sender"
        if not all(map(math.isfinite, (msg.eta, msg.eta_dot, msg.v, msg.length))):
            return "non_finite"
        if msg.stamp.nanosec >= NS_PER_S or msg.length <= 0.0:
            return "malformed"
        last = self._last_seq.get(msg.sender)
        if last is not None and msg.seq <= last:
            return "replayed"
        stamp_ns = time_to_ns(msg.stamp)
        now_ns = round(self._clock() * NS_PER_S)
        if stamp_ns > now_ns + self._future_ns:
            return "future"
        if stamp_ns < now_ns - self._timeout_ns:
            return "stale"
        return None

    @property
    def counts(self) -> dict[str, int]:
        """Rejections so far by reason (a copy; every reason present, zeros included)."""
        return dict(self._counts)

    @property
    def rejected(self) -> int:
        """Total number of rejected messages (the node's ``messages_rejected``)."""
        return sum(self._counts.values())

    @property
    def accepted(self) -> int:
        """Total number of accepted messages."""
        return self._accepted

    def last_seq(self, sender: str) -> int | None:
        """The last accepted ``seq`` of ``sender``, or None before its first message."""
        return self._last_seq.get(sender)
