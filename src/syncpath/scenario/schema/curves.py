"""Curve tables of a scenario (``curve = {type = ...}``)."""

from __future__ import annotations

from typing import Annotated, Any, ClassVar, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    Field,
)

from .fields import (
    TWO_PI,
    Implicit,
    Positive,
    Vec2,
    _components,
    _points,
    _Table,
)

#: Curve types of the ``curve`` tables.
CURVE_TYPES: tuple[str, ...] = ("circle", "ellipse", "expression", "waypoints")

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

