"""A fast XCDR1 codec for the message types: the bytes of :mod:`syncpath.runtime.wire`, sooner.

:func:`encode` gives exactly the bytes of :func:`~syncpath.runtime.wire.to_cdr` (header
``00 01 00 00``, little-endian XCDR1 body, zeros up to a multiple of 4) and :func:`decode`
the same object as :func:`~syncpath.runtime.wire.from_cdr` (either byte order). Those two
go through cyclonedds' general serializer, which walks a tree of Python objects and calls
``struct`` once per field. Here each type gets, once, a *plan* derived from the annotations
of its dataclass (:mod:`syncpath.runtime.codec_plan`), and a message costs one ``struct``
call per run of fixed-size fields (across nested structs) plus one step per string,
sequence or array, with the offset and its alignment tracked at run time: 6-12 times
faster to encode, 4-10 times to decode (``docs/benchmarks.md``). The in-process
bus's ``"cdr"`` copies, the DDS transport and the MCAP recorder use it; ``to_cdr`` and
``from_cdr`` stay as the reference it is tested against.

Checks
------
Encoding raises :class:`~syncpath.errors.SpecError` for every value ``to_cdr`` refuses
(an integer out of its range, a non-number, a string that is not UTF-8 encodable, a
``uint8[16]`` of another length, an array of another length), naming the field and the
value. It also accepts any sized iterable where a sequence is expected (a tuple, a numpy
array), where cyclonedds refuses a numpy array of more than one element. Decoding checks
every length against the end of the data before it reads or allocates, and raises
``SpecError`` naming the field for truncated data, a string of length 0 or without its NUL
(which Cyclone's C layer refuses as well), invalid UTF-8, or a count that does not fit in
what is left; it ignores bytes after the last field (the padding, as cyclonedds does).
"""

from __future__ import annotations

import struct
from operator import attrgetter
from typing import Any

from cyclonedds.idl import IdlStruct

from syncpath.errors import SpecError
from syncpath.runtime.codec_plan import (
    ARR_BYTES,
    ARR_PRIM,
    ARR_STR,
    ARR_STRUCT,
    MIN_STRING,
    RUN,
    RUN1,
    SEQ_PRIM,
    SEQ_STR,
    SEQ_STRUCT,
    STR,
    Plan,
    plan_for,
)
from syncpath.runtime.ros_types import ros_type_name

__all__ = ["decode", "encode", "prepare"]

_HEADER_LE = b"\x00\x01\x00\x00"
_PAD = tuple(bytes(n) for n in range(8))
# byte order -> message type -> plan, for the types that passed ros_type_name
_PLANS: dict[str, dict[type, Plan]] = {"<": {}, ">": {}}
_LE_PLANS = _PLANS["<"]


class _FieldError(Exception):
    """A value (encode) or a byte range (decode) that does not fit its field."""

    def __init__(self, path: str, reason: str) -> None:
        super().__init__(path, reason)
        self.path = path
        self.reason = reason


def _known_plan(cls: Any, endian: str) -> Plan:
    """The plan of one of the message types (SpecError for any other class), kept."""
    ros_type_name(cls)
    plan = plan_for(cls, endian)
    _PLANS[endian][cls] = plan
    return plan


def prepare(msg_type: type[IdlStruct]) -> None:
    """Build and keep the plans of ``msg_type`` for both byte orders now.

    A plan is otherwise built on the type's first :func:`encode` or :func:`decode` (0.3-0.9
    ms for the ROS 2 types on the standard machine), which in a real-time node would fall
    into its first tick; the transports call this when they make a writer or a reader.

    Raises
    ------
    SpecError
        If ``msg_type`` is not one of the message types.
    """
    for endian in ("<", ">"):
        if msg_type not in _PLANS[endian]:
            _known_plan(msg_type, endian)


# --- encoding ---------------------------------------------------------------------------------


def _encode_ops(ops: tuple, msg: Any, buf: bytearray) -> None:
    """Append the bytes of ``msg`` to ``buf``, which holds the header and what precedes."""
    for kind, get, a, b, info in ops:
        if kind == RUN or kind == ARR_PRIM:  # a: Struct per phase
            buf += a[len(buf) & 7].pack(*get(msg))
        elif kind == RUN1:
            buf += a[len(buf) & 7].pack(get(msg))
        elif kind == STR:  # a: uint32 Struct per phase
            s = get(msg).encode()
            buf += a[len(buf) & 3].pack(len(s) + 1)
            buf += s
            buf.append(0)
        elif kind == SEQ_PRIM:  # a: SeqStructs with the count
            v = get(msg)
            key = (len(buf) & 7) | (len(v) << 3)
            buf += (a.get(key) or a.get_struct(key)).pack(len(v), *v)
        elif kind == SEQ_STR:
            v = get(msg)
            buf += a[len(buf) & 3].pack(len(v))
            for s in v:
                s = s.encode()
                buf += a[len(buf) & 3].pack(len(s) + 1)
                buf += s
                buf.append(0)
        elif kind == SEQ_STRUCT:  # b: the element's plan
            v = get(msg)
            buf += a[len(buf) & 3].pack(len(v))
            for e in v:
                _encode_ops(b.enc, e, buf)
        elif kind == ARR_BYTES:  # a: length
            v = get(msg)
            if len(v) != a:
                raise _FieldError(info, f"expected {a} bytes, got {len(v)}")
            buf.extend(v)
        elif kind == ARR_STR:  # b: length
            v = get(msg)
            if len(v) != b:
                raise _FieldError(info, f"expected {b} strings, got {len(v)}")
            for s in v:
                s = s.encode()
                buf += a[len(buf) & 3].pack(len(s) + 1)
                buf += s
                buf.append(0)
        else:  # ARR_STRUCT; a: the element's plan, b: length
            v = get(msg)
            if len(v) != b:
                raise _FieldError(info, f"expected {b} elements, got {len(v)}")
            for e in v:
                _encode_ops(a.enc, e, buf)


def _diagnose(ops: tuple, msg: Any, prefix: str = "") -> tuple[str, str]:
    """(path, reason) of the first field of ``msg`` the ops cannot encode (reason "" if none).

    The slow path of :func:`encode`, taken only after it failed: each field, and each element
    of a sequence or array, is checked alone.
    """
    for kind, get, a, b, info in ops:
        if kind == RUN or kind == RUN1:
            for path, fmt in info:
                bad = _check_value(prefix + path, attrgetter(path), msg, _pack_one(fmt))
                if bad:
                    return bad
            continue
        where = prefix + (info[0] if kind == ARR_PRIM else info)
        try:
            v = get(msg)
        except Exception as exc:  # a missing attribute on the way
            return where, f"{type(exc).__name__}: {exc}"
        if kind == STR:
            bad = _check_value(where, lambda x: x, v, _encode_str)
            if bad:
                return bad
            continue
        try:
            n = len(v)
        except TypeError as exc:
            return where, _why(v, exc)
        expected = {ARR_BYTES: a, ARR_PRIM: info[1], ARR_STR: b, ARR_STRUCT: b}.get(kind)
        if expected is not None and n != expected:
            return where, f"expected {expected} elements, got {n}"
        if n > 0xFFFFFFFF:
            return where, f"{n} elements: expected at most 2^32 - 1"
        if kind == ARR_BYTES:
            exc = _fails(bytearray().extend, v)
            if exc:
                return where, _why(v, exc)
            continue
        if kind == SEQ_PRIM:
            check = _pack_one(a.endian + a.code)
        elif kind == ARR_PRIM:
            check = _pack_one(info[2])
        elif kind == SEQ_STR or kind == ARR_STR:
            check = _encode_str
        else:
            sub = b if kind == SEQ_STRUCT else a
            check = None
        for i, e in enumerate(v):
            if check is not None:
                bad = _check_value(f"{where}[{i}]", lambda x: x, e, check)
            else:
                bad = _diagnose(sub.enc, e, f"{where}[{i}].")
                bad = bad if bad[1] else None
            if bad:
                return bad
    return prefix, ""


_INT_RANGES = {c: (-(2 ** (8 * n - 1)), 2 ** (8 * n - 1) - 1) for c, n in (("b", 1), ("h", 2),
                                                                              ("i", 4), ("q", 8))}
_INT_RANGES.update({c: (0, 2 ** (8 * n) - 1) for c, n in (("B", 1), ("H", 2), ("I", 4), ("Q", 8))})


def _pack_one(fmt: str) -> Any:
    """A check of one value: struct's error, with the range for integers."""

    def check(x: Any) -> None:
        try:
            struct.pack(fmt, x)
        except struct.error as exc:
            if fmt[-1] not in _INT_RANGES or not isinstance(x, int):
                raise
            lo, hi = _INT_RANGES[fmt[-1]]
            raise ValueError(f"expected an integer in [{lo}, {hi}]") from exc

    return check


def _encode_str(x: Any) -> None:
    x.encode()


def _fails(fn: Any, *args: Any) -> Exception | None:
    try:
        fn(*args)
    except Exception as exc:
        return exc
    return None


def _check_value(where: str, get: Any, obj: Any, check: Any) -> tuple[str, str] | None:
    try:
        v = get(obj)
    except Exception as exc:  # a missing attribute on the way
        return where, f"{type(exc).__name__}: {exc}"
    exc = _fails(check, v)
    return None if exc is None else (where, _why(v, exc))


def _why(value: Any, exc: Exception) -> str:
    text = repr(value)
    if len(text) > 80:
        text = text[:77] + "..."
    return f"{text} does not fit: {exc}"


def encode(msg: IdlStruct) -> bytes:
    """Serialize a message to its wire bytes: the bytes of :func:`~syncpath.runtime.wire.to_cdr`.

    Parameters
    ----------
    msg : IdlStruct
        An instance of one of the classes of :data:`~syncpath.runtime.ros_types.MESSAGE_TYPES`.

    Returns
    -------
    bytes
        Header ``00 01 00 00``, the little-endian XCDR1 body, zeros up to a multiple of 4.

    Raises
    ------
    SpecError
        If ``msg`` is not of a known message type, or a field's value does not fit its type
        (the message names the field, its value and why).
    """
    cls = type(msg)
    plan = _LE_PLANS.get(cls)
    if plan is None:
        plan = _known_plan(cls, "<")
    buf = bytearray(_HEADER_LE)
    try:
        _encode_ops(plan.enc, msg, buf)
    except Exception as exc:
        path, reason = _diagnose(plan.enc, msg)
        if not reason:  # pragma: no cover - an op that fails in the message fails alone too
            path, reason = "?", f"{type(exc).__name__}: {exc}"
        raise SpecError(f"cannot serialize {ros_type_name(cls)}: field {path}: {reason}") from None
    buf += _PAD[-len(buf) & 3]
    return bytes(buf)


# --- decoding ---------------------------------------------------------------------------------


def _bad_str(data: bytes, p: int, n: int, path: str) -> _FieldError:
    """Why the string of ``n`` bytes whose length is at byte ``p - 4`` is not valid."""
    if n == 0:
        return _FieldError(path, f"string length 0 at byte {p - 4}: expected at least 1 (the NUL)")
    if p + n > len(data):
        return _FieldError(path, f"string of {n} bytes at byte {p} runs past the end "
                    f"({len(data)} bytes)")
    return _FieldError(path, f"string at byte {p} does not end with a NUL")


def _bad_count(data: bytes, p: int, n: int, path: str) -> _FieldError:
    left = len(data) - p
    return _FieldError(path, f"count {n} at byte {p - 4} does not fit in the {left} bytes left")


def _decode_at(plan: Plan, data: bytes, pos: int) -> tuple[Any, int]:
    """The message of ``plan`` that starts at byte ``pos``, and the offset after it."""
    vals: list = []
    path = ""
    size = len(data)
    try:
        for kind, a, b, c, path in plan.dec:
            if kind == RUN:  # a: Struct per phase
                s = a[pos & 7]
                vals += s.unpack_from(data, pos)
                pos += s.size
            elif kind == ARR_PRIM:  # a: Struct per phase
                s = a[pos & 7]
                vals.append(list(s.unpack_from(data, pos)))
                pos += s.size
            elif kind == STR:  # a: uint32 Struct
                pos += -pos & 3
                (n,) = a.unpack_from(data, pos)
                pos += 4
                end = pos + n
                if not n or end > size or data[end - 1]:
                    raise _bad_str(data, pos, n, path)
                vals.append(data[pos : end - 1].decode())
                pos = end
            elif kind == SEQ_PRIM:  # b: SeqStructs, c: element size
                pos += -pos & 3
                (n,) = a.unpack_from(data, pos)
                pos += 4
                if n * c > size - pos:
                    raise _bad_count(data, pos, n, path)
                key = (pos & 7) | (n << 3)
                s = b.get(key) or b.get_struct(key)
                vals.append(list(s.unpack_from(data, pos)))
                pos += s.size
            elif kind == SEQ_STR or kind == ARR_STR:
                if kind == SEQ_STR:
                    pos += -pos & 3
                    (count,) = a.unpack_from(data, pos)
                    pos += 4
                    if count * MIN_STRING > size - pos:
                        raise _bad_count(data, pos, count, path)
                else:
                    count = b
                v = []
                for _ in range(count):
                    pos += -pos & 3
                    (n,) = a.unpack_from(data, pos)
                    pos += 4
                    end = pos + n
                    if not n or end > size or data[end - 1]:
                        raise _bad_str(data, pos, n, path)
                    v.append(data[pos : end - 1].decode())
                    pos = end
                vals.append(v)
            elif kind == SEQ_STRUCT or kind == ARR_STRUCT:
                if kind == SEQ_STRUCT:  # b: the element's plan, c: its minimum size
                    pos += -pos & 3
                    (count,) = a.unpack_from(data, pos)
                    pos += 4
                    if count * c > size - pos:
                        raise _bad_count(data, pos, count, path)
                    sub = b
                else:  # a: the element's plan, b: length
                    sub, count = a, b
                v = []
                for i in range(count):
                    try:
                        e, pos = _decode_at(sub, data, pos)
                    except _FieldError as exc:
                        raise _FieldError(f"{path}[{i}].{exc.path}", exc.reason) from None
                    v.append(e)
                vals.append(v)
            else:  # ARR_BYTES; a: length
                end = pos + a
                if end > size:
                    raise _FieldError(
                        path, f"{a} bytes at byte {pos} run past the end ({size} bytes)"
                    )
                vals.append(data[pos:end])
                pos = end
    except struct.error:
        raise _FieldError(path, f"the sample ends at byte {size}: truncated") from None
    except UnicodeDecodeError as exc:
        raise _FieldError(path, f"string is not UTF-8 ({exc.reason})") from None
    if plan.flat:
        return plan.cls(*vals), pos
    for cls, get, n in plan.builds:
        vals.append(cls(*get(vals)) if n > 1 else cls(get(vals)))
    return vals[-1], pos


def decode(data: bytes | bytearray | memoryview, msg_type: type[IdlStruct]) -> IdlStruct:
    """Deserialize wire bytes (with their header) into what :func:`.wire.from_cdr` gives.

    Accepts both byte orders of XCDR1 (representation ``0x0000`` big endian, ``0x0001``
    little endian); the options bytes and any bytes after the last field are ignored.

    Parameters
    ----------
    data : bytes-like
        The serialized sample, starting with its 4-byte encapsulation header.
    msg_type : type
        One of the classes of :data:`~syncpath.runtime.ros_types.MESSAGE_TYPES`.

    Returns
    -------
    IdlStruct
        A new instance of ``msg_type``.

    Raises
    ------
    SpecError
        If ``msg_type`` is unknown, the header is not XCDR1, or the bytes are not a valid
        sample of that type (truncated, a bad string or count; the message names the field).
    """
    if type(data) is not bytes:
        data = bytes(data)
    if len(data) < 4 or data[0] or data[1] > 1:
        name = ros_type_name(msg_type)
        if len(data) < 4:
            raise SpecError(
                f"{name} sample of {len(data)} bytes: expected at least a 4-byte header"
            )
        raise SpecError(
            f"{name} sample with representation 0x{data[0]:02x}{data[1]:02x}: expected XCDR1 "
            "(0x0000 big endian or 0x0001 little endian)"
        )
    endian = "<" if data[1] else ">"
    try:
        plan = _PLANS[endian].get(msg_type)
    except TypeError:  # unhashable: not a message type
        plan = None
    if plan is None:
        plan = _known_plan(msg_type, endian)
    try:
        return _decode_at(plan, data, 4)[0]
    except _FieldError as exc:
        raise SpecError(
            f"invalid {ros_type_name(msg_type)} sample ({len(data)} bytes): field {exc.path}: "
            f"{exc.reason}"
        ) from None
