"""The plan of a message type for the XCDR1 codec (:mod:`syncpath.runtime.codec`).

A plan is derived once per type and byte order from the annotations of its
:class:`~cyclonedds.idl.IdlStruct` dataclass (``typing.get_type_hints``): the fields of
the type and of the structs nested in it are flattened, depth first, into *leaves*:
primitives (``int32``, ``uint32``, ``uint8``, ``float64``, ... and Python's ``int``,
``float``, ``bool``), strings, sequences and fixed arrays (of primitives, strings or
structs; ``uint8[N]`` is ``bytes``). Consecutive primitives form a *run*, also across the
boundaries of nested structs (a ``Twist`` is one run of 6 doubles).

Alignment in XCDR1 counts from the end of the 4-byte header, at most 8, so it depends on
the offset modulo 8, which is only known at run time after a string or a sequence. Each run
therefore has one :class:`struct.Struct` per phase (absolute offset modulo 8) with all its
padding, the leading padding included, as ``x`` bytes; the codec picks ``table[pos & 7]``.
Fields are read with :func:`operator.attrgetter` over the leaves' dotted paths (one C
call per run), and a decoded message is built from the flat list of leaf values by a list
of constructor calls in post order, each with an :func:`operator.itemgetter` of its
fields' positions. Sequences and arrays of structs use the plan of the element type.

Nothing is generated as source code: a plan is data (tuples of ops). Only final
(non-appendable, non-mutable) structs without bounds are planned, since the XCDR1 of the
others differs; a type with anything else is refused (``TypeError``) when its plan is made.
"""

from __future__ import annotations

import dataclasses
import struct
import typing
from operator import attrgetter, itemgetter
from typing import Any

from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types as idl_types

__all__ = [
    "ARR_BYTES",
    "ARR_PRIM",
    "ARR_STR",
    "ARR_STRUCT",
    "MIN_STRING",
    "RUN",
    "RUN1",
    "SEQ_PRIM",
    "SEQ_STR",
    "SEQ_STRUCT",
    "STR",
    "Plan",
    "SeqStructs",
    "plan_for",
]

# IDL primitive name -> (struct code, size in bytes); Python's plain types as cyclonedds maps them
_PRIMITIVES: dict[object, tuple[str, int]] = {
    "int8": ("b", 1),
    "uint8": ("B", 1),
    "byte": ("B", 1),
    "int16": ("h", 2),
    "uint16": ("H", 2),
    "int32": ("i", 4),
    "uint32": ("I", 4),
    "int64": ("q", 8),
    "uint64": ("Q", 8),
    "float32": ("f", 4),
    "float64": ("d", 8),
    int: ("q", 8),
    float: ("d", 8),
    bool: ("?", 1),
}
MIN_STRING = 5  # bytes of the shortest string: a uint32 length and the NUL

# op kinds
RUN, RUN1, STR, SEQ_PRIM, SEQ_STR, SEQ_STRUCT = range(6)
ARR_BYTES, ARR_PRIM, ARR_STR, ARR_STRUCT = range(6, 10)


# --- field kinds ------------------------------------------------------------------------------


def _kind(hint: Any, where: str) -> tuple:
    """``("prim", code, size)``, ``("str",)``, ``("struct", cls)``, ``("seq", kind)`` or
    ``("array", kind, n)`` of a field's annotation."""
    if hint is str:
        return ("str",)
    if hint in _PRIMITIVES:
        return ("prim", *_PRIMITIVES[hint])
    if isinstance(hint, type) and issubclass(hint, IdlStruct):
        return ("struct", hint)
    if typing.get_origin(hint) is typing.Annotated:
        meta = typing.get_args(hint)[1]
        if isinstance(meta, str) and meta in _PRIMITIVES:
            return ("prim", *_PRIMITIVES[meta])
        if isinstance(meta, idl_types.sequence) and meta.max_length is None:
            sub = _kind(meta.subtype, where)
            if sub[0] in ("prim", "str", "struct"):
                return ("seq", sub)
        if isinstance(meta, idl_types.array):
            sub = _kind(meta.subtype, where)
            if sub[0] in ("prim", "str", "struct"):
                return ("array", sub, meta.length)
    raise TypeError(f"field {where}: type {hint!r} is not supported by the XCDR1 codec")


# --- plans ------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Plan:
    """How to encode and decode one type in one byte order.

    ``enc`` holds ``(kind, getter, a, b, info)`` and ``dec`` ``(kind, a, b, c, path)`` per
    leaf op (what ``a``, ``b``, ``c`` are depends on the kind, see :func:`_make_plan`);
    ``builds`` ``(cls, itemgetter, n_fields)`` per struct of the tree, in post order (the
    last one is the message); ``flat`` when the type has no nested struct (it is then
    ``cls(*leaf_values)``).
    """

    cls: type
    enc: tuple
    dec: tuple
    builds: tuple
    flat: bool
    min_size: int  # a lower bound of the body's size in bytes (padding left out)


_CACHE: dict[tuple[type, str], Plan] = {}
_CACHED_COUNTS = 256  # sequences of primitives up to this length keep their Struct


def _run_table(endian: str, fields: list[tuple[str, int]]) -> tuple[struct.Struct, ...]:
    """One Struct per phase of the absolute offset (modulo 8), with all padding as ``x``.

    The body starts after the 4-byte header, so absolute offset ``p`` is body offset
    ``p - 4``, the one alignment counts from.
    """
    table = []
    for phase in range(8):
        pos = (phase - 4) % 8
        fmt = [endian]
        for code, size in fields:
            pad = -pos % min(size, 8)
            fmt.append("x" * pad + code)
            pos += pad + size
        table.append(struct.Struct("".join(fmt)))
    return tuple(table)


def _u32_table(endian: str) -> tuple[struct.Struct, ...]:
    """The uint32 length of a string or sequence with its padding to 4, per offset modulo 4."""
    return tuple(struct.Struct(endian + "x" * (-p % 4) + "I") for p in range(4))


class SeqStructs(dict):
    """Struct of a sequence of ``n`` primitives at phase ``p`` (key ``p | n << 3``), made on
    first use: for encoding the count, its padding, the elements' padding and the elements;
    for decoding the elements' padding and the elements."""

    def __init__(self, endian: str, code: str, size: int, with_count: bool) -> None:
        super().__init__()
        self.endian, self.code, self.size, self.with_count = endian, code, size, with_count

    def get_struct(self, key: int) -> struct.Struct:
        s = self.get(key)
        if s is None:
            phase, n = key & 7, key >> 3
            pos = (phase - 4) % 8
            fmt = self.endian
            if self.with_count:
                pad = -pos % 4
                fmt += "x" * pad + "I"
                pos += pad + 4
            if n:
                fmt += "x" * (-pos % min(self.size, 8)) + f"{n}{self.code}"
            s = struct.Struct(fmt)
            if n <= _CACHED_COUNTS:
                self[key] = s
        return s


def _flatten(cls: type, prefix: str, leaves: list, nodes: list, active: tuple) -> int:
    """Append the leaves of ``cls`` (path, kind) and its struct nodes (cls, args) in post order."""
    if cls in active:
        raise TypeError(f"type {cls.__name__} contains itself: not supported by the XCDR1 codec")
    if cls.__idl_annotations__.get("extensibility", "final") != "final":
        raise TypeError(f"type {cls.__name__} is not final: not supported by the XCDR1 codec")
    hints = typing.get_type_hints(cls, include_extras=True)
    args = []
    for f in dataclasses.fields(cls):
        path = prefix + f.name
        kind = _kind(hints[f.name], f"{cls.__name__}.{f.name}")
        if kind[0] == "struct":
            args.append(("node", _flatten(kind[1], path + ".", leaves, nodes, (*active, cls))))
        else:
            leaves.append((path, kind))
            args.append(("leaf", len(leaves) - 1))
    nodes.append((cls, args))
    return len(nodes) - 1


def plan_for(cls: type, endian: str = "<") -> Plan:
    """The plan of ``cls`` in byte order ``endian`` (``"<"`` or ``">"``), made on first use."""
    plan = _CACHE.get((cls, endian))
    if plan is None:
        plan = _make_plan(cls, endian)
        _CACHE[(cls, endian)] = plan
    return plan


def _make_plan(cls: type, endian: str) -> Plan:
    leaves: list = []
    nodes: list = []
    _flatten(cls, "", leaves, nodes, ())
    u32 = _u32_table(endian)
    enc: list[tuple] = []
    dec: list[tuple] = []
    min_size = 0
    i = 0
    while i < len(leaves):
        path, kind = leaves[i]
        if kind[0] == "prim":  # a run of primitives, as long as it goes
            j = i
            while j < len(leaves) and leaves[j][1][0] == "prim":
                j += 1
            run = leaves[i:j]
            fields = [(k[1], k[2]) for _, k in run]
            paths = [p for p, _ in run]
            table = _run_table(endian, fields)
            min_size += sum(s for _, s in fields)
            info = tuple((p, endian + k[1]) for p, k in run)
            if len(run) == 1:
                enc.append((RUN1, attrgetter(path), table, None, info))
            else:
                enc.append((RUN, attrgetter(*paths), table, None, info))
            dec.append((RUN, table, None, None, ", ".join(paths)))
            i = j
            continue
        get = attrgetter(path)
        if kind[0] == "str":
            enc.append((STR, get, u32, None, path))
            dec.append((STR, u32[0], None, None, path))
            min_size += MIN_STRING
        elif kind[0] == "seq":
            sub = kind[1]
            min_size += 4
            if sub[0] == "prim":
                code, size = sub[1], sub[2]
                enc.append((SEQ_PRIM, get, SeqStructs(endian, code, size, True), None, path))
                dec.append((SEQ_PRIM, u32[0], SeqStructs(endian, code, size, False), size,
                            path))
            elif sub[0] == "str":
                enc.append((SEQ_STR, get, u32, None, path))
                dec.append((SEQ_STR, u32[0], None, None, path))
            else:
                subplan = plan_for(sub[1], endian)
                enc.append((SEQ_STRUCT, get, u32, subplan, path))
                dec.append((SEQ_STRUCT, u32[0], subplan, max(subplan.min_size, 1), path))
        else:  # a fixed array: no count
            sub, n = kind[1], kind[2]
            if sub[0] == "prim" and sub[1] == "B":  # uint8[N] / byte[N] is bytes
                enc.append((ARR_BYTES, get, n, None, path))
                dec.append((ARR_BYTES, n, None, None, path))
                min_size += n
            elif sub[0] == "prim":
                table = _run_table(endian, [(sub[1], sub[2])] * n)
                enc.append((ARR_PRIM, get, table, None, (path, n, endian + sub[1])))
                dec.append((ARR_PRIM, table, None, None, path))
                min_size += n * sub[2]
            elif sub[0] == "str":
                enc.append((ARR_STR, get, u32, n, path))
                dec.append((ARR_STR, u32[0], n, None, path))
                min_size += n * MIN_STRING
            else:
                subplan = plan_for(sub[1], endian)
                enc.append((ARR_STRUCT, get, subplan, n, path))
                dec.append((ARR_STRUCT, subplan, n, None, path))
                min_size += n * subplan.min_size
        i += 1
    n_leaves = len(leaves)
    builds = []
    for node_cls, args in nodes:
        idx = [k if what == "leaf" else n_leaves + k for what, k in args]
        builds.append((node_cls, itemgetter(*idx), len(idx)))
    return Plan(cls, tuple(enc), tuple(dec), tuple(builds), len(nodes) == 1, min_size)
