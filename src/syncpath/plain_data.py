"""Plain Python data from user input that may hold numpy values.

Scenario dicts and curve specifications built in Python often carry numpy arrays and
scalars (``np.array([0.7, 0.0])``, ``np.int64(3)``, ``np.float32(0.5)``). The validators
accept Python numbers and lists; :func:`plain` turns numpy values into those first, so that
a value is judged by what it is, not by its container type.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["plain"]


def plain(value: Any) -> Any:
    """``value`` with numpy arrays as (nested) lists and numpy scalars as Python scalars,
    recursively through mappings, lists and tuples (other values are returned as they are).
    """
    if isinstance(value, Mapping):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(plain(v) for v in value)
    module = type(value).__module__
    if module == "numpy" and hasattr(value, "tolist"):  # ndarray or numpy scalar
        return plain(value.tolist())
    return value
