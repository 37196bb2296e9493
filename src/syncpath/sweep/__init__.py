"""Sweeps: many runs of a scenario over a grid or random samples of its settings, on Dask.

``syncpath sweep SCENARIO --vary KEY=START:STOP:N ...`` and :func:`sweep` (docs/sweeps.md).
One concept per module: :mod:`.spec` (keys and ranges), :mod:`.sampling` (the runs),
:mod:`.batch` (the worker side: structures, :func:`~.batch.run_batch`), :mod:`.runner`
(Dask, progress), :mod:`.results` (part files, ``sweep.parquet``), :mod:`.figures` (heat
maps), :mod:`.bundled` (the shipped studies), :mod:`.api` (:func:`sweep`).

``syncpath.sweep`` is both this package and the function: the package is callable, and
``syncpath.sweep(scenario, vary=...)`` is :func:`syncpath.sweep.api.sweep` (a submodule
import binds the package as the attribute ``sweep`` of ``syncpath``, so the function could
not keep that name otherwise).
"""

from __future__ import annotations

import sys
import types
from importlib import import_module
from typing import Any

__all__ = ["SweepInterrupted", "run_bundled", "sweep"]

_LAZY = {
    "sweep": (".api", "sweep"),
    "SweepInterrupted": (".api", "SweepInterrupted"),
    "run_bundled": (".bundled", "run_bundled"),
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        module, attr = _LAZY[name]
        value = getattr(import_module(module, __name__), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'syncpath.sweep' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)


class _CallableModule(types.ModuleType):
    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        from .api import sweep

        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
