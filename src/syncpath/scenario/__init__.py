"""Scenarios: the TOML schema, validation, building simulation objects, bundled scenarios.

>>> from syncpath.scenario import load_scenario, build
>>> sc = load_scenario("default")          # a bundled name, a TOML file or a dict
>>> b = build(sc)                           # every check, nothing simulated
>>> b.warnings, b.system                    # doctest: +SKIP
"""

from .build import AgentInfo, Build, build, build_system, run, simulate
from .schema import Scenario, ScenarioError, load_scenario, validate_scenario

__all__ = [
    "AgentInfo",
    "Build",
    "Scenario",
    "ScenarioError",
    "build",
    "build_system",
    "load_scenario",
    "run",
    "simulate",
    "validate_scenario",
]
