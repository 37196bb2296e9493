"""Remembered outcomes of ``syncpath check``, so that checking an unchanged scenario again
costs a file read instead of the whole numerical stack.

A check validates the scenario and builds every agent (curve tables, curve and reach
checks, the compiled kernels): 2.7-3.5 s and about 250 MB in a fresh process, most of it
importing and loading numba's machine code. Its outcome is a function of the scenario's
text and of the code that checks it, so a check that passed is remembered under a key made
of

* the bytes of the scenario (the file, or the bundled scenario's text),
* the hash of syncpath's own sources (:func:`syncpath.compile_cache.source_fingerprint`),
* the Python version and the versions of the numerical libraries the checks use,

in ``$XDG_CACHE_HOME/syncpath/checks/<key>.json`` (the lines it printed and its
warnings). A scenario that names other files (a ``urdf`` agent: its URDF, or a robot of
example-robot-data) is never remembered, since its outcome depends on them too; nor is a
check that failed (its error is computed again, as the first time), nor one during which
a Python warning escaped. ``syncpath check --no-cache`` ignores what is remembered,
``SYNCPATH_CHECK_CACHE`` moves it (or turns it off), ``make clean-cache`` removes it.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import sys
import tomllib
from importlib import metadata, resources
from pathlib import Path
from typing import Any

__all__ = ["check_key", "recall", "remember", "scenario_bytes"]

#: Bumped when what is stored changes.
FORMAT = 1
#: Libraries whose version is part of the key (the checks' numbers come from them).
DEPENDENCIES = ("numpy", "scipy", "sympy", "numba", "pydantic")


#: Environment variable: the directory of the remembered checks, or ``off`` (or ``0``) for
#: none (the test suite sets it, so that its checks are computed every time).
ENV = "SYNCPATH_CHECK_CACHE"


def cache_dir() -> Path | None:
    """``$SYNCPATH_CHECK_CACHE``, else ``$XDG_CACHE_HOME/syncpath/checks`` (``~/.cache``
    without the variable); None when ``SYNCPATH_CHECK_CACHE`` is ``off`` or ``0``."""
    chosen = os.environ.get(ENV)
    if chosen is not None:
        return None if chosen.strip().lower() in ("", "0", "off") else Path(chosen)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "syncpath" / "checks"


def scenario_bytes(source: str) -> bytes | None:
    """The text of the scenario ``source`` names, as :func:`~syncpath.scenario.load_scenario`
    finds it (a file first, then a bundled name); None when it names neither (the check
    then reports that)."""
    path = Path(source)
    try:
        if path.is_file():
            return path.read_bytes()
        if source and not any(ch in source for ch in "/\\") and not source.startswith("."):
            bundled = resources.files("syncpath").joinpath("scenario", "bundled",
                                                           f"{source}.toml")
            if bundled.is_file():
                return bundled.read_bytes()
    except OSError:
        return None
    return None


def _names_files(data: Any) -> bool:
    """Whether a parsed scenario refers to files or installed robots (a ``urdf`` agent)."""
    agents = data.get("agents") if isinstance(data, dict) else None
    if not isinstance(agents, dict):
        return False
    return any(isinstance(a, dict) and (a.get("model") == "urdf" or "urdf" in a or "robot" in a)
               for a in agents.values())


def check_key(text: bytes) -> str | None:
    """The key of a check of the scenario ``text``, or None when it may not be remembered
    (it refers to other files, or is not valid TOML, nested too deeply to read: the check
    reports that) or there is no cache (``SYNCPATH_CHECK_CACHE=off``)."""
    if cache_dir() is None:
        return None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError, MemoryError):
        return None  # the check itself says what is wrong
    if _names_files(data):
        return None
    from .compile_cache import source_fingerprint

    digest = hashlib.sha256()
    digest.update(f"syncpath-check-{FORMAT}\0{source_fingerprint()}\0".encode())
    digest.update(f"{sys.version_info[:3]}\0".encode())
    for name in DEPENDENCIES:
        try:
            version = metadata.version(name)
        except metadata.PackageNotFoundError:
            version = "-"
        digest.update(f"{name}={version}\0".encode())
    digest.update(text)
    return digest.hexdigest()[:32]


def recall(key: str) -> dict[str, list[str]] | None:
    """What a passed check of ``key`` printed, ``{"lines": [...], "warnings": [...]}``, or
    None (never checked, the entry cannot be read, or no cache)."""
    directory = cache_dir()
    if directory is None:
        return None
    try:
        entry = json.loads((directory / f"{key}.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(entry, dict) or entry.get("format") != FORMAT:
        return None
    lines, warns = entry.get("lines"), entry.get("warnings")
    if not (isinstance(lines, list) and isinstance(warns, list)
            and all(isinstance(s, str) for s in lines + warns)):
        return None
    return {"lines": lines, "warnings": warns}


def remember(key: str, lines: list[str], warnings: list[str]) -> None:
    """Store what a passed check printed (atomically; a cache that cannot be written is
    skipped: the check itself has passed)."""
    directory = cache_dir()
    if directory is None:
        return
    part = directory / f".{key}.{os.getpid()}.part"
    try:
        directory.mkdir(parents=True, exist_ok=True)
        part.write_text(json.dumps({"format": FORMAT, "lines": list(lines),
                                    "warnings": list(warnings)}), encoding="utf-8")
        os.replace(part, directory / f"{key}.json")
    except OSError:
        with contextlib.suppress(OSError):
            part.unlink(missing_ok=True)
