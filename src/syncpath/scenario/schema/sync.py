"""The ``[sync]`` table of a scenario: the synchronization law."""

from __future__ import annotations

from typing import Annotated, ClassVar

from pydantic import (
    BeforeValidator,
    Field,
    model_validator,
)

from .fields import (
    Finite,
    NegPair,
    NonNegative,
    OpenUnit,
    OptPositive,
    _choice,
    _err,
    _expression,
    _name,
    _name_list,
    _Table,
)

#: The finite-time law runs sampled; this is its rate when ``sync.rate`` is absent (Hz).
FINITE_TIME_DEFAULT_RATE = 1000.0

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

