"""The scenario schema (CONTRACT.md "Scenario file") as pydantic v2 models, and loading.

Every table of a scenario file is a frozen pydantic model that forbids unknown keys. The
validators are written here rather than taken from pydantic so that every problem becomes
ONE readable message that names the dotted key and says what was expected, e.g. ::

    agents.arm.transversal_gains: expected two negative numbers, got [1.0, -1.0]
    agents.arm.transversal_gain: unknown key; did you mean "transversal_gains"? (...)

:func:`load_scenario` accepts a path to a TOML file, the name of a bundled scenario, a dict
of the same shape as the file, or a :class:`Scenario`, and raises :class:`ScenarioError`
(a :class:`~syncpath.errors.SpecError`) for invalid input of any kind. The checks that need
the geometry (curves, reachability, the tube, the synchronization law) are made by
:func:`syncpath.scenario.build.build_system`.
"""

from __future__ import annotations

import difflib
import json
import math
import os
import re
import tomllib
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    model_validator,
)
from pydantic_core import PydanticCustomError

from ..errors import SpecError

__all__ = [
    "CURVE_TYPES",
    "MODELS",
    "AgentSpec",
    "Arm4Spec",
    "CurveSpec",
    "Scenario",
    "ScenarioError",
    "SimulationSpec",
    "SyncSpec",
    "UnicycleSpec",
    "did_you_mean",
    "load_scenario",
    "sampling_rates",
    "show",
]

#: Curve types of the ``curve`` tables.
CURVE_TYPES: tuple[str, ...] = ("circle", "ellipse", "expression", "waypoints")
#: Agent models.
MODELS: tuple[str, ...] = ("unicycle", "arm4")
#: Names that cannot be agent names (``sync.error`` is a column of trajectory.csv).
RESERVED_NAMES: tuple[str, ...] = ("sync", "t")
#: Agent names: identifiers, as TOML bare keys allow them.
NAME_PATTERN = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*")
#: The finite-time law runs sampled; this is its rate when ``sync.rate`` is absent (Hz).
FINITE_TIME_DEFAULT_RATE = 1000.0
#: Largest number of output rows of a run (t_final / output_dt + 1).
MAX_OUTPUT_ROWS = 10_000_000
#: Largest number of sampling instants of a run (t_final times the fastest rate); at about
#: 10 us per instant and agent pair, 5e7 is about ten minutes.
MAX_SAMPLES = 50_000_000

TWO_PI = 2.0 * math.pi


class ScenarioError(SpecError):
    """An invalid scenario; the message names the dotted key and says what was expected.

    Parameters
    ----------
    message : str
        What is wrong and what was expected.
    key : str, optional
        Dotted name of the offending setting (``"agents.arm.curve"``); prefixed to the
        message when given.
    """


# --------------------------------------------------------------------------- messages


def show(value: Any, limit: int = 160) -> str:
    """Render a value the way it would be written in TOML (for error messages).

    Parameters
    ----------
    value : Any
        The offending value.
    limit : int
        Longer renderings are cut and end with ``"..."``.

    Returns
    -------
    str
    """
    text = _show(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _show(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_show(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{k} = {_show(x)}" for k, x in v.items()) + "}"
    if v is None:
        return "nothing (None)"
    return str(v)


def did_you_mean(word: Any, options: Iterable[str]) -> str:
    """``'; did you mean "x"?'`` for the closest option, or ``""`` (difflib).

    Parameters
    ----------
    word : Any
        What was given.
    options : iterable of str
        What is allowed.
    """
    if not isinstance(word, str):
        return ""
    options = list(options)
    lower = {o.lower(): o for o in options}
    if word.lower() in lower and lower[word.lower()] != word:
        return f'; did you mean "{lower[word.lower()]}"?'
    close = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    if not close:
        close = difflib.get_close_matches(word.lower(), list(lower), n=1, cutoff=0.6)
        close = [lower[c] for c in close]
    return f'; did you mean "{close[0]}"?' if close else ""


def _err(message: str, sub: str = "") -> PydanticCustomError:
    """A validation error carrying our message; ``sub`` extends the key (".x", "[1]")."""
    return PydanticCustomError("spec", "{message}", {"message": message, "sub": sub})


def _join(key: str, sub: str) -> str:
    if not sub:
        return key
    if not key:
        return sub.lstrip(".")
    return key + sub if sub.startswith("[") else f"{key}.{sub.lstrip('.')}"


def _dotted(loc: Sequence[Any]) -> str:
    key = ""
    for part in loc:
        key = _join(key, f"[{part}]" if isinstance(part, int) else str(part))
    return key


# --------------------------------------------------------------------------- validators


def _need_number(v: Any, expect: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise _err(f"expected {expect}, got {show(v)}")
    try:
        x = float(v)
    except OverflowError:
        raise _err(f"expected {expect}, got {show(v)} (too large)") from None
    if not math.isfinite(x):
        raise _err(f"expected {expect}, got {show(v)} (NaN and infinity are not allowed)")
    return x


def _number(expect: str, check: Callable[[float], bool] | None = None,
            optional: bool = False) -> BeforeValidator:
    def validate(v: Any) -> float | None:
        if v is None and optional:
            return None
        x = _need_number(v, expect)
        if check is not None and not check(x):
            raise _err(f"expected {expect}, got {show(v)}")
        return x

    return BeforeValidator(validate)


def _vector(n: int, expect: str, check: Callable[[float], bool] | None = None,
            optional: bool = False) -> BeforeValidator:
    def validate(v: Any) -> tuple[float, ...] | None:
        if v is None and optional:
            return None
        if not isinstance(v, list | tuple):
            raise _err(f"expected {expect}, got {show(v)}")
        if len(v) != n:
            raise _err(f"expected {expect}, got {len(v)} value{'s' * (len(v) != 1)}: {show(v)}")
        out = []
        for x in v:
            if isinstance(x, bool) or not isinstance(x, int | float):
                raise _err(f"expected {expect}, got {show(v)}")
            y = float(x)
            if not math.isfinite(y):
                raise _err(f"expected {expect}, got {show(v)} (NaN and infinity are not "
                           "allowed)")
            if check is not None and not check(y):
                raise _err(f"expected {expect}, got {show(v)}")
            out.append(y)
        return tuple(out)

    return BeforeValidator(validate)


def _choice(*options: str) -> BeforeValidator:
    quoted = [f'"{o}"' for o in options]
    expect = quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]

    def validate(v: Any) -> str:
        if isinstance(v, str) and v in options:
            return v
        raise _err(f"expected {expect}, got {show(v)}{did_you_mean(v, options)}")

    return BeforeValidator(validate)


def _one_line(expect: str) -> BeforeValidator:
    def validate(v: Any) -> str:
        if not isinstance(v, str):
            raise _err(f"expected {expect}, got {show(v)}")
        if "\n" in v or "\r" in v:
            raise _err(f"expected {expect} on one line, got a text with line breaks")
        return v.strip()

    return BeforeValidator(validate)


def _parse(text: str, variables: list[str]) -> None:
    """Check an expression with the safe parser; raise a message without a key."""
    from ..geometry.expressions import parse_expression  # lazy: imports sympy

    try:
        parse_expression(text, variables, where="")
    except SpecError as exc:
        msg = str(exc)
        raise _err(msg[2:] if msg.startswith(": ") else msg) from None


def _expression(variables: list[str], expect: str, optional: bool = False) -> BeforeValidator:
    def validate(v: Any) -> str | None:
        if v is None and optional:
            return None
        if not isinstance(v, str):
            raise _err(f"expected {expect}, got {show(v)}")
        _parse(v, variables)
        return v

    return BeforeValidator(validate)


def _components(v: Any) -> tuple[str, ...]:
    expect = 'a list of 2 or more expression strings in t, e.g. ["0.4*cos(t)", "0.4*sin(t)"]'
    if not isinstance(v, list | tuple) or len(v) < 2:
        raise _err(f"expected {expect}, got {show(v)}")
    for i, text in enumerate(v):
        if not isinstance(text, str):
            raise _err(f"expected an expression string in t, got {show(text)}", f"[{i}]")
        try:
            _parse(text, ["t"])
        except PydanticCustomError as exc:
            raise _err(exc.context["message"], f"[{i}]") from None
    return tuple(v)


def _points(v: Any) -> tuple[tuple[float, ...], ...]:
    expect = "a list of at least 4 points [x, y] or [x, y, z] of equal dimension"
    if not isinstance(v, list | tuple) or len(v) < 4:
        raise _err(f"expected {expect}, got {show(v)}")
    out = []
    for i, p in enumerate(v):
        if not isinstance(p, list | tuple) or len(p) < 2:
            raise _err(f"expected a point [x, y] or [x, y, z] (m), got {show(p)}", f"[{i}]")
        if len(p) != len(v[0]):
            raise _err(f"expected a point of dimension {len(v[0])} like the first, got "
                       f"{show(p)}", f"[{i}]")
        for x in p:
            if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
                raise _err(f"expected finite numbers (m), got {show(p)}", f"[{i}]")
        out.append(tuple(float(x) for x in p))
    return tuple(out)


def _arm_gains(v: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    expect = ("two negative numbers [K1, K2] or two such pairs [[K1, K2], [K1, K2]] (one per "
              "transversal channel)")

    def pair(p: Any) -> tuple[float, float] | None:
        if not isinstance(p, list | tuple) or len(p) != 2:
            return None
        if any(isinstance(x, bool) or not isinstance(x, int | float) for x in p):
            return None
        a, b = float(p[0]), float(p[1])
        return (a, b) if all(math.isfinite(x) and x < 0 for x in (a, b)) else None

    if isinstance(v, list | tuple) and len(v) == 2 and all(isinstance(p, list | tuple) for p in v):
        pairs = (pair(v[0]), pair(v[1]))
        if pairs[0] is not None and pairs[1] is not None:
            return pairs  # type: ignore[return-value]
    else:
        p = pair(v)
        if p is not None:
            return (p, p)
    raise _err(f"expected {expect}, got {show(v)}")


def _name_list(v: Any) -> tuple[str, str]:
    if (not isinstance(v, list | tuple) or len(v) != 2
            or not all(isinstance(x, str) for x in v)):
        raise _err(f'expected two agent names, e.g. ["vehicle", "arm"], got {show(v)}')
    return (v[0], v[1])


def _name(v: Any) -> str | None:
    if v is None:
        return None
    if not isinstance(v, str):
        raise _err(f"expected an agent name, got {show(v)}")
    return v


# --------------------------------------------------------------------------- field types

Finite = Annotated[float, _number("a finite number")]
Positive = Annotated[float, _number("a positive number", lambda x: x > 0)]
OptPositive = Annotated[float | None, _number("a positive number", lambda x: x > 0, True)]
NonNegative = Annotated[float, _number("a number >= 0", lambda x: x >= 0)]
OpenUnit = Annotated[float, _number("a number in (0, 1)", lambda x: 0 < x < 1)]
AboveOne = Annotated[float, _number("a number > 1", lambda x: x > 1)]
Vec2 = Annotated[tuple[float, float], _vector(2, "two finite numbers [cx, cy] (m)")]
NegPair = Annotated[tuple[float, float], _vector(2, "two negative numbers", lambda x: x < 0)]
PosPair = Annotated[tuple[float, float], _vector(2, "two positive numbers", lambda x: x > 0)]
Implicit = Annotated[str | None, _expression(["x", "y"], "an expression string in x and y",
                                             optional=True)]


# --------------------------------------------------------------------------- base table


class _Table(BaseModel):
    """A table of the scenario file: unknown keys named with a suggestion, no extras."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=False)

    #: How the table is named in messages ("[simulation]", "an arm4 agent", ...).
    table: ClassVar[str] = "table"
    #: What the table looks like, for "expected ..." when it is not a table at all.
    looks_like: ClassVar[str] = "a table"

    @model_validator(mode="before")
    @classmethod
    def _check_keys(cls, data: Any) -> Any:
        if isinstance(data, BaseModel):
            return data
        if not isinstance(data, Mapping):
            raise _err(f"expected {cls.looks_like}, got {show(data)}")
        allowed = list(cls.model_fields)
        for key in data:
            if key not in cls.model_fields:
                hint = did_you_mean(key, allowed)
                raise _err(f"unknown key{hint} (keys of {cls.table}: {', '.join(allowed)})",
                           str(key))
        for key, info in cls.model_fields.items():
            if info.is_required() and key not in data:
                what = f"; expected {info.description}" if info.description else ""
                raise _err(f"missing required key{what}", key)
        return data


# --------------------------------------------------------------------------- curves

_IMPLICIT_DOC = ("an expression string in x and y used as the transversal output s(y) "
                 "instead of the construction of chapter 4 (planar curves only)")


class CircleCurve(_Table):
    """``{type = "circle", radius = R, center = [cx, cy]}``."""

    table: ClassVar[str] = "a circle curve"
    type: Literal["circle"] = Field(description='"circle"')
    radius: Positive = Field(description="the radius, a positive number (m)")
    center: Vec2 = Field((0.0, 0.0), description="[cx, cy] (m)")
    implicit: Implicit = Field(None, description=_IMPLICIT_DOC)


class EllipseCurve(_Table):
    """``{type = "ellipse", a = A, b = B, center = [cx, cy]}``."""

    table: ClassVar[str] = "an ellipse curve"
    type: Literal["ellipse"] = Field(description='"ellipse"')
    a: Positive = Field(description="the semi-axis along x, a positive number (m)")
    b: Positive = Field(description="the semi-axis along y, a positive number (m)")
    center: Vec2 = Field((0.0, 0.0), description="[cx, cy] (m)")
    implicit: Implicit = Field(None, description=_IMPLICIT_DOC)


class ExpressionCurveSpec(_Table):
    """``{type = "expression", components = [...], period = P}``."""

    table: ClassVar[str] = "an expression curve"
    type: Literal["expression"] = Field(description='"expression"')
    components: Annotated[tuple[str, ...], BeforeValidator(_components)] = Field(
        description="one expression string in t per output coordinate (2 or more)")
    period: Positive = Field(TWO_PI, description="the period in t, a positive number")
    implicit: Implicit = Field(None, description=_IMPLICIT_DOC)


class WaypointsCurve(_Table):
    """``{type = "waypoints", points = [[x, y(, z)], ...]}`` (closed periodic spline)."""

    table: ClassVar[str] = "a waypoints curve"
    type: Literal["waypoints"] = Field(description='"waypoints"')
    points: Annotated[tuple[tuple[float, ...], ...], BeforeValidator(_points)] = Field(
        description="at least 4 points [x, y] or [x, y, z] (m)")
    implicit: Implicit = Field(None, description=_IMPLICIT_DOC)


CurveSpec = Annotated[CircleCurve | EllipseCurve | ExpressionCurveSpec | WaypointsCurve,
                      Field(discriminator="type")]

_CURVE_DOC = ('a curve table, e.g. {type = "ellipse", a = 0.6, b = 0.3} (types: '
              + ", ".join(CURVE_TYPES) + ")")


def curve_dict(spec: BaseModel) -> dict[str, Any]:
    """The curve specification as the plain dict :func:`syncpath.geometry.curve` takes."""
    out: dict[str, Any] = {}
    for key, value in spec.model_dump(exclude_none=True).items():
        if isinstance(value, tuple):
            value = [list(p) if isinstance(p, tuple) else p for p in value]
        out[key] = value
    return out


# --------------------------------------------------------------------------- agents


class UnicycleSpec(_Table):
    """``[agents.NAME]`` with ``model = "unicycle"``: the dynamic unicycle (2.1)."""

    table: ClassVar[str] = "a unicycle agent"
    looks_like: ClassVar[str] = 'an agent table with model = "unicycle" or "arm4"'
    model: Literal["unicycle"] = Field(description='"unicycle"')
    initial_state: Annotated[
        tuple[float, float, float, float],
        _vector(4, "four finite numbers [x1, x2, x3, x4]: position (m), heading (rad), "
                   "speed (m/s)"),
    ] = Field(description="four finite numbers [x1, x2, x3, x4]: position (m), heading (rad), "
                          "speed (m/s)")
    curve: CurveSpec = Field(description=_CURVE_DOC + "; planar")
    transversal_gains: NegPair = Field((-1.0, -1.0),
                                       description="two negative numbers [K1, K2]")
    singular_band: Positive = Field(0.01, description="delta, a positive number (m/s)")
    singular_gains: PosPair = Field((1.0, math.sqrt(2.0)),
                                    description="two positive numbers [a, b]")
    singular_hysteresis: AboveOne = Field(2.0, description="a number > 1")
    speed: Finite = Field(0.2, description="a finite number (m/s)")
    speed_gain: Positive = Field(1.0, description="a positive number (1/s)")
    track: Positive = Field(0.5, description="a positive number (m)")
    wheel_speed_limit: OptPositive = Field(None, description="a positive number (m/s)")


_JOINTS_DOC = "four finite numbers [q1, q2, q3, q4] (rad)"


class Arm4Spec(_Table):
    """``[agents.NAME]`` with ``model = "arm4"``: the thesis's 4-DOF manipulator (3.11)."""

    table: ClassVar[str] = "an arm4 agent"
    looks_like: ClassVar[str] = 'an agent table with model = "unicycle" or "arm4"'
    model: Literal["arm4"] = Field(description='"arm4"')
    initial_joints: Annotated[tuple[float, float, float, float] | None,
                              _vector(4, _JOINTS_DOC, optional=True)] = Field(
        None, description=_JOINTS_DOC + " (or initial_position)")
    initial_position: Annotated[
        tuple[float, float, float] | None,
        _vector(3, "three finite numbers [x, y, z] (m)", optional=True),
    ] = Field(None, description="three finite numbers [x, y, z] (m)")
    elbow: Annotated[str, _choice("up", "down")] = Field("up", description='"up" or "down"')
    initial_joint_rates: Annotated[
        tuple[float, float, float, float],
        _vector(4, "four finite numbers [dq1, dq2, dq3, dq4] (rad/s)"),
    ] = Field((0.0, 0.0, 0.0, 0.0), description="four finite numbers (rad/s)")
    curve: CurveSpec = Field(description=_CURVE_DOC + "; in R^3")
    transversal_gains: Annotated[
        tuple[tuple[float, float], tuple[float, float]], BeforeValidator(_arm_gains)
    ] = Field(((-1.0, -1.0), (-1.0, -1.0)),
              description="[K1, K2] (negative) or [[K1, K2], [K1, K2]]")
    wrist_setpoint: Finite = Field(0.0, description="a finite number (rad)")
    wrist_gains: PosPair = Field((1.0, 1.0), description="two positive numbers [K1, K2]")
    speed: Finite = Field(0.1, description="a finite number (m/s)")
    speed_gain: Positive = Field(1.0, description="a positive number (1/s)")

    @model_validator(mode="after")
    def _one_start(self) -> Arm4Spec:
        if self.initial_joints is None and self.initial_position is None:
            raise _err(f"missing required key; expected {_JOINTS_DOC} (or initial_position = "
                       "[x, y, z] (m), reached by inverse kinematics with q4 = wrist_setpoint)",
                       "initial_joints")
        if self.initial_joints is not None and self.initial_position is not None:
            raise _err("give either initial_joints or initial_position, not both",
                       "initial_position")
        return self


AgentSpec = Annotated[UnicycleSpec | Arm4Spec, Field(discriminator="model")]


# --------------------------------------------------------------------------- sections


class SimulationSpec(_Table):
    """``[simulation]``: horizon, output sampling, tolerances, control rate."""

    table: ClassVar[str] = "[simulation]"
    looks_like: ClassVar[str] = "a table [simulation] with t_final = ... (s)"
    t_final: Positive = Field(description="the horizon, a positive number (s)")
    output_dt: Positive = Field(0.01, description="a positive number (s)")
    rtol: OpenUnit = Field(1e-10, description="a number in (0, 1)")
    atol: Positive = Field(1e-12, description="a positive number")
    control_rate: OptPositive = Field(None, description="a positive number (Hz)")


_SYNC_ONLY = {
    "velocity": ("gains",),
    "position": ("constraint", "controller", "error_gains", "alpha", "pacer", "pacer_speed",
                 "pacer_coupling", "communication"),
}


class SyncSpec(_Table):
    """``[sync]``: the synchronization law coupling two agents."""

    table: ClassVar[str] = "[sync]"
    looks_like: ClassVar[str] = 'a table [sync] with type = "none", "velocity" or "position"'
    type: Annotated[str, _choice("none", "velocity", "position")] = Field(
        description='"none", "velocity" or "position"')
    agents: Annotated[tuple[str, str] | None, BeforeValidator(
        lambda v: None if v is None else _name_list(v))] = Field(
        None, description='two agent names, e.g. ["vehicle", "arm"]')
    gains: NegPair = Field((-1.0, -1.0), description="two negative numbers [K_vs1, K_vs2]")
    constraint: Annotated[str | None, _expression(
        ["s", "L1", "L2"], "an expression string in s, L1 and L2, e.g. \"L2/L1*s\"",
        optional=True)] = Field(None, description='an expression in s, L1, L2, e.g. "L2/L1*s"')
    controller: Annotated[str, _choice("linear", "finite-time")] = Field(
        "linear", description='"linear" or "finite-time"')
    error_gains: NegPair = Field((-1.0, -1.0), description="two negative numbers [k_e1, k_e2]")
    alpha: OpenUnit = Field(0.5, description="a number in (0, 1)")
    pacer: Annotated[str | None, BeforeValidator(_name)] = Field(
        None, description="one of the two agent names")
    pacer_speed: Finite = Field(0.1, description="a finite number (m/s)")
    pacer_coupling: NonNegative = Field(1.0, description="a number >= 0 (1/s^2)")
    communication: Annotated[str, _choice("full", "input", "none")] = Field(
        "full", description='"full", "input" or "none"')
    rate: OptPositive = Field(None, description="a positive number (Hz)")

    @model_validator(mode="after")
    def _needs(self) -> SyncSpec:
        if self.type != "none" and self.agents is None:
            raise _err(f'missing required key; expected the two agent names of the {self.type} '
                       'synchronization, e.g. ["vehicle", "arm"]', "agents")
        if self.type == "position" and self.constraint is None:
            raise _err('missing required key; expected the position constraint f(s), an '
                       'expression in s, L1 and L2 such as "L2/L1*s"', "constraint")
        return self

    def ignored_keys(self) -> list[str]:
        """Keys set in the file that the chosen ``type`` does not use."""
        used = set(_SYNC_ONLY.get(self.type, ())) | {"type", "agents", "rate"}
        if self.type == "none":
            used = {"type"}
        return [k for k in type(self).model_fields if k in self.model_fields_set and k not in used]

    @property
    def effective_rate(self) -> float | None:
        """Rate at which the law is evaluated (Hz); None = continuous."""
        if self.type == "position" and self.controller == "finite-time" and self.rate is None:
            return FINITE_TIME_DEFAULT_RATE
        return self.rate


def _agent_names(v: Any) -> Any:
    if not isinstance(v, Mapping):
        raise _err(f"expected a table of agent tables ([agents.NAME] with model = \"unicycle\" "
                   f"or \"arm4\"), got {show(v)}")
    if not v:
        raise _err("expected at least one agent table [agents.NAME]")
    for name in v:
        if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
            raise _err(f"invalid agent name {show(name)}: expected an identifier (letters, "
                       "digits, _ and -, not starting with a digit or -)")
        if name in RESERVED_NAMES:
            raise _err(f"invalid agent name {show(name)}: reserved (trajectory.csv has the "
                       f"columns t and sync.error)")
    return v


class Scenario(_Table):
    """A validated scenario (CONTRACT.md "Scenario file").

    Build one with :func:`load_scenario`. Agents keep the order of the file.
    """

    table: ClassVar[str] = "a scenario"
    looks_like: ClassVar[str] = "a scenario table with name, [simulation] and [agents.NAME]"
    name: Annotated[str, _one_line("a name")] = Field(
        description="a one-line name (a string)")
    description: Annotated[str, _one_line("a description")] = Field(
        "", description="a one-line description (a string)")
    simulation: SimulationSpec = Field(description="a table [simulation] with t_final (s)")
    agents: Annotated[dict[str, AgentSpec], BeforeValidator(_agent_names)] = Field(
        description="agent tables [agents.NAME] with model = \"unicycle\" or \"arm4\"")
    sync: SyncSpec = Field(default_factory=lambda: SyncSpec(type="none"),
                           description='a table [sync] with type = "none", "velocity" or '
                                       '"position"')

    @model_validator(mode="after")
    def _cross(self) -> Scenario:
        s = self.sync
        names = list(self.agents)
        if s.type != "none":
            assert s.agents is not None
            for i, n in enumerate(s.agents):
                if n not in self.agents:
                    raise _err(f"unknown agent {show(n)}{did_you_mean(n, names)} (agents: "
                               f"{', '.join(names)})", f"sync.agents[{i}]")
            if s.agents[0] == s.agents[1]:
                raise _err(f"expected two different agents, got {show(list(s.agents))}",
                           "sync.agents")
            if s.type == "position" and s.pacer is not None and s.pacer not in s.agents:
                raise _err(f"expected one of the synchronized agents "
                           f"{' or '.join(show(a) for a in s.agents)}, got {show(s.pacer)}"
                           f"{did_you_mean(s.pacer, s.agents)}", "sync.pacer")
        self._check_timing()
        return self

    def _check_timing(self) -> None:
        sim = self.simulation
        if sim.output_dt > sim.t_final:
            raise _err(f"expected output_dt <= t_final = {sim.t_final:g} s, got "
                       f"{sim.output_dt:g} s", "simulation.output_dt")
        rows = sim.t_final / sim.output_dt + 1
        if rows > MAX_OUTPUT_ROWS:
            raise _err(f"t_final / output_dt + 1 = {rows:.3g} output rows; at most "
                       f"{MAX_OUTPUT_ROWS:.0e} (choose a larger output_dt)", "simulation.output_dt")
        rates, sync_rate = sampling_rates(self)
        if rates:
            dt = 1.0 / max(rates)
            ticks = sim.t_final / dt
            if ticks > MAX_SAMPLES:
                key = ("simulation.control_rate" if sim.control_rate is not None
                       and sim.control_rate >= max(rates) else "sync.rate")
                raise _err(f"t_final x rate = {ticks:.3g} sampling instants; at most "
                           f"{MAX_SAMPLES:.0e} (a lower rate or a shorter t_final)", key)
            per_out = round(sim.output_dt / dt)
            if per_out < 1 or abs(per_out * dt - sim.output_dt) > 1e-9 * sim.output_dt:
                src = []
                if sim.control_rate is not None:
                    src.append(f"simulation.control_rate = {sim.control_rate:g} Hz")
                if sync_rate is not None and (sim.control_rate is None
                                              or sync_rate > sim.control_rate):
                    src.append(f"sync.rate = {sync_rate:g} Hz" if self.sync.rate is not None
                               else f"the finite-time law's default rate {sync_rate:g} Hz")
                raise _err(f"expected a multiple of the sampling period {dt:.6g} s (from "
                           f"{' and '.join(src)}), got {sim.output_dt:g} s",
                           "simulation.output_dt")
            if sync_rate is not None:
                per_sync = round((1.0 / sync_rate) / dt)
                if per_sync < 1 or abs(per_sync * dt * sync_rate - 1.0) > 1e-9:
                    raise _err(f"the synchronization period 1/{sync_rate:g} s must be a "
                               f"multiple of the control period 1/simulation.control_rate = "
                               f"{dt:.6g} s", "sync.rate")

    # ---- conveniences ------------------------------------------------------------------

    def with_t_final(self, t_final: float) -> Scenario:
        """A copy with another horizon, validated again (s)."""
        data = self.model_dump(exclude_unset=True)
        data["simulation"]["t_final"] = t_final
        return validate_scenario(data)

    def agent_index(self, name: str) -> int:
        """Position of an agent in the file."""
        return list(self.agents).index(name)


def sampling_rates(scenario: Scenario) -> tuple[list[float], float | None]:
    """Sampling rates of a run (Hz) as the simulator derives them.

    Returns
    -------
    rates : list of float
        ``control_rate`` (when set) and the synchronization rate (when sampled).
    sync_rate : float or None
        Rate of the synchronization law, capped at the control rate; None = continuous.
    """
    sim = scenario.simulation
    rates = [sim.control_rate] if sim.control_rate is not None else []
    sync_rate = None
    if scenario.sync.type != "none":
        sync_rate = scenario.sync.effective_rate
        if sim.control_rate is not None and (sync_rate is None or sync_rate > sim.control_rate):
            sync_rate = sim.control_rate
        if sync_rate is not None:
            rates.append(sync_rate)
    return rates, sync_rate


# --------------------------------------------------------------------------- loading

_TAGS = {"model": MODELS, "type": CURVE_TYPES}


def _strip_tags(loc: Sequence[Any]) -> list[Any]:
    """Remove the discriminator tags pydantic inserts into error locations."""
    out: list[Any] = []
    for i, part in enumerate(loc):
        if (i == 2 and loc[0] == "agents" and part in MODELS) or (
                i > 0 and loc[i - 1] == "curve" and part in CURVE_TYPES):
            continue
        out.append(part)
    return out


def _message(err: Mapping[str, Any]) -> tuple[str, str]:
    """(key, message) of one pydantic error."""
    loc = _strip_tags(err.get("loc", ()))
    key = _dotted(loc)
    kind = err.get("type", "")
    ctx = err.get("ctx") or {}
    value = err.get("input")
    if kind == "spec":
        return _join(key, ctx.get("sub", "")), ctx["message"]
    if kind in ("union_tag_not_found", "union_tag_invalid"):
        field = "model" if loc and loc[-1] != "curve" and loc[0] == "agents" else "type"
        options = MODELS if field == "model" else CURVE_TYPES
        expect = " or ".join(f'"{o}"' for o in options) if len(options) == 2 else (
            "one of " + ", ".join(f'"{o}"' for o in options))
        if kind == "union_tag_not_found":
            return _join(key, field), f"missing required key; expected {expect}"
        tag = value.get(field) if isinstance(value, Mapping) else value
        return _join(key, field), f"expected {expect}, got {show(tag)}{did_you_mean(tag, options)}"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return key, f"expected a table, got {show(value)}"
    if kind == "missing":
        return key, "missing required key"
    if kind == "extra_forbidden":
        return key, "unknown key"
    if kind == "value_error" and "error" in ctx:
        return key, str(ctx["error"])
    return key, f"{err.get('msg', 'invalid value')}, got {show(value)}"


def validate_scenario(data: Any) -> Scenario:
    """Validate a dict of the scenario file's shape.

    Raises
    ------
    ScenarioError
        Naming the first offending key.
    """
    if isinstance(data, Scenario):
        return data
    if not isinstance(data, Mapping):
        raise ScenarioError(f"expected a scenario table (a dict), got {show(data)}")
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors(include_url=False)
        key, message = _message(errors[0])
        raise ScenarioError(message, key or None) from None


def read_toml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a TOML file; every problem becomes a one-line :class:`ScenarioError`."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise ScenarioError(f"scenario file not found: {p}") from None
    except IsADirectoryError:
        raise ScenarioError(f"scenario {p} is a directory, expected a TOML file") from None
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario file {p}: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{p}: not a UTF-8 text file (byte {exc.start})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = " ".join(str(exc).split())
        raise ScenarioError(f"{p}: TOML syntax error: {msg}") from None


def load_scenario(source: Any) -> Scenario:
    """Load and validate a scenario.

    Parameters
    ----------
    source : str, os.PathLike, Mapping or Scenario
        A TOML file, the name of a bundled scenario (see ``syncpath scenarios``), a dict of
        the same shape as the file, or a :class:`Scenario` (returned as is).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        For a missing file, a TOML syntax error (with line and column), an unknown bundled
        name, or any schema violation; the message names the dotted key.
    """
    if isinstance(source, Scenario):
        return source
    if isinstance(source, Mapping):
        return validate_scenario(source)
    if not isinstance(source, str | os.PathLike):
        raise ScenarioError(f"expected a scenario file, a bundled scenario name or a dict, got "
                            f"{type(source).__name__}")
    from . import bundled

    path = Path(source)
    text = os.fspath(source)
    if path.is_file():
        return validate_scenario(read_toml(path))
    if isinstance(source, str) and text in bundled.names():
        return validate_scenario(bundled.read(text))
    if path.exists():
        return validate_scenario(read_toml(path))  # a directory: reported by read_toml
    looks_like_path = isinstance(source, os.PathLike) or text.endswith(".toml") or any(
        sep in text for sep in ("/", os.sep))
    if looks_like_path:
        raise ScenarioError(f"scenario file not found: {text}")
    raise ScenarioError(f"unknown scenario {show(text)}: not a file and not a bundled scenario"
                        f"{did_you_mean(text, bundled.names())} (bundled: "
                        f"{', '.join(bundled.names())})")
