"""Closest-point map (global and tracked), implicit form s(y) and the path-coordinate jet."""

from __future__ import annotations

import numpy as np
import pytest

from curves_fixtures import (
    ARM_ELLIPSE,
    ARM_LIMACON,
    CIRCLE,
    CURVE_4D,
    ELLIPSE,
    LIMACON,
    TREFOIL,
    WAYPOINTS_2D,
    WAYPOINTS_3D,
)
from syncpath.errors import CurveError
from syncpath.geometry import curve

CURVES = [ELLIPSE, CIRCLE, TREFOIL, ARM_LIMACON, ARM_ELLIPSE, WAYPOINTS_2D, WAYPOINTS_3D, CURVE_4D]
IDS = ["ellipse", "circle", "trefoil", "arm-limacon", "arm-ellipse", "wp2", "wp3", "r4"]


def tube_points(c, n, fraction, rng):
    """Points sigma(lam) + normal offset of norm < fraction * reach, with their feet.

    Inside the reach the foot of the normal is the unique closest point, so (lam, |offset|)
    is the exact answer of the projection.
    """
    reach = c.check().reach
    lam = rng.uniform(0.0, c.period, n)
    F = c.frame(lam)
    direction = rng.normal(size=(n, c.p - 1))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    radius = fraction * reach * rng.uniform(0.0, 1.0, n) ** (1.0 / (c.p - 1))
    off = np.einsum("nck,nk->nc", F[:, :, 1:], direction * radius[:, None])
    return c(lam) + off, lam, radius, reach


def brute_force(c, Y, n_dense=4096):
    """Dense global search over the curve, then bisection on the stationarity condition."""
    lam_d = np.arange(n_dense) * (c.period / n_dense)
    P = c(lam_d)
    best = np.empty(len(Y), dtype=int)
    for i0 in range(0, len(Y), 1000):
        blk = Y[i0 : i0 + 1000]
        d2 = ((blk[:, None, :] - P[None, :, :]) ** 2).sum(-1)
        best[i0 : i0 + 1000] = np.argmin(d2, axis=1)
    h = c.period / n_dense
    lo = lam_d[best] - h
    hi = lam_d[best] + h

    def g(lam):
        d = c.derivatives(lam, 1)
        return np.einsum("ij,ij->i", d[1], Y - d[0])

    glo = g(lo)
    for _ in range(60):  # bisection on the sign of <sigma', y - sigma> (no Newton)
        mid = 0.5 * (lo + hi)
        gm = g(mid)
        left = np.sign(gm) == np.sign(glo)
        lo = np.where(left, mid, lo)
        glo = np.where(left, gm, glo)
        hi = np.where(left, hi, mid)
    lam = np.mod(0.5 * (lo + hi), c.period)
    return lam, np.linalg.norm(Y - c(lam), axis=1)


def circ_diff(a, b, period):
    d = np.mod(a - b + 0.5 * period, period) - 0.5 * period
    return np.abs(d)


@pytest.mark.parametrize("spec", CURVES, ids=IDS)
def test_closest_point_global_matches_brute_force(spec):
    c = curve(spec)
    rng = np.random.default_rng(11)
    Y, lam_true, radius, _ = tube_points(c, 20_000, 0.9, rng)
    lam, dist = c.closest_parameter(Y)
    # exact answer inside the tube
    assert np.max(np.abs(dist - radius)) <= 1e-9
    assert np.max(circ_diff(lam, lam_true, c.period)) <= 1e-9 * c.period
    # independent dense brute force (4096 samples, then bisection) on every point
    lam_b, dist_b = brute_force(c, Y)
    assert np.max(np.abs(dist - dist_b)) <= 1e-9
    assert np.max(circ_diff(lam, lam_b, c.period)) <= 1e-9 * c.period
    # arc-length version
    s, d2 = c.closest(Y)
    assert np.all((s >= 0.0) & (s < c.length))
    assert np.max(np.abs(circ_diff(s, c.arc_length(lam_true), c.length))) <= 1e-9 * c.length
    assert np.array_equal(d2, dist)
    # single-point call returns floats and agrees
    s1, d1 = c.closest(Y[0])
    assert isinstance(s1, float) and abs(s1 - s[0]) <= 1e-15 * c.length and d1 == dist[0]


def test_global_projection_of_a_curve_of_many_wiggles_anywhere_in_its_box():
    """A circle with 600 wiggles of 1 mm: 512 samples alias it. The coarse table grows
    with the curve's turning and every candidate valley is refined, so the global closest
    point of any point (far outside the tiny reach, 4.5e-4 m) matches a brute force over
    2 million samples to its resolution (spacing 3.6e-6 m: distances within 1e-9 m)."""
    c = curve({"type": "expression",
               "components": ["cos(t)+0.001*cos(600*t)", "sin(t)+0.001*sin(600*t)"]})
    assert c._coarse[0].shape[0] > 20 * c.n_coarse
    rng = np.random.default_rng(0)
    Y = rng.uniform(-1.3, 1.3, (200, 2))
    _, dist = c.closest_parameter(Y)
    P = c(np.linspace(0.0, c.period, 2_000_001))
    brute = np.array([np.sqrt(np.min(np.sum((P - y) ** 2, axis=1))) for y in Y])
    assert np.all(dist <= brute + 1e-12)  # never above a sample's distance
    assert np.max(brute - dist) <= 1e-9
    # the report's point: the best of 3 coarse minima was 4.6 cm too far
    lam, d = c.closest_parameter([-1.1993779826100144, 0.4434757209755247])
    assert d == pytest.approx(0.27775797, abs=1e-8) and lam == pytest.approx(2.790141, abs=1e-6)


@pytest.mark.parametrize("spec", CURVES, ids=IDS)
def test_ordinary_curves_keep_the_512_coarse_samples(spec):
    """Curves that turn a few times (total turning < 25 rad) keep the coarse table of 512
    samples, so their projections are unchanged."""
    c = curve(spec)
    if c._kind != 0:  # ellipses project in closed form, without a table
        assert c._coarse[0].shape[0] == c.n_coarse


@pytest.mark.parametrize(
    "spec",
    [ELLIPSE, TREFOIL, ARM_LIMACON, WAYPOINTS_3D],
    ids=["ellipse", "trefoil", "arm-limacon", "wp3"],
)
def test_tracked_projection_agrees_with_global(spec):
    c = curve(spec)
    rng = np.random.default_rng(5)
    reach = c.check().reach
    # a wandering point that goes round the curve twice, staying in the tube
    t = np.linspace(0.0, 2.0 * c.period, 3000)
    lam_path = t + 0.05 * np.sin(3.1 * t)
    F = c.frame(lam_path)
    wobble = 0.8 * reach * np.sin(np.outer(t, np.arange(1, c.p)) * 1.7 + rng.uniform(size=c.p - 1))
    wobble /= np.sqrt(c.p - 1)
    Y = c(lam_path) + np.einsum("nck,nk->nc", F[:, :, 1:], wobble)
    lam_prev = c.closest_parameter(Y[0])[0]
    tracked = []
    for y in Y:
        lam_prev, _ = c.track(y, lam_prev)
        tracked.append(lam_prev)
    tracked = np.array(tracked)
    lam_g, _ = c.closest_parameter(Y)
    assert np.max(circ_diff(tracked, lam_g, c.period)) <= 1e-9 * c.period
    # the tracked parameter is continuous (unwrapped): it went round twice
    assert abs((tracked[-1] - tracked[0]) - (lam_path[-1] - lam_path[0])) < 0.5


def test_tracked_projection_follows_branch_of_self_intersecting_limacon():
    c = curve(LIMACON)
    # walk along the curve through its node at the origin, slightly off the curve
    lam = np.linspace(1.5, 5.0, 2000)  # the node is crossed at acos(-2/3) ~ 2.30 and ~3.98
    F = c.frame(lam)
    Y = c(lam) + 1e-3 * np.sin(5 * lam)[:, None] * F[:, :, 1]
    lam_prev = lam[0]
    out = []
    for y in Y:
        lam_prev, _ = c.track(y, lam_prev, window=0.05)
        out.append(lam_prev)
    # the tracked parameter stays on the branch it was on (no jump across the node)
    assert np.max(np.abs(np.array(out) - lam)) <= 1e-6


@pytest.mark.parametrize("spec", CURVES, ids=IDS)
def test_implicit_form_vanishes_on_curve_with_full_rank_differential(spec):
    c = curve(spec)
    lam = np.linspace(0.0, c.period, 25)[:-1] + 0.01
    on = c(lam)
    assert np.max(np.abs(c.transversal(on))) <= 1e-12
    # ds/dy by central differences at points of the curve: rank p - 1, rows = v2..vp
    h = 1e-6
    F = c.frame(lam)
    for i in range(0, len(lam), 6):
        J = np.empty((c.p - 1, c.p))
        for j in range(c.p):
            e = np.zeros(c.p)
            e[j] = h
            J[:, j] = (c.transversal(on[i] + e) - c.transversal(on[i] - e)) / (2 * h)
        assert np.linalg.matrix_rank(J, tol=1e-6) == c.p - 1
        assert np.max(np.abs(J - F[i][:, 1:].T)) <= 1e-6


def _trajectory(y0, v0, a0, t):
    return y0 + v0 * t + 0.5 * a0 * t * t, v0 + a0 * t


@pytest.mark.parametrize("spec", CURVES, ids=IDS)
def test_jet_matches_finite_differences_off_path(spec):
    c = curve(spec)
    rng = np.random.default_rng(21)
    Y, _, _, _ = tube_points(c, 12, 0.7, rng)
    h = 1e-5
    for y0 in Y:
        v0 = rng.normal(size=c.p)
        a0 = rng.normal(size=c.p)
        j0 = c.jet(y0, v0)
        jp = c.jet(*_trajectory(y0, v0, a0, h))
        jm = c.jet(*_trajectory(y0, v0, a0, -h))
        z = lambda j: np.concatenate([[j.eta], j.xi])  # noqa: E731
        zd = lambda j: np.concatenate([[j.eta_dot], j.xi_dot])  # noqa: E731
        dz = z(jp) - z(jm)
        dz[0] = (dz[0] + 0.5 * c.length) % c.length - 0.5 * c.length  # unwrap eta
        fd1 = dz / (2 * h)
        fd2 = (zd(jp) - zd(jm)) / (2 * h)
        acc = j0.A @ a0 + j0.c
        # central differences, h = 1e-5: truncation ~ h^2 * O(1) ~ 1e-10, rounding ~ 1e-11 / h
        for got, ref in [(zd(j0), fd1), (acc, fd2)]:
            assert np.max(np.abs(got - ref)) <= 1e-6 * (1.0 + np.max(np.abs(ref)))


@pytest.mark.parametrize(
    "spec", [CIRCLE, ELLIPSE, TREFOIL, WAYPOINTS_2D], ids=["circle", "ellipse", "trefoil", "wp2"]
)
def test_planar_jet_closed_forms(spec):
    """eta_dot = <T, ydot> / (1 - kappa l), xi = l, xi_dot = <N, ydot> (MATH_NOTES.md 1)."""
    c = curve(spec)
    rng = np.random.default_rng(8)
    Y, _, _, _ = tube_points(c, 30, 0.8, rng)
    for y in Y:
        ydot = rng.normal(size=2)
        j = c.jet(y, ydot)
        F = c.frame(j.lam)[0]
        T, N = F[:, 0], F[:, 1]
        kappa = c.curvature(j.lam)
        l = float(N @ (y - c(j.lam)))
        assert abs(j.xi[0] - l) <= 1e-13
        assert abs(j.xi_dot[0] - N @ ydot) <= 1e-12
        assert abs(j.eta_dot - (T @ ydot) / (1.0 - kappa * l)) <= 1e-12 * (1 + abs(j.eta_dot))


def test_circle_with_implicit_override_uses_given_function():
    spec = {"type": "circle", "radius": 1.0, "implicit": "x^2 + y^2 - 1"}
    c = curve(spec)
    y = np.array([1.1, 0.3])
    ydot = np.array([-0.2, 0.5])
    j = c.jet(y, ydot)
    assert abs(j.xi[0] - (y @ y - 1.0)) <= 1e-15
    assert abs(j.xi_dot[0] - 2.0 * y @ ydot) <= 1e-15
    assert np.allclose(j.A[1], 2.0 * y, atol=1e-15) and abs(j.c[1] - 2.0 * ydot @ ydot) <= 1e-15


@pytest.mark.parametrize("spec", [ELLIPSE, CIRCLE], ids=["ellipse", "circle"])
def test_points_numerically_on_an_axis_are_projected(spec):
    # an offset of 1e-17 from the major axis once rounded -b^2 + b v to -b^2 (division by 0)
    c = curve(spec)
    cx, cy = spec.get("center", [0.0, 0.0])
    a = spec.get("a", spec.get("radius"))
    Y = np.array([[cx + 1.1 * a, cy + 1e-17], [cx + 0.9 * a, cy - 1e-18],
                  [cx + 1e-17, cy + 0.5 * spec.get("b", a)], [cx - 1.2 * a, cy + 1e-300]])
    Y = np.vstack([Y, np.random.default_rng(2).normal(size=(60, 2)) * 0.3 + [cx, cy]])
    _, dist = c.closest_parameter(Y)
    _, dist_b = brute_force(c, Y)
    assert np.all(np.isfinite(dist))
    assert np.max(np.abs(dist - dist_b)) <= 1e-9
    for y in Y[:4]:
        s, d = c.closest(y)
        assert np.isfinite(s) and np.isfinite(d)


def test_single_point_calls_check_their_shapes():
    c = curve(ELLIPSE)
    buf = np.array([0.7, 0.05, 0.0])
    with pytest.raises(ValueError, match="shape"):
        c.jet(buf[:1], [0.0, 1.0])
    with pytest.raises(ValueError, match="shape"):
        c.jet([1.1, 0.0], [0.0])
    with pytest.raises(ValueError, match="shape"):
        c.track(buf[:1], 0.0)
    with pytest.raises(ValueError, match="shape"):
        c.closest(np.zeros((4, 3)))


@pytest.mark.parametrize("scale", [1e10, 1.0, 1e-12])
def test_implicit_forms_are_checked_whatever_their_scale(scale):
    """F and c F describe the same circle: the checks test F / |grad F| (a distance) and
    the gradient relative to its largest value, so neither 1e10 F nor 1e-12 F is refused,
    while a circle of another radius still is."""
    c = curve({"type": "circle", "radius": 1.0, "implicit": f"{scale:g}*(x^2 + y^2 - 1)"})
    assert c.transversal([1.1, 0.0])[0] == pytest.approx(scale * 0.21, rel=1e-12)
    with pytest.raises(CurveError, match=r"is not zero on the curve: .*\(F / \|grad F\| = "):
        curve({"type": "circle", "radius": 1.0, "implicit": f"{scale:g}*(x^2 + y^2 - 1.01)"})
    with pytest.raises(CurveError, match="vanishes on the curve"):
        curve({"type": "circle", "radius": 1.0, "implicit": f"{scale:g}*(x^2 + y^2 - 1)^2"})


def test_jet_eta_is_wrapped_into_the_half_open_interval():
    c = curve(ELLIPSE)
    j = c.jet([0.7, 0.0], [0.0, 0.1], lam=-5e-324)
    assert 0.0 <= j.eta < c.length


# --------------------------------------------------------------------------- circles


def _newton_ellipse_projection(rec, y, lam0):
    """The safeguarded Newton of the ellipse (what a circle took before its closed form)."""
    from syncpath.geometry.projection import refine_into

    lam, d2, m = refine_into(rec, np.asarray(y, dtype=float), lam0, lam0, lam0, np.empty((3, 2)))
    return lam, np.sqrt(d2), m


def test_circle_projection_in_closed_form_matches_newton():
    """The radial closed form agrees with Newton's iteration on the same record to
    rounding: the parameter to 1e-14 rad and the distance to 1e-15 m (both ~10 ulps of
    their magnitude), from points inside and outside the circle."""
    c = curve(CIRCLE)
    rng = np.random.default_rng(5)
    Y, lam_true, _, _ = tube_points(c, 400, 0.9, rng)
    lam, dist = c.closest_parameter(Y)
    assert np.all((lam >= 0.0) & (lam < c.period))
    for y, lam_g, d_g, lt in zip(Y, lam, dist, lam_true, strict=True):
        lam_n, d_n, m = _newton_ellipse_projection(c.record, y, lt)
        assert m > 0.0
        assert circ_diff(lam_g, lam_n, c.period) <= 1e-14
        assert abs(d_g - d_n) <= 1e-15


def test_circle_tracking_unwraps_to_the_hints_turn_and_gives_up_beyond_its_window():
    c = curve(CIRCLE)
    cx, cy = CIRCLE["center"]
    R = CIRCLE["radius"]
    for turns in (-3, 0, 2, 40):
        for lam in (0.1, 3.1, 6.2):
            y = np.array([cx + 1.1 * R * np.cos(lam), cy + 1.1 * R * np.sin(lam)])
            hint = lam + 2 * np.pi * turns + 0.05
            got, d = c.track(y, hint)
            assert abs(got - (lam + 2 * np.pi * turns)) <= 1e-12
            assert abs(d - 0.1 * R) <= 1e-15
    y = np.array([cx + R, cy])  # lam = 0, a quarter turn from the hint: outside the window
    with pytest.raises(CurveError, match="lost the curve"):
        c.track(y, 0.5 * np.pi)


def test_circle_centre_has_a_projection_and_derivatives_need_a_direction():
    """At the centre every point is closest: the global projection still answers (the
    ellipse's Newton, from its closed-form start), and the radial derivatives decline."""
    from syncpath.geometry.derivatives import circle_derivs_at_closest

    c = curve(CIRCLE)
    centre = np.array(CIRCLE["center"], dtype=float)
    lam, d = c.closest_parameter(centre)
    assert 0.0 <= lam < c.period and abs(d - CIRCLE["radius"]) <= 1e-15
    out = np.full((4, 2), 7.0)
    assert not circle_derivs_at_closest(c.record, centre, out)
    assert np.all(out == 7.0)


def test_circle_derivatives_from_the_radial_direction_equal_those_of_the_parameter():
    from syncpath.geometry.derivatives import circle_derivs_at_closest

    c = curve(CIRCLE)
    rng = np.random.default_rng(9)
    Y, _, _, _ = tube_points(c, 100, 0.9, rng)
    out = np.empty((4, 2))
    for y in Y:
        lam, _ = c.closest_parameter(y)
        assert circle_derivs_at_closest(c.record, y, out)
        ref = c.derivatives(np.array([lam]), 3)[:, 0, :]
        assert np.max(np.abs(out - ref)) <= 4e-16 * (1.0 + CIRCLE["radius"])


def test_circle_arc_length_is_radius_times_parameter():
    c = curve(CIRCLE)
    lam = np.array([-7.0, 0.0, 1.0, 2 * np.pi, 40.0])
    assert np.allclose(c.arc_length(lam), CIRCLE["radius"] * lam, rtol=0, atol=1e-15)
    assert abs(c.length - 2 * np.pi * CIRCLE["radius"]) <= 1e-14
