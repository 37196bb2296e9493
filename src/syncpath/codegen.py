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
        try:
            path = write_generated(directory, f"{prefix}_{key}.py",
                                   source.replace(cache_marker, "True"))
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


def values_callback_source(name: str, args: list[str], exprs: list[Any], sig: str) -> str:
    """Module text with ``<name>_values(*args)`` (njit, returns the tuple of ``exprs``) and
    ``<name>(*args, outp)`` (a cfunc of signature ``syncpath.kernel_types.<sig>`` writing
    them to ``outp``). Expressions are SymPy trees; common subexpressions are shared.
    """
    import sympy as sp
    from sympy.printing.pycode import PythonCodePrinter

    printer = PythonCodePrinter({"fully_qualified_modules": True})
    subs, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("w"))
    pre = [f"    {printer.doprint(a)} = {printer.doprint(b)}" for a, b in subs]
    vals = [printer.doprint(sp.Float(e) if e.is_number else e) for e in reduced]
    arglist = ", ".join(args)
    n = len(exprs)
    return "\n".join([
        "import math",
        "from numba import carray, cfunc, njit",
        f"from syncpath.kernel_types import {sig}",
        "",
        "",
        "@njit(cache=CACHE)",
        f"def {name}_values({arglist}):",
        *pre,
        "    return (" + ", ".join(vals) + ",)",
        "",
        "",
        f"@cfunc({sig}, cache=CACHE)",
        f"def {name}({arglist}, outp):",
        f"    out = carray(outp, ({n},))",
        f"    v = {name}_values({arglist})",
        *[f"    out[{i}] = v[{i}]" for i in range(n)],
        "",
    ])


def write_generated(directory: Path, name: str, source: str) -> Path:
    """Write ``source`` to ``directory/name`` atomically (if absent); return the path."""
    path = directory / name
    if not path.exists():
        directory.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=directory, suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(source)
        os.replace(tmp, path)
    return path


def import_file(path: Path, module_name: str) -> ModuleType:
    """Import the module at ``path`` under ``module_name``."""
    return _import_file(path, module_name)
