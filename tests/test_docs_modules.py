"""docs/architecture.md names every module of the package, and only modules that exist.

The page names modules by their path under ``src/syncpath/`` in backticks, e.g.
``sync/laws.py``, ``scenario/schema/sync.py`` or ``cli.py``. Package ``__init__.py`` and
``__main__.py`` files are not required (they are described with their package).
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "src" / "syncpath"
ARCHITECTURE = ROOT / "docs" / "architecture.md"

# a backticked relative path of a Python file: `geometry/kernels.py`, `cli.py`
NAMED = re.compile(r"`((?:[A-Za-z_][A-Za-z0-9_]*/)*[A-Za-z_][A-Za-z0-9_]*\.py)`")


def package_modules() -> set[str]:
    return {p.relative_to(PACKAGE).as_posix() for p in PACKAGE.rglob("*.py")
            if p.name not in ("__init__.py", "__main__.py")}


def named_modules(text: str) -> set[str]:
    return set(NAMED.findall(text))


def test_the_pattern_reads_the_documented_format():
    text = "see `sync/laws.py`, `scenario/schema/sync.py` and `cli.py`; not `a.py.txt` or sync.py"
    assert named_modules(text) == {"sync/laws.py", "scenario/schema/sync.py", "cli.py"}


def test_every_module_is_named_in_architecture_md():
    named = named_modules(ARCHITECTURE.read_text(encoding="utf-8"))
    modules = package_modules()
    assert len(modules) > 90  # the walk found the package (about a hundred modules)
    missing = sorted(modules - named)
    assert not missing, f"modules not named in docs/architecture.md: {missing}"


def test_every_module_named_in_architecture_md_exists():
    named = named_modules(ARCHITECTURE.read_text(encoding="utf-8"))
    assert named
    absent = sorted(m for m in named if not (PACKAGE / m).is_file())
    assert not absent, f"docs/architecture.md names modules that do not exist: {absent}"
