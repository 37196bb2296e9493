"""The experiments of thesis chapters 5 and 6, in report order (one module each).

Every function takes the output directory (where it writes its figures) and ``quick``
(horizons shortened by :data:`QUICK_FACTOR`, every table row and figure kept) and returns a
JSON-ready dict with the same keys:

``id``, ``key``, ``title``, ``thesis_section``
    What is reproduced.
``summary``
    One paragraph: what was run and what came out.
``scenarios``
    Each simulation: ``label``, ``name``, ``based_on`` (a bundled scenario), ``bundled``
    (run exactly as bundled), ``overrides`` (dotted keys changed) and ``settings`` (the
    full scenario as run).
``design_choices``
    ``choice``, ``value``, ``reason``: everything the thesis does not fix.
``definitions``
    ``term``, ``meaning``: what the reported numbers mean (settling time, steady state).
``results``
    Our numbers (structured).
``thesis``
    The thesis's numbers and claims (from :mod:`.thesis_values` and the text).
``tables``
    ``title``, ``columns``, ``rows`` (strings), ``note``: the comparisons, as shown in the
    report.
``differences``
    ``topic``, ``explanation``: one paragraph per difference from the thesis.
``figures``
    ``file``, ``caption``.
``warnings``
    What the scenario checks reported (self-intersections, non-circle-map constraints).

Nothing is tuned to match the thesis (MATH_NOTES.md 8): the stated design is simulated and
compared.

The experiments live in one module per thesis section: :mod:`.path_following` (5.2),
:mod:`.phase_portrait` (Figure 5.6), :mod:`.velocity_sync` (6.2.1),
:mod:`.linear_constraint` and :mod:`.nonlinear_constraint` (6.2.2, with the helpers they
share in :mod:`.position_sync`), :mod:`.lengths` and :mod:`.limacons` (Figure 4.2); the
search for what produces the thesis's Table 5.1/5.2 settling times is :mod:`.settling_search`,
the metrics are in :mod:`.metrics` and the shared scenario and formatting helpers in
:mod:`.common`. This module lists them
(:data:`EXPERIMENTS`) and re-exports their public names.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from .common import BAND, HORIZONS, QUICK_FACTOR, horizon
from .lengths import curve_lengths
from .limacons import limacons
from .linear_constraint import linear_constraint
from .metrics import analytic_settling_time, settling_time, steady_state
from .nonlinear_constraint import nonlinear_constraint
from .path_following import path_following
from .phase_portrait import phase_portrait
from .velocity_sync import velocity_sync

__all__ = [
    "BAND",
    "EXPERIMENTS",
    "HORIZONS",
    "QUICK_FACTOR",
    "analytic_settling_time",
    "curve_lengths",
    "horizon",
    "limacons",
    "linear_constraint",
    "nonlinear_constraint",
    "path_following",
    "phase_portrait",
    "settling_time",
    "steady_state",
    "velocity_sync",
]

#: The experiments in report order: (label for the progress line, function).
EXPERIMENTS: tuple[tuple[str, Callable[..., dict[str, Any]]], ...] = (
    ("path-following controllers (5.2)", path_following),
    ("phase portrait (Figure 5.6)", phase_portrait),
    ("velocity synchronization (6.2.1)", velocity_sync),
    ("linear position constraint (6.2.2)", linear_constraint),
    ("nonlinear position constraint (6.2.2)", nonlinear_constraint),
    ("curve lengths (6.2.2)", curve_lengths),
    ("limacons of Figure 4.2 (4.2)", limacons),
)
