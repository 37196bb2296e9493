"""Generated Python modules, cached on disk so that numba's own cache applies to them.

Code generated from SymPy expressions (curve derivatives, Euler-Lagrange terms,
constraints) is written to ``$SYNCPATH_CODEGEN_DIR`` (default
``$XDG_CACHE_HOME/syncpath/codegen`` or ``~/.cache/syncpath/codegen``) under a name derived
from a hash of its source, and imported from there; numba then caches the compiled
machine code next to it, so a second process neither derives nor compiles again. Set
``SYNCPATH_CODEGEN_DIR=off`` to keep generated code in memory only (no disk writes; every
process compiles again). The source is generated from SymPy trees that were built by the
safe expression parser, never from user text directly.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import tempfile
from pathlib import Path
from types import ModuleType, SimpleNamespace
from typing import Any

__all__ = ["codegen_dir", "load_generated", "source_key"]


def codegen_dir() -> Path | None:
    """Directory of generated modules, or None when disabled."""
    setting = os.environ.get("SYNCPATH_CODEGEN_DIR", "")
    if setting.lower() in {"off", "0", "none", "false"}:
        return None
    if setting:
        return Path(setting)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "syncpath" / "codegen"


def source_key(*parts: str) -> str:
    """A short stable hash of the given strings."""
    digest = hashlib.sha256()
    for item in parts:
        digest.update(item.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:24]


def _import_file(path: Path, module_name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:  # pragma: no cover - defensive
        raise ImportError(f"cannot load generated module {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    spec.loader.exec_module(module)
    return module


_LOADED: dict[str, Any] = {}


def load_generated(prefix: str, source: str, *, cache_marker: str = "CACHE") -> Any:
    """Import generated ``source`` (a module text); returns the module or a namespace.

    ``cache_marker`` in the source is replaced by ``True`` when the module lives on disk
    (numba may cache it) and by ``False`` when it is executed in memory.
    """
    key = source_key(prefix, source)
    if key in _LOADED:
        return _LOADED[key]
    directory = codegen_dir()
    module: Any = None
    if directory is not None:
        path = directory / f"{prefix}_{key}.py"
        try:
            if not path.exists():
                directory.mkdir(parents=True, exist_ok=True)
                fd, tmp = tempfile.mkstemp(dir=directory, suffix=".tmp")
                with os.fdopen(fd, "w", encoding="utf-8") as fh:
                    fh.write(source.replace(cache_marker, "True"))
                os.replace(tmp, path)
            module = _import_file(path, f"syncpath_codegen_{prefix}_{key}")
        except (OSError, SyntaxError, ImportError):
            module = None  # unwritable cache or damaged file: compile in memory
    if module is None:
        namespace: dict[str, Any] = {"__name__": f"syncpath_codegen_{prefix}_{key}"}
        code = compile(source.replace(cache_marker, "False"), f"<generated {prefix}>", "exec")
        exec(code, namespace)  # safe: source generated from SymPy trees, not user text
        module = SimpleNamespace(**namespace)
    _LOADED[key] = module
    return module
