"""The bundled scenarios (``src/syncpath/scenario/bundled/*.toml``).

``syncpath scenarios`` lists them; ``syncpath run NAME`` and ``load_scenario(NAME)`` load
them by name. ``default`` comes first, the others in alphabetical order.
"""

from __future__ import annotations

import tomllib
from functools import lru_cache
from importlib import resources
from typing import Any

__all__ = ["DEFAULT", "describe", "folder", "names", "read", "text"]

#: The scenario of ``syncpath run`` without an argument.
DEFAULT = "default"


def _files():
    return resources.files("syncpath.scenario").joinpath("bundled")


def folder() -> str | None:
    """The folder of the bundled scenarios on disk (relative file names in them resolve
    against it), or None when the package is not installed as files."""
    from pathlib import Path

    path = Path(str(_files()))
    return str(path) if path.is_dir() else None


@lru_cache(maxsize=1)
def names() -> tuple[str, ...]:
    """Names of the bundled scenarios, ``default`` first."""
    found = sorted(p.name[: -len(".toml")] for p in _files().iterdir()
                   if p.name.endswith(".toml"))
    if DEFAULT in found:
        found.remove(DEFAULT)
        found.insert(0, DEFAULT)
    return tuple(found)


def text(name: str) -> str:
    """The TOML text of a bundled scenario.

    Raises
    ------
    KeyError
        If there is no bundled scenario of that name.
    """
    if name not in names():
        raise KeyError(name)
    return _files().joinpath(f"{name}.toml").read_text(encoding="utf-8")


def read(name: str) -> dict[str, Any]:
    """The parsed TOML of a bundled scenario (not yet validated)."""
    return tomllib.loads(text(name))


def describe() -> list[tuple[str, str]]:
    """``(name, one-line description)`` of every bundled scenario."""
    out = []
    for n in names():
        desc = read(n).get("description", "")
        out.append((n, desc if isinstance(desc, str) else ""))
    return out
