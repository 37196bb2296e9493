"""Limits on the shape and size of scenario input, checked before the schema.

A scenario is a small table: its deepest values are the points of a waypoints curve,
``agents.NAME.curve.points[i][j]``, six levels down. Input nested much deeper (a fuzzer's
``[[[[...]]]]`` thousands deep) would exhaust the recursion of the TOML parser, of pydantic
and of the error messages, so it is refused first, iteratively, with the key where it goes
too deep. Files larger than :data:`MAX_FILE_BYTES` are refused before they are read.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from typing import Any

__all__ = ["MAX_DEPTH", "MAX_FILE_BYTES", "MAX_VALUES", "check_shape", "key_part",
           "toml_nesting"]

#: Deepest nesting of tables and arrays accepted (a scenario needs 6).
MAX_DEPTH = 16
#: Largest scenario file (bytes); the bundled ones are 2 to 3 kB.
MAX_FILE_BYTES = 16 * 1024 * 1024
#: Largest number of values (tables, arrays and scalars) in a scenario.
MAX_VALUES = 1_000_000

_BARE = re.compile(r"[A-Za-z0-9_-]+")


def key_part(key: Any) -> str:
    """A key as it is written in a dotted TOML key: bare, or quoted (``"a b"``, ``""``)."""
    text = str(key)
    return text if _BARE.fullmatch(text) else json.dumps(text, ensure_ascii=False)


def _dotted(path: list[Any]) -> str:
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out = key_part(part) if not out else f"{out}.{key_part(part)}"
    return out


def _outer(path: list[Any]) -> str:
    """The key a deep value starts at: up to its first array index, at most 4 keys."""
    keys: list[Any] = []
    for part in path:
        if isinstance(part, int) or len(keys) == 4:
            break
        keys.append(part)
    return _dotted(keys)


def toml_nesting(text: str) -> tuple[int, str] | None:
    """Where a TOML text nests arrays or inline tables deeper than :data:`MAX_DEPTH`.

    A scan of the brackets outside strings and comments, for the message when the TOML
    parser runs out of recursion: the first such line and the dotted key being assigned.

    Returns
    -------
    (line, key) or None
    """
    depth = 0
    line = 1
    table = ""
    key = ""
    start = 0  # start of the current line
    i = 0
    n = len(text)
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            start = i + 1
        elif c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        elif c in "\"'":
            quote = text[i: i + 3] if text[i: i + 3] in ('"""', "'''") else c
            j = i + len(quote)
            while j < n and text[j: j + len(quote)] != quote:
                if text[j] == "\\" and c == '"':
                    j += 1
                elif text[j] == "\n":
                    line += 1
                j += 1
            i = j + len(quote)
            continue
        elif c in "[{":
            if depth == 0 and c == "[" and not text[start:i].strip():
                end = text.find("\n", i)
                table = text[i: end if end >= 0 else n].strip().strip("[]").strip()
                i = end if end >= 0 else n
                continue
            if depth == 0:
                key = text[start:i].split("=")[0].strip()
            depth += 1
            if depth > MAX_DEPTH:
                return line, f"{table}.{key}" if table else key
        elif c in "]}":
            depth = max(0, depth - 1)
        i += 1
    return None


def check_shape(data: Any) -> tuple[str, str] | None:
    """The first problem of shape in a scenario dict, as (key, message), or None.

    Walks the data without recursion: nesting deeper than :data:`MAX_DEPTH`, more than
    :data:`MAX_VALUES` values, or keys that are not strings.
    """
    stack: list[tuple[Any, list[Any]]] = [(data, [])]
    count = 0
    while stack:
        node, path = stack.pop()
        count += 1
        if count > MAX_VALUES:
            return (_dotted(path) or "scenario",
                    f"too large: more than {MAX_VALUES:,} values in the scenario")
        if len(path) > MAX_DEPTH:
            return (_outer(path) or "scenario",
                    f"nested too deeply: arrays or tables more than {MAX_DEPTH} levels deep "
                    "(a scenario needs at most 6)")
        if isinstance(node, Mapping):
            for k, v in node.items():
                if not isinstance(k, str):
                    return (_dotted(path) or "scenario",
                            f"keys must be strings, got {type(k).__name__} {k!r:.40}")
                stack.append((v, [*path, k]))
        elif isinstance(node, list | tuple):
            for i, v in enumerate(node):
                stack.append((v, [*path, i]))
    return None
