"""The safe expression language and curve-specification errors."""

from __future__ import annotations

import math

import pytest
import sympy as sp

from syncpath.errors import CurveError, SpecError
from syncpath.geometry import ExpressionError, curve, parse_expression

t = sp.Symbol("t", real=True)


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("1 + 2*3", 7.0),
        ("2^3^2", 512.0),  # right associative like **
        ("-2^2", -4.0),
        ("2**-1", 0.5),
        ("sin(pi/2) + cos(0) + e", 2.0 + math.e),
        ("sqrt(16) + abs(-3) + exp(0) + log(e)", 9.0),
        ("tan(0) + sinh(0) + cosh(0) + tanh(0) + atan(1)", 1.0 + math.pi / 4),
        ("1.5e-3 * 2", 3e-3),
    ],
)
def test_language_evaluates(text, value):
    assert float(parse_expression(text, [])) == pytest.approx(value, rel=1e-15)


def test_variables_and_caret_precedence():
    e = parse_expression("t^2 + 3*t - 1", ["t"], symbols={"t": t})
    assert sp.simplify(e - (t**2 + 3 * t - 1)) == 0


@pytest.mark.parametrize(
    "text",
    [
        "__import__('os').system('touch syncpath-pwned')",
        "().__class__",
        "().__class__.__bases__[0].__subclasses__()",
        "open('x')",
        "eval('1')",  # safe: a rejected input string
        "exec('import os')",  # safe: a rejected input string
        "t.real",
        "[1, 2][0]",
        "lambda: 1",
        "'abc'",
        "1 if t else 2",
        "t < 1",
        "sin(t, 2)",
        "sin(x=1)",
        "sin(*t)",
        "globals()",
        "x",
        "sin",
        "1 +",
        "",
        "   ",
        "True",
        "1j",
        "t @ t",
        "t // 2",
        "t % 2",
        "~t",
        "(" * 500 + "1" + ")" * 500,
        "1/0",
        "9^9^9^9",
        "(-8)^(1/3)",
        "0^-1",
    ],
)
def test_unsafe_or_invalid_expressions_are_rejected(text, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # anything executed would leave files here
    with pytest.raises(ExpressionError) as err:
        parse_expression(text, ["t"], where="agents.arm.curve.components[0]")
    assert str(err.value).startswith("agents.arm.curve.components[0]: ")
    assert list(tmp_path.iterdir()) == []


def test_non_string_is_rejected():
    with pytest.raises(ExpressionError, match="expected an expression string"):
        parse_expression(3.0, ["t"])


def test_unknown_name_lists_allowed_variables():
    with pytest.raises(ExpressionError, match=r"unknown name 'y'.*allowed variables: t"):
        parse_expression("cos(y)", ["t"])


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ("circle", "expected a table"),
        ({}, "missing required key 'type'"),
        ({"type": "spiral"}, r"curve.type: unknown curve type 'spiral'"),
        ({"type": "circle"}, "missing required key 'radius'"),
        ({"type": "circle", "radius": -1.0}, "curve.radius: expected a positive number"),
        ({"type": "circle", "radius": "1"}, "curve.radius: expected a number"),
        ({"type": "circle", "radius": float("nan")}, "curve.radius: expected a finite number"),
        ({"type": "circle", "radius": True}, "curve.radius: expected a number"),
        ({"type": "circle", "radius": 1.0, "centre": [0, 0]}, "unknown key 'centre'"),
        (
            {"type": "ellipse", "a": 1.0, "b": 0.5, "center": [0.0]},
            "curve.center: expected a list of 2",
        ),
        ({"type": "ellipse", "a": 1.0}, "missing required key 'b'"),
        ({"type": "expression"}, "missing required key 'components'"),
        ({"type": "expression", "components": ["cos(t)"]}, "at least 2"),
        ({"type": "expression", "components": "cos(t)"}, "at least 2"),
        ({"type": "expression", "components": ["cos(t)", "sin(t)"], "period": 0}, "positive"),
        ({"type": "expression", "components": ["cos(t)", "open('f')"]}, r"components\[1\]"),
        ({"type": "waypoints", "points": [[0, 0], [1, 0], [1, 1]]}, "at least 4 points"),
        ({"type": "waypoints", "points": [[0, 0], [1, "a"], [1, 1], [0, 1]]}, "points"),
        ({"type": "waypoints", "points": [[0, 0], [1, 0], [1, 0], [0, 1]]}, "coincide"),
        (
            {"type": "circle", "radius": 1.0, "implicit": 3},
            "curve.implicit: expected an expression",
        ),
        ({"type": "circle", "radius": 1.0, "implicit": "x^2 + y^2 - 4"}, "not zero on the curve"),
        ({"type": "circle", "radius": 1.0, "implicit": "(x^2 + y^2 - 1)^2"}, "gradient"),
    ],
)
def test_curve_spec_errors_name_the_key(spec, match):
    with pytest.raises(SpecError, match=match):
        curve(spec)


def test_non_closed_expression_curve_is_rejected():
    with pytest.raises(CurveError, match="not closed"):
        curve({"type": "expression", "components": ["cos(t)", "sin(t) + 0.1*t"]})
    with pytest.raises(CurveError, match="not closed"):
        curve({"type": "expression", "components": ["cos(t)", "sin(t)"], "period": 3.0})


# ---- found by fuzzing: messages that misled


@pytest.mark.parametrize(
    ("text", "message"),
    [
        # 3e400 parses as inf: once "is not finite (division by zero?)"
        ("3e400*cos(t)", "W: the constant 3e400 overflows float64 (|x| > 1.8e308)"),
        ("-3e400", "W: the constant 3e400 overflows float64"),
        ("1" + "0" * 400 + "*t", "W: the constant 1000000000"),
        # SymPy folded these into Floats beyond float64, which the tape printed as
        # "the constant 1.0000000000000000000000000000000000... is not finite"
        ("1e308*1e308", "W: the constant 1e308*1e308 = 1.00e+616 overflows float64"),
        ("1e308*1e308*cos(t)",
         "W: the constant factor 1.00e+616 of '1e308*1e308*cos(t)' overflows float64"),
        ("t + 1e308 + 1e308", "W: the constant term 2.00e+308 of 't + 1e308 + 1e308' overflows"),
        ("2*t/1e-308/1e-308", "the constant factor 2.00e+616 of '2*t/1e-308/1e-308' overflows"),
        # printed as written (not "1e+308 ** 2")
        ("t*1e308^2", "W: '1e308^2' cannot be evaluated: it overflows float64"),
        ("exp(1e300) + t", "W: 'exp(1e300)' cannot be evaluated: it overflows float64"),
        ("log(-1) + t", "W: 'log(-1)' cannot be evaluated: outside the domain of log"),
    ],
)
def test_overflowing_constants_are_named_as_written(text, message):
    with pytest.raises(ExpressionError) as info:
        parse_expression(text, ["t"], where="W")
    assert message in str(info.value)
    assert "is not finite" not in str(info.value)


def test_constants_within_float64_are_accepted():
    assert float(parse_expression("1e308*1e308/1e308", [])) == pytest.approx(1e308)
    assert float(parse_expression("1.7e308", [])) == 1.7e308


def test_period_mismatch_of_float64_rounding_is_said_as_such():
    # sin(1e9*t) is 2 pi-periodic, but not in float64: 1e9 * fl(2 pi) misses a multiple of
    # 2 pi by 1e-6 rad. Once "closed but not smooth at the period" (the value's gap 1e-10
    # passes the 1e-9 tolerance, the derivatives' gaps do not) or "not closed".
    for third in ("1e-4*sin(1e9*t)", "sin(1e9*t)"):
        with pytest.raises(CurveError) as info:
            curve({"type": "expression", "components": ["cos(t)", "sin(t)", third]})
        msg = str(info.value)
        assert "the curve is periodic only up to float64 rounding" in msg, msg
        assert "components[2] changes at" in msg and "float64 spacings" in msg, msg
        assert "expected components that are 6.28318530718-periodic in t" in msg, msg
        assert "not smooth" not in msg and "not closed" not in msg, msg


def test_derivative_that_is_not_periodic_is_named():
    # |sin(t/2)| closes up, but its derivative jumps from -1/2 to 1/2 at t = 0
    with pytest.raises(CurveError) as info:
        curve({"type": "expression", "components": ["cos(t)", "sin(t)", "abs(sin(t/2))"]})
    msg = str(info.value)
    assert "the curve is closed but not smooth at the period: its derivative of order 1 " \
           "differs by 0.5 between t = 0 and t + period = 6.28319" in msg, msg
    assert "float64" not in msg
    # a slightly wrong frequency is not rounding: 1e6 (1 + 1e-12) misses by 6e-6 rad
    with pytest.raises(CurveError, match=r"the curve is not closed: .* expected components "
                                         r"that are 6\.28318530718-periodic in t"):
        curve({"type": "expression",
               "components": ["cos(t)", "sin(t)", "1e-3*sin(1e6*(1 + 1e-12)*t)"]})
