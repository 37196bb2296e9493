"""Section 4.2, Example 4.2.1 and Figure 4.2: the two limacons and Assumption 3.

Assumption 3 asks the arm's curve to be a Frenet curve (in R^3: ``sigma' x sigma''`` never
0), because the frame ``v1, v2, v3`` of (4.5)-(4.6) is built from ``sigma'`` and ``sigma''``.
The limacon of Figure 4.2(a) violates it: with ``a0 = c0`` and ``a = c`` it lies in the
plane ``y3 = y1``, where it is the planar limacon ``r = a0 + a cos l`` seen obliquely, and
that limacon has two inflection points when ``a <= a0 <= 2 a``. There ``sigma'`` and
``sigma''`` are parallel, the normal ``v2`` flips, and the implicit form ``(<v2, r>, <v3, r>)``
changes sign across the point. ``check_curve`` finds both points.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from . import figures as rf
from . import thesis_values as tv

__all__ = ["limacon_spec", "limacons"]


def limacon_spec(p: dict[str, float]) -> dict[str, Any]:
    """The curve specification of the limacon of Example 4.2.1 with parameters ``p``."""
    return {"type": "expression", "components": [
        f"({p['a0']:g} + {p['a']:g}*cos(t))*cos(t)",
        f"({p['b0']:g} + {p['b']:g}*cos(t))*sin(t)",
        f"({p['c0']:g} + {p['c']:g}*cos(t))*cos(t)"]}


def _inflections(p: dict[str, float]) -> list[float]:
    """Closed-form inflection parameters of a planar limacon ``r = a0 + a cos l`` (rad).

    The polar curvature's numerator ``r^2 + 2 r'^2 - r r''`` vanishes where ``cos l =
    -(a0^2 + 2 a^2) / (3 a a0)``, which has solutions when ``a <= a0 <= 2 a``.
    """
    a0, a = p["a0"], p["a"]
    c = -(a0 * a0 + 2.0 * a * a) / (3.0 * a * a0)
    if abs(c) > 1.0:
        return []
    t = math.acos(c)
    return [t, 2.0 * math.pi - t]


def _figure(out_dir: Path, curves: dict[str, Any], found: dict[str, list[float]]) -> str:
    fig = rf.new_figure((11.0, 5.0))
    axes = fig.subplots(1, 2)
    for ax, (key, c) in zip(axes, curves.items(), strict=True):
        C = rf.curve_points(c)
        frame = rf.plane_frame(C)
        _, u, v, _ = frame
        ax.plot(*rf.plane_coordinates(C, frame), color="0.4", lw=2.0, label="curve")
        lam = np.linspace(0.0, c.period, 61)[:-1]
        scale = 0.02
        if found[key]:  # denser arrows across the failures, where v2 flips
            lo, hi = min(found[key]) - 0.4, max(found[key]) + 0.4
            lam = np.union1d(lam[(lam < lo) | (lam > hi)], np.linspace(lo, hi, 25))
        V2 = c.frame(lam)[:, :, 1]
        pu, pv = rf.plane_coordinates(c(lam), frame)
        ax.quiver(pu, pv, V2 @ u, V2 @ v, angles="xy", scale_units="xy", scale=1.0 / scale,
                  width=0.004, color="C0", label=f"v2, normal of the frame (arrows {scale:g} m)")
        for k, t in enumerate(found[key]):
            fu, fv = rf.plane_coordinates(c(np.array([t])), frame)
            ax.plot(fu, fv, "x", color="C3", ms=11, mew=2.5,
                    label="sigma' x sigma'' = 0 (Assumption 3 fails)" if k == 0 else None)
            ax.annotate(f"t = {t:.6f}", (float(fu[0]), float(fv[0])), textcoords="offset points",
                        xytext=(8, 8 if k == 0 else -16), fontsize="small", color="C3")
        p = tv.FIGURE_4_2[key]
        ax.set_title(f"({key}) a = {p['a']:g}, b = {p['b']:g}, c = {p['c']:g}, "
                     f"a0 = {p['a0']:g}, b0 = {p['b0']:g}, c0 = {p['c0']:g}",
                     fontsize="medium")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"u (m), along {rf.fmt_vector(u)}")
        ax.set_ylabel(f"v (m), along {rf.fmt_vector(v)}")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="center", bbox_to_anchor=(0.47, 0.78) if found[key] else (0.5, 0.5),
                  fontsize="x-small", framealpha=0.9)
        if found[key]:  # a zoom on the dimple, where v2 flips
            lo, hi = min(found[key]) - 0.3, max(found[key]) + 0.3
            lz = np.linspace(lo, hi, 25)
            zu, zv = rf.plane_coordinates(c(lz), frame)
            Vz = c.frame(lz)[:, :, 1]
            ins = ax.inset_axes([0.36, 0.2, 0.34, 0.42])
            cu, cv = rf.plane_coordinates(c(np.linspace(lo, hi, 400)), frame)
            half = 0.6 * float(np.ptp(cv))
            mid_u = float(np.mean(cu))
            arrow = 0.25 * half
            ins.plot(cu, cv, color="0.4", lw=1.5)
            ins.quiver(zu, zv, Vz @ u, Vz @ v, angles="xy", scale_units="xy",
                       scale=1.0 / arrow, width=0.012, color="C0")
            for t in found[key]:
                fu, fv = rf.plane_coordinates(c(np.array([t])), frame)
                ins.plot(fu, fv, "x", color="C3", ms=8, mew=2.0)
            ins.set_xlim(mid_u - 0.75 * half, mid_u + 0.75 * half)
            ins.set_ylim(-half, half)
            ins.set_aspect("equal", adjustable="box")
            ins.set_title(f"zoom (arrows {arrow * 1e3:.0f} mm): v2 flips", fontsize="x-small")
            ins.tick_params(labelsize="xx-small")
    fig.suptitle("Figure 4.2: the limacons of Example 4.2.1, each seen along the normal of "
                 "its best-fitting plane")
    return rf.save(fig, out_dir, "fig_4_2.png")


def limacons(out_dir: Path, *, quick: bool = False) -> dict[str, Any]:
    """Figure 4.2: the limacons of Example 4.2.1 checked against Assumption 3.

    Both are checked by :func:`syncpath.geometry.checks.check_curve`; the failures of
    curve (a) are compared with the closed form of its inflection points. No simulation, so
    a quick run is the same.
    """
    from ..geometry import curve
    from ..geometry.checks import check_curve

    out_dir = Path(out_dir)
    curves = {k: curve(limacon_spec(p)) for k, p in tv.FIGURE_4_2.items()}
    rows = {}
    found: dict[str, list[float]] = {}
    for key, c in curves.items():
        rep = check_curve(c, raise_on_error=False)
        p = tv.FIGURE_4_2[key]
        lam = np.linspace(0.0, c.period, 20001)
        kappa = np.asarray(c.curvature(lam), dtype=float)
        fails = [float(t) for t in rep.frenet_fail_at]
        d = c.derivatives(np.asarray(fails or [0.0]), 2)
        cross = [float(np.linalg.norm(np.cross(d[1, i], d[2, i])) /
                       (np.linalg.norm(d[1, i]) * np.linalg.norm(d[2, i])))
                 for i in range(len(fails))]
        planar = (p["a0"] == p["c0"] and p["a"] == p["c"])
        found[key] = fails
        rows[key] = {
            "parameters": dict(p), "spec": limacon_spec(p), "length": float(c.length),
            "frenet": bool(rep.frenet), "fails_at": fails,
            "points": [[float(v) for v in c(np.array([t]))[0]] for t in fails],
            "arc_lengths": [float(s) for s in np.asarray(c.arc_length(np.array(fails)))]
            if fails else [],
            "sin_angle_at_failures": cross,
            "min_curvature": float(kappa.min()),
            "planar_in_y3_eq_y1": planar,
            "closed_form_inflections": _inflections(p) if planar else None,
            "messages": [" ".join(m.split()) for m in rep.messages],
        }
    a = rows["a"]
    cf = a["closed_form_inflections"] or []
    dev = max((abs(x - y) for x, y in zip(a["fails_at"], cf, strict=False)), default=None)
    fig = _figure(out_dir, curves, found)
    pa = tv.FIGURE_4_2["a"]
    c17 = -(pa["a0"] ** 2 + 2 * pa["a"] ** 2) / (3 * pa["a"] * pa["a0"])

    def where(r: dict[str, Any]) -> str:
        return " and ".join(f"t = {t:.6f} (point ({', '.join(f'{v:.6f}' for v in pt)}))"
                            for t, pt in zip(r["fails_at"], r["points"], strict=True))

    table = [[f"({k})", ", ".join(f"{n} = {v:g}" for n, v in r["parameters"].items()),
              f"{r['length']:.6f}", "holds" if r["frenet"] else "fails",
              where(r) or "-", f"{r['min_curvature']:.2e}", tv.cell("assumption_3")]
             for k, r in rows.items()]
    return {
        "id": "4.2",
        "key": "limacons",
        "title": "The limacons of Figure 4.2 and Assumption 3",
        "thesis_section": "4.2: Example 4.2.1, Figure 4.2",
        "summary": (
            "Example 4.2.1 builds the Frenet frame of the two limacons of Figure 4.2 under "
            "Assumption 3 (the curve is a Frenet curve: in R^3, sigma' x sigma'' never 0). "
            f"Limacon (b) satisfies it (smallest curvature {rows['b']['min_curvature']:.3f} "
            "1/m). Limacon (a) does not: check_curve finds sigma' and sigma'' parallel at "
            f"{where(a)}, the inflection points of the planar limacon r = {pa['a0']:g} + "
            f"{pa['a']:g} cos t in the plane y3 = y1 that it lies in (cos t = {c17:.6f} in "
            "closed form"
            + (f", matched to {dev:.1e} rad" if dev is not None else "") + ")."),
        "scenarios": [],
        "design_choices": [
            {"choice": "parameters", "value": "; ".join(
                f"({k}) " + ", ".join(f"{n} = {v:g}" for n, v in p.items())
                for k, p in tv.FIGURE_4_2.items()),
             "reason": "the caption of Figure 4.2, whose two halves the copy interleaves "
                       "(de-interleaved as the only reading that gives each curve all six "
                       "parameters)"},
            {"choice": "check", "value": "syncpath.geometry.checks.check_curve, "
                                         "raise_on_error=False",
             "reason": "the check scenarios run on every arm curve (Frenet condition required "
                       "for p >= 3)"},
        ],
        "definitions": [
            {"term": "Frenet condition (p = 3)",
             "meaning": "sigma' and sigma'' linearly independent, i.e. nonzero curvature; "
                        "checked on a dense sample, and failures located by root-finding"},
        ],
        "results": {"curves": rows, "closed_form_deviation": dev},
        "thesis": {"figure_4_2": {k: dict(p) for k, p in tv.FIGURE_4_2.items()},
                   "assumption_3": tv.CLAIMS["assumption_3"]._asdict()},
        "tables": [{"title": "Assumption 3 for the limacons of Figure 4.2",
                    "columns": ["curve", "parameters (thesis)", "length (m)",
                                "Frenet condition", "fails at",
                                "smallest curvature on 20001 samples (1/m)",
                                "thesis"],
                    "rows": table,
                    "note": "The thesis states no length for these curves. 'fails at': the "
                            "parameter t and the point (m) where sigma' x sigma'' = 0."}],
        "differences": [
            {"topic": "Figure 4.2(a) is not a Frenet curve",
             "explanation":
                f"With a0 = c0 = {pa['a0']:g} and a = c = {pa['a']:g} the third component "
                "equals the first, so the curve lies in the plane y3 = y1; there it is the "
                f"limacon r = {pa['a0']:g} + {pa['a']:g} cos t, stretched by sqrt 2 along y1. A "
                "planar limacon r = a0 + a cos t has inflection points where r^2 + 2 r'^2 - "
                "r r'' = 0, i.e. cos t = -(a0^2 + 2 a^2) / (3 a a0), which has solutions when "
                f"a <= a0 <= 2 a; here cos t = {c17:.6f}, t = "
                + " and ".join(f"{t:.6f}" for t in cf) + ". The linear map onto the plane "
                "keeps sigma' and sigma'' parallel there, so sigma' x sigma'' = 0 and "
                "Assumption 3 fails for the thesis's own example: at these points sigma'' has "
                "no component normal to sigma', so the frame's normal v2 (Gram-Schmidt on "
                "sigma', sigma'') is undefined, and Example 4.2.1's v2 = sigma''/|sigma''| "
                "is parallel to v1, making v3 = v1 x v2 = 0. Across the points v2 flips (the "
                "arrows of the figure), so the implicit form (4.6) changes sign there. "
                "check_curve reports both points"
                + (f" (to {dev:.1e} rad of the closed form)" if dev is not None else "")
                + "; a scenario with this arm curve is rejected. Limacon (b) has no "
                "inflection (smallest curvature "
                f"{rows['b']['min_curvature']:.3f} 1/m) and is a Frenet curve; it is the "
                "6.2.2 arm curve without its 0.6 m offset in y2."},
        ],
        "figures": [{"file": fig, "caption":
                     "Figure 4.2. The limacons (a) and (b) of Example 4.2.1 in their planes "
                     "(u, v: orthonormal directions in the best-fitting plane, about the "
                     "curve's centroid), with the frame's normal v2 (arrows) and, on (a), the "
                     "two points where sigma' x sigma'' = 0: v2 flips across them."}],
        "warnings": [],
    }
