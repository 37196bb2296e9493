"""The command line: scenarios, check, run (outputs of the contract), python -m syncpath."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from syncpath.cli import main, summary_table
from syncpath.scenario import bundled

PNG = b"\x89PNG\r\n\x1a\n"

VEHICLE_COLS = ["x1", "x2", "x3", "x4", "eta", "eta_dot", "xi1", "xi1_dot", "dist", "chart",
                "u1", "u2"]
ARM_COLS = ["q1", "q2", "q3", "q4", "dq1", "dq2", "dq3", "dq4", "eta", "eta_dot", "xi1",
            "xi1_dot", "xi2", "xi2_dot", "dist", "tau1", "tau2", "tau3", "tau4"]
HEADER = (["t"] + [f"vehicle.{c}" for c in VEHICLE_COLS] + [f"arm.{c}" for c in ARM_COLS]
          + ["sync.error"])


def test_scenarios_lists_every_bundled_scenario(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == len(bundled.names())
    for line, (name, desc) in zip(out, bundled.describe(), strict=True):
        assert line.split()[0] == name
        assert line.endswith(desc) and desc
    assert out[0].startswith("default ")


@pytest.mark.parametrize("name", bundled.names())
def test_check_passes_for_every_bundled_scenario(name, capsys):
    assert main(["check", name]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith(f"ok: {name}: ")
    assert "error:" not in captured.err
    assert all(ln.startswith("warning: ") for ln in captured.err.splitlines())


def test_check_default_reports_the_checks(capsys):
    assert main(["check", "default"]) == 0
    out = capsys.readouterr().out
    assert "vehicle: unicycle, curve length 2.906534 m, start 0.1 m from the curve (tube " \
           "radius 0.15 m)" in out
    assert "arm: arm4, curve length 2.663667 m" in out
    assert "finite-time law, pacer arm, communication full, sampled at 1000 Hz" in out
    # the size of the run's output, said before running (60 s every 0.01 s, both ends)
    assert "output: 6001 rows of trajectory.csv (60 s every 0.01 s)" in out


def test_check_prints_warnings_on_stderr(capsys):
    assert main(["check", "linear-constraint"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1
    assert err[0].startswith("warning: agents.vehicle.curve: self-intersecting")
    assert "(0, 0)" in err[0]


def test_an_invalid_expression_is_reported_without_the_compiled_stack(tmp_path):
    """Schema validation parses expressions with sympy alone: a typo is reported before
    numba or scipy is imported (in a fresh process, as a user meets it)."""
    path = tmp_path / "typo.toml"
    path.write_text(bundled.text("default").replace('"0.4*sin(t)"', '"0.4*sin(t"'),
                    encoding="utf-8")
    code = ("import sys\nfrom syncpath.cli import main\n"
            f"rc = main(['check', {str(path)!r}, '--no-cache'])\n"
            "print(rc, sorted(m for m in ('numba', 'scipy') if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.stdout.splitlines()[-1] == "2 []", proc
    err = proc.stderr.splitlines()
    assert len(err) == 1 and err[0].startswith("error: agents.arm.curve.components[1]: "), err


def _rows(path: Path) -> list[list[str]]:
    with path.open(newline="") as f:
        return list(csv.reader(f))


def _check_run_outputs(out: Path, t_final: float, dt: float = 0.01) -> dict:
    summary = json.loads((out / "summary.json").read_text())
    assert summary["name"] == "default"
    assert summary["t_final"] == pytest.approx(t_final)
    assert isinstance(summary["wall_time_s"], float)
    agents = summary["agents"]
    assert list(agents) == ["vehicle", "arm"]
    keys = {"model", "curve_length", "dist_final", "dist_max_tail", "settling_time"}
    assert set(agents["vehicle"]) >= keys | {"chart_switches"}
    assert set(agents["arm"]) >= keys
    assert agents["vehicle"]["model"] == "unicycle" and agents["arm"]["model"] == "arm4"
    assert agents["arm"]["curve_length"] == pytest.approx(2.663667, abs=1e-6)
    assert set(summary["sync"]) >= {"type", "error_final", "error_max_tail", "settling_time"}
    assert summary["sync"]["type"] == "position"
    rows = _rows(out / "trajectory.csv")
    # the contract's columns in its order; further signals only after sync.error
    assert rows[0][: len(HEADER)] == HEADER
    extra = rows[0][len(HEADER):]
    # part 2 of the contract: the edge's errors, then further signals of the agents
    assert extra[:2] == ["sync.vehicle-arm.e1", "sync.vehicle-arm.e2"]
    assert all(c.split(".")[0] in ("vehicle", "arm") for c in extra[2:])
    assert len(rows) - 1 == round(t_final / dt) + 1
    assert float(rows[1][0]) == 0.0 and float(rows[-1][0]) == pytest.approx(t_final)
    assert all(len(r) == len(rows[0]) for r in rows)
    for name in ("path_vehicle.png", "path_arm.png", "transversal.png", "tangential.png",
                 "sync.png", "inputs.png"):
        assert (out / name).read_bytes()[:8] == PNG, name
    return summary


def test_run_writes_the_contract_outputs_and_keeps_other_files(tmp_path, capsys):
    out = tmp_path / "results"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    (out / "summary.json").write_text("{}")
    assert main(["run", "default", "--t-final", "2", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    summary = _check_run_outputs(out, 2.0)
    assert (out / "notes.txt").read_text() == "mine\n"
    table = captured.out
    assert "agent    model     curve length (m)  final distance (m)  settling time (s)" in table
    assert "vehicle  unicycle  2.906534" in table and "arm      arm4      2.663667" in table
    assert "sync: position, final error" in table
    assert f"{summary['sync']['error_final']:.3g} m" in table
    assert "error:" not in captured.err
    # no temporary directory is left next to DIR
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]

    # a second run into the same directory (another, cheaper scenario: one unicycle)
    # replaces the files it writes and keeps every other file
    old_arm_png = (out / "path_arm.png").read_bytes()
    assert main(["run", "circle-regular", "--t-final", "1", "--out", str(out)]) == 0
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["name"] == "circle-regular" and summary["sync"] == {"type": "none"}
    assert summary["agents"]["vehicle"]["curve_length"] == pytest.approx(6.283185307, abs=1e-8)
    rows = _rows(out / "trajectory.csv")
    assert rows[0][: 1 + len(VEHICLE_COLS)] == ["t"] + [f"vehicle.{c}" for c in VEHICLE_COLS]
    assert len(rows) - 1 == 101
    assert (out / "notes.txt").read_text() == "mine\n"
    assert (out / "path_arm.png").read_bytes() == old_arm_png  # not written by this run
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


def test_summary_table_formats_missing_values():
    s = {"agents": {"v": {"model": "unicycle", "curve_length": 1.0, "dist_final": 1e-9,
                          "settling_time": None}},
         "sync": {"type": "none"}}
    text = summary_table(s)
    assert text.splitlines()[1].split() == ["v", "unicycle", "1.000000", "1e-09", "-"]
    assert text.splitlines()[-1] == "sync: none"


def test_python_m_syncpath(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "syncpath", "scenarios"], capture_output=True,
                          text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split()[0] == "default"
    proc = subprocess.run([sys.executable, "-m", "syncpath", "--help"], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0 and "run" in proc.stdout and "check" in proc.stdout
    proc = subprocess.run([sys.executable, "-m", "syncpath"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "error: missing command: expected one of run, check, scenarios, sweep, sweeps, launch, "
        "node, plant, reproduce (see syncpath --help)"]


def test_version(capsys):
    import syncpath

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"syncpath {syncpath.__version__}"


def test_reproduce_is_delegated(capsys):
    assert main(["reproduce", "--no-such-option"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "--no-such-option" in err[0]


def test_run_replaces_nothing_when_an_output_name_is_taken_by_a_directory(tmp_path):
    from syncpath.cli import main

    out = tmp_path / "ex"
    (out / "trajectory.csv").mkdir(parents=True)
    (out / "summary.json").write_text("keep")
    code = main(["run", "circle-regular", "--t-final", "0.5", "--out", str(out)])
    assert code == 2
    assert (out / "summary.json").read_text() == "keep"
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "trajectory.csv"]
