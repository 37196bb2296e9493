"""MATH_NOTES.md 3: the lengths of the thesis's curves, stated against computed."""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from . import thesis_values as tv

__all__ = ["THESIS_CURVES", "curve_length", "curve_lengths"]


# --------------------------------------------------------------------------- lengths


#: The six curves of the thesis (MATH_NOTES.md 3), with the length stated beside each.
THESIS_CURVES: tuple[tuple[str, dict[str, Any], float | None], ...] = (
    ("6.2.1 velocity sync, vehicle", {"type": "ellipse", "a": 0.6, "b": 0.3}, None),
    ("6.2.1 velocity sync, arm", {"type": "expression", "components": [
        "0.6*cos(t)", "0.3*sin(t)", "0.3*cos(t)+0.07"]}, None),
    ("6.2.2 linear constraint, vehicle (L_u)", {"type": "expression", "components": [
        "(0.2 + 0.3*cos(t))*cos(t)", "(0.2 + 0.3*cos(t))*sin(t)"]}, tv.STATED_LENGTHS[0].value),
    ("6.2.2 linear constraint, arm (L_r)", {"type": "expression", "components": [
        "(0.2 + 0.05*cos(t))*cos(t)", "(0.2 + 0.05*cos(t))*sin(t) + 0.6",
        "(0.25 + 0.1*cos(t))*cos(t)"]}, tv.STATED_LENGTHS[1].value),
    ("6.2.2 nonlinear constraint, vehicle (L_u)", {"type": "ellipse", "a": 0.6, "b": 0.3},
     tv.STATED_LENGTHS[2].value),
    ("6.2.2 nonlinear constraint, arm (L_r)", {"type": "expression", "components": [
        "0.4*cos(t)", "0.4*sin(t)", "0.2*cos(t)+0.07"]}, tv.STATED_LENGTHS[3].value),
)


def curve_length(spec: Mapping[str, Any]) -> float:
    from ..geometry import curve

    return float(curve(dict(spec)).length)


def _quadrature_length(spec: Mapping[str, Any]) -> float:
    """An independent length: adaptive quadrature of |sigma'| over one period."""
    from scipy.integrate import quad

    from ..geometry import curve

    c = curve(dict(spec))

    def speed(lam: float) -> float:
        return float(np.linalg.norm(c.derivatives(np.array([lam]), 1)[1, 0]))

    n = 16
    edges = np.linspace(0.0, c.period, n + 1)
    return float(sum(quad(speed, a, b, epsabs=1e-14, epsrel=1e-13, limit=200)[0]
                     for a, b in itertools.pairwise(edges)))


def curve_lengths(out_dir: Path, *, quick: bool = False) -> dict[str, Any]:
    """MATH_NOTES.md 3: the lengths of the six thesis curves, stated against computed.

    Computed as ``syncpath.curve(spec).length`` and, independently, by adaptive quadrature
    of ``|sigma'|``. No figure.
    """
    rows = []
    for label, spec, stated in THESIS_CURVES:
        L = curve_length(spec)
        q = _quadrature_length(spec)
        rows.append({"curve": label, "spec": spec, "length": L, "quadrature": q,
                     "stated": stated, "difference": None if stated is None else L - stated})
    by_label = {r["curve"]: r for r in rows}
    arm621 = by_label["6.2.1 velocity sync, arm"]["length"]
    nl_arm = by_label["6.2.2 nonlinear constraint, arm (L_r)"]
    wrong = float(nl_arm["stated"])
    table = [[r["curve"], f"{r['length']:.6f}", f"{r['quadrature']:.9f}",
              "not stated" if r["stated"] is None else f"{r['stated']:.4f}",
              "-" if r["difference"] is None else f"{r['difference']:+.6f}"] for r in rows]
    agree = [r for r in rows if r["stated"] is not None and abs(r["difference"]) < 5e-5]
    return {
        "id": "lengths",
        "key": "curve_lengths",
        "title": "Curve lengths",
        "thesis_section": "6.2.2 (stated L_u, L_r); MATH_NOTES.md 3",
        "summary": (
            f"The six curves of chapter 6 were measured. {len(agree)} of the "
            f"{len(tv.STATED_LENGTHS)} stated lengths agree with the computed ones to their "
            "four decimals; the stated "
            f"L_r = {wrong:.4f} of the nonlinear experiment does not: that curve is "
            f"{nl_arm['length']:.6f} m long, and {wrong:.4f} is the length of the 6.2.1 arm curve "
            f"({arm621:.6f} m)."),
        "scenarios": [],
        "design_choices": [
            {"choice": "method", "value": "syncpath.curve(spec).length (arc-length table refined "
                                          "to 1e-14 relative) and scipy quad of |sigma'| on 16 "
                                          "sub-intervals",
             "reason": "two independent computations; lengths are always computed from the "
                       "curve, never taken from the thesis"},
        ],
        "definitions": [],
        "results": {"curves": rows},
        "thesis": {"stated_lengths": [s._asdict() for s in tv.STATED_LENGTHS]},
        "tables": [{"title": "Lengths of the thesis's curves (m)",
                    "columns": ["curve", "syncpath", "quadrature", "stated in the thesis",
                                "syncpath - stated"],
                    "rows": table,
                    "note": f"Section 6.2.1 states no length. {wrong:.4f} belongs to the 6.2.1 arm "
                            f"curve ({arm621:.6f} m)."}],
        "differences": [
            {"topic": f"L_r = {wrong:.4f} of the nonlinear constraint",
             "explanation":
                f"The curve printed with it, (0.4 cos l, 0.4 sin l, 0.2 cos l + 0.07), is "
                f"{nl_arm['length']:.6f} m long (difference {nl_arm['difference']:+.4f} m). "
                f"{wrong:.4f} is the length of the 6.2.1 arm curve (0.6 cos l, 0.3 sin l, "
                f"0.3 cos l + 0.07), {arm621:.6f} m, rounded: the value was carried over from "
                "the other experiment. The other three stated lengths are right to four decimals."},
        ],
        "figures": [],
        "warnings": [],
    }
