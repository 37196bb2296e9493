"""Names of a package imported from their modules on first access (PEP 562).

The packages ``agent``, ``geometry``, ``launch``, ``sim`` and ``sync`` export their public
classes lazily, so that importing one of their light modules (the scenario schema reads
``agent.layout``, ``sim.defaults``, ``sync.topology``, ``geometry.expressions``) does not
load numba and the compiled kernels with it.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from importlib import import_module
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(package: str, modules: Mapping[str, str]) -> Callable[[str], Any]:
    """A module-level ``__getattr__`` for ``package``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    modules : mapping of str to str
        Each exported name and the module (relative to the package) that defines it.

    Returns
    -------
    callable
        ``__getattr__(name)``: imports the name's module on first access and keeps the
        value in the package; an unknown name raises AttributeError.
    """

    def lazy_getattr(name: str) -> Any:
        if name in modules:
            value = getattr(import_module(modules[name], package), name)
            setattr(sys.modules[package], name, value)
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return lazy_getattr
