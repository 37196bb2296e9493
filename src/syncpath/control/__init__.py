"""Control laws: transversal (path following), tangential, synchronization."""

from .transversal import SingularChartLaw, TransversalPD, linear_response, pd_gains_from_poles

__all__ = ["SingularChartLaw", "TransversalPD", "linear_response", "pd_gains_from_poles"]
