"""Exact transverse feedback linearization: path-coordinate jets + plant jets."""

from .euler_lagrange import EulerLagrangeNormalForm
from .unicycle import UnicycleNormalForm, UnicycleState

__all__ = ["EulerLagrangeNormalForm", "UnicycleNormalForm", "UnicycleState"]
