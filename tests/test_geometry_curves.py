"""Curves: derivatives, arc length and its inverse, frames, curvature and torsion."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import ellipe

from curves_fixtures import (
    ARM_ELLIPSE,
    ARM_LIMACON,
    ARM_TILTED,
    CIRCLE,
    CURVE_4D,
    ELLIPSE,
    LIMACON,
    TREFOIL,
    WAYPOINTS_2D,
    WAYPOINTS_3D,
)
from syncpath.errors import CurveError, SpecError
from syncpath.geometry import curve

ALL = [ELLIPSE, CIRCLE, TREFOIL, ARM_LIMACON, ARM_ELLIPSE, WAYPOINTS_2D, WAYPOINTS_3D, CURVE_4D]
IDS = ["ellipse", "circle", "trefoil", "arm-limacon", "arm-ellipse", "wp2", "wp3", "r4"]


def test_ellipse_length_matches_complete_elliptic_integral():
    for a, b in [(0.6, 0.3), (0.3, 0.6), (2.0, 0.1), (1.0, 1.0)]:
        c = curve({"type": "ellipse", "a": a, "b": b})
        big, small = max(a, b), min(a, b)
        exact = 4.0 * big * ellipe(1.0 - (small / big) ** 2)
        assert abs(c.length - exact) <= 1e-10 * exact


@pytest.mark.parametrize(
    ("spec", "length"),
    [
        ({"type": "ellipse", "a": 0.6, "b": 0.3}, 2.906534),
        (ARM_ELLIPSE, 3.162220),
        (LIMACON, 2.101004),
        (ARM_LIMACON, 1.689115),
        (ARM_TILTED, 2.663667),
    ],
)
def test_thesis_curve_lengths(spec, length):
    # MATH_NOTES.md 3 gives six decimals: agreement to 1e-6 is what the table allows.
    assert abs(curve(spec).length - length) <= 1e-6


@pytest.mark.parametrize("spec", ALL, ids=IDS)
def test_arc_length_map_and_inverse(spec):
    c = curve(spec)
    rng = np.random.default_rng(3)
    lam = np.sort(rng.uniform(0.0, c.period, 12))

    def speed(x):
        return float(np.linalg.norm(c.derivatives(x, 1)[1, 0]))

    # Reference: adaptive quadrature, tolerances far below the 1e-12 asked of the table.
    ref = np.array([quad(speed, 0.0, x, epsabs=0.0, epsrel=1e-13, limit=400)[0] for x in lam])
    got = c.arc_length(lam)
    assert np.max(np.abs(got - ref) / c.length) <= 1e-12
    # inverse, also for arc lengths beyond one turn and negative ones
    s = np.concatenate([ref, ref + c.length, ref - 2 * c.length])
    lam_back = c.parameter_at(s)
    lam_ref = np.concatenate([lam, lam + c.period, lam - 2 * c.period])
    assert np.max(np.abs(lam_back - lam_ref)) <= 1e-12 * c.period
    assert abs(c.arc_length(c.period) - c.length) <= 1e-12 * c.length


@pytest.mark.parametrize("spec", ALL, ids=IDS)
def test_derivatives_match_finite_differences(spec):
    c = curve(spec)
    lam = np.array([0.3, 1.7, 0.71 * c.period])
    K = min(c.kmax, 5)
    d = c.derivatives(lam, K)
    h = 1e-5 * c.period
    dp = c.derivatives(lam + h, K)
    dm = c.derivatives(lam - h, K)
    for k in range(K):
        fd = (dp[k] - dm[k]) / (2 * h)
        scale = 1.0 + np.max(np.abs(d[k + 1]))
        # central differences: error ~ h^2 |sigma^(k+3)| / 6, about 1e-9 here
        assert np.max(np.abs(fd - d[k + 1])) <= 1e-6 * scale, f"order {k + 1}"


@pytest.mark.parametrize("spec", ALL, ids=IDS)
def test_frames_orthonormal_and_positively_oriented(spec):
    c = curve(spec)
    lam = np.linspace(0.0, c.period, 41)[:-1] + 0.013
    F = c.frame(lam)
    eye = np.eye(c.p)
    for Fi in F:
        assert np.max(np.abs(Fi.T @ Fi - eye)) <= 1e-12
        assert abs(np.linalg.det(Fi) - 1.0) <= 1e-12
    # v1 is the unit tangent
    d1 = c.derivatives(lam, 1)[1]
    T = d1 / np.linalg.norm(d1, axis=1)[:, None]
    assert np.max(np.abs(F[:, :, 0] - T)) <= 1e-13
    if c.p == 2:  # N = R(pi/2) T
        assert np.max(np.abs(F[:, :, 1] - np.c_[-T[:, 1], T[:, 0]])) <= 1e-13
    else:  # span(v1, v2) = span(sigma', sigma''), <sigma'', v2> > 0 (Frenet)
        d2 = c.derivatives(lam, 2)[2]
        assert np.all(np.einsum("ij,ij->i", d2, F[:, :, 1]) > 0)
        resid = d2 - np.einsum(
            "ij,ijk->ik", np.einsum("ij,ijk->ik", d2, F[:, :, :2]), F[:, :, :2].transpose(0, 2, 1)
        )
        assert np.max(np.abs(resid)) <= 1e-12 * (1 + np.max(np.abs(d2)))


@pytest.mark.parametrize("spec", ALL, ids=IDS)
def test_frame_derivatives_match_finite_differences(spec):
    c = curve(spec)
    lam = np.array([0.4, 0.57 * c.period])
    h = 1e-5 * c.period
    J = c.frame_jet(lam)
    Jp = c.frame_jet(lam + h)
    Jm = c.frame_jet(lam - h)
    for j in range(2):
        fd = (Jp[:, j] - Jm[:, j]) / (2 * h)
        scale = 1.0 + np.max(np.abs(J[:, j + 1]))
        assert np.max(np.abs(fd - J[:, j + 1])) <= 1e-6 * scale


def test_curvature_and_torsion_closed_forms():
    e = curve({"type": "ellipse", "a": 0.6, "b": 0.3})
    lam = np.linspace(0, 2 * np.pi, 13)
    a, b = 0.6, 0.3
    k_exact = a * b / (a**2 * np.sin(lam) ** 2 + b**2 * np.cos(lam) ** 2) ** 1.5
    assert np.max(np.abs(e.curvature(lam) - k_exact)) <= 1e-12 * np.max(k_exact)
    # clockwise circle: negative signed curvature
    cw = curve({"type": "expression", "components": ["0.5*cos(t)", "-0.5*sin(t)"]})
    assert np.allclose(cw.curvature(lam), -2.0, atol=1e-12)
    # circular helix closed into a loop is impossible; use a (3,2)-type curve vs a symbolic
    # formula: for sigma = (cos t, sin t, h sin t) (a planar ellipse in R^3) torsion = 0
    tilt = curve(ARM_TILTED)
    assert np.max(np.abs(tilt.torsion(lam))) <= 1e-12
    # generic torsion vs the cross-product formula evaluated independently with sympy
    import sympy as sp

    t = sp.Symbol("t")
    s = sp.Matrix([sp.cos(t), sp.sin(t), 0.3 * sp.sin(2 * t)])
    d1, d2, d3 = s.diff(t), s.diff(t, 2), s.diff(t, 3)
    cr = d1.cross(d2)
    tau_expr = sp.lambdify(t, cr.dot(d3) / cr.dot(cr))
    c3 = curve({"type": "expression", "components": ["cos(t)", "sin(t)", "0.3*sin(2*t)"]})
    assert np.max(np.abs(c3.torsion(lam) - np.array([tau_expr(x) for x in lam]))) <= 1e-12


def test_waypoint_spline_interpolates_and_is_c4():
    c = curve(WAYPOINTS_3D)
    P = np.asarray(WAYPOINTS_3D["points"])
    lam_nodes = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    assert np.max(np.abs(c(lam_nodes) - P)) <= 1e-13
    # derivatives up to order 4 continuous across the knots (C^4), the fifth jumps
    eps = 1e-9
    left = c.derivatives(lam_nodes[1:] - eps, 5)
    right = c.derivatives(lam_nodes[1:] + eps, 5)
    for k in range(5):
        assert np.max(np.abs(left[k] - right[k])) <= 1e-6 * (1 + np.max(np.abs(left[k])))
    assert np.max(np.abs(left[5] - right[5])) > 1e-3
    # closed: periodic in value and derivatives
    d0 = c.derivatives([0.0], 4)
    d1 = c.derivatives([c.period], 4)
    assert np.max(np.abs(d0 - d1)) <= 1e-9


def test_expression_curve_with_custom_period():
    c = curve({"type": "expression", "components": ["2*cos(pi*t)", "sin(pi*t)"], "period": 2.0})
    ref = curve({"type": "ellipse", "a": 2.0, "b": 1.0})
    assert abs(c.length - ref.length) <= 1e-12 * ref.length


def test_parameter_arrays_of_any_shape_keep_their_shape():
    """Parameters of shape (2, 3) give (order+1, 2, 3, p) derivatives, (2, 3, p) points,
    (2, 3) curvatures and (2, 3, p, p) frames, equal to the flat calls."""
    c = curve({"type": "expression", "components": ["cos(t)", "0.5*sin(t)"]})
    lam = np.linspace(0.0, 6.0, 6).reshape(2, 3)
    flat = lam.ravel()
    assert np.array_equal(c.derivatives(lam, 2), c.derivatives(flat, 2).reshape(3, 2, 3, 2))
    assert np.array_equal(c(lam), c(flat).reshape(2, 3, 2))
    assert np.array_equal(c.curvature(lam), c.curvature(flat).reshape(2, 3))
    assert np.array_equal(c.frame(lam), c.frame(flat).reshape(2, 3, 2, 2))
    assert np.array_equal(c.arc_length(lam), c.arc_length(flat).reshape(2, 3))
    # scalars keep their documented shapes
    assert c.derivatives(0.2).shape == (1, 1, 2) and c(0.2).shape == (2,)
    assert c.frame(0.2).shape == (1, 2, 2) and isinstance(c.curvature(0.2), float)


@pytest.mark.parametrize("call, message", [
    (lambda c: c.derivatives(np.nan), "expected finite values of lam"),
    (lambda c: c(np.array([0.0, np.inf])), "expected finite values of lam"),
    (lambda c: c.arc_length(np.nan), "expected finite values of lam"),
    (lambda c: c.parameter_at(-np.inf), "expected finite values of s"),
    (lambda c: c.arc_length(1e20), r"expected \|lam\| <= 2\^52 periods"),
    (lambda c: c.parameter_at(1e40), r"expected \|s\| <= 2\^52 curve lengths"),
    (lambda c: c.derivatives(0.1, "1"), r"order must be an integer in \[0, "),
    (lambda c: c.derivatives(0.1, 2.5), r"order must be an integer in \[0, "),
    (lambda c: c.derivatives("a"), "expected lam as a number or an array of numbers"),
    (lambda c: c.closest([np.nan, 0.0]), r"expected finite points, got \[nan, 0.0\]"),
    (lambda c: c.closest(np.array([np.nan, 0.0])), "expected finite points"),
    (lambda c: c.closest_parameter([[0.0, 0.0], [np.inf, 0.0]]), r"\(row 1\)"),
    (lambda c: c.track([0.1, 0.2], None), "expected lam_prev as a number, got None"),
    (lambda c: c.track([1.0, 0.0], 0.0, -1.0), "expected a window > 0"),
    (lambda c: c.jet([0.7, 0.0], [0.0, 1.0], lam=np.nan), "expected a finite lam"),
    (lambda c: c.jet([np.nan, 0.0], [0.0, 1.0]), "expected a finite y"),
])
def test_invalid_parameters_and_points_are_refused_by_name(call, message):
    """No NaN, wrong number or numba typing error comes back from a bad argument."""
    c = curve({"type": "expression", "components": ["cos(t)", "0.5*sin(t)"]})
    with pytest.raises(ValueError, match=message):
        call(c)


def test_jet_at_a_centre_of_curvature_is_a_curve_error():
    """At the centre of a circle every point is closest: the path coordinates do not
    exist there (m = 0), which is said instead of a ZeroDivisionError."""
    c = curve({"type": "circle", "radius": 1.0})
    with pytest.raises(CurveError, match="centre of curvature"):
        c.jet([0.0, 0.0], [1.0, 0.0])


@pytest.mark.parametrize("spec, error, message", [
    ({"type": "waypoints", "points": [[0, 0], [1e300, 0], [1e300, 1e300], [0, 1e300]]},
     SpecError, r"curve.points: coordinates must be at most 1e\+15 m"),
    ({"type": "waypoints", "points": [[0, 0], [1, 0], [1, 1], [0, 0]]},
     SpecError, "expected at least 4 distinct points, got 3 and the closing point"),
    ({"type": "circle", "radius": 1e200}, SpecError,
     r"curve.radius: expected a size in \[1e-09, 1e\+15\] m, got 1e\+200"),
    ({"type": "ellipse", "a": 0.6, "b": 1e-300}, SpecError, "curve.b: expected a size in"),
    ({"type": "expression", "components": ["1e300*cos(t)", "1e300*sin(t)"]}, CurveError,
     "the curve's length is not a finite"),
])
def test_curves_too_large_or_too_few_points_are_refused(spec, error, message):
    with pytest.raises(error, match=message), np.errstate(over="ignore", invalid="ignore"):
        _ = curve(spec).length


def test_a_curve_without_curvature_is_reported_not_regular():
    """Collinear waypoints: the closed spline runs to and fro on a line. Its checks said
    ZeroDivisionError (no curvature anywhere for the chord band); they now report where
    it stops and turns back."""
    c = curve({"type": "waypoints", "points": [[0, 0], [1, 0], [2, 0], [3, 0]]})
    with pytest.raises(CurveError, match="not regular: sigma' = 0 at t = "):
        c.check()


@pytest.mark.parametrize("components, order", [
    (["abs(cos(t))", "sin(t)"], 1),                  # retraces a half circle (reversal)
    (["cos(t)", "sin(t) + abs(cos(t))"], 1),         # two corners
    (["(1 + 0.2*abs(sin(t)))*cos(t)", "sin(t)"], 1),
    (["cos(t)", "sin(t) + 0.1*abs(cos(t))^3"], 3),   # C^2 only
])
def test_a_kink_through_abs_is_refused_when_the_curve_is_built(components, order):
    with pytest.raises(CurveError, match=rf"not smooth at t = (1\.5708|3\.14159): abs\(.*"
                       rf"derivative of order {order} of the curve jumps"):
        curve({"type": "expression", "components": components})


@pytest.mark.parametrize("components", [
    ["cos(t)", "sin(t) + 0.1*abs(cos(t))^5"],   # C^4: smooth enough for the plane
    ["cos(t)", "sin(t) + 0.1*abs(cos(t)^2)"],   # the argument never changes sign
    ["0.6*cos(t)", "0.3*sin(t) + 0.01*sinh(abs(2 + sin(t)))"],
])
def test_abs_that_leaves_the_curve_smooth_is_accepted(components):
    c = curve({"type": "expression", "components": components})
    assert c.check().regular


def test_numpy_values_in_specs_and_scenarios_are_plain_numbers():
    """np.int64, np.float32 and arrays are what they hold: a circle of radius np.int64(1)
    is the unit circle, a scenario with numpy values equals the plain one; numeric strings
    and booleans stay refused as waypoints (as in the scenario schema)."""
    from syncpath.scenario import bundled, load_scenario

    c = curve({"type": "circle", "radius": np.int64(1), "center": np.array([0.5, 0.0])})
    assert c.length == curve({"type": "circle", "radius": 1.0, "center": [0.5, 0]}).length
    assert curve({"type": "circle", "radius": np.float32(2.0)}).radius == 2.0
    d = bundled.read("circle-regular")
    ref = load_scenario(d)
    d["simulation"]["t_final"] = np.int64(round(ref.simulation.t_final))
    d["agents"]["vehicle"]["initial_state"] = np.array(ref.agents["vehicle"].initial_state)
    assert load_scenario(d) == ref
    for bad in ([["0", "0"], ["1", "0"], ["1", "1"], ["0", "1"]],
                [[True, False], [1, 0], [1, 1], [0, 1]]):
        with pytest.raises(SpecError, match="expected a list of points"):
            curve({"type": "waypoints", "points": bad})


@pytest.mark.parametrize("kwargs, error, message", [
    ({"n_samples": "100"}, ValueError, r"n_samples must be an integer in \[16, 65536\]"),
    ({"n_samples": 2.5}, ValueError, "got 2.5"),
    ({"n_samples": 10**6}, ValueError, "got 1000000"),
    ({"rais_on_error": False}, TypeError, "unexpected keyword argument 'rais_on_error'"),
])
@pytest.mark.parametrize("spec", [{"type": "circle", "radius": 1.0},
                                  {"type": "expression", "components": ["cos(t)", "sin(t)"]}])
def test_check_keywords_are_validated_for_every_curve(spec, kwargs, error, message):
    with pytest.raises(error, match=message):
        curve(spec).check(**kwargs)
