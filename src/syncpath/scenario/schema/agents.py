"""Agent tables of a scenario (``[agents.NAME]``), one model each."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from typing import Annotated, Any, ClassVar, Literal

from pydantic import (
    BeforeValidator,
    Field,
    model_validator,
)

from ...control import defaults as d
from .curves import (
    _CURVE_DOC,
    CurveSpec,
)
from .fields import (
    AboveOne,
    Finite,
    NegPair,
    OptPositive,
    Positive,
    PosPair,
    _arm_gains,
    _choice,
    _err,
    _expression,
    _Table,
    _vector,
    did_you_mean,
    show,
)
from .urdf import UrdfSpec

_PHASE_DOC = ('the phase of a leaderless position graph, a circle map of the curve onto '
              'R mod 1: an expression in s and L (default "s/L")')
#: ``phase``: an expression in the arc length s and the curve length L.
Phase = Annotated[str | None, _expression(["s", "L"], 'an expression string in s and L, '
                                                      'e.g. "s/L"', optional=True)]

#: Agent models.
MODELS: tuple[str, ...] = ("unicycle", "arm4", "urdf")

# --------------------------------------------------------------------------- plant overrides

#: Parameters of each model's plant that ``plant = {...}`` may override, with the rule each
#: value must satisfy (the names of ``ARM4_PARAM_NAMES`` and ``UNICYCLE_PARAM_NAMES``).
PLANT_PARAMS: dict[str, dict[str, str]] = {
    "unicycle": {"track": "positive", "wheel_speed_limit": "positive"},
    "arm4": {"d1": "finite", "l2": "positive", "l3": "positive", "l4": "positive",
             "m2": "positive", "m3": "positive", "m4": "positive", "m_tool": "non-negative",
             "I1": "positive", "g": "finite"},
}
_RULES = {"positive": (lambda x: x > 0, "a positive number"),
          "non-negative": (lambda x: x >= 0, "a number >= 0"),
          "finite": (lambda x: True, "a finite number")}


def _plant(model: str) -> BeforeValidator:
    """``plant = {name = value, ...}``: overrides of the integrated plant's parameters."""
    names = PLANT_PARAMS[model]

    def validate(v: Any) -> dict[str, float]:
        if not isinstance(v, Mapping):
            raise _err(f"expected a table of {model} plant parameters, e.g. "
                       f"{{{next(iter(names))} = ...}} (names: {', '.join(names)}), got {show(v)}")
        out: dict[str, float] = {}
        for key, value in v.items():
            if key not in names:
                raise _err(f"unknown {model} plant parameter{did_you_mean(key, names)} "
                           f"(parameters: {', '.join(names)})", f".{key}")
            check, expect = _RULES[names[key]]
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise _err(f"expected {expect}, got {show(value)}", f".{key}")
            x = float(value)
            if not math.isfinite(x) or not check(x):
                raise _err(f"expected {expect}, got {show(value)}", f".{key}")
            out[str(key)] = x
        return out

    return BeforeValidator(validate)


_PLANT_DOC = ("a table overriding parameters of the integrated plant only (the controller "
              "keeps the nominal model): ")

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
    transversal_gains: NegPair = Field(d.TRANSVERSAL_GAINS,
                                       description="two negative numbers [K1, K2]")
    singular_band: Positive = Field(d.SINGULAR_BAND, description="delta, a positive number (m/s)")
    singular_gains: PosPair = Field(d.SINGULAR_GAINS,
                                    description="two positive numbers [a, b]")
    singular_hysteresis: AboveOne = Field(d.SINGULAR_HYSTERESIS, description="a number > 1")
    speed: Finite = Field(d.UNICYCLE_SPEED, description="a finite number (m/s)")
    speed_gain: Positive = Field(d.SPEED_GAIN, description="a positive number (1/s)")
    track: Positive = Field(0.5, description="a positive number (m)")
    wheel_speed_limit: OptPositive = Field(None, description="a positive number (m/s)")
    phase: Phase = Field(None, description=_PHASE_DOC)
    plant: Annotated[dict[str, float], _plant("unicycle")] = Field(
        default_factory=dict, description=_PLANT_DOC + ", ".join(PLANT_PARAMS["unicycle"]))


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
    ] = Field((d.TRANSVERSAL_GAINS, d.TRANSVERSAL_GAINS),
              description="[K1, K2] (negative) or [[K1, K2], [K1, K2]]")
    wrist_setpoint: Finite = Field(0.0, description="a finite number (rad)")
    wrist_gains: PosPair = Field(d.EXTRA_JOINT_GAINS, description="two positive numbers [K1, K2]")
    speed: Finite = Field(d.ARM_SPEED, description="a finite number (m/s)")
    speed_gain: Positive = Field(d.SPEED_GAIN, description="a positive number (1/s)")
    phase: Phase = Field(None, description=_PHASE_DOC)
    plant: Annotated[dict[str, float], _plant("arm4")] = Field(
        default_factory=dict, description=_PLANT_DOC + ", ".join(PLANT_PARAMS["arm4"]))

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


AgentSpec = Annotated[UnicycleSpec | Arm4Spec | UrdfSpec, Field(discriminator="model")]

