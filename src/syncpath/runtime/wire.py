"""Serialized form of the messages: CDR bytes exactly as Cyclone DDS puts them on the wire.

A serialized sample is a 4-byte encapsulation header followed by the XCDR1 (classic CDR)
body:

* header ``00 01 00 00``: representation ``CDR_LE`` (little endian, XCDR1), options 0;
* body: the fields in declaration order, each primitive aligned to its own size (at most 8)
  counted from the start of the body; a string is a ``uint32`` length that counts the
  terminating NUL, the UTF-8 bytes and the NUL; a sequence is a ``uint32`` element count,
  then the elements (the first one aligned to its own size only when there is one); a
  fixed array is its elements without a count (``uint8[16]`` is 16 bytes, no alignment);
* zero bytes up to a multiple of 4, as Cyclone's Python writer pads every sample (the
  options field stays 0). Every type published on a syncpath topic already ends on a
  4-byte boundary; of the types here only a bare ``Header`` can need padding.

These are the bytes a ROS 2 node exchanges with any RMW, and the ``cdr`` message encoding of
an MCAP file.
"""

from __future__ import annotations

from cyclonedds.idl import IdlStruct
from cyclonedds.idl._support import Endianness

from syncpath.errors import SpecError
from syncpath.runtime.ros_types import ros_type_name

__all__ = ["CDR_LE_HEADER", "from_cdr", "to_cdr"]

#: Encapsulation header of a little-endian XCDR1 sample.
CDR_LE_HEADER = b"\x00\x01\x00\x00"
_XCDR1_IDS = (0x0000, 0x0001)  # CDR_BE, CDR_LE


def to_cdr(msg: IdlStruct) -> bytes:
    """Serialize a message to its wire bytes (header, little-endian XCDR1 body, padding).

    Parameters
    ----------
    msg : IdlStruct
        An instance of one of the classes of :mod:`syncpath.runtime.ros_types`.

    Returns
    -------
    bytes
        The sample as Cyclone DDS sends it, a multiple of 4 bytes long.

    Raises
    ------
    SpecError
        If ``msg`` is not of a known message type, or a field does not fit its type (for
        example a ``tag`` that is not 16 bytes or an integer out of range).
    """
    name = ros_type_name(type(msg))
    try:
        data = msg.serialize(endianness=Endianness.Little, use_version_2=False)
    except Exception as exc:  # cyclonedds raises bare Exception, struct.error, TypeError...
        raise SpecError(f"cannot serialize {name}: {exc}") from exc
    return data + bytes(-len(data) % 4)


def from_cdr(data: bytes | bytearray | memoryview, msg_type: type[IdlStruct]) -> IdlStruct:
    """Deserialize wire bytes (with their encapsulation header) into a message.

    Accepts both byte orders of XCDR1, as any DDS reader must.

    Raises
    ------
    SpecError
        If ``msg_type`` is unknown, the header is not XCDR1, or the bytes are not a valid
        sample of that type.
    """
    name = ros_type_name(msg_type)
    raw = bytes(data)
    if len(raw) < 4:
        raise SpecError(f"{name} sample of {len(raw)} bytes: expected at least a 4-byte header")
    rep_id = int.from_bytes(raw[:2], "big")
    if rep_id not in _XCDR1_IDS:
        raise SpecError(
            f"{name} sample with representation 0x{rep_id:04x}: expected XCDR1 "
            "(0x0000 big endian or 0x0001 little endian)"
        )
    try:
        return msg_type.deserialize(raw)
    except Exception as exc:  # truncated data, bad UTF-8, lengths past the end...
        raise SpecError(f"invalid {name} sample ({len(raw)} bytes): {exc}") from exc
