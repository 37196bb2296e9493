"""Loading a scenario: TOML files, bundled names, dicts; pydantic errors become one line."""

from __future__ import annotations

import os
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from pydantic import (
    ValidationError,
)

from ...plain_data import plain
from .agents import MODELS
from .curves import CURVE_TYPES
from .fields import (
    ScenarioError,
    _dotted,
    _join,
    did_you_mean,
    show,
)
from .limits import MAX_DEPTH, MAX_FILE_BYTES, check_shape, toml_nesting
from .scenario import (
    Scenario,
)

# --------------------------------------------------------------------------- loading

_TAGS = {"model": MODELS, "type": CURVE_TYPES}


def _strip_tags(loc: Sequence[Any]) -> list[Any]:
    """Remove the discriminator tags pydantic inserts into error locations."""
    out: list[Any] = []
    for i, part in enumerate(loc):
        if (i == 2 and loc[0] == "agents" and part in MODELS) or (
                i > 0 and loc[i - 1] == "curve" and part in CURVE_TYPES):
            continue
        out.append(part)
    return out


def _message(err: Mapping[str, Any]) -> tuple[str, str]:
    """(key, message) of one pydantic error."""
    loc = _strip_tags(err.get("loc", ()))
    key = _dotted(loc)
    kind = err.get("type", "")
    ctx = err.get("ctx") or {}
    value = err.get("input")
    if kind == "spec":
        return _join(key, ctx.get("sub", "")), ctx["message"]
    if kind in ("union_tag_not_found", "union_tag_invalid"):
        field = "model" if loc and loc[-1] != "curve" and loc[0] == "agents" else "type"
        options = MODELS if field == "model" else CURVE_TYPES
        expect = " or ".join(f'"{o}"' for o in options) if len(options) == 2 else (
            "one of " + ", ".join(f'"{o}"' for o in options))
        if kind == "union_tag_not_found":
            return _join(key, field), f"missing required key; expected {expect}"
        tag = value.get(field) if isinstance(value, Mapping) else value
        return _join(key, field), f"expected {expect}, got {show(tag)}{did_you_mean(tag, options)}"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return key, f"expected a table, got {show(value)}"
    if kind == "missing":
        return key, "missing required key"
    if kind == "extra_forbidden":
        return key, "unknown key"
    if kind == "value_error" and "error" in ctx:
        return key, str(ctx["error"])
    return key, f"{err.get('msg', 'invalid value')}, got {show(value)}"


def validate_scenario(data: Any, base_dir: str | os.PathLike[str] | None = None) -> Scenario:
    """Validate a dict of the scenario file's shape.

    ``base_dir`` is the folder that relative file names in the scenario (a URDF) are
    resolved against; None means the current directory.

    Raises
    ------
    ScenarioError
        Naming the first offending key.
    """
    if isinstance(data, Scenario):
        return data
    if not isinstance(data, Mapping):
        raise ScenarioError(f"expected a scenario table (a dict), got {show(data)}")
    problem = check_shape(data)
    if problem is not None:
        raise ScenarioError(problem[1], problem[0])
    data = plain(data)  # numpy arrays and scalars of a dict built in Python
    try:
        return Scenario.model_validate(data, context={"base_dir": base_dir})
    except ValidationError as exc:
        errors = exc.errors(include_url=False)
        key, message = _message(errors[0])
        raise ScenarioError(message, key or None) from None


def read_toml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a TOML file; every problem becomes a one-line :class:`ScenarioError`."""
    p = Path(path)
    try:
        size = p.stat().st_size
    except OSError:
        size = 0  # reported by read_bytes below
    if size > MAX_FILE_BYTES:
        raise ScenarioError(f"scenario file {p} is too large: {size:,} bytes, at most "
                            f"{MAX_FILE_BYTES:,}")
    try:
        with p.open("rb") as f:  # at most one byte past the limit (a device or FIFO has
            raw = f.read(MAX_FILE_BYTES + 1)  # no size to test beforehand)
        if len(raw) > MAX_FILE_BYTES:
            raise ScenarioError(f"scenario file {p} is too large: more than "
                                f"{MAX_FILE_BYTES:,} bytes")
    except FileNotFoundError:
        raise ScenarioError(f"scenario file not found: {p}") from None
    except IsADirectoryError:
        raise ScenarioError(f"scenario {p} is a directory, expected a TOML file") from None
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario file {p}: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8-sig")  # a byte-order mark (some editors write one) is dropped
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{p}: not a UTF-8 text file (byte {exc.start})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = " ".join(str(exc).split())
        raise ScenarioError(f"{p}: TOML syntax error: {msg}") from None
    except RecursionError:
        where = toml_nesting(text)
        at = f"line {where[0]} of {p}" if where else str(p)
        key = where[1] if where and where[1] else None
        raise ScenarioError(f"arrays or inline tables nested too deeply at {at} (a scenario "
                            f"needs at most 6 levels, {MAX_DEPTH} are accepted)", key) from None


def load_scenario(source: Any) -> Scenario:
    """Load and validate a scenario.

    Parameters
    ----------
    source : str, os.PathLike, Mapping or Scenario
        A TOML file, the name of a bundled scenario (see ``syncpath scenarios``), a dict of
        the same shape as the file, or a :class:`Scenario` (returned as is).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        For a missing file, a TOML syntax error (with line and column), an unknown bundled
        name, or any schema violation; the message names the dotted key.
    """
    if isinstance(source, Scenario):
        return source
    if isinstance(source, Mapping):
        return validate_scenario(source)
    if not isinstance(source, str | os.PathLike):
        raise ScenarioError(f"expected a scenario file, a bundled scenario name or a dict, got "
                            f"{type(source).__name__}")
    from .. import bundled

    path = Path(source)
    text = os.fspath(source)
    try:
        is_file, exists = path.is_file(), path.exists()
    except OSError as exc:  # e.g. a name too long for the file system
        raise ScenarioError(f"cannot read scenario file {show(text)}: "
                            f"{exc.strerror or exc}") from None
    if is_file:
        return validate_scenario(read_toml(path), base_dir=path.resolve().parent)
    if isinstance(source, str) and text in bundled.names():
        return validate_scenario(bundled.read(text), base_dir=bundled.folder())
    if exists:
        return validate_scenario(read_toml(path))  # a directory: reported by read_toml
    looks_like_path = isinstance(source, os.PathLike) or text.endswith(".toml") or any(
        sep in text for sep in ("/", os.sep))
    if looks_like_path:
        raise ScenarioError(f"scenario file not found: {text}")
    raise ScenarioError(f"unknown scenario {show(text)}: not a file and not a bundled scenario"
                        f"{did_you_mean(text, bundled.names())} (bundled: "
                        f"{', '.join(bundled.names())})")
