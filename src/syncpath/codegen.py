"""Generated Python modules, cached on disk so that numba's own cache applies to them.

Code generated from SymPy expressions (curve derivatives, Euler-Lagrange terms,
constraints) is written to ``$SYNCPATH_CODEGEN_DIR`` (default
``$XDG_CACHE_HOME/syncpath/codegen`` or ``~/.cache/syncpath/codegen``) under a name derived
from a hash of its source, and imported from there; numba then caches the compiled
machine code next to it, so a second process neither derives nor compiles again. Set
``SYNCPATH_CODEGEN_DIR=off`` to keep generated code in memory only (no disk writes; every
process compiles again). The source is generated from SymPy trees that were built by the
safe expression parser, never from user text directly.

Generated code never raises at run time: it is compiled with ``error_model="numpy"``
(a division by zero gives inf or NaN) and printed by :func:`code_printer`, which writes
negative integer powers with float exponents (numba raises on ``0.0 ** -2``) and integers
beyond 2^53 as floats (numba cannot type larger integer literals). A failure to compile it
(:class:`GeneratedCodeError`) is a :class:`~syncpath.errors.SpecError`: the callers add the
key of the expression.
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

from .errors import SpecError

__all__ = ["GeneratedCodeError", "code_printer", "codegen_dir", "load_generated", "source_key"]


class GeneratedCodeError(SpecError):
    """Code generated from an expression could not be compiled (too large, or not typable)."""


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
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(module_name, None)
        raise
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
    try:
        module = _load(prefix, key, source, cache_marker)
    except GeneratedCodeError:
        raise
    except Exception as exc:  # numba typing or lowering errors, LLVM errors, recursion
        first = " ".join(str(exc).split())[:200]
        raise GeneratedCodeError(f"the code generated for this expression cannot be compiled "
                                 f"({type(exc).__name__}: {first})") from None
    _LOADED[key] = module
    return module


def _load(prefix: str, key: str, source: str, cache_marker: str) -> Any:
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
    return module


def code_printer() -> Any:
    """A SymPy printer of Python code that numba compiles and that cannot raise.

    Integers beyond 2^53 and rationals are printed as floats, negative integer powers with
    float exponents (``x**(-2.0)``: inf at 0 instead of numba's ZeroDivisionError).
    """
    from sympy.printing.pycode import PythonCodePrinter

    class _SafePrinter(PythonCodePrinter):
        def _print_Integer(self, expr: Any) -> str:
            if abs(int(expr)) <= 2**53:
                return str(int(expr))
            return repr(float(expr)) if abs(expr) < 1e308 else "math.inf"

        def _print_Rational(self, expr: Any) -> str:
            return repr(float(expr))

        def _print_Pow(self, expr: Any, rational: bool = False) -> str:
            if expr.exp.is_Integer and expr.exp < -1:
                base = self.parenthesize(expr.base, 60)
                return f"{base}**({float(expr.exp)!r})"
            return super()._print_Pow(expr, rational=rational)

    return _SafePrinter({"fully_qualified_modules": True})


def values_callback_source(name: str, args: list[str], exprs: list[Any], sig: str) -> str:
    """Module text with ``<name>_values(*args)`` (njit, returns the tuple of ``exprs``) and
    ``<name>(*args, outp)`` (a cfunc of signature ``syncpath.kernel_types.<sig>`` writing
    them to ``outp``). Expressions are SymPy trees; common subexpressions are shared.
    """
    import sympy as sp

    printer = code_printer()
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
        '@njit(error_model="numpy", cache=CACHE)',
        f"def {name}_values({arglist}):",
        *pre,
        "    return (" + ", ".join(vals) + ",)",
        "",
        "",
        f'@cfunc({sig}, error_model="numpy", cache=CACHE)',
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
