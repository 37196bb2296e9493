"""The runtime package imports only syncpath.errors from syncpath; lower layers never import it."""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "syncpath"
LOWER_LAYERS = ("geometry", "plants", "normal_form", "control", "sim", "scenario", "plots")


def imported_modules(path: Path) -> set[str]:
    """Absolute names of the modules imported by a file (relative imports resolved)."""
    package = ".".join(path.relative_to(SRC.parent).with_suffix("").parts[:-1])
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                names.add(f"{base}.{node.module}" if node.module else base)
            else:
                names.add(node.module)
    return names


def test_runtime_imports_only_errors_from_syncpath():
    for path in (SRC / "runtime").rglob("*.py"):
        for name in imported_modules(path):
            if name == "syncpath" or name.startswith("syncpath."):
                assert name == "syncpath.errors" or name.startswith("syncpath.runtime"), (
                    f"{path.name} imports {name}"
                )


def test_lower_layers_do_not_import_runtime():
    for layer in LOWER_LAYERS:
        for path in (SRC / layer).rglob("*.py"):
            bad = {n for n in imported_modules(path) if n.startswith("syncpath.runtime")}
            assert not bad, f"{path.relative_to(SRC)} imports {sorted(bad)}"


def test_launch_sits_above_the_layers_it_drives():
    allowed = ("syncpath.launch", "syncpath.scenario", "syncpath.sim", "syncpath.sync",
               "syncpath.agent", "syncpath.runtime", "syncpath.errors", "syncpath.lazy_exports")
    for path in (SRC / "launch").rglob("*.py"):
        for name in imported_modules(path):
            if name == "syncpath" or name.startswith("syncpath."):
                assert name.startswith(allowed), f"launch/{path.name} imports {name}"
    # only the command line imports the launch layer
    for path in SRC.rglob("*.py"):
        if path.is_relative_to(SRC / "launch") or path == SRC / "cli.py":
            continue
        bad = {n for n in imported_modules(path) if n.startswith("syncpath.launch")}
        assert not bad, f"{path.relative_to(SRC)} imports {sorted(bad)}"
