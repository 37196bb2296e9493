"""Figures of a run (matplotlib, no GUI backend needed); see :mod:`.figures`."""

from .figures import (
    chart_figure,
    inputs_figure,
    output_trajectory,
    path_figure,
    sync_figure,
    tangential_figure,
    transversal_figure,
    write_figures,
)

__all__ = [
    "chart_figure",
    "inputs_figure",
    "output_trajectory",
    "path_figure",
    "sync_figure",
    "tangential_figure",
    "transversal_figure",
    "write_figures",
]
