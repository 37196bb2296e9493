"""Where numba keeps its compiled machine code: one directory per version of the sources.

numba's on-disk cache checks only the source file of each compiled function, not the files
of the functions it calls and inlines: after an edit of a kernel in one module, a caller in
another module would load machine code built from the old kernel. syncpath therefore points
``NUMBA_CACHE_DIR`` at a directory named by a hash of the package's own sources
(``$XDG_CACHE_HOME/syncpath/numba/<hash>``, next to the generated code of
:mod:`syncpath.codegen`), so any change to any module starts from an empty cache and a
released package shares one cache between all its processes. A ``NUMBA_CACHE_DIR`` the user
set is left alone. ``make clean-cache`` removes all of them.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

__all__ = ["configure_numba_cache", "source_fingerprint"]

_PACKAGE = Path(__file__).resolve().parent


def source_fingerprint(root: Path = _PACKAGE) -> str:
    """A 16-hex-digit hash of the contents and relative paths of every ``.py`` under root."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(b"\0")
        try:
            digest.update(path.read_bytes())
        except OSError:  # pragma: no cover - a file removed while hashing
            continue
        digest.update(b"\0")
    return digest.hexdigest()[:16]


def configure_numba_cache() -> str:
    """Set ``NUMBA_CACHE_DIR`` (unless already set) and return the directory in use."""
    current = os.environ.get("NUMBA_CACHE_DIR")
    if current:
        return current
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    directory = str(Path(base) / "syncpath" / "numba" / source_fingerprint())
    os.environ["NUMBA_CACHE_DIR"] = directory  # inherited by worker and node processes
    numba = sys.modules.get("numba")
    if numba is not None:  # imported before syncpath: its config was already read
        numba.config.CACHE_DIR = directory
    return directory
