"""Validators and messages shared by every table of the scenario schema.

Every problem becomes ONE readable message that names the dotted key and says what was
expected. The validators are written here rather than taken from pydantic so that the
messages read ``agents.arm.transversal_gains: expected two negative numbers, got [1.0, -1.0]``.
"""

from __future__ import annotations

import difflib
import json
import math
import numbers
import unicodedata
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Annotated, Any, ClassVar

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    model_validator,
)
from pydantic_core import PydanticCustomError

from ...errors import SpecError
from .limits import key_part

TWO_PI = 2.0 * math.pi


class ScenarioError(SpecError):
    """An invalid scenario; the message names the dotted key and says what was expected.

    Parameters
    ----------
    message : str
        What is wrong and what was expected.
    key : str, optional
        Dotted name of the offending setting (``"agents.arm.curve"``); prefixed to the
        message when given.
    """


# --------------------------------------------------------------------------- messages


def show(value: Any, limit: int = 160) -> str:
    """Render a value the way it would be written in TOML (for error messages).

    Parameters
    ----------
    value : Any
        The offending value.
    limit : int
        Longer renderings are cut and end with ``"..."``.

    Returns
    -------
    str
        Nested values deeper than 4 levels and arrays past their first 12 items are
        elided, so that huge or deeply nested input renders quickly.
    """
    text = _show(value, 4)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _show(v: Any, depth: int) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v if len(v) <= 200 else v[:200] + "...", ensure_ascii=False)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return str(v) if abs(v) < 10**30 else f"{'-' if v < 0 else ''}{abs(v)!s:.12}... " \
            f"({len(str(abs(v)))} digits)"
    if isinstance(v, list | tuple):
        if depth <= 0:
            return "[...]"
        items = [_show(x, depth - 1) for x in v[:12]]
        return "[" + ", ".join(items) + (", ..." if len(v) > 12 else "") + "]"
    if isinstance(v, Mapping):
        if depth <= 0:
            return "{...}"
        items = [f"{k} = {_show(x, depth - 1)}" for k, x in list(v.items())[:12]]
        return "{" + ", ".join(items) + (", ..." if len(v) > 12 else "") + "}"
    if v is None:
        return "nothing (None)"
    return str(v)[:200]


def did_you_mean(word: Any, options: Iterable[str]) -> str:
    """``'; did you mean "x"?'`` for the closest option, or ``""`` (difflib).

    Parameters
    ----------
    word : Any
        What was given.
    options : iterable of str
        What is allowed.
    """
    if not isinstance(word, str):
        return ""
    options = list(options)
    lower = {o.lower(): o for o in options}
    if word.lower() in lower and lower[word.lower()] != word:
        return f'; did you mean "{lower[word.lower()]}"?'
    close = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    if not close:
        close = difflib.get_close_matches(word.lower(), list(lower), n=1, cutoff=0.6)
        close = [lower[c] for c in close]
    return f'; did you mean "{close[0]}"?' if close else ""


def _err(message: str, sub: str = "") -> PydanticCustomError:
    """A validation error carrying our message; ``sub`` extends the key (".x", "[1]")."""
    return PydanticCustomError("spec", "{message}", {"message": message, "sub": sub})


def _join(key: str, sub: str) -> str:
    if not sub:
        return key
    if not key:
        return sub[1:] if sub.startswith(".") else sub
    return key + sub if sub.startswith("[") else f"{key}.{sub[1:] if sub.startswith('.') else sub}"


def _dotted(loc: Sequence[Any]) -> str:
    key = ""
    for part in loc:
        key = _join(key, f"[{part}]" if isinstance(part, int) else key_part(part))
    return key


# --------------------------------------------------------------------------- validators


def _finite(v: Any) -> float | None:
    """``float(v)`` for a finite int or float (not a bool), else None."""
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        return None
    try:
        x = float(v)
    except OverflowError:
        return None
    return x if math.isfinite(x) else None


def _need_number(v: Any, expect: str) -> float:
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise _err(f"expected {expect}, got {show(v)}")
    try:
        x = float(v)
    except OverflowError:
        raise _err(f"expected {expect}, got {show(v)} (too large)") from None
    if not math.isfinite(x):
        raise _err(f"expected {expect}, got {show(v)} (NaN and infinity are not allowed)")
    return x


def _number(expect: str, check: Callable[[float], bool] | None = None,
            optional: bool = False) -> BeforeValidator:
    def validate(v: Any) -> float | None:
        if v is None and optional:
            return None
        x = _need_number(v, expect)
        if check is not None and not check(x):
            raise _err(f"expected {expect}, got {show(v)}")
        return x

    return BeforeValidator(validate)


def _vector(n: int, expect: str, check: Callable[[float], bool] | None = None,
            optional: bool = False) -> BeforeValidator:
    def validate(v: Any) -> tuple[float, ...] | None:
        if v is None and optional:
            return None
        if not isinstance(v, list | tuple):
            raise _err(f"expected {expect}, got {show(v)}")
        if len(v) != n:
            raise _err(f"expected {expect}, got {len(v)} value{'s' * (len(v) != 1)}: {show(v)}")
        out = []
        for x in v:
            if isinstance(x, bool) or not isinstance(x, numbers.Real):
                raise _err(f"expected {expect}, got {show(v)}")
            try:
                y = float(x)
            except OverflowError:
                raise _err(f"expected {expect}, got {show(v)} (too large)") from None
            if not math.isfinite(y):
                raise _err(f"expected {expect}, got {show(v)} (NaN and infinity are not "
                           "allowed)")
            if check is not None and not check(y):
                raise _err(f"expected {expect}, got {show(v)}")
            out.append(y)
        return tuple(out)

    return BeforeValidator(validate)


def _choice(*options: str) -> BeforeValidator:
    quoted = [f'"{o}"' for o in options]
    expect = quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]

    def validate(v: Any) -> str:
        if isinstance(v, str) and v in options:
            return v
        raise _err(f"expected {expect}, got {show(v)}{did_you_mean(v, options)}")

    return BeforeValidator(validate)


def _one_line(expect: str, required: bool = False) -> BeforeValidator:
    """A one-line text: no line breaks, and no other control or format character (they
    would reach the terminal when the text is printed); not empty if ``required``."""
    def validate(v: Any) -> str:
        if not isinstance(v, str):
            raise _err(f"expected {expect}, got {show(v)}")
        if "\n" in v or "\r" in v:
            raise _err(f"expected {expect} on one line, got a text with line breaks")
        bad = next((ch for ch in v if unicodedata.category(ch) in ("Cc", "Cf", "Zl", "Zp")),
                   None)
        if bad is not None:
            raise _err(f"expected {expect} of printable characters, got one with the control "
                       f"character U+{ord(bad):04X}")
        if required and not v.strip():
            raise _err(f"expected {expect}, got an empty text")
        return v.strip()

    return BeforeValidator(validate)


def _parse(text: str, variables: list[str]) -> None:
    """Check an expression with the safe parser; raise a message without a key."""
    from ...geometry.expressions import parse_expression  # lazy: imports sympy

    try:
        parse_expression(text, variables, where="")
    except SpecError as exc:
        msg = str(exc)
        raise _err(msg[2:] if msg.startswith(": ") else msg) from None


def _expression(variables: list[str], expect: str, optional: bool = False) -> BeforeValidator:
    def validate(v: Any) -> str | None:
        if v is None and optional:
            return None
        if not isinstance(v, str):
            raise _err(f"expected {expect}, got {show(v)}")
        _parse(v, variables)
        return v

    return BeforeValidator(validate)


def _components(v: Any) -> tuple[str, ...]:
    expect = 'a list of 2 or more expression strings in t, e.g. ["0.4*cos(t)", "0.4*sin(t)"]'
    if not isinstance(v, list | tuple) or len(v) < 2:
        raise _err(f"expected {expect}, got {show(v)}")
    for i, text in enumerate(v):
        if not isinstance(text, str):
            raise _err(f"expected an expression string in t, got {show(text)}", f"[{i}]")
        try:
            _parse(text, ["t"])
        except PydanticCustomError as exc:
            raise _err(exc.context["message"], f"[{i}]") from None
    return tuple(v)


def _points(v: Any) -> tuple[tuple[float, ...], ...]:
    expect = "a list of at least 4 points [x, y] or [x, y, z] of equal dimension"
    if not isinstance(v, list | tuple) or len(v) < 4:
        raise _err(f"expected {expect}, got {show(v)}")
    out = []
    for i, p in enumerate(v):
        if not isinstance(p, list | tuple) or len(p) < 2:
            raise _err(f"expected a point [x, y] or [x, y, z] (m), got {show(p)}", f"[{i}]")
        if len(p) != len(v[0]):
            raise _err(f"expected a point of dimension {len(v[0])} like the first, got "
                       f"{show(p)}", f"[{i}]")
        xs = [_finite(x) for x in p]
        if any(x is None for x in xs):
            raise _err(f"expected finite numbers (m), got {show(p)}", f"[{i}]")
        out.append(tuple(xs))
    return tuple(out)


def _arm_gains(v: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    expect = ("two negative numbers [K1, K2] or two such pairs [[K1, K2], [K1, K2]] (one per "
              "transversal channel)")

    def pair(p: Any) -> tuple[float, float] | None:
        if not isinstance(p, list | tuple) or len(p) != 2:
            return None
        a, b = _finite(p[0]), _finite(p[1])
        return (a, b) if a is not None and b is not None and a < 0 and b < 0 else None

    if isinstance(v, list | tuple) and len(v) == 2 and all(isinstance(p, list | tuple) for p in v):
        pairs = (pair(v[0]), pair(v[1]))
        if pairs[0] is not None and pairs[1] is not None:
            return pairs  # type: ignore[return-value]
    else:
        p = pair(v)
        if p is not None:
            return (p, p)
    raise _err(f"expected {expect}, got {show(v)}")


def _name_list(v: Any) -> tuple[str, str]:
    if (not isinstance(v, list | tuple) or len(v) != 2
            or not all(isinstance(x, str) for x in v)):
        raise _err(f'expected two agent names, e.g. ["vehicle", "arm"], got {show(v)}')
    return (v[0], v[1])


def _name(v: Any) -> str | None:
    if v is None:
        return None
    if not isinstance(v, str):
        raise _err(f"expected an agent name, got {show(v)}")
    return v


# --------------------------------------------------------------------------- field types

Finite = Annotated[float, _number("a finite number")]
Positive = Annotated[float, _number("a positive number", lambda x: x > 0)]
OptPositive = Annotated[float | None, _number("a positive number", lambda x: x > 0, True)]
NonNegative = Annotated[float, _number("a number >= 0", lambda x: x >= 0)]
OpenUnit = Annotated[float, _number("a number in (0, 1)", lambda x: 0 < x < 1)]
AboveOne = Annotated[float, _number("a number > 1", lambda x: x > 1)]
Vec2 = Annotated[tuple[float, float], _vector(2, "two finite numbers [cx, cy] (m)")]
NegPair = Annotated[tuple[float, float], _vector(2, "two negative numbers", lambda x: x < 0)]
PosPair = Annotated[tuple[float, float], _vector(2, "two positive numbers", lambda x: x > 0)]
Implicit = Annotated[str | None, _expression(["x", "y"], "an expression string in x and y",
                                             optional=True)]


# --------------------------------------------------------------------------- base table


class _Table(BaseModel):
    """A table of the scenario file: unknown keys named with a suggestion, no extras."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=False)

    #: How the table is named in messages ("[simulation]", "an arm4 agent", ...).
    table: ClassVar[str] = "table"
    #: What the table looks like, for "expected ..." when it is not a table at all.
    looks_like: ClassVar[str] = "a table"

    @model_validator(mode="before")
    @classmethod
    def _check_keys(cls, data: Any) -> Any:
        if isinstance(data, BaseModel):
            return data
        if not isinstance(data, Mapping):
            raise _err(f"expected {cls.looks_like}, got {show(data)}")
        names = {(info.alias or name): info for name, info in cls.model_fields.items()}
        allowed = list(names)
        for key in data:
            if key not in names:
                hint = did_you_mean(key, allowed)
                raise _err(f"unknown key{hint} (keys of {cls.table}: {', '.join(allowed)})",
                           key_part(key))
        for key, info in names.items():
            if info.is_required() and key not in data:
                what = f"; expected {info.description}" if info.description else ""
                raise _err(f"missing required key{what}", key)
        return data

