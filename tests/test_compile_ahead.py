"""The engine compiled in a second process on empty caches (syncpath/sim/compile_ahead.py)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from syncpath import cli
from syncpath.scenario import bundled
from syncpath.scenario.build import simulate
from syncpath.sim import compile_ahead, loops

SLEEPER = [sys.executable, "-c", "import time; time.sleep(120)"]


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


@pytest.fixture(scope="module")
def ran_once():
    src = bundled.read("circle-regular")
    src["simulation"]["t_final"] = 0.2
    return simulate(src)


def test_the_signature_is_the_one_every_run_compiles(ran_once):
    # one signature for every scenario kind: a lone agent here, sampled teams elsewhere
    assert [tuple(s) for s in loops.engine.signatures] == [compile_ahead.engine_signature()]


def test_a_cached_engine_starts_no_child(ran_once):
    assert compile_ahead.engine_cached()
    assert compile_ahead.start() is None


def test_disabled_or_single_cpu_starts_no_child(monkeypatch):
    monkeypatch.setenv(compile_ahead.ENV, "off")
    assert compile_ahead.start(argv=SLEEPER) is None
    monkeypatch.delenv(compile_ahead.ENV)
    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: {0})
    assert compile_ahead.start(argv=SLEEPER) is None


def test_a_child_past_its_limit_is_ended_by_pid():
    ahead = compile_ahead.start(argv=SLEEPER)
    assert ahead is not None
    pid = ahead.process.pid
    assert ahead.wait(limit=0.3) is False  # still sleeping: ended, not waited for
    assert ahead.process.returncode is not None and _gone(pid)
    ahead.stop()  # a second stop is harmless


def test_the_child_fills_an_empty_cache(tmp_path):
    """The child compiles the engine (and the arm's kernels) into the cache directory it
    inherits; a later process finds the engine there (numba loads it instead of compiling)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    check = [sys.executable, "-c",
             "from syncpath.sim import compile_ahead as c; print(c.engine_cached())"]
    before = subprocess.run(check, env=env, capture_output=True, text=True, timeout=300)
    assert before.stdout.strip() == "False", before.stderr
    child = subprocess.run(compile_ahead.child_command(["arm4"]), env=env,
                           capture_output=True, text=True, timeout=600)
    assert child.returncode == 0, child.stderr[-2000:]
    after = subprocess.run(check, env=env, capture_output=True, text=True, timeout=300)
    assert after.stdout.strip() == "True", after.stderr


def test_run_ends_its_child_when_the_build_fails(tmp_path, monkeypatch, capsys):
    started = []

    def start(models=()):
        ahead = compile_ahead.Ahead(subprocess.Popen(SLEEPER), 0.0)
        started.append((ahead, list(models)))
        return ahead

    monkeypatch.setattr(compile_ahead, "start", start)
    bad = tmp_path / "bad.toml"
    # valid file, invalid start: the build's checks reject it (outside the curve's tube)
    text = bundled.text("default")
    bad.write_text(text.replace("initial_state = [0.7,", "initial_state = [3.0,"))
    assert cli.main(["run", str(bad), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.startswith("error: ")
    assert len(started) == 1
    ahead, models = started[0]
    assert models == ["unicycle", "arm4"]  # the scenario's models, for the arm's kernels
    assert ahead.process.returncode is not None and _gone(ahead.process.pid)


def test_the_child_compiles_the_kernels_of_known_models_only():
    cmd = compile_ahead.child_command(["unicycle", "arm4", "urdf", "arm4"])
    assert cmd == [sys.executable, "-m", "syncpath.sim.compile_ahead", "arm4"]
    assert compile_ahead.child_command() == [sys.executable, "-m", "syncpath.sim.compile_ahead"]
