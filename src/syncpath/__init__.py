"""syncpath: synchronized closed-path following for heterogeneous robots.

Public API (CONTRACT.md "Python")::

    import syncpath
    c = syncpath.curve({"type": "ellipse", "a": 0.6, "b": 0.3})
    sc = syncpath.load_scenario("default")     # a TOML file, a bundled name or a dict
    res = syncpath.simulate(sc)                # .summary, .to_pandas()
    df = syncpath.sweep(sc, vary={"sync.alpha": (0.2, 0.8, 7)})   # one row per run (Dask)

The heavy parts (numba, sympy) are imported on first use.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from .compile_cache import configure_numba_cache
from .errors import CurveError, SpecError, SyncpathError

configure_numba_cache()

try:
    from importlib.metadata import PackageNotFoundError, version

    __version__ = version("syncpath")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.1.0"

__all__ = [
    "CurveError",
    "ScenarioError",
    "SpecError",
    "SyncpathError",
    "__version__",
    "curve",
    "load_scenario",
    "simulate",
    "sweep",
]

_LAZY = {
    "curve": ("syncpath.geometry", "curve"),
    "load_scenario": ("syncpath.scenario.schema", "load_scenario"),
    "ScenarioError": ("syncpath.scenario.schema", "ScenarioError"),
    "simulate": ("syncpath.scenario.build", "simulate"),
    "sweep": ("syncpath", "sweep"),  # the callable package syncpath.sweep (docs/sweeps.md)
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        module, attr = _LAZY[name]
        value = (import_module(f"syncpath.{name}") if module == "syncpath"
                 else getattr(import_module(module), attr))
        globals()[name] = value
        return value
    raise AttributeError(f"module 'syncpath' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
