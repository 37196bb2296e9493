"""Figures of a run (matplotlib, no GUI backend needed); see :mod:`.figures` and, for
teams and networks, :mod:`.team`."""

from .figures import (
    chart_figure,
    inputs_figure,
    output_trajectory,
    path_figure,
    sync_figure,
    tangential_figure,
    team_figures,
    transversal_figure,
    write_figures,
)
from .team import edge_errors_figure, graph_figure, network_figure

__all__ = [
    "chart_figure",
    "edge_errors_figure",
    "graph_figure",
    "inputs_figure",
    "network_figure",
    "output_trajectory",
    "path_figure",
    "sync_figure",
    "tangential_figure",
    "team_figures",
    "transversal_figure",
    "write_figures",
]
