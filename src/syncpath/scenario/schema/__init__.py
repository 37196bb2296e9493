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


from .agents import MODELS, AgentSpec, Arm4Spec, UnicycleSpec
from .curves import (
    CURVE_TYPES,
    CircleCurve,
    CurveSpec,
    EllipseCurve,
    ExpressionCurveSpec,
    WaypointsCurve,
    curve_dict,
)
from .fields import ScenarioError, did_you_mean, show
from .loading import load_scenario, read_toml, validate_scenario
from .scenario import (
    MAX_OUTPUT_ROWS,
    MAX_SAMPLES,
    Scenario,
    SimulationSpec,
    sampling_rates,
)
from .sync import FINITE_TIME_DEFAULT_RATE, SyncSpec
from .urdf import PlantSpec, UrdfSpec

__all__ = [
    "CURVE_TYPES",
    "FINITE_TIME_DEFAULT_RATE",
    "MAX_OUTPUT_ROWS",
    "MAX_SAMPLES",
    "MODELS",
    "AgentSpec",
    "Arm4Spec",
    "CircleCurve",
    "CurveSpec",
    "EllipseCurve",
    "ExpressionCurveSpec",
    "PlantSpec",
    "Scenario",
    "ScenarioError",
    "SimulationSpec",
    "SyncSpec",
    "UnicycleSpec",
    "UrdfSpec",
    "WaypointsCurve",
    "curve_dict",
    "did_you_mean",
    "load_scenario",
    "read_toml",
    "sampling_rates",
    "show",
    "validate_scenario",
]
