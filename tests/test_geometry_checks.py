"""Tests of :mod:`syncpath.geometry.checks`: closed, regular, simple, Frenet, reach.

Reference values are exact (closed forms) where possible; otherwise they come from an
independent brute-force evaluation of Federer's formula for the reach,

    reach = inf_{x != y on the curve} |y - x|^2 / (2 dist(y - x, T_x)),

which uses neither curvature nor chords explicitly.
"""

from __future__ import annotations

import dataclasses
import math
import re
import time

import numpy as np
import pytest
from scipy.optimize import minimize

from syncpath.errors import CurveError
from syncpath.geometry import curve
from syncpath.geometry.checks import CurveReport, check_curve
from syncpath.geometry.curves import Ellipse

TWO_PI = 2.0 * math.pi


def expr(*components: str) -> dict:
    return {"type": "expression", "components": list(components)}


ELLIPSE = {"type": "ellipse", "a": 0.6, "b": 0.3}
CIRCLE = {"type": "circle", "radius": 0.7, "center": [0.3, -0.2]}
# Dumbbell: lobes at x = +-2, waist of half-width 0.3 at x = 0 (t = pi/2, 3pi/2), where the
# tangent is horizontal (y'(pi/2) = 0), so the vertical chord of length 0.6 is doubly normal.
DUMBBELL = expr("2*cos(t)", "sin(t)*(0.3 + 0.7*cos(t)**2)")
LIMACON = expr("(0.2 + 0.3*cos(t))*cos(t)", "(0.2 + 0.3*cos(t))*sin(t)")
ASTROID = expr("cos(t)**3", "sin(t)**3")
ASTROID_SHIFTED = expr("cos(t + 0.1)**3", "sin(t + 0.1)**3")
# Dimpled limacon r = 1 + e cos t (e = 0.8) in the tilted plane z = 0.5 x + 0.1. The polar
# curvature numerator r^2 + 2 r'^2 - r r'' = 1 + 3 e cos t + 2 e^2 changes sign at
# cos t = -(1 + 2 e^2) / (3 e) = -0.95: two inflections, where sigma'' is parallel to sigma'.
INFLECTION_3D = expr("(1 + 0.8*cos(t))*cos(t)", "(1 + 0.8*cos(t))*sin(t)",
                     "0.5*(1 + 0.8*cos(t))*cos(t) + 0.1")
T_INFLECTION = math.acos(-0.95)
THESIS_3D = [
    expr("0.6*cos(t)", "0.3*sin(t)", "0.3*cos(t) + 0.07"),
    expr("(0.2 + 0.05*cos(t))*cos(t)", "(0.2 + 0.05*cos(t))*sin(t) + 0.6",
         "(0.25 + 0.1*cos(t))*cos(t)"),
    expr("0.4*cos(t)", "0.4*sin(t)", "0.2*cos(t) + 0.07"),
]
ROUNDED_SQUARE = {"type": "waypoints", "points": [
    [1.0, 0.4], [0.4, 1.0], [-0.4, 1.0], [-1.0, 0.4],
    [-1.0, -0.4], [-0.4, -1.0], [0.4, -1.0], [1.0, -0.4]]}
# Lemniscate of Gerono (cos th, sin th cos th) sampled at 12 points symmetric under x -> -x
# and y -> -y, so the interpolating spline crosses itself exactly at the origin.
FIGURE_EIGHT = {"type": "waypoints", "points": [
    [math.cos(th), math.sin(th) * math.cos(th)]
    for th in (np.arange(12) + 0.5) * TWO_PI / 12]}
TREFOIL = expr("(2 + cos(3*t))*cos(2*t)", "(2 + cos(3*t))*sin(2*t)", "sin(3*t)")
R4 = expr("cos(t)", "sin(t)", "cos(2*t)", "sin(2*t)")
R4_FLAT = expr("cos(t)", "sin(t)", "0", "0.5*cos(t)")  # an ellipse in a 2-plane of R^4


def federer_reach(c, n: int = 1999, polish: bool = False) -> tuple[float, float, float]:
    """Brute-force reach from Federer's formula over all pairs of ``n`` samples.

    ``n`` is odd so that the samples do not contain the symmetry points of the test curves.
    With ``polish`` the best pair is refined by Nelder-Mead on the same formula (only
    meaningful when the infimum is attained at two distinct points, a bottleneck).
    Returns (reach, lam_x, lam_y).
    """
    lam = np.arange(n) * (c.period / n)
    d = c.derivatives(lam, 1)
    X = d[0]
    T = d[1] / np.linalg.norm(d[1], axis=1)[:, None]
    V = X[None, :, :] - X[:, None, :]  # V[i, j] = X_j - X_i
    n2 = np.einsum("ijk,ijk->ij", V, V)
    par = np.einsum("ijk,ik->ij", V, T)
    perp = np.sqrt(np.maximum(n2 - par**2, 0.0))
    np.fill_diagonal(perp, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        R = n2 / (2.0 * perp)
    k = int(np.nanargmin(R))
    i, j = divmod(k, n)
    best = (float(R[i, j]), float(lam[i]), float(lam[j]))
    if not polish:
        return best

    def f(z: np.ndarray) -> float:
        dd = c.derivatives(np.asarray(z, dtype=float), 1)
        v = dd[0, 1] - dd[0, 0]
        t = dd[1, 0] / np.linalg.norm(dd[1, 0])
        q = v - (v @ t) * t
        return float(v @ v / (2.0 * np.linalg.norm(q)))

    res = minimize(f, [best[1], best[2]], method="Nelder-Mead",
                   options={"xatol": 1e-11, "fatol": 1e-14, "maxiter": 4000})
    return float(res.fun), float(res.x[0]), float(res.x[1])


def periodic_close(x: float, y: float, period: float = TWO_PI) -> float:
    """Distance of two parameters modulo the period."""
    d = (x - y) % period
    return min(d, period - d)


# --------------------------------------------------------------------------- planar curves


def test_ellipse_reach_is_set_by_curvature():
    c = curve(ELLIPSE)
    r = check_curve(c)
    assert isinstance(r, CurveReport)
    assert r.closed and r.regular and r.simple and r.ok
    assert r.frenet is None and r.frenet_fail_at == []
    assert r.crossings == [] and r.messages == []
    # The maximum of the curvature a/b^2 is at t = 0, a sample point, and the refinement can
    # only increase the sampled value: the result is exact up to rounding (1e-12).
    assert r.max_curvature == pytest.approx(0.6 / 0.3**2, rel=1e-12)
    assert r.reach == pytest.approx(0.3**2 / 0.6, abs=1e-12)
    assert r.reach_reason.startswith("curvature at lam=")
    lam_k = float(r.reach_reason.split("=")[1])
    assert min(periodic_close(lam_k, 0.0), periodic_close(lam_k, math.pi)) < 1e-6
    # |sigma'| = (a^2 sin^2 + b^2 cos^2)^(1/2): minimum b at t = 0 or pi (sample points)
    assert r.min_speed == pytest.approx(0.3, rel=1e-12)
    assert min(periodic_close(r.min_speed_at, 0.0), periodic_close(r.min_speed_at, math.pi)) < 1e-6
    assert r.length == pytest.approx(c.length, rel=1e-14)
    # the sampled Federer formula converges from above with O(h^2) error (~5e-7 here)
    fed = federer_reach(c)[0]
    assert r.reach <= fed + 1e-12 and fed - r.reach < 1e-5


def test_circle_reach_is_the_radius():
    r = check_curve(curve(CIRCLE))
    assert r.ok and r.messages == []
    assert r.reach == pytest.approx(0.7, rel=1e-12)
    assert r.max_curvature == pytest.approx(1 / 0.7, rel=1e-12)
    assert r.min_speed == pytest.approx(0.7, rel=1e-12)
    assert r.reach_reason.startswith("curvature")


def test_dumbbell_reach_is_set_by_the_bottleneck():
    c = curve(DUMBBELL)
    r = check_curve(c)
    assert r.ok and r.messages == []
    # exact: half the waist chord sigma(pi/2) - sigma(3 pi/2) = (0, 0.6); Newton converges
    # quadratically, so the chord and its ends are exact to rounding (1e-12, 1e-9 in t)
    assert r.reach == pytest.approx(0.3, abs=1e-12)
    m = re.fullmatch(r"bottleneck between lam=(\S+) and lam=(\S+)", r.reach_reason)
    assert m, r.reach_reason
    a, b = float(m.group(1)), float(m.group(2))
    assert abs(a - 0.5 * math.pi) < 1e-6 and abs(b - 1.5 * math.pi) < 1e-6  # 7 digits printed
    # the curvature bound is looser: the reach really is set by the waist
    assert 1.0 / r.max_curvature > 0.4
    # independent: Federer's formula, brute force on 1999 samples then polished by
    # Nelder-Mead (xatol 1e-11): agreement to 1e-9
    fed, la, lb = federer_reach(c, polish=True)
    assert fed == pytest.approx(r.reach, abs=1e-9)
    assert {round(la % TWO_PI, 5), round(lb % TWO_PI, 5)} == {round(a, 5), round(b, 5)}


def test_limacon_self_intersection_at_the_origin():
    c = curve(LIMACON)
    with pytest.raises(CurveError, match="self-intersecting") as exc:
        check_curve(c)
    msg = str(exc.value)
    assert msg.startswith("curve: ")
    assert "point (0, 0)" in msg and "t = 2.300524" in msg and "t = 3.982661" in msg
    r = check_curve(c, allow_self_intersection=True)
    assert r.regular and not r.simple and not r.ok
    assert len(r.crossings) == 1
    la, lb, pt = r.crossings[0]
    # r = 0.2 + 0.3 cos t = 0 at cos t = -2/3, reached at t = +-acos(-2/3): the node is the
    # origin. Newton on a transversal crossing converges quadratically: 1e-9 / 1e-8 hold with
    # a wide margin (observed 1e-17 and 1e-15).
    assert np.linalg.norm(pt) < 1e-9
    t0 = math.acos(-2.0 / 3.0)
    assert la == pytest.approx(t0, abs=1e-8)
    assert lb == pytest.approx(TWO_PI - t0, abs=1e-8)
    assert r.reach == 0.0
    assert r.reach_reason.startswith("self-intersection between lam=2.300524")
    assert len(r.messages) == 1 and r.messages[0].startswith("warning: self-intersecting")
    # report-only mode keeps the error as a message
    r2 = check_curve(c, raise_on_error=False)
    assert not r2.simple and r2.messages[0].startswith("self-intersecting")


def test_astroid_cusps_are_not_regular():
    c = curve(ASTROID)
    with pytest.raises(CurveError, match="not regular: sigma' = 0 at t = ") as exc:
        check_curve(c)
    t = float(re.search(r"not regular: sigma' = 0 at t = (\S+)", str(exc.value)).group(1))
    assert min(periodic_close(t, k * 0.5 * math.pi) for k in range(4)) < 1e-6
    assert "point (1, 0)" in str(exc.value)
    r = check_curve(c, raise_on_error=False)
    assert not r.regular and r.simple  # the astroid has cusps but no crossing
    assert r.min_speed < 1e-12
    assert r.max_curvature == math.inf and r.reach == 0.0
    assert r.reach_reason.startswith("not regular at lam=")
    assert r.messages[0].count("at t = ") == 4  # all four cusps are named


def test_cusps_between_samples_are_located():
    # cusps at t = k pi/2 - 0.1, not on the sample grid: Brent + Newton polishing of
    # |sigma'|^2 (a quadratic minimum) locates them to ~1e-15; asserted to 1e-9
    r = check_curve(curve(ASTROID_SHIFTED), raise_on_error=False)
    assert not r.regular
    assert r.min_speed < 1e-12
    assert min(periodic_close(r.min_speed_at, k * 0.5 * math.pi - 0.1) for k in range(4)) < 1e-9
    cusps = [float(x) for x in re.findall(r"at t = (\S+) \(", r.messages[0])]
    assert len(cusps) == 4
    for k, x in enumerate(sorted(cusps)):
        assert x == pytest.approx((k + 1) * 0.5 * math.pi - 0.1, abs=1e-6)  # 7 digits printed


def test_figure_eight_waypoints_self_intersect():
    c = curve(FIGURE_EIGHT)
    with pytest.raises(CurveError, match="self-intersecting"):
        c.check()
    r = c.check(allow_self_intersection=True)
    assert not r.simple and len(r.crossings) == 1
    la, lb, pt = r.crossings[0]
    # by the symmetry of the waypoints the crossing is the origin (rounding: 1e-12)
    assert np.linalg.norm(pt) < 1e-12
    assert np.linalg.norm(c(la) - c(lb)) < 1e-12
    # the two passes are half a period apart (central symmetry sigma(t + P/2) = -sigma(t))
    assert lb - la == pytest.approx(0.5 * c.period, abs=1e-9)


def test_rounded_square_waypoints_pass():
    c = curve(ROUNDED_SQUARE)
    r = c.check()
    assert r.ok and r.messages == [] and r.frenet is None
    fed = federer_reach(c)[0]
    # curvature-limited (the chord across the sides is slightly longer): sampled Federer
    # is an upper bound with O(h^2) error
    assert r.reach <= fed + 1e-12 and fed - r.reach < 1e-5


def test_not_closed_expression_is_rejected_at_construction():
    with pytest.raises(CurveError, match="not closed"):
        curve(expr("cos(t)", "sin(t) + 0.1*t"))


def test_not_closed_detected_by_the_check():
    # constructors only build closed curves; break one by hand (a fresh object, not cached)
    c = Ellipse(0.6, 0.3)
    c.period = 6.0
    with pytest.raises(CurveError, match=r"not closed: sigma\(t \+ P\) != sigma\(t\)"):
        check_curve(c)
    assert not check_curve(c, raise_on_error=False).closed


# --------------------------------------------------------------------------- curves in R^3


def test_inflection_in_space_fails_frenet():
    c = curve(INFLECTION_3D)
    with pytest.raises(CurveError, match="Frenet condition fails") as exc:
        check_curve(c)  # require_frenet defaults to True in R^3
    assert "t = 2.824032" in str(exc.value) and "parallel" in str(exc.value)
    r = check_curve(c, require_frenet=False)
    assert r.regular and r.simple and r.frenet is False
    # minimum of G = (l kappa)^2, a quadratic zero: Brent locates it to ~1e-13; 1e-6 asserted
    assert len(r.frenet_fail_at) == 2
    assert r.frenet_fail_at[0] == pytest.approx(T_INFLECTION, abs=1e-6)
    assert r.frenet_fail_at[1] == pytest.approx(TWO_PI - T_INFLECTION, abs=1e-6)
    assert np.max(np.abs(c.curvature(np.array(r.frenet_fail_at)))) < 1e-8
    assert all(m.startswith("warning: Frenet") for m in r.messages)
    # reach is unaffected by the Frenet condition: Federer brute force, O(h^2) upper bound
    fed = federer_reach(c)[0]
    assert r.reach <= fed + 1e-12 and fed - r.reach < 1e-5


@pytest.mark.parametrize("spec", THESIS_3D, ids=["ellipse-tilted", "tube-like", "circle-tilted"])
def test_thesis_curves_in_space_pass(spec):
    c = curve(spec)
    r = check_curve(c)
    assert r.ok and r.frenet is True and r.frenet_fail_at == [] and r.messages == []
    assert r.simple and r.regular
    fed = federer_reach(c)[0]
    assert r.reach <= fed + 1e-12 and fed - r.reach < 1e-5


def test_thesis_planar_ellipses_in_space_have_exact_reach():
    # (0.6 cos, 0.3 sin, 0.3 cos + 0.07): an ellipse with semi-axes |(0.6, 0, 0.3)| and 0.3;
    # (0.4 cos, 0.4 sin, 0.2 cos + 0.07): semi-axes |(0.4, 0, 0.2)| and 0.4. reach = b^2 / a.
    r1 = check_curve(curve(THESIS_3D[0]))
    r3 = check_curve(curve(THESIS_3D[2]))
    assert r1.reach == pytest.approx(0.3**2 / math.sqrt(0.45), rel=1e-9)
    assert r3.reach == pytest.approx(0.4**2 / math.sqrt(0.2), rel=1e-9)


def test_trefoil_bottleneck_in_space():
    c = curve(TREFOIL)
    r = check_curve(c)
    assert r.ok and r.reach_reason.startswith("bottleneck")
    fed, _, _ = federer_reach(c, polish=True)
    assert r.reach == pytest.approx(fed, rel=1e-8)  # both converged local solves
    assert r.reach < 1.0 / r.max_curvature


# --------------------------------------------------------------------------- curves in R^4


def test_frenet_in_r4():
    r = check_curve(curve(R4))
    assert r.ok and r.frenet is True
    # d(a, b)^2 = 4 - 2 cos(b - a) - 2 cos(2 (b - a)) has a local minimum 4 at b - a = pi:
    # bottleneck 2, reach 1 < 1/kappa = 5^1.5 / sqrt(85) = 1.2127
    assert r.reach == pytest.approx(1.0, abs=1e-12)
    assert r.max_curvature == pytest.approx(math.sqrt(85.0) / 5.0**1.5, rel=1e-12)
    # an ellipse in a 2-plane: sigma''' is parallel to sigma' everywhere
    c = curve(R4_FLAT)
    with pytest.raises(CurveError, match="linearly dependent everywhere"):
        check_curve(c)
    r = check_curve(c, require_frenet=False)
    assert r.frenet is False and len(r.frenet_fail_at) == 1 and r.simple


# --------------------------------------------------------------------------- API details


def test_report_is_frozen_and_fast():
    c = curve(ELLIPSE)
    check_curve(c)
    t0 = time.perf_counter()
    r = check_curve(c)
    elapsed = time.perf_counter() - t0
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.reach = 1.0  # type: ignore[misc]
    # typically 0.05-0.2 s; a generous bound so that a loaded machine does not fail it
    assert elapsed < 1.5
    assert check_curve(c, n_samples=256).reach == pytest.approx(0.15, abs=1e-12)


@pytest.mark.parametrize(("a", "b"), [(0.6, 0.3), (0.3, 0.6), (1.0, 1.0), (2.0, 0.05)])
def test_ellipse_closed_form_report_equals_the_sampled_checks(a, b):
    # circles and ellipses are checked in closed form (issue: 36 ms of sampling for a
    # unit circle); the sampled checks agree: curvature and speed extremes lie on sample
    # points (exact to rounding, 1e-12), the reach is the smallest radius of curvature
    c = Ellipse(a, b)
    fast = c.check()
    slow = check_curve(c, n_samples=4096)
    assert fast.n_samples == 0 and slow.n_samples == 4096
    assert fast.ok and slow.ok and fast.messages == slow.messages == []
    for key in ("max_curvature", "reach", "min_speed", "length"):
        assert getattr(fast, key) == pytest.approx(getattr(slow, key), rel=1e-12), key
    if a != b:  # (a circle's speed is the same everywhere)
        assert min(periodic_close(fast.min_speed_at, slow.min_speed_at),
                   periodic_close(fast.min_speed_at, slow.min_speed_at + math.pi)) < 1e-9
    assert fast.reach_reason.startswith("curvature at lam=")
