"""Tests of the dynamic unicycle (thesis (2.1)) and the differential-drive maps."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit
from scipy.integrate import solve_ivp

from syncpath.plants import OutputJet, Unicycle

RNG = np.random.default_rng(20240611)


def _fd_derivatives(fun, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Fourth-order central differences of fun(t) at t = 0: first and second derivative."""
    f = {k: np.asarray(fun(k * h)) for k in (-2, -1, 0, 1, 2)}
    d1 = (-f[2] + 8 * f[1] - 8 * f[-1] + f[-2]) / (12 * h)
    d2 = (-f[2] + 16 * f[1] - 30 * f[0] + 16 * f[-1] - f[-2]) / (12 * h * h)
    return d1, d2


@pytest.fixture(scope="module")
def uni() -> Unicycle:
    return Unicycle(track=0.437, wheel_speed_limit=0.8)


def test_f_matches_thesis_2_1(uni: Unicycle) -> None:
    xdot = np.empty(4)
    for _ in range(20):
        x = RNG.normal(size=4) * np.array([1.3, 0.7, 2.9, 0.6])
        u = RNG.normal(size=2) * np.array([0.4, 1.7])
        # (2.1): f_u(x) + g1 u1 + g2 u2 with g1 = e4, g2 = e3
        expected = np.array([x[3] * math.cos(x[2]), x[3] * math.sin(x[2]), 0.0, 0.0])
        expected += np.array([0, 0, 0, 1.0]) * u[0] + np.array([0, 0, 1.0, 0]) * u[1]
        np.testing.assert_allclose(uni.f(0.3, x, u), expected, rtol=0, atol=1e-15)
        uni.dynamics_kernel(x, u, uni.params_array, xdot)
        np.testing.assert_allclose(xdot, expected, rtol=0, atol=1e-15)


def test_names_and_params(uni: Unicycle) -> None:
    assert uni.state_names == ("x1", "x2", "x3", "x4")
    assert uni.input_names == ("u1", "u2")
    assert uni.params_array.dtype == np.float64
    np.testing.assert_array_equal(uni.params_array, [0.437, 0.8])
    assert math.isinf(Unicycle().params_array[1])
    with pytest.raises(ValueError, match="track"):
        Unicycle(track=-1.0)


def test_output_jet_closed_form(uni: Unicycle) -> None:
    x = np.array([0.31, -1.27, 2.41, -0.57])
    jet = uni.output_jet(x)
    assert isinstance(jet, OutputJet)
    e = np.array([math.cos(x[2]), math.sin(x[2])])
    ep = np.array([-e[1], e[0]])
    np.testing.assert_allclose(jet.y, x[:2], atol=0)
    np.testing.assert_allclose(jet.ydot, x[3] * e, atol=1e-16)
    np.testing.assert_allclose(jet.a, 0.0, atol=0)
    np.testing.assert_allclose(jet.b, np.column_stack([e, x[3] * ep]), atol=1e-16)


@pytest.mark.parametrize("u", [(0.37, -0.81), (-0.23, 1.9)])
def test_output_jet_vs_finite_differences_of_simulation(uni: Unicycle, u) -> None:
    u = np.asarray(u)
    x0 = np.array([0.3, -1.2, 0.7, 0.45])
    t0, h = 0.8, 1e-2
    times = t0 + h * np.arange(-2, 3)
    sol = solve_ivp(
        uni.f,
        (0.0, times[-1]),
        x0,
        args=(u,),
        method="DOP853",
        rtol=1e-13,
        atol=1e-14,
        t_eval=np.concatenate([[0.0], times]),
    )
    assert sol.success
    Y = sol.y[:2, 1:].T  # output at t0 - 2h .. t0 + 2h
    ydot_fd, yddot_fd = _fd_derivatives(lambda s: Y[round(s / h) + 2], h)
    jet = uni.output_jet(sol.y[:, 3])
    np.testing.assert_allclose(jet.ydot, ydot_fd, rtol=1e-6, atol=1e-6 * np.linalg.norm(ydot_fd))
    yddot = jet.yddot(u)
    np.testing.assert_allclose(yddot, yddot_fd, rtol=1e-6, atol=1e-6 * np.linalg.norm(yddot_fd))


def test_kernel_agrees_with_python(uni: Unicycle) -> None:
    y, yd, a = np.empty(2), np.empty(2), np.empty(2)
    b = np.empty((2, 2))
    yk = np.empty(2)
    for _ in range(25):
        x = RNG.normal(size=4) * np.array([2.0, 3.0, 4.0, 1.5])
        uni.output_jet_kernel(x, uni.params_array, y, yd, a, b)
        jet = uni.output_jet(x)
        for got, want in ((y, jet.y), (yd, jet.ydot), (a, jet.a), (b, jet.b)):
            np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)
        uni.output_kernel(x, uni.params_array, yk)
        np.testing.assert_array_equal(yk, x[:2])


def test_kernel_callable_from_other_njit_code(uni: Unicycle) -> None:
    kernel = uni.output_jet_kernel

    @njit
    def speed_squared(x, params):
        y, yd, a = np.empty(2), np.empty(2), np.empty(2)
        b = np.empty((2, 2))
        kernel(x, params, y, yd, a, b)
        return yd[0] ** 2 + yd[1] ** 2

    @njit
    def passed_as_argument(k, x, params):
        y, yd, a = np.empty(2), np.empty(2), np.empty(2)
        b = np.empty((2, 2))
        k(x, params, y, yd, a, b)
        return b[1, 1]

    x = np.array([0.1, 0.2, 0.3, -0.75])
    assert speed_squared(x, uni.params_array) == pytest.approx(0.75**2, rel=1e-15)
    assert passed_as_argument(kernel, x, uni.params_array) == pytest.approx(
        -0.75 * math.cos(0.3), rel=1e-15
    )


def test_wheel_maps_are_mutually_inverse(uni: Unicycle) -> None:
    v = RNG.normal(size=50) * 0.7
    w = RNG.normal(size=50) * 2.3
    vl, vr = uni.wheel_speeds(v, w)
    v2, w2 = uni.body_velocity(vl, vr)
    np.testing.assert_allclose(v2, v, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(w2, w, rtol=1e-14, atol=1e-14)
    vl2, vr2 = uni.wheel_speeds(*uni.body_velocity(vl, vr))
    np.testing.assert_allclose(vl2, vl, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(vr2, vr, rtol=1e-14, atol=1e-15)
    assert isinstance(uni.wheel_speeds(0.2, 0.1)[0], float)


def test_left_wheel_faster_turns_clockwise(uni: Unicycle) -> None:
    v, omega = uni.body_velocity(0.61, 0.43)
    assert omega < 0.0
    assert omega == pytest.approx((0.43 - 0.61) / 0.437, rel=1e-15)
    assert v == pytest.approx(0.52, rel=1e-15)
    # The thesis's second row, (v_l - v_r) / track, would give the opposite sign.
    assert (0.61 - 0.43) / 0.437 > 0.0


def test_wheel_speeds_from_rigid_body_kinematics(uni: Unicycle) -> None:
    """Wheel contact velocities of a rigid body moving with (v, omega), computed directly."""
    heading, v, omega = 0.83, 0.37, -1.41
    e = np.array([math.cos(heading), math.sin(heading), 0.0])
    left = 0.5 * uni.track * np.array([-e[1], e[0], 0.0])  # left wheel is at +e_perp
    right = -left
    w = np.array([0.0, 0.0, omega])
    v_left = (v * e + np.cross(w, left)) @ e
    v_right = (v * e + np.cross(w, right)) @ e
    vl, vr = uni.wheel_speeds(v, omega)
    assert vl == pytest.approx(v_left, rel=1e-14)
    assert vr == pytest.approx(v_right, rel=1e-14)


def test_check_wheel_speeds_reports_first_violation(uni: Unicycle) -> None:
    t = np.linspace(0.0, 5.0, 501)
    x4 = 0.3 + 0.1 * t  # m/s
    u2 = np.full_like(t, 0.9)  # rad/s: right wheel = x4 + 0.9 * 0.437 / 2
    res = uni.check_wheel_speeds(t, x4, u2)
    assert not res.ok
    v_r = x4 + 0.45 * 0.437
    k = int(np.argmax(v_r > 0.8))
    assert res.first_violation_time == pytest.approx(t[k], abs=1e-15)
    assert res.wheel == "right"
    assert res.peak == pytest.approx(v_r[-1], rel=1e-14)
    ok = uni.check_wheel_speeds(t, 0.1 * np.ones_like(t), 0.2 * np.ones_like(t))
    assert ok.ok and ok.first_violation_time is None
    with pytest.raises(ValueError, match="wheel_speed_limit"):
        Unicycle().check_wheel_speeds(t, x4, u2)
    res2 = Unicycle(0.437).check_wheel_speeds(t, x4, -u2, limit=0.8)
    assert res2.wheel == "left" and res2.first_violation_time == pytest.approx(t[k])


def test_wheel_speed_peak_is_the_largest_wheel_speed_of_the_series():
    p = Unicycle(track=0.3)
    rng = np.random.default_rng(3)
    v = rng.normal(size=5000)
    w = rng.normal(size=5000) * 4.0
    vl, vr = p.wheel_speeds(v, w)
    assert p.wheel_speed_peak(v, w) == max(np.max(np.abs(vl)), np.max(np.abs(vr)))
    w[1234] = np.nan
    assert np.isnan(p.wheel_speed_peak(v, w))
    with pytest.raises(ValueError, match="equal length"):
        p.wheel_speed_peak(v, w[:10])
