"""Invalid scenarios of every kind: exit status 2, one readable error line, outputs untouched.

Every case is run through the command line in-process (``main([...])``), for ``run`` into a
pre-populated output directory and for ``check``; a few also through ``python -m syncpath``
in a subprocess. Nothing may be simulated: the simulator is replaced by a function that
fails the test if it is reached.
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from syncpath.cli import main
from syncpath.errors import SpecError
from syncpath.scenario import ScenarioError, bundled, load_scenario, validate_scenario

# --------------------------------------------------------------------------- helpers


def _tkey(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def _tval(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_tval(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_tkey(k)} = {_tval(x)}" for k, x in v.items()) + " }"
    raise TypeError(v)


def to_toml(d: dict[str, Any]) -> str:
    """A small TOML writer for scenario-shaped dicts (tables of scalars and inline tables)."""
    lines = [f"{_tkey(k)} = {_tval(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if not isinstance(v, dict):
            continue
        if k == "agents" and v and all(isinstance(x, dict) for x in v.values()):
            for name, tab in v.items():
                lines.append(f"\n[agents.{_tkey(name)}]")
                lines += [f"{_tkey(kk)} = {_tval(vv)}" for kk, vv in tab.items()]
        else:
            lines.append(f"\n[{_tkey(k)}]")
            lines += [f"{_tkey(kk)} = {_tval(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


def snapshot(root: Path) -> dict[str, bytes | None]:
    """Every file (bytes) and directory (None) under root."""
    return {str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(root.rglob("*"))}


def populated_out(root: Path) -> Path:
    out = root / "out"
    out.mkdir()
    (out / "sentinel.txt").write_text("keep me\n")
    (out / "summary.json").write_text('{"name": "old run"}\n')
    (out / "trajectory.csv").write_text("t\n0\n")
    return out


@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if anything is simulated."""
    import syncpath.sim.simulator as simulator

    def forbidden(*args, **kwargs):
        raise AssertionError("an invalid scenario reached the simulator")

    monkeypatch.setattr(simulator, "simulate_system", forbidden)


def base() -> dict[str, Any]:
    return bundled.read("default")


V = "vehicle"
A = "arm"


def agent(d: dict[str, Any], name: str) -> dict[str, Any]:
    return d["agents"][name]


# --------------------------------------------------------------------------- the cases


@dataclass
class Case:
    """An invalid input, the key its error must name and a phrase it must contain."""

    id: str
    key: str
    text: str
    mutate: Callable[[dict[str, Any]], Any] | None = None
    source: str | None = None  # raw TOML text instead of a mutated default
    base: str = "default"
    args: Callable[[Path, Path], list[str]] | None = None  # (scenario file, out dir) -> argv
    extra: list[str] = field(default_factory=list)
    warnings: bool = False  # warning lines expected before the error


def _set(table: Callable[[dict[str, Any]], dict[str, Any]], **kw: Any):
    return lambda d: table(d).update(kw)


def _pop(table: Callable[[dict[str, Any]], dict[str, Any]], key: str):
    return lambda d: table(d).pop(key)


SIM = lambda d: d["simulation"]  # noqa: E731
VEH = lambda d: agent(d, V)  # noqa: E731
ARM = lambda d: agent(d, A)  # noqa: E731
SYNC = lambda d: d["sync"]  # noqa: E731

ARM_621 = {"type": "expression", "components": ["0.6*cos(t)", "0.3*sin(t)", "0.3*cos(t) + 0.07"]}

CASES = [
    # ---- unknown and misspelt keys at every level
    Case("top-level-misspelt", "nmae", 'did you mean "name"', lambda d: d.update(nmae="x")),
    Case("simulation-misspelt", "simulation.t_finall", 'did you mean "t_final"',
         _set(SIM, t_finall=3.0)),
    Case("agent-misspelt", "agents.arm.transversal_gain", 'did you mean "transversal_gains"',
         _set(ARM, transversal_gain=[-1.0, -1.0])),
    Case("agent-key-of-other-model", "agents.vehicle.wrist_setpoint", "unknown key",
         _set(VEH, wrist_setpoint=0.0)),
    Case("curve-misspelt", "agents.vehicle.curve.bb", 'did you mean "b"',
         _set(VEH, curve={"type": "ellipse", "a": 0.6, "bb": 0.3})),
    Case("sync-misspelt", "sync.constrant", 'did you mean "constraint"',
         _set(SYNC, constrant="L2/L1*s")),
    Case("unknown-table", "simulaton", 'did you mean "simulation"',
         lambda d: d.update(simulaton={"t_final": 1.0})),
    # ---- missing keys
    Case("missing-t_final", "simulation.t_final", "missing required key", _pop(SIM, "t_final")),
    Case("missing-simulation", "simulation", "missing required key",
         lambda d: d.pop("simulation")),
    Case("missing-curve", "agents.vehicle.curve", "missing required key", _pop(VEH, "curve")),
    Case("missing-model", "agents.arm.model", "missing required key", _pop(ARM, "model")),
    Case("missing-initial-joints", "agents.arm.initial_joints", "missing required key",
         _pop(ARM, "initial_joints")),
    Case("missing-constraint", "sync.constraint", "missing required key",
         _pop(SYNC, "constraint")),
    Case("missing-curve-b", "agents.vehicle.curve.b", "missing required key",
         _set(VEH, curve={"type": "ellipse", "a": 0.6})),
    # ---- wrong types, lengths, values
    Case("unknown-model", "agents.arm.model", 'did you mean "arm4"', _set(ARM, model="arm5")),
    Case("unknown-curve-type", "agents.vehicle.curve.type", 'did you mean "ellipse"',
         _set(VEH, curve={"type": "elipse", "a": 0.6, "b": 0.3})),
    Case("t_final-string", "simulation.t_final", "expected a positive number, got \"60\"",
         _set(SIM, t_final="60")),
    Case("t_final-negative", "simulation.t_final", "expected a positive number, got -5.0",
         _set(SIM, t_final=-5.0)),
    Case("t_final-inf", "simulation.t_final", "NaN and infinity are not allowed",
         _set(SIM, t_final=math.inf)),
    Case("initial-state-nan", "agents.vehicle.initial_state", "nan",
         _set(VEH, initial_state=[0.7, math.nan, 1.5707963, 0.1])),
    Case("initial-state-length", "agents.vehicle.initial_state", "got 3 values",
         _set(VEH, initial_state=[0.7, 0.0, 1.5707963])),
    Case("initial-joints-length", "agents.arm.initial_joints", "got 5 values",
         _set(ARM, initial_joints=[0.0, 0.5, -1.0, 0.0, 0.0])),
    Case("curve-not-a-table", "agents.vehicle.curve", "expected a table, got 5",
         _set(VEH, curve=5)),
    Case("speed-bool", "agents.vehicle.speed", "expected a finite number, got true",
         _set(VEH, speed=True)),
    Case("arm-gains-positive", "agents.arm.transversal_gains",
         "expected two negative numbers", _set(ARM, transversal_gains=[1.0, -1.0])),
    Case("vehicle-gains-zero", "agents.vehicle.transversal_gains",
         "expected two negative numbers, got [-1.0, 0.0]",
         _set(VEH, transversal_gains=[-1.0, 0.0])),
    Case("wrist-gains-negative", "agents.arm.wrist_gains", "expected two positive numbers",
         _set(ARM, wrist_gains=[-1.0, 1.0])),
    Case("singular-band-zero", "agents.vehicle.singular_band", "expected a positive number",
         _set(VEH, singular_band=0.0)),
    Case("alpha-above-1", "sync.alpha", "expected a number in (0, 1), got 1.5",
         _set(SYNC, alpha=1.5)),
    Case("alpha-zero", "sync.alpha", "expected a number in (0, 1)", _set(SYNC, alpha=0.0)),
    Case("sync-type", "sync.type", 'did you mean "position"', _set(SYNC, type="positon")),
    Case("controller", "sync.controller", 'did you mean "finite-time"',
         _set(SYNC, controller="finite")),
    Case("communication-value", "sync.communication", 'expected "full", "input" or "none"',
         _set(SYNC, communication="partial")),
    Case("elbow", "agents.arm.elbow", 'expected "up" or "down"', _set(ARM, elbow="sideways")),
    Case("both-starts", "agents.arm.initial_position", "not both",
         _set(ARM, initial_position=[0.3, 0.0, 0.3])),
    Case("name-not-string", "name", "expected a name", lambda d: d.update(name=5)),
    # ---- agent names and the pair
    Case("bad-agent-name", "agents", 'invalid agent name "2arm"',
         lambda d: d["agents"].update({"2arm": d["agents"].pop(A)})),
    Case("reserved-agent-name", "agents", 'invalid agent name "sync"',
         lambda d: d["agents"].update({"sync": d["agents"].pop(A)})),
    Case("sync-agent-undefined", "sync.agents[1]", 'unknown agent "arn"; did you mean "arm"',
         _set(SYNC, agents=["vehicle", "arn"])),
    Case("sync-same-agent", "sync.agents", "expected two different agents",
         _set(SYNC, agents=["arm", "arm"])),
    Case("pacer-not-in-pair", "sync.pacer", "expected one of the synchronized agents",
         _set(SYNC, pacer="truck")),
    Case("sync-agents-one", "sync.agents", "expected two agent names",
         _set(SYNC, agents=["vehicle"])),
    # ---- timing
    Case("output-dt-not-multiple", "simulation.output_dt",
         "expected a multiple of the sampling period 0.001 s", _set(SIM, output_dt=0.0105)),
    Case("sync-rate-vs-control-rate", "sync.rate", "multiple of the control period",
         lambda d: (SIM(d).update(control_rate=1000.0), SYNC(d).update(rate=300.0))),
    Case("output-dt-above-t-final", "simulation.output_dt", "expected output_dt <= t_final",
         _set(SIM, t_final=0.5, output_dt=1.0)),
    # ---- expressions
    Case("unsafe-expression", "agents.arm.curve.components[0]", "not allowed",
         _set(ARM, curve={"type": "expression",
                          "components": ["__import__('os').system('echo pwned')", "sin(t)",
                                         "0.1"]})),
    Case("unsafe-attribute", "sync.constraint", "not allowed",
         _set(SYNC, constraint="s.__class__")),
    Case("implicit-unknown-name", "agents.vehicle.curve.implicit", "unknown name 'z'",
         _set(VEH, curve={"type": "ellipse", "a": 0.6, "b": 0.3, "implicit": "x^2 + z^2 - 1"})),
    Case("constraint-log-zero", "sync.constraint", "not continuous on",
         _set(SYNC, constraint="log(s)")),
    # ---- curves (checked by the geometry, before simulating)
    Case("curve-not-closed", "agents.vehicle.curve", "not closed",
         _set(VEH, curve={"type": "expression", "components": ["cos(t)", "sin(t) + 0.1*t"]})),
    Case("curve-cusp", "agents.vehicle.curve", "not regular",
         _set(VEH, initial_state=[0.1, 0.05, 0.0, 0.1],
              curve={"type": "expression", "components": ["0.3*(1 - cos(t))*cos(t)",
                                                          "0.3*(1 - cos(t))*sin(t)"]})),
    Case("curve-not-finite", "agents.vehicle.curve", "not finite",
         _set(VEH, curve={"type": "expression", "components": ["log(cos(t))", "sin(t)"]})),
    Case("arm-planar-curve", "agents.arm.curve", "follows curves in R^3",
         _set(ARM, curve={"type": "ellipse", "a": 0.5, "b": 0.3})),
    Case("vehicle-spatial-curve", "agents.vehicle.curve", "follows planar curves",
         _set(VEH, curve=ARM_621)),
    Case("arm-frenet", "agents.arm.curve", "Frenet condition fails",
         _set(ARM, curve={"type": "expression", "components": [
             "(0.3 + 0.1*cos(3*t))*cos(t) + 0.1", "(0.3 + 0.1*cos(3*t))*sin(t) + 0.4", "0.3"]})),
    Case("waypoints-coincide", "agents.vehicle.curve.points", "coincide",
         _set(VEH, curve={"type": "waypoints", "points": [[0, 0], [1, 0], [1, 0], [0, 1]]})),
    # ---- reachability and the tube
    Case("arm-unreachable-621", "agents.arm.curve", "unreachable for arc length in [",
         _set(ARM, curve=ARM_621)),
    Case("vehicle-outside-tube", "agents.vehicle.initial_state",
         "is 0.5 m from the curve, outside its tubular neighbourhood of radius 0.15 m",
         _set(VEH, initial_state=[1.1, 0.0, 1.5707963, 0.1])),
    Case("arm-outside-tube", "agents.arm.initial_joints", "outside its tubular neighbourhood",
         _set(ARM, initial_joints=[0.0, 0.5, -1.0, 0.0])),
    Case("arm-singular-start", "agents.arm.initial_joints", "kinematically singular",
         _set(ARM, initial_joints=[0.0, 0.0, 0.0, 0.0])),
    Case("arm-initial-position-unreachable", "agents.arm.initial_position",
         "from the shoulder", lambda d: (ARM(d).pop("initial_joints"),
                                        ARM(d).update(initial_position=[2.0, 0.0, 0.0]))),
    Case("limacon-start-outside-inverse-curvature", "agents.vehicle.initial_state",
         "1/max curvature", base="linear-constraint", warnings=True,
         mutate=_set(VEH, initial_state=[0.54, 0.0, 1.5707963, 0.1])),
    # ---- infeasible synchronization
    Case("communication-none-linear", "sync.communication",
         "feasible only for a constant constraint",
         _set(SYNC, communication="none", pacer="vehicle")),
    Case("communication-none-pacer-second", "sync.pacer", "only the first agent can pace",
         _set(SYNC, communication="none", constraint="0.5")),
    Case("communication-input-nonlinear", "sync.communication",
         "feasible only when f' is a non-zero constant",
         _set(SYNC, communication="input", constraint="L2/L1^2*s^2"), warnings=True),
    Case("pacer-second-fprime-zero", "sync.pacer", "make the first agent the pacer",
         _set(SYNC, constraint="L2/L1^2*s^2"), warnings=True),
    # ---- files, names, options
    Case("toml-syntax", "", "TOML syntax error",
         source='name = "x"\n[simulation]\nt_final 60.0\n'),
    Case("toml-duplicate-key", "", "TOML syntax error",
         source='name = "x"\nname = "y"\n'),
    Case("toml-unclosed-array", "", "TOML syntax error",
         source='name = "x"\n[simulation]\nt_final = [1.0, 2.0\n'),
    Case("empty-agents", "agents", "expected at least one agent table",
         source='name = "x"\n[simulation]\nt_final = 1.0\n[agents]\n'),
    Case("unknown-bundled-name", "", 'unknown scenario "defualt"',
         args=lambda path, out: ["run", "defualt", "--out", str(out)]),
    Case("missing-file", "", "scenario file not found",
         args=lambda path, out: ["run", str(path.parent / "nope.toml"), "--out", str(out)]),
    Case("scenario-is-directory", "", "is a directory",
         args=lambda path, out: ["run", str(out), "--out", str(out)]),
    Case("t-final-option-text", "--t-final", "expected a positive number of seconds",
         args=lambda path, out: ["run", "default", "--t-final", "abc", "--out", str(out)]),
    Case("t-final-option-negative", "--t-final", "got '-2'",
         args=lambda path, out: ["run", "default", "--t-final", "-2", "--out", str(out)]),
    Case("t-final-option-nan", "--t-final", "got 'nan'",
         args=lambda path, out: ["run", "default", "--t-final", "nan", "--out", str(out)]),
    Case("out-is-a-file", "--out", "is not a directory",
         args=lambda path, out: ["run", "default", "--out", str(out / "sentinel.txt")]),
    Case("unknown-option", "", "unrecognized arguments: --fast",
         args=lambda path, out: ["run", "default", "--fast", "--out", str(out)]),
    # ---- found by fuzzing: values that passed the checks and crashed the run
    Case("max-steps-beyond-int64", "simulation.max_steps", "expected a whole number in [1, 1e+15]",
         _set(SIM, max_steps=99999999999999999999)),
    Case("out-empty", "--out", "expected a directory name, got an empty one",
         args=lambda path, out: ["run", "default", "--out", ""]),
    Case("device-file", "", "is too large: more than 16,777,216 bytes",
         args=lambda path, out: ["run", "/dev/zero", "--out", str(out)]),
    Case("waypoints-spacing-below-resolution", "agents.vehicle.curve.points",
         "too close for a curve 2e+14 m long",
         _set(VEH, curve={"type": "waypoints",
                          "points": [[0.6, 0], [0, 1e14], [-0.6, 0], [0, -0.3]]})),
    Case("name-empty", "name", "expected a name, got an empty text",
         lambda d: d.update(name="")),
    Case("name-escape-sequence", "name", "control character U+001B",
         lambda d: d.update(name="x\x1b[2Jy")),
    Case("description-bidi-override", "description", "control character U+202E",
         lambda d: d.update(description="abc\u202edef")),
    Case("network-seed-beyond-int64", "network.seed", "expected a whole number in [0, 2^63 - 1]",
         lambda d: d.update(network={"seed": 2**63})),
    Case("network-delay-too-many-messages", "network.delay",
         "messages in flight on a link at 1000 Hz; at most 1e+06",
         lambda d: d.update(network={"delay": 1e6, "timeout": 2e6})),
    # ---- found by fuzzing: misleading messages
    Case("curve-constant-overflows", "agents.arm.curve.components[0]",
         "the constant 3e400 overflows float64 (|x| > 1.8e308)",
         _set(ARM, curve={"type": "expression",
                          "components": ["3e400*cos(t)", "0.4*sin(t)", "0.2*cos(t)+0.07"]})),
    Case("curve-constant-product-overflows", "agents.arm.curve.components[0]",
         "the constant factor 1.00e+616 of '1e308*1e308*cos(t)' overflows float64",
         _set(ARM, curve={"type": "expression",
                          "components": ["1e308*1e308*cos(t)", "0.4*sin(t)", "0.2*cos(t)+0.07"]})),
    Case("constraint-constant-overflows", "sync.constraint",
         "the constant 1e308*1e308 = 1.00e+616 overflows float64",
         _set(SYNC, constraint="s + 1e308*1e308")),
    Case("constraint-overflows-on-domain", "sync.constraint",
         "'1e308*s' overflows float64 at s = 1.79813 in [0, L1] = [0, 2.90653]: f(s) is not "
         "finite", _set(SYNC, constraint="1e308*s")),
    Case("constraint-overflows-with-lengths", "sync.constraint",
         "'L1*1e308*s' overflows float64 with L1 = 2.90653, L2 = 2.66367: it has the constant "
         "2.907e+308", _set(SYNC, constraint="L1*1e308*s")),
]

assert len({c.id for c in CASES}) == len(CASES)


def _scenario_file(case: Case, root: Path) -> Path:
    path = root / "scenario.toml"
    if case.source is not None:
        path.write_text(case.source)
    else:
        d = copy.deepcopy(bundled.read(case.base))
        if case.mutate is not None:
            case.mutate(d)
        path.write_text(to_toml(d))
    return path


def _argv(case: Case, path: Path, out: Path) -> list[str]:
    if case.args is not None:
        return case.args(path, out)
    return ["run", str(path), "--out", str(out), *case.extra]


def _check_stderr(case: Case, err: str) -> str:
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert lines, "nothing on stderr"
    errors = [ln for ln in lines if ln.startswith("error: ")]
    assert len(errors) == 1, lines
    assert lines[-1] == errors[0], "the error line comes last"
    assert all(ln.startswith("warning: ") for ln in lines[:-1]), lines
    if case.warnings:
        assert len(lines) >= 2, "expected warning lines before the error"
    line = errors[0]
    if case.key:
        assert line.startswith(f"error: {case.key}: ") or f" {case.key}: " in line, line
    assert case.text in line, line
    return line


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_invalid_input_exits_2_and_leaves_outputs_untouched(case, tmp_path, capsys,
                                                            no_simulation):
    path = _scenario_file(case, tmp_path)
    out = populated_out(tmp_path)
    before = snapshot(tmp_path)
    rc = main(_argv(case, path, out))
    captured = capsys.readouterr()
    assert rc == 2, captured.err
    _check_stderr(case, captured.err)
    assert snapshot(tmp_path) == before  # byte for byte, and no temporary directory left


CHECK_CASES = [c for c in CASES if c.args is None]


@pytest.mark.parametrize("case", CHECK_CASES, ids=[c.id for c in CHECK_CASES])
def test_check_rejects_the_same_input(case, tmp_path, capsys, no_simulation):
    path = _scenario_file(case, tmp_path)
    rc = main(["check", str(path)])
    captured = capsys.readouterr()
    assert rc == 2, captured.err
    _check_stderr(case, captured.err)
    assert "ok:" not in captured.out


@pytest.mark.parametrize("case_id", ["curve-constant-overflows", "curve-constant-product-overflows",
                                     "constraint-constant-overflows",
                                     "constraint-overflows-on-domain",
                                     "constraint-overflows-with-lengths"])
def test_expression_errors_name_their_key_once(case_id, tmp_path, capsys, no_simulation):
    # once "error: sync: sync.constraint: the constant 1.0000000000000000000... is not finite"
    case = next(c for c in CASES if c.id == case_id)
    assert main(["check", str(_scenario_file(case, tmp_path))]) == 2
    line = _check_stderr(case, capsys.readouterr().err)
    assert line.startswith(f"error: {case.key}: ") and line.count(case.key) == 1, line
    assert "not continuous" not in line and "is not finite in floating point" not in line, line


def test_at_least_thirty_distinct_invalid_scenarios():
    assert len(CASES) >= 30


SUBPROCESS_CASES = ["toml-syntax", "agent-misspelt", "unknown-bundled-name",
                    "arm-unreachable-621", "vehicle-outside-tube"]


@pytest.mark.parametrize("case_id", SUBPROCESS_CASES)
def test_invalid_input_through_python_m_syncpath(case_id, tmp_path):
    case = next(c for c in CASES if c.id == case_id)
    path = _scenario_file(case, tmp_path)
    out = populated_out(tmp_path)
    before = snapshot(tmp_path)
    env = {k: v for k, v in os.environ.items() if k != "SYNCPATH_DEBUG"}
    proc = subprocess.run([sys.executable, "-m", "syncpath", *_argv(case, path, out)],
                          capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 2, proc.stderr
    _check_stderr(case, proc.stderr)
    assert snapshot(tmp_path) == before


# --------------------------------------------------------------------------- messages


def test_message_names_key_expected_and_got():
    d = base()
    agent(d, A)["transversal_gains"] = [1.0, -1.0]
    with pytest.raises(ScenarioError) as info:
        validate_scenario(d)
    assert info.value.key == "agents.arm.transversal_gains"
    assert str(info.value).startswith("agents.arm.transversal_gains: expected two negative "
                                      "numbers")
    assert str(info.value).endswith("got [1.0, -1.0]")
    assert isinstance(info.value, SpecError)


def test_unreachable_arm_suggests_wrist_setpoints(no_simulation):
    from syncpath.scenario import build

    d = base()
    agent(d, A)["curve"] = ARM_621
    with pytest.raises(ScenarioError) as info:
        build(d)
    msg = str(info.value)
    # the 6.2.1 curve comes within 0.30 m of the shoulder; q4 = 0 reaches 0.335 m
    assert "outside the reachable shell [0.335, 1.005] m" in msg
    # the exact feasible set is |q4| in [0.737183, 2.056893] rad, shown rounded inwards
    assert "wrist_setpoint in [-2.056, -0.738] or [0.738, 2.056] rad" in msg
    m = re.search(r"arc length in \[([0-9.]+), ([0-9.]+)\] m", msg)
    assert m is not None and 0.55 < float(m.group(1)) < float(m.group(2)) < 1.0


def test_toml_error_reports_line_and_column(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('name = "x"\n\n[simulation]\nt_final 60.0\n')
    with pytest.raises(ScenarioError) as info:
        load_scenario(p)
    assert "line 4" in str(info.value) and "column" in str(info.value)
    assert "\n" not in str(info.value)


def test_internal_error_exits_1_without_traceback(tmp_path, capsys, monkeypatch):
    import syncpath.sim.simulator as simulator

    def boom(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(simulator, "simulate_system", boom)
    out = populated_out(tmp_path)
    before = snapshot(tmp_path)
    monkeypatch.delenv("SYNCPATH_DEBUG", raising=False)
    assert main(["run", "default", "--t-final", "0.1", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.strip().splitlines()[-1] == "error: internal error: RuntimeError: boom"
    assert "Traceback" not in err
    assert snapshot(tmp_path) == before
    monkeypatch.setenv("SYNCPATH_DEBUG", "1")
    assert main(["run", "default", "--t-final", "0.1", "--out", str(out)]) == 1
    assert "Traceback" in capsys.readouterr().err


def test_a_figure_that_cannot_be_drawn_costs_no_data(tmp_path, capsys):
    """speed = 1e308 (valid input, the run stops at t = 0): drawing the figures failed in
    matplotlib and nothing was written. Now summary.json and trajectory.csv are written,
    with a warning, and the exit status is the run's (1)."""
    path = tmp_path / "s.toml"
    d = bundled.read("default")
    del d["agents"]["arm"], d["sync"]
    d["simulation"]["t_final"] = 1.0
    d["agents"]["vehicle"]["speed"] = 1e308
    path.write_text(to_toml(d))
    out = tmp_path / "o"
    assert main(["run", str(path), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and "warning: figures: not all drawn (" in err
    summary = json.loads((out / "summary.json").read_text())
    assert any(w.startswith("figures: not all drawn") for w in summary["warnings"])
    assert (out / "trajectory.csv").stat().st_size > 0


def test_failure_while_writing_leaves_directory_untouched(tmp_path):
    from types import SimpleNamespace

    import numpy as np

    from syncpath.scenario.output import write_outputs

    class Result:
        def __init__(self):
            self.t = np.arange(3) * 0.5
            self.signals = {}
            self.summary = {"name": "fake", "t_final": 1.0}
            self.system = SimpleNamespace(agents=[], graph=None)

        def __getitem__(self, k):
            return self.t

    def failing_figures(result, directory):
        (Path(directory) / "half.png").write_bytes(b"\x89PNG")
        raise OSError("disk full")

    out = populated_out(tmp_path)
    before = snapshot(tmp_path)
    with pytest.raises(OSError, match="disk full"):
        write_outputs(Result(), out, figures=failing_figures)
    assert snapshot(tmp_path) == before
    files = write_outputs(Result(), out, figures=lambda r, d: [])
    assert {f.name for f in files} == {"summary.json", "trajectory.csv"}
    assert (out / "sentinel.txt").read_text() == "keep me\n"
    assert json.loads((out / "summary.json").read_text())["name"] == "fake"
