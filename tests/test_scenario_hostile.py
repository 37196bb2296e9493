"""Regression tests for the hostile inputs of issue 13 (parts 1 and 2).

Each case once ended in an internal error, a traceback from compiled code, a hang or an
unnamed key. Through the command line in-process (``main([...])``): the exit status is 0,
1 (a valid run that failed, with its outputs) or 2 (invalid input), stderr has at most one
``error:`` line, which names the key, and no traceback.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import sympy as sp

import syncpath
from scenario_fuzz import deep_list, deep_table, to_toml
from syncpath.cli import main
from syncpath.errors import SpecError
from syncpath.geometry.expression_limits import MAX_CURVE_OPS
from syncpath.geometry.expressions import parse_expression
from syncpath.geometry.tape import build_tape
from syncpath.scenario import ScenarioError, bundled, load_scenario
from syncpath.scenario.schema.scenario import MAX_OUTPUT_ROWS, MIN_RTOL
from syncpath.scenario.schema.stiffness import DP5_STABILITY, fastest_pole, sampled_radius


def _vehicle(**kw):
    """A one-vehicle scenario on an ellipse (valid as it stands)."""
    v = {"model": "unicycle", "initial_state": [0.7, 0.0, 1.5707963, 0.1],
         "curve": {"type": "ellipse", "a": 0.6, "b": 0.3}}
    v.update(kw)
    return {"name": "hostile", "simulation": {"t_final": 2.0, "output_dt": 0.01},
            "agents": {"vehicle": v}}


def _cli(capfd, tmp_path, data, *args):
    """Run ``syncpath <args> FILE`` on ``data``; returns (status, stdout, error lines)."""
    path = tmp_path / "s.toml"
    path.write_text(data if isinstance(data, str) else to_toml(data))
    argv = [args[0], str(path), *args[1:]]
    if args[0] == "run":
        argv += ["--out", str(tmp_path / "out")]
    code = main(argv)
    out, err = capfd.readouterr()  # capfd: also what compiled code would print
    assert "Traceback" not in err and "Exception ignored" not in err, err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(errors) <= 1, err
    return code, out, errors


def _expression_vehicle(x: str, y: str = "0.3*sin(t)"):
    return _vehicle(curve={"type": "expression", "components": [x, y]})


# --------------------------------------------------------------------------- part 1


def test_huge_integer_power_is_evaluated_not_compiled(capfd, tmp_path):
    # cos(t)^99999999 once made numba fail ("Int value is too large"). As a tape it is 27
    # squarings and products; the curve is then 0.6 cos t + a spike of width ~1e-4 at t = 0
    # (cos(t)^n ~ exp(-n t^2 / 2)), whose derivatives are far beyond what the checks accept
    code, _, errors = _cli(capfd, tmp_path, _expression_vehicle(
        "0.6*cos(t) + cos(t)**99999999"), "check")
    assert code == 2
    assert errors[0].startswith("error: agents.vehicle.curve")
    tape = build_tape([parse_expression("cos(t)**99999999", ["t"])], [sp.Symbol("t", real=True)])
    assert tape.n_ops <= 2 * 27 + 4  # binary powering: at most 2 log2(n) products


@pytest.mark.parametrize("depth", [1000, 5000])
@pytest.mark.parametrize("kind", ["array", "table"])
def test_deep_nesting_is_refused_with_the_key(capfd, tmp_path, depth, kind):
    data = _vehicle()
    data["simulation"]["extra"] = deep_list(depth) if kind == "array" else deep_table(depth)
    code, _, errors = _cli(capfd, tmp_path, data, "check")
    assert code == 2
    assert "simulation.extra" in errors[0] and "nest" in errors[0], errors
    # the same dict given to the library: a ScenarioError, not a RecursionError
    with pytest.raises(ScenarioError, match=r"simulation\.extra"):
        load_scenario(data)


@pytest.mark.parametrize("depth", [20, 100])
def test_nested_sin_is_checked_in_linear_work(capfd, tmp_path, depth):
    # sin nested 20 deep took `check` 43 s and 100 deep over 150 s (symbolic derivatives of
    # order 5 grow exponentially). On a tape the work is one operation per function per
    # evaluation, whatever the derivative order: the tape has ~ depth operations
    inner = "sin(" * depth + "t" + ")" * depth
    code, out, errors = _cli(capfd, tmp_path, _expression_vehicle(
        f"0.6*cos(t) + 0.01*{inner}"), "check")
    assert code == 0 and not errors and out.startswith("ok:")
    t = sp.Symbol("t", real=True)
    tape = build_tape([parse_expression(inner, ["t"], symbols={"t": t})], [t])
    assert tape.n_ops <= depth + 2


def test_expression_size_is_bounded_with_a_keyed_error(capfd, tmp_path):
    # integer powers become products: 250 terms (t + k)^(2^62 - 1) make 250 x 122
    # operations, more than the bound of a curve's tape (MAX_CURVE_OPS)
    terms = "+".join(f"1e-9*(t+{k})^4611686018427387903" for k in range(250))
    assert len(terms) < 10_000  # within the parser's length limit: the tape bound decides
    code, _, errors = _cli(capfd, tmp_path, _expression_vehicle(
        f"0.6*cos(t) + {terms}"), "check")
    assert code == 2
    assert errors[0].startswith("error: agents.vehicle.curve")
    assert f"too large: more than {MAX_CURVE_OPS} operations" in errors[0]


def test_extreme_gains_are_refused_before_any_compiled_code_runs(capfd, tmp_path):
    # [-1e308, -1e308] once printed "mass matrix is not positive definite" from inside a
    # compiled callback ("Exception ignored in ...") and a Python traceback
    data = copy.deepcopy(bundled.read("default"))
    data["agents"]["arm"]["transversal_gains"] = [-1e308, -1e308]
    code, _, errors = _cli(capfd, tmp_path, data, "run")
    assert code == 2
    assert errors[0].startswith("error: agents.arm.transversal_gains")
    assert "pole" in errors[0] and "max_steps" in errors[0]
    assert not (tmp_path / "out").exists()


def test_non_spd_mass_matrix_gives_nan_inside_compiled_code():
    # the generated Cholesky solve runs inside compiled callbacks, which must not raise: a
    # mass matrix that is not positive definite (negative link masses here, or a state
    # that is not finite) gives NaN, which the integrator treats as a failed step
    from syncpath.plants.arm4 import Arm4

    x = np.array([0.1, 0.2, -0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    xdot = np.empty(8)
    good = Arm4()
    good.dynamics_kernel(x, np.zeros(4), good.params_array, xdot)
    assert np.all(np.isfinite(xdot))
    p = good.params_array.copy()  # masses the constructor would refuse, given to the kernel
    for name in ("m2", "m3", "m4"):
        p[good.param_names.index(name)] = -50.0
    good.dynamics_kernel(x, np.zeros(4), p, xdot)
    assert np.all(np.isnan(xdot[4:])) and np.all(xdot[:4] == 0.0)
    good.dynamics_kernel(np.full(8, np.nan), np.zeros(4), good.params_array, xdot)
    assert np.all(np.isnan(xdot[4:]))


@pytest.mark.filterwarnings("error::pytest.PytestUnraisableExceptionWarning")
def test_start_at_zero_speed_perpendicular_to_the_curve_is_handled(capfd, tmp_path):
    # a start at (0.7, 0) heading 0 (along the normal of the ellipse) at speed 0 raised
    # ZeroDivisionError inside compiled code: at zero speed the singular chart is in use,
    # whose tangential control divides by D[0, 0] = 0. Later the run stopped at once
    # (exit 1); the law's input at the start is now checked, so `check` and `run` refuse
    # it (exit 2, one error line that says why) and nothing is written
    data = _vehicle(initial_state=[0.7, 0.0, 0.0, 0.0])
    for command in ("check", "run"):
        code, _, errors = _cli(capfd, tmp_path, data, command)
        assert code == 2 and len(errors) == 1, errors
        assert errors[0].startswith("error: agents.vehicle.initial_state: the control law "
                                    "gives a non-finite input at the start"), errors
        assert "singular chart" in errors[0] and "cos(theta_tilde) = 0" in errors[0]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("table, key", [("simulation", "simulation.t_fnal"),
                                        ("sync", "sync.typ"),
                                        ("agents.vehicle", "agents.vehicle.speeed"),
                                        ("", "nmae")])
def test_unknown_key_at_the_top_of_a_table_is_named(capfd, tmp_path, table, key):
    data = _vehicle()
    data["sync"] = {"type": "none"}
    where = data
    for part in filter(None, table.split(".")):
        where = where[part]
    where[key.rsplit(".", 1)[-1]] = 1.0
    code, _, errors = _cli(capfd, tmp_path, data, "check")
    assert code == 2
    assert errors[0].startswith(f"error: {key}: unknown key"), errors


def test_blank_key_is_quoted_in_the_message(capfd, tmp_path):
    data = _vehicle()
    data["simulation"][" "] = 1
    code, _, errors = _cli(capfd, tmp_path, data, "check")
    assert code == 2 and errors[0].startswith('error: simulation." ": unknown key'), errors


def test_integer_beyond_float_range_is_too_large(capfd, tmp_path):
    data = _vehicle()
    data["simulation"]["t_final"] = 10**400
    code, _, errors = _cli(capfd, tmp_path, data, "check")
    assert code == 2 and errors[0].startswith("error: simulation.t_final") and "large" in errors[0]


def test_constant_subexpressions_are_folded_in_floating_point():
    # sin(exp(99999999)) made SymPy compute with ~1e8 digits; folded, exp overflows and the
    # error says which subexpression cannot be evaluated
    with pytest.raises(SpecError, match="cannot be evaluated"):
        parse_expression("t + sin(exp(99999999))", ["t"])
    e = parse_expression("t + sin(exp(2))", ["t"])
    (t,) = e.free_symbols
    assert float(e.subs(t, 0)) == pytest.approx(math.sin(math.exp(2)), rel=1e-15)


# --------------------------------------------------------------------------- part 2


def test_rtol_below_double_precision_is_refused_with_the_reason(capfd, tmp_path):
    data = _vehicle()
    data["simulation"]["rtol"] = 1e-16
    code, _, errors = _cli(capfd, tmp_path, data, "check")
    assert code == 2
    assert errors[0].startswith("error: simulation.rtol") and "machine epsilon" in errors[0]
    data["simulation"]["rtol"] = MIN_RTOL  # the bound itself is accepted
    code, _, errors = _cli(capfd, tmp_path, data, "check")
    assert code == 0, errors


@pytest.mark.parametrize("key, value", [("transversal_gains", [-1e9, -1e9]),
                                        ("speed_gain", 1e9)])
def test_gains_stiffer_than_the_step_budget_allows_are_refused(capfd, tmp_path, key, value):
    # a pole of 1e9 1/s over t_final = 2 s needs >= 2e9 / 3.3 = 6e8 explicit steps, more than
    # the default budget of 5e7: refused at once instead of running for hours
    data = _vehicle(**{key: value})
    code, _, errors = _cli(capfd, tmp_path, data, "check")
    assert code == 2
    assert errors[0].startswith(f"error: agents.vehicle.{key}")
    assert "pole" in errors[0] and "max_steps" in errors[0]
    # the same gains fit a budget that allows them
    data["simulation"]["max_steps"] = 10**9
    code, _, errors = _cli(capfd, tmp_path, data, "check")
    assert code == 0, errors


def test_gains_too_fast_for_the_control_rate_are_refused(capfd, tmp_path):
    # poles -100 and -100.01 1/s sampled at 10 Hz (T = 0.1 s): the zero-order-hold loop of
    # the double integrator is unstable
    data = _vehicle(transversal_gains=[-1e4, -200.0])
    data["simulation"]["control_rate"] = 10.0
    data["simulation"]["output_dt"] = 0.1
    code, _, errors = _cli(capfd, tmp_path, data, "check")
    assert code == 2
    assert errors[0].startswith("error: agents.vehicle.transversal_gains")
    assert "control_rate" in errors[0] and "unstable" in errors[0]


def test_stiffness_bounds():
    # s^2 + 3 s + 2 = (s + 1)(s + 2); s^2 + s + 1 has |s| = 1; huge gains do not overflow
    assert fastest_pole(-2.0, -3.0) == pytest.approx(2.0, rel=1e-15)
    assert fastest_pole(-1.0, -1.0) == pytest.approx(1.0, rel=1e-15)
    assert fastest_pole(-1e308, -1e308) == pytest.approx(1e308, rel=1e-15)
    assert DP5_STABILITY == pytest.approx(3.3, abs=0.01)
    # zero-order hold: poles -1 and -2 at 1 kHz: the radius is 1 - T |lambda_slow| up to
    # O(T^2) = 1e-6
    assert sampled_radius(-2.0, -3.0, 1e-3) == pytest.approx(1.0 - 1e-3, abs=2e-6)
    # T = 1 ms with gains (-4e6, -4e3): eigenvalues -2 +- sqrt(5), radius 4.24
    assert sampled_radius(-4e6, -4e3, 1e-3) == pytest.approx(2.0 + math.sqrt(5.0), rel=1e-12)


def test_output_rows_are_bounded_with_the_key(capfd, tmp_path):
    data = _vehicle()
    data["simulation"].update(t_final=1e6, output_dt=1e-3)  # 1e9 rows
    code, _, errors = _cli(capfd, tmp_path, data, "check")
    assert code == 2
    assert errors[0].startswith("error: simulation.output_dt") and "rows" in errors[0]
    sc = load_scenario(_vehicle())
    # t_final = 2 s every 0.01 s: rows at 0, 0.01, ..., 2 (the header aside)
    assert sc.output_rows() == 201
    assert MAX_OUTPUT_ROWS >= 10**6


def test_run_writes_the_rows_the_scenario_announces(tmp_path):
    sc = load_scenario(_vehicle())
    res = syncpath.simulate(sc)
    assert len(res.t) == sc.output_rows()


def test_huge_integer_in_urdf_joints_is_too_large_not_an_internal_error(capfd, tmp_path):
    # found by the fuzz: math.isfinite(10**400) raised OverflowError inside the URDF table
    data = copy.deepcopy(bundled.read("ur5"))
    name = next(n for n, a in data["agents"].items() if a.get("model") == "urdf")
    data["agents"][name]["initial_joints"][0] = 10**400
    code, _, errors = _cli(capfd, tmp_path, data, "check")
    assert code == 2 and errors[0].startswith(f"error: agents.{name}.initial_joints"), errors


def test_deep_expression_is_not_differentiated_symbolically():
    # found by the fuzz: atan nested 190 deep sent SymPy's recursive diff to the stack
    # limit (61 s); deep trees go to the tape without symbolic derivatives
    from syncpath.geometry.symbolic import MAX_SYMBOLIC_DEPTH, small_derivatives

    t = sp.Symbol("t", real=True)
    deep = parse_expression("atan(" * 190 + "sin(t)" + ")" * 190, ["t"], symbols={"t": t})
    assert not small_derivatives([deep], [t], 5)
    shallow = parse_expression("atan(" * (MAX_SYMBOLIC_DEPTH - 3) + "t" + ")" * (
        MAX_SYMBOLIC_DEPTH - 3), ["t"], symbols={"t": t})
    assert small_derivatives([shallow], [t], 0)
    c = syncpath.curve({"type": "expression", "components": [
        "0.4*cos(t)", "atan(" * 190 + "sin(t)" + ")" * 190]})
    assert c.derivatives(np.array([0.0]), 1)[1, 0, 1] == pytest.approx(1.0, rel=1e-12)


def test_derivatives_outside_the_printed_language_fall_back_to_the_tape(capfd, tmp_path):
    # found by the fuzz: the symbolic derivative of sinh(abs(t)) holds DiracDelta, which the
    # code printer cannot write (an internal error); such expressions run on the tape, whose
    # abs has the one-sided derivatives sign(u) u^(k)
    c = syncpath.curve({"type": "expression", "components": [
        "0.6*cos(t)", "0.3*sin(t) + 0.01*sinh(abs(2 + sin(t)))"]})
    D = c.derivatives(np.array([1.0]), 2)[:, 0, 1]
    # 2 + sin t > 0: d/dt of 0.01 sinh(2 + sin t) is 0.01 cosh(2 + sin t) cos t (rounding)
    want = 0.3 * math.cos(1.0) + 0.01 * math.cosh(2.0 + math.sin(1.0)) * math.cos(1.0)
    assert D[1] == pytest.approx(want, rel=1e-14)
    code, _, errors = _cli(capfd, tmp_path, _expression_vehicle(
        "0.6*cos(t)", "0.3*sin(t) + 0.01*sinh(abs(2 + sin(t)))"), "check")
    assert code in (0, 2) and not any("internal error" in e for e in errors), errors


@pytest.mark.parametrize(("change", "key"), [
    ({"pacer_gain": 1e4}, "sync.pacer_gain"),  # T k_p = 200 at 50 Hz: |1 - T k_p| = 199
    ({"error_gains": [-1e6, -1e3]}, "sync.error_gains"),
])
def test_sync_gains_unstable_at_the_sync_rate_are_refused(tmp_path, capsys, change, key):
    # found by the fuzz: the delay-margin scenario (laws sampled at 50 Hz) with pacer_gain
    # scaled by 1e4 spent its whole step budget inside one tick (232 s) instead of exiting 2
    import syncpath
    from syncpath.cli import main
    from test_scenario_validation import to_toml

    data = syncpath.load_scenario("delay-margin").model_dump(exclude_unset=True, by_alias=True)
    data["sync"].update(change)
    path = tmp_path / "s.toml"
    path.write_text(to_toml(data))
    assert main(["check", str(path)]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert len(err) == 1 and err[0].startswith(f"error: {key}") and "50 Hz" in err[0], err
