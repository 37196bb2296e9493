"""``syncpath check`` remembers the checks that passed (``syncpath.check_cache``): the same
output, recalled without building anything, for the same scenario text and code only."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from syncpath import check_cache
from syncpath.cli import main
from syncpath.scenario import bundled


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """The check cache on, in a directory of the test's own."""
    d = tmp_path / "checks"
    monkeypatch.setenv(check_cache.ENV, str(d))
    return d


def _check(args, capsys) -> tuple[int, str, str]:
    rc = main(["check", *args])
    out = capsys.readouterr()
    return rc, out.out, out.err


def _no_build(monkeypatch):
    """Make any build fail: what passes after this was recalled, not computed."""
    import importlib

    build_module = importlib.import_module("syncpath.scenario.build")

    def refuse(*a, **k):
        raise AssertionError("built although remembered")

    monkeypatch.setattr(build_module, "build", refuse)


def test_a_passed_check_is_recalled_with_its_warnings(cache, tmp_path, capsys, monkeypatch):
    # a scenario with a warning (a self-intersecting curve), from a file
    path = tmp_path / "mine.toml"
    path.write_text(bundled.text("linear-constraint"), encoding="utf-8")
    first = _check([str(path)], capsys)
    assert first[0] == 0 and first[2].startswith("warning: agents.vehicle.curve: self-")
    assert len(list(cache.glob("*.json"))) == 1
    _no_build(monkeypatch)
    assert _check([str(path)], capsys) == first
    # --no-cache checks again (and here meets the refusing build)
    assert _check([str(path), "--no-cache"], capsys)[0] == 1


def test_a_changed_scenario_or_code_is_checked_again(cache, tmp_path, capsys, monkeypatch):
    path = tmp_path / "mine.toml"
    text = bundled.text("circle-regular")
    path.write_text(text, encoding="utf-8")
    assert _check([str(path)], capsys)[0] == 0
    path.write_text(text.replace("t_final = 60.0", "t_final = 30.0"), encoding="utf-8")
    rc, out, _ = _check([str(path)], capsys)
    assert rc == 0 and "(30 s every 0.01 s)" in out
    assert len(list(cache.glob("*.json"))) == 2
    # another version of the sources: another key
    key = check_cache.check_key(path.read_bytes())
    monkeypatch.setattr("syncpath.compile_cache.source_fingerprint", lambda: "0" * 16)
    assert check_cache.check_key(path.read_bytes()) not in (key, None)


def test_a_failed_check_is_not_remembered(cache, tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(bundled.text("circle-regular").replace("radius = 1.0", "radius = -1.0"),
                    encoding="utf-8")
    for _ in range(2):
        rc, _, err = _check([str(path)], capsys)
        assert rc == 2 and err.startswith("error: agents.vehicle.curve")
    assert not cache.exists() or not list(cache.glob("*.json"))


def test_scenarios_that_name_files_are_never_remembered(cache, capsys):
    # a URDF agent's outcome depends on its URDF file (or on example-robot-data)
    assert check_cache.check_key(bundled.text("panda").encode()) is None
    assert check_cache.check_key(b"[agents.a]\nmodel = 'urdf'\nurdf = 'x.urdf'\n") is None
    assert check_cache.check_key(b"not = [toml") is None
    assert check_cache.check_key(b"x = " + b"[" * 5000 + b"]" * 5000) is None  # too deep
    assert check_cache.check_key(bundled.text("default").encode()) is not None


def test_an_unreadable_entry_is_ignored_and_replaced(cache, capsys, monkeypatch):
    first = _check(["default"], capsys)
    (entry,) = cache.glob("*.json")
    for bad in ("{", json.dumps({"format": 1, "lines": [1], "warnings": []}),
                json.dumps({"format": 999, "lines": [], "warnings": []})):
        entry.write_text(bad, encoding="utf-8")
        assert check_cache.recall(entry.stem) is None
        assert _check(["default"], capsys) == first
        assert check_cache.recall(entry.stem) is not None


def test_off_turns_it_off(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(check_cache.ENV, "off")
    assert check_cache.cache_dir() is None
    assert check_cache.check_key(bundled.text("default").encode()) is None
    assert _check(["circle-regular"], capsys)[0] == 0
    check_cache.remember("k", ["x"], [])  # nowhere to go: nothing happens
    assert check_cache.recall("k") is None


def test_scenario_bytes_finds_files_before_bundled_names(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert check_cache.scenario_bytes("default") == bundled.text("default").encode()
    Path("default").write_text("name = 'mine'\n", encoding="utf-8")
    assert check_cache.scenario_bytes("default") == b"name = 'mine'\n"
    assert check_cache.scenario_bytes("no-such") is None
    assert check_cache.scenario_bytes("../default") is None


def test_a_recalled_check_imports_no_numerical_stack(cache, capsys):
    """What a fresh process pays for a remembered check: no numba, sympy or scipy."""
    assert _check(["default"], capsys)[0] == 0
    code = ("import sys\nfrom syncpath.cli import main\nrc = main(['check', 'default'])\n"
            "print(rc, sorted(m for m in ('numba', 'sympy', 'scipy', 'pydantic') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout.splitlines()
    assert out[0].startswith("ok: default: ") and out[-1] == "0 []", out


def test_input_too_deep_to_read_is_still_one_error_line_with_the_cache_on(cache, tmp_path,
                                                                         capsys):
    path = tmp_path / "deep.toml"
    path.write_text(bundled.text("circle-regular") + "\n[extra]\nx = " + "[" * 5000
                    + "]" * 5000 + "\n", encoding="utf-8")
    rc, out, err = _check([str(path)], capsys)
    assert rc == 2 and out == "" and len(err.splitlines()) == 1 and err.startswith("error: ")
    assert not cache.exists() or not list(cache.glob("*.json"))
