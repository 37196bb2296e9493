"""Plant models: the dynamic unicycle, Euler-Lagrange systems and the thesis's 4-DOF arm.

Every plant offers ``f(t, x, u, params=None) -> xdot``, ``state_names``, ``input_names``,
``output_names``, ``params_array`` (float64) and its output jet ``y = h(x)``, ``ydot`` and
``yddot = a(x) + b(x) @ u``, both as a Python method (``output_jet(x) -> OutputJet``) and as
numba kernels with a common calling convention::

    plant.output_jet_kernel(x, plant.params_array, y, ydot, a, b)   # fills y, ydot, a, b
    plant.dynamics_kernel(x, u, plant.params_array, xdot)           # fills xdot
    plant.output_kernel(x, plant.params_array, y)                   # fills y
    plant.config_jet_kernel(x, plant.params_array, aq, bq)          # Euler-Lagrange only

See ``docs/plants.md``.
"""

from .arm4 import ARM4_PARAM_NAMES, Arm4, check_reachable
from .arm4_actuator import ActuatorGeometry, ActuatorMapError
from .arm4_reach import ArcInterval, ReachabilityError
from .euler_lagrange import (
    ConfigurationJet,
    EulerLagrangeSystem,
    LagrangianTerms,
    OutputJet,
    derive_lagrangian_terms,
    resolve_params,
)
from .unicycle import (
    UNICYCLE_PARAM_NAMES,
    Unicycle,
    WheelSpeedCheck,
    unicycle_dynamics_kernel,
    unicycle_output_jet_kernel,
    unicycle_output_kernel,
)

__all__ = [
    "ARM4_PARAM_NAMES",
    "UNICYCLE_PARAM_NAMES",
    "ActuatorGeometry",
    "ActuatorMapError",
    "ArcInterval",
    "Arm4",
    "ConfigurationJet",
    "EulerLagrangeSystem",
    "LagrangianTerms",
    "OutputJet",
    "ReachabilityError",
    "Unicycle",
    "WheelSpeedCheck",
    "check_reachable",
    "derive_lagrangian_terms",
    "resolve_params",
    "unicycle_dynamics_kernel",
    "unicycle_output_jet_kernel",
    "unicycle_output_kernel",
]
