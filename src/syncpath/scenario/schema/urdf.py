"""``[agents.NAME]`` with ``model = "urdf"``: a fully actuated arm read from a URDF.

CONTRACT.md "Robot models from URDF". A relative ``urdf`` path is resolved at validation
against the folder of the scenario file (the loader passes it as the validation context
``base_dir``; dict scenarios resolve against the current directory) and stored absolute.
``robot = "panda" | "ur5" | "kinova"`` names a URDF of example-robot-data and supplies
defaults for ``end_effector``, ``joints`` and ``locked_joints``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

from pydantic import BeforeValidator, Field, ValidationInfo, field_validator, model_validator

from .curves import _CURVE_DOC, CurveSpec
from .fields import (
    Finite,
    NonNegative,
    OptPositive,
    Positive,
    PosPair,
    _arm_gains,
    _choice,
    _err,
    _finite,
    _Table,
    _vector,
    did_you_mean,
    show,
)

__all__ = ["ENGINES", "ROBOT_NAMES", "JointFrictionSpec", "PlantSpec", "UrdfSpec"]

#: Robots of example-robot-data known by name (see syncpath.plants.urdf.ROBOTS).
ROBOT_NAMES: tuple[str, ...] = ("panda", "ur5", "kinova")
#: Plant engines.
ENGINES: tuple[str, ...] = ("builtin", "mujoco")
#: MuJoCo integrators offered.
INTEGRATORS: tuple[str, ...] = ("RK4", "implicitfast", "Euler")


def _robot_defaults(name: str) -> tuple[str, tuple[str, ...], dict[str, float]]:
    from ...plants.urdf import ROBOTS

    _, ee, joints, locked = ROBOTS[name]
    return ee, joints, dict(locked)


def _names(v: Any) -> tuple[str, ...]:
    expect = 'a list of joint names, e.g. ["joint1", "joint2", "joint3"]'
    if not isinstance(v, list | tuple) or not v:
        raise _err(f"expected {expect}, got {show(v)}")
    for i, x in enumerate(v):
        if not isinstance(x, str) or not x:
            raise _err(f"expected a joint name (a string), got {show(x)}", f"[{i}]")
        if x in v[:i]:
            raise _err(f"joint {show(x)} is listed twice (also joints[{list(v).index(x)}]); "
                       "expected each actuated joint once", f"[{i}]")
    return tuple(v)


def _joint_values(v: Any) -> dict[str, float]:
    expect = "a table {joint = value} of finite numbers (rad, or m for prismatic joints)"
    if not isinstance(v, Mapping):
        raise _err(f"expected {expect}, got {show(v)}")
    out = {}
    for k, x in v.items():
        y = _finite(x)  # None for non-numbers, non-finite ones and integers past float range
        if y is None:
            raise _err(f"expected a finite number (rad, or m), got {show(x)}", f".{k}")
        out[str(k)] = y
    return out


def _floats(v: Any) -> tuple[float, ...]:
    expect = "a list of finite numbers, one per joint (rad or m; rates in rad/s or m/s)"
    if not isinstance(v, list | tuple):
        raise _err(f"expected {expect}, got {show(v)}")
    out = []
    for x in v:
        y = _finite(x)
        if y is None:
            raise _err(f"expected {expect}, got {show(v)}")
        out.append(y)
    return tuple(out)


class JointFrictionSpec(_Table):
    """``joint_friction = {damping, frictionloss}``: unmodelled friction at every joint."""

    table: ClassVar[str] = "joint_friction"
    looks_like: ClassVar[str] = "a table {damping = ..., frictionloss = ...}"
    damping: NonNegative = Field(0.0, description="viscous damping, a number >= 0 (N m s/rad)")
    frictionloss: NonNegative = Field(0.0, description="dry friction torque, a number >= 0 "
                                                       "(N m; MuJoCo only)")


class PlantSpec(_Table):
    """``plant = {...}``: which plant is integrated, and its errors against the model."""

    table: ClassVar[str] = "plant"
    looks_like: ClassVar[str] = 'a table {engine = "builtin" or "mujoco", ...}'
    engine: Annotated[str, _choice(*ENGINES)] = Field("builtin",
                                                      description='"builtin" or "mujoco"')
    joint_friction: JointFrictionSpec = Field(default_factory=JointFrictionSpec,
                                              description="a table {damping, frictionloss}")
    payload: NonNegative = Field(0.0, description="a mass >= 0 at the end effector (kg), "
                                                  "unknown to the controller")
    timestep: OptPositive = Field(None, description="MuJoCo's step, a positive number (s)")
    integrator: Annotated[str, _choice(*INTEGRATORS)] = Field(
        "RK4", description='MuJoCo\'s integrator, "RK4", "implicitfast" or "Euler"')

    @model_validator(mode="after")
    def _engine_keys(self) -> PlantSpec:
        if self.engine == "builtin":
            if self.joint_friction.frictionloss > 0.0:
                raise _err('dry friction needs engine = "mujoco" (the built-in plant is '
                           "smooth); use damping, or engine = \"mujoco\"",
                           "joint_friction.frictionloss")
            if self.timestep is not None:
                raise _err('has no effect with engine = "builtin" (the built-in plant uses '
                           "the adaptive integrator of [simulation])", "timestep")
        return self


_JOINTS_DOC = "a list of finite numbers in the order of joints (rad, or m)"


class UrdfSpec(_Table):
    """``[agents.NAME]`` with ``model = "urdf"``: an arm from a URDF (CONTRACT.md part 2)."""

    table: ClassVar[str] = "a urdf agent"
    looks_like: ClassVar[str] = 'an agent table with model = "unicycle", "arm4" or "urdf"'
    model: Literal["urdf"] = Field(description='"urdf"')
    urdf: str | None = Field(None, description="a path to a URDF file (relative to the "
                                               "scenario's folder)")
    robot: Annotated[str | None, BeforeValidator(
        lambda v: v if v is None else _choice(*ROBOT_NAMES).func(v))] = Field(
        None, description='"panda", "ur5" or "kinova" (example-robot-data)')
    end_effector: str | None = Field(None, description="a frame of the model (its position "
                                                       "is the output)")
    joints: Annotated[tuple[str, ...] | None, BeforeValidator(
        lambda v: v if v is None else _names(v))] = Field(
        None, description="the actuated joints, in order")
    locked_joints: Annotated[dict[str, float] | None, BeforeValidator(
        lambda v: v if v is None else _joint_values(v))] = Field(
        None, description="joints held at fixed values {joint = value}")
    extra_joint_setpoints: Annotated[dict[str, float], BeforeValidator(_joint_values)] = Field(
        default_factory=dict, description="set points of the joints beyond the output's "
                                          "dimension {joint = value}")
    initial_joints: Annotated[tuple[float, ...], BeforeValidator(_floats)] = Field(
        description=_JOINTS_DOC)
    initial_position: Annotated[
        tuple[float, float, float] | None,
        _vector(3, "three finite numbers [x, y, z] (m)", optional=True),
    ] = Field(None, description="three finite numbers [x, y, z] (m): the end effector's start, "
                                "reached by inverse kinematics from initial_joints")
    initial_joint_rates: Annotated[tuple[float, ...] | None, BeforeValidator(
        lambda v: v if v is None else _floats(v))] = Field(
        None, description=_JOINTS_DOC + " (per second)")
    curve: CurveSpec = Field(description=_CURVE_DOC + "; in R^3")
    transversal_gains: Annotated[
        tuple[tuple[float, float], tuple[float, float]], BeforeValidator(_arm_gains)
    ] = Field(((-1.0, -1.0), (-1.0, -1.0)),
              description="[K1, K2] (negative) or [[K1, K2], [K1, K2]]")
    extra_joint_gains: PosPair = Field((1.0, 1.0), description="two positive numbers [K1, K2]")
    speed: Finite = Field(0.1, description="a finite number (m/s)")
    speed_gain: Positive = Field(1.0, description="a positive number (1/s)")
    plant: PlantSpec = Field(default_factory=PlantSpec,
                             description='a table {engine = "builtin" or "mujoco", ...}')

    @field_validator("urdf", mode="before")
    @classmethod
    def _resolve(cls, v: Any, info: ValidationInfo) -> Any:
        if v is None:
            return None
        if not isinstance(v, str) or not v.strip():
            raise _err(f"expected a path to a URDF file (a string), got {show(v)}")
        path = Path(v).expanduser()
        if not path.is_absolute():
            ctx = info.context if isinstance(info.context, Mapping) else {}
            base = ctx.get("base_dir")
            path = (Path(base) if base is not None else Path.cwd()) / path
        return str(path)

    @model_validator(mode="before")
    @classmethod
    def _defaults(cls, data: Any) -> Any:
        if not isinstance(data, Mapping) or not isinstance(data.get("robot"), str):
            return data
        if data["robot"] not in ROBOT_NAMES:
            return data  # reported by the field validator
        ee, joints, locked = _robot_defaults(data["robot"])
        out = dict(data)
        out.setdefault("end_effector", ee)
        if "joints" not in out:
            out["joints"] = list(joints)
            out.setdefault("locked_joints", locked)
        return out

    @model_validator(mode="after")
    def _consistent(self) -> UrdfSpec:
        if (self.urdf is None) == (self.robot is None):
            raise _err("give either urdf = \"path/to/robot.urdf\" or robot = \"panda\", "
                       "\"ur5\" or \"kinova\"" + ("" if self.urdf is None else ", not both"),
                       "urdf" if self.urdf is None else "robot")
        if self.end_effector is None:
            raise _err("missing required key; expected a frame of the model (its position is "
                       "the output)", "end_effector")
        if self.joints is None:
            raise _err("missing required key; expected the actuated joints, in order",
                       "joints")
        n = len(self.joints)
        if n < 3:
            raise _err(f"the output is a position in R^3, so the arm needs at least 3 actuated "
                       f"joints, got {n} ({', '.join(self.joints)}); list at least 3 in joints",
                       "joints")
        for name in self.extra_joint_setpoints:
            if name not in self.joints:
                raise _err(f"{show(name)} is not one of the actuated joints"
                           f"{did_you_mean(name, self.joints)} ({', '.join(self.joints)})",
                           f"extra_joint_setpoints.{name}")
        moving = n - len(self.extra_joint_setpoints)
        if moving != 3:
            need = n - 3
            raise _err(f"the output is a position in R^3, so {n} joints need {need} of them "
                       f"held at set points (extra_joint_setpoints), got "
                       f"{len(self.extra_joint_setpoints)}"
                       + ("" if self.extra_joint_setpoints or need <= 0 else
                          ", e.g. extra_joint_setpoints = {"
                          + ", ".join(f"{j} = 0.0" for j in self.joints[3:]) + "}"),
                       "extra_joint_setpoints")
        if len(self.initial_joints) != n:
            raise _err(f"expected {n} numbers, one per joint of joints (rad, or m), got "
                       f"{len(self.initial_joints)}", "initial_joints")
        if self.initial_joint_rates is not None and len(self.initial_joint_rates) != n:
            raise _err(f"expected {n} numbers, one per joint of joints (rad/s, or m/s), got "
                       f"{len(self.initial_joint_rates)}", "initial_joint_rates")
        return self

