"""Tests of the 4-DOF manipulator model (thesis section 3.3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit
from scipy.integrate import cumulative_trapezoid, solve_ivp

from syncpath.plants import (
    ARM4_PARAM_NAMES,
    ActuatorMapError,
    Arm4,
    ReachabilityError,
    check_reachable,
)

RNG = np.random.default_rng(31415)


@pytest.fixture(scope="module")
def arm() -> Arm4:
    return Arm4()


@pytest.fixture(scope="module")
def odd_arm() -> Arm4:
    """Non-symmetric, non-unit parameters (shares the compiled kernels)."""
    return Arm4(
        d1=0.083,
        l2=0.31,
        l3=0.27,
        l4=0.19,
        m2=0.61,
        m3=0.43,
        m4=0.27,
        m_tool=0.13,
        I1=0.017,
        g=9.79,
    )


def random_state(n_scale: float = 1.0) -> np.ndarray:
    q = RNG.uniform(-np.pi, np.pi, size=4)
    dq = RNG.normal(size=4) * 1.3 * n_scale
    return np.concatenate([q, dq])


def test_params_layout(arm: Arm4, odd_arm: Arm4) -> None:
    assert arm.param_names == ARM4_PARAM_NAMES
    np.testing.assert_array_equal(
        arm.params_array, [0.070, 0.335, 0.335, 0.335, 0.5, 0.5, 0.3, 0.1, 0.01, 9.81]
    )
    assert arm.state_names == ("q1", "q2", "q3", "q4", "dq1", "dq2", "dq3", "dq4")
    assert arm.input_names == ("tau1", "tau2", "tau3", "tau4")
    assert (arm.n_dof, arm.n_inputs, arm.n_outputs) == (4, 4, 3)
    assert odd_arm.lengths == (0.31, 0.27, 0.19)
    assert odd_arm.output_jet_kernel is arm.output_jet_kernel


@pytest.mark.parametrize("which", ["arm", "odd_arm"])
def test_mass_matrix_spd_and_skew_symmetry(which: str, request) -> None:
    model: Arm4 = request.getfixturevalue(which)
    for _ in range(50):
        x = random_state()
        q, dq = x[:4], x[4:]
        M = model.mass_matrix(q)
        np.testing.assert_allclose(M, M.T, atol=1e-15)
        assert np.linalg.eigvalsh(M).min() > 0.0
        Md = model.mass_matrix_dot(q, dq)
        S = Md - 2.0 * model.coriolis_matrix(q, dq)
        np.testing.assert_allclose(S + S.T, 0.0, atol=1e-10)
        # independent dM/dt: central difference along dq. Step 1e-5: truncation
        # ~1e-10 |d3M|, rounding ~1e-16 |M| / 1e-5 ~ 1e-12, so 1e-8 is a safe bound.
        h = 1e-5
        Md_fd = (model.mass_matrix(q + h * dq) - model.mass_matrix(q - h * dq)) / (2 * h)
        np.testing.assert_allclose(Md, Md_fd, atol=1e-8)


def _link_points(model: Arm4, q: np.ndarray, s: np.ndarray) -> list[np.ndarray]:
    """Points at fractions s along links 2, 3, 4 (closed-form FK, works with complex q)."""
    l2, l3, l4 = model.lengths
    t2 = q[1]
    t3 = t2 + q[2]
    t4 = t3 + q[3]
    out = []
    for k in range(3):
        lengths = [
            l2 * (s if k == 0 else 1.0),
            l3 * (s if k == 1 else (k > 1)),
            l4 * (s if k == 2 else 0.0),
        ]
        rho = lengths[0] * np.cos(t2) + lengths[1] * np.cos(t3) + lengths[2] * np.cos(t4)
        z = model.d1 + lengths[0] * np.sin(t2) + lengths[1] * np.sin(t3) + lengths[2] * np.sin(t4)
        out.append(np.stack([np.cos(q[0]) * rho, np.sin(q[0]) * rho, z]))
    return out


def test_inertia_model_against_mass_integration(odd_arm: Arm4) -> None:
    """T and V from integrating over the rods (Gauss-Legendre) with complex-step velocities."""
    p = odd_arm.params
    nodes, weights = np.polynomial.legendre.leggauss(4)
    s = 0.5 * (nodes + 1.0)
    w = 0.5 * weights
    masses = (p["m2"], p["m3"], p["m4"])
    for _ in range(10):
        x = random_state()
        q, dq = x[:4], x[4:]
        eps = 1e-30
        moving = _link_points(odd_arm, q + 1j * eps * dq, s)
        T = 0.5 * p["I1"] * dq[0] ** 2
        V = 0.0
        for mass, pts in zip(masses, moving, strict=True):
            vel = pts.imag / eps  # (3, n) exact velocities of the rod points
            T += 0.5 * mass * np.sum(w * np.sum(vel**2, axis=0))
            V += mass * p["g"] * np.sum(w * pts.real[2])
        end = odd_arm.forward_kinematics(q + 1j * eps * dq)
        T += 0.5 * p["m_tool"] * np.sum((end.imag / eps) ** 2)
        V += p["m_tool"] * p["g"] * end.real[2]
        assert odd_arm.kinetic_energy(x) == pytest.approx(T, rel=1e-12)
        assert odd_arm.potential_energy(x) == pytest.approx(V, rel=1e-12, abs=1e-14)


def test_forward_kinematics_matches_thesis_3_11(arm: Arm4) -> None:
    l2 = l3 = l4 = 0.335
    d1 = 0.070
    for _ in range(20):
        q = RNG.uniform(-np.pi, np.pi, size=4)
        c1, s1 = math.cos(q[0]), math.sin(q[0])
        c2, s2 = math.cos(q[1]), math.sin(q[1])
        c23, s23 = math.cos(q[1] + q[2]), math.sin(q[1] + q[2])
        c234, s234 = math.cos(q[1:].sum()), math.sin(q[1:].sum())
        rho = l2 * c2 + l3 * c23 + l4 * c234
        y = np.array([c1 * rho, s1 * rho, d1 + l2 * s2 + l3 * s23 + l4 * s234])
        np.testing.assert_allclose(arm.forward_kinematics(q), y, atol=1e-15)
        np.testing.assert_allclose(arm.task_output(q), y, atol=2e-16)
        yk = np.empty(3)
        arm.output_kernel(np.concatenate([q, np.zeros(4)]), arm.params_array, yk)
        np.testing.assert_allclose(yk, y, atol=2e-16)
    Q = RNG.uniform(-np.pi, np.pi, size=(5, 7, 4))
    assert arm.forward_kinematics(Q).shape == (5, 7, 3)


def test_jacobian_and_jdot_vs_finite_differences(odd_arm: Arm4) -> None:
    for _ in range(20):
        x = random_state()
        q, dq = x[:4], x[4:]
        J = odd_arm.jacobian(q)
        # complex step: exact to rounding
        J_cs = np.column_stack(
            [odd_arm.forward_kinematics(q + 1e-30j * np.eye(4)[k]).imag / 1e-30 for k in range(4)]
        )
        np.testing.assert_allclose(J, J_cs, rtol=1e-13, atol=1e-14)
        # Jdot = d/dt J(q + t dq), central difference, step 1e-6 (error ~1e-12 |d3J| + 1e-10)
        h = 1e-6
        Jd_fd = (odd_arm.jacobian(q + h * dq) - odd_arm.jacobian(q - h * dq)) / (2 * h)
        np.testing.assert_allclose(odd_arm.jacobian_dot(q, dq), Jd_fd, atol=1e-8)


def _fd(Y: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    d1 = (-Y[4] + 8 * Y[3] - 8 * Y[1] + Y[0]) / (12 * h)
    d2 = (-Y[4] + 16 * Y[3] - 30 * Y[2] + 16 * Y[1] - Y[0]) / (12 * h * h)
    return d1, d2


@pytest.mark.parametrize("which", ["arm", "odd_arm"])
def test_output_jet_vs_finite_differences_of_simulation(which: str, request) -> None:
    model: Arm4 = request.getfixturevalue(which)
    x0 = np.array([0.3, 0.5, -1.0, 0.4, 0.5, -0.3, 0.8, 1.2])
    tau = model.gravity_vector(x0[:4]) + np.array([0.05, -0.3, 0.2, 0.04])
    t0, h = 0.2, 1e-3
    times = t0 + h * np.arange(-2, 3)
    sol = solve_ivp(
        model.f,
        (0.0, times[-1]),
        x0,
        args=(tau,),
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
        t_eval=np.concatenate([[0.0], times]),
    )
    assert sol.success
    Y = model.forward_kinematics(sol.y[:4, 1:].T)
    ydot_fd, yddot_fd = _fd(Y, h)  # truncation ~h^4, rounding ~1e-12 / h^2
    jet = model.output_jet(sol.y[:, 3])
    np.testing.assert_allclose(jet.ydot, ydot_fd, atol=1e-6 * np.linalg.norm(ydot_fd))
    np.testing.assert_allclose(jet.yddot(tau), yddot_fd, atol=1e-6 * np.linalg.norm(yddot_fd))


def test_energy_conservation_without_input(odd_arm: Arm4) -> None:
    x0 = np.array([0.3, 0.5, -1.0, 0.4, 0.5, -0.3, 0.8, 1.2])
    zero = np.zeros(4)
    sol = solve_ivp(
        odd_arm.f,
        (0.0, 2.0),
        x0,
        args=(zero,),
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        t_eval=np.linspace(0.0, 2.0, 41),
    )
    assert sol.success
    E = np.array([odd_arm.energy(x) for x in sol.y.T])
    assert np.ptp(sol.y[1]) > 1.0  # the arm does fall and swing
    assert np.max(np.abs(E - E[0])) < 1e-8


def _scaled_close(got, want, tol=1e-13):
    scale = max(1.0, float(np.max(np.abs(want))))
    np.testing.assert_allclose(got, want, rtol=0, atol=tol * scale)


def test_kernels_agree_with_python(odd_arm: Arm4) -> None:
    m = odd_arm
    p = m.params_array
    y, yd, a = np.empty(3), np.empty(3), np.empty(3)
    b = np.empty((3, 4))
    aq, bq = np.empty(4), np.empty((4, 4))
    xdot = np.empty(8)
    for _ in range(25):
        x = random_state()
        u = RNG.normal(size=4)
        m.output_jet_kernel(x, p, y, yd, a, b)
        jet = m.output_jet(x)
        for got, want in ((y, jet.y), (yd, jet.ydot), (a, jet.a), (b, jet.b)):
            _scaled_close(got, want)
        m.config_jet_kernel(x, p, aq, bq)
        cj = m.configuration_jet(x)
        _scaled_close(aq, cj.aq)
        _scaled_close(bq, cj.bq)
        m.dynamics_kernel(x, u, p, xdot)
        t = m._terms(x[:4], x[4:])
        qdd = np.linalg.solve(t["M"], t["B"] @ u - t["C"] @ x[4:] - t["G"])
        _scaled_close(xdot, np.concatenate([x[4:], qdd]))


def test_kernels_compose_in_njit(arm: Arm4) -> None:
    """The normal form's use: task outputs plus q4 as a fourth output, inside njit code."""
    jet_k, cfg_k = arm.output_jet_kernel, arm.config_jet_kernel

    @njit
    def decoupling(x, params):
        y, yd, a = np.empty(3), np.empty(3), np.empty(3)
        b = np.empty((3, 4))
        aq, bq = np.empty(4), np.empty((4, 4))
        jet_k(x, params, y, yd, a, b)
        cfg_k(x, params, aq, bq)
        D = np.empty((4, 4))
        D[:3, :] = b
        D[3, :] = bq[3, :]
        return D

    x = np.array([0.2, 0.6, -1.1, 0.3, 0.1, 0.2, -0.3, 0.4])
    D = decoupling(x, arm.params_array)
    Minv = np.linalg.inv(arm.mass_matrix(x[:4]))
    expected = np.vstack([arm.jacobian(x[:4]) @ Minv, Minv[3]])
    _scaled_close(D, expected)
    # det D = det(J[:, :3]) / det(M)
    assert np.linalg.det(D) == pytest.approx(
        arm.task_jacobian_det(x[:4]) / np.linalg.det(arm.mass_matrix(x[:4])), rel=1e-10
    )


def test_jacobian_determinant_closed_form(odd_arm: Arm4) -> None:
    for _ in range(20):
        q = RNG.uniform(-np.pi, np.pi, size=4)
        det = np.linalg.det(odd_arm.jacobian(q)[:, :3])
        assert odd_arm.task_jacobian_det(q) == pytest.approx(det, rel=1e-11, abs=1e-15)


# -- actuator map T0 ---------------------------------------------------------------------


def test_actuator_map_values(arm: Arm4) -> None:
    q = np.array([0.4, 0.21, -0.37, 0.52])
    beta = np.radians([65.38, 152.45, 45.0])
    ell, h = 0.335, 0.054
    d = np.sqrt(ell**2 + h**2 - 2 * ell * h * np.cos(beta - q[1:]))
    np.testing.assert_allclose(arm.actuator_map(q), np.concatenate([[0.4], d]), rtol=1e-15)
    dd = arm.actuator_map_jacobian(q)
    assert np.count_nonzero(dd - np.diag(np.diag(dd))) == 0
    np.testing.assert_allclose(np.diag(dd)[1:], -ell * h * np.sin(beta - q[1:]) / d, rtol=1e-14)


def test_actuator_jacobian_vs_finite_differences(arm: Arm4) -> None:
    for _ in range(20):
        q = RNG.uniform(-2.5, 2.5, size=4)
        try:
            dT = arm.actuator_map_jacobian(q)
        except ActuatorMapError:
            continue
        h = 1e-6
        fd = np.column_stack(
            [
                (arm.actuator_map(q + h * e) - arm.actuator_map(q - h * e)) / (2 * h)
                for e in np.eye(4)
            ]
        )
        np.testing.assert_allclose(dT, fd, atol=1e-9)


@pytest.mark.parametrize("joint", [2, 3, 4])
def test_actuator_singularity_raises_naming_joint(arm: Arm4, joint: int) -> None:
    beta = np.radians([65.38, 152.45, 45.0])
    q = np.array([0.1, 0.2, -0.3, 0.4])
    q[joint - 1] = beta[joint - 2]
    with pytest.raises(ActuatorMapError, match=f"joint {joint}.*fully retracted"):
        arm.actuator_map_jacobian(q)
    q[joint - 1] = beta[joint - 2] + 3e-7
    with pytest.raises(ValueError, match=f"joint {joint}"):
        arm.check_actuator_map(q)
    q[joint - 1] = beta[joint - 2] - math.pi  # the case the thesis does not mention
    with pytest.raises(ActuatorMapError, match=f"joint {joint}.*fully extended"):
        arm.actuator_map_jacobian(q)
    q[joint - 1] = beta[joint - 2] - 0.3
    arm.check_actuator_map(q)  # regular: no error


def test_actuator_map_inverse(arm: Arm4) -> None:
    beta = np.radians([65.38, 152.45, 45.0])
    q = np.array([0.3, 0.2, -0.4, 0.1])
    branch = np.sign(np.sin(beta - q[1:])).astype(int)
    np.testing.assert_allclose(arm.actuator_map_inverse(arm.actuator_map(q), branch), q, atol=1e-12)
    with pytest.raises(ActuatorMapError, match="d3"):
        arm.actuator_map_inverse([0.0, 0.3, 0.9, 0.3])


# -- inverse kinematics and workspace ------------------------------------------------------


@pytest.mark.parametrize("which", ["arm", "odd_arm"])
@pytest.mark.parametrize("elbow", ["up", "down"])
def test_inverse_kinematics_round_trip(which: str, elbow: str, request) -> None:
    model: Arm4 = request.getfixturevalue(which)
    for q4 in (0.0, 0.7, -1.3):
        q = RNG.uniform(-np.pi, np.pi, size=(40, 4))
        q[:, 3] = q4
        y = model.forward_kinematics(q)
        q_ik = model.inverse_kinematics(y, q4=q4, elbow=elbow)
        np.testing.assert_allclose(model.forward_kinematics(q_ik), y, rtol=0, atol=1e-12)
        np.testing.assert_allclose(q_ik[:, 3], q4, atol=0)
        one = model.inverse_kinematics(y[0], q4=q4, elbow=elbow)
        assert one.shape == (4,)
        # elbow up: the determinant's sign (= -sign(sin(q3 + phi))) is positive
        dets = model.task_jacobian_det(q_ik)
        assert np.all(dets >= -1e-12) if elbow == "up" else np.all(dets <= 1e-12)


def test_inverse_kinematics_unreachable(arm: Arm4) -> None:
    with pytest.raises(ReachabilityError, match=r"distance 1\.2.*\[0\.335, 1\.005\]"):
        arm.inverse_kinematics([1.2, 0.0, 0.07])
    with pytest.raises(ReachabilityError, match=r"distance 0\.1"):
        arm.inverse_kinematics([0.1, 0.0, 0.07])
    with pytest.raises(ValueError, match="elbow"):
        arm.inverse_kinematics([0.5, 0.0, 0.07], elbow="sideways")
    # on the base axis q1 is undefined; the requested value is used
    q = arm.inverse_kinematics([0.0, 0.0, 0.6], q1_on_axis=0.25)
    assert q[0] == 0.25
    np.testing.assert_allclose(arm.forward_kinematics(q), [0.0, 0.0, 0.6], atol=1e-12)


def test_reachable_shell(arm: Arm4, odd_arm: Arm4) -> None:
    r_min, r_max = arm.reachable_shell(0.0)
    assert r_min == pytest.approx(0.335, abs=1e-15)
    assert r_max == pytest.approx(1.005, abs=1e-15)
    l34, phi = arm.wrist_link(0.0)
    assert (l34, phi) == (pytest.approx(0.67), 0.0)
    r_min, r_max = arm.reachable_shell(math.pi / 2)
    assert r_min == pytest.approx(0.335 * (math.sqrt(2) - 1), rel=1e-14)
    assert r_max == pytest.approx(0.335 * (math.sqrt(2) + 1), rel=1e-14)
    # odd arm: l34 = sqrt(l3^2 + l4^2 + 2 l3 l4 cos q4)
    l34 = math.sqrt(0.27**2 + 0.19**2 + 2 * 0.27 * 0.19 * math.cos(0.9))
    assert odd_arm.reachable_shell(0.9) == (
        pytest.approx(abs(0.31 - l34)),
        pytest.approx(0.31 + l34),
    )


def _sample(curve, n: int = 4001) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.linspace(0.0, 2 * np.pi, n)
    pts, vel = curve(t)
    s = cumulative_trapezoid(np.linalg.norm(vel, axis=1), t, initial=0.0)
    return t, pts, s


def curve_621(t):
    """Thesis 6.2.1 arm curve and its derivative."""
    pts = np.column_stack([0.6 * np.cos(t), 0.3 * np.sin(t), 0.3 * np.cos(t) + 0.07])
    vel = np.column_stack([-0.6 * np.sin(t), 0.3 * np.cos(t), -0.3 * np.sin(t)])
    return pts, vel


def curve_622(t):
    """Thesis 6.2.2 nonlinear-constraint arm curve and its derivative."""
    pts = np.column_stack([0.4 * np.cos(t), 0.4 * np.sin(t), 0.2 * np.cos(t) + 0.07])
    vel = np.column_stack([-0.4 * np.sin(t), 0.4 * np.cos(t), -0.2 * np.sin(t)])
    return pts, vel


def test_curve_621_unreachable_with_locked_wrist(arm: Arm4) -> None:
    t, pts, s = _sample(curve_621)
    # distance from the shoulder is sqrt(0.09 + 0.36 cos^2 t) < 0.335 for |cos t| < c*
    c_star = math.sqrt((0.335**2 - 0.09) / 0.36)
    bad = arm.check_reachable(pts, s, 0.0, margin=0.0, det_tol=1e-12)
    assert len(bad) == 2
    t_cross = [
        math.acos(c_star),
        math.pi - math.acos(c_star),
        math.pi + math.acos(c_star),
        2 * math.pi - math.acos(c_star),
    ]
    s_cross = np.interp(t_cross, t, s)
    ds = np.max(np.diff(s))
    for iv, (a, b) in zip(bad, s_cross.reshape(2, 2), strict=True):
        assert iv.start == pytest.approx(a, abs=ds)
        assert iv.end == pytest.approx(b, abs=ds)
        assert "outside the reachable shell" in iv.reason
    # with the default margin the same two regions are flagged (slightly wider)
    bad_default = check_reachable(pts, s, 0.0, arm=arm)
    assert len(bad_default) == 2
    assert bad_default[0].start < bad[0].start and bad_default[0].end > bad[0].end
    with pytest.raises(ReachabilityError, match=r"curve unreachable for arc length in \[0\.59"):
        arm.require_reachable(pts, s, 0.0)


def test_curve_621_reachable_with_some_wrist_setpoint(arm: Arm4) -> None:
    _, pts, s = _sample(curve_621)
    candidates = np.radians(np.arange(-180.0, 181.0, 5.0))
    ok = arm.feasible_wrist_setpoints(pts, s, candidates)
    assert ok.size > 0 and np.all(ok != 0.0)
    # l34 = 0.67 cos(q4 / 2) must lie in about [0.335 + margin, 0.635 - margin]
    assert np.all((np.abs(ok) > 0.64) & (np.abs(ok) < 2.1))
    q4_ref = 1.2
    assert arm.check_reachable(pts, s, q4_ref) == []
    q = arm.inverse_kinematics(pts, q4=q4_ref)
    np.testing.assert_allclose(arm.forward_kinematics(q), pts, atol=1e-12)
    assert np.min(np.abs(arm.task_jacobian_det(q))) > 1e-3


def test_feasible_wrist_intervals_of_curve_621_exact_and_against_a_dense_grid(arm: Arm4) -> None:
    _, pts, s = _sample(curve_621)  # 4001 samples: t = pi/2 and t = 0 are among them
    margin = 0.01
    got = arm.feasible_wrist_intervals(pts, margin=margin)
    # Closed form: the curve's distance from the shoulder spans [0.3, sqrt(0.45)] m, so the
    # shell |l2 - l34| + margin <= 0.3, l2 + l34 - margin >= sqrt(0.45) holds for l34 in
    # [sqrt(0.45) + margin - l2, l2 + 0.3 - margin], l34^2 = l3^2 + l4^2 + 2 l3 l4 cos q4
    # (the determinant condition does not bind on this curve).
    l2, l3, l4 = arm.lengths
    lo = math.acos(((l2 + 0.3 - margin) ** 2 - l3**2 - l4**2) / (2 * l3 * l4))
    hi = math.acos(((math.sqrt(0.45) + margin - l2) ** 2 - l3**2 - l4**2) / (2 * l3 * l4))
    assert len(got) == 2
    # Brent's method to xtol 1e-12 on a function with slope ~0.3 m/rad: 1e-10 rad is loose
    for (a, b), (ea, eb) in zip(got, [(-hi, -lo), (lo, hi)], strict=True):
        assert a == pytest.approx(ea, abs=1e-10) and b == pytest.approx(eb, abs=1e-10)
    assert lo == pytest.approx(0.737183, abs=1e-6) and hi == pytest.approx(2.056893, abs=1e-6)
    # the check itself flips at the ends (1e-9 rad: far beyond xtol, far below any grid)
    for a, b in got:
        assert arm.check_reachable(pts, s, a + 1e-9, margin=margin) == []
        assert arm.check_reachable(pts, s, b - 1e-9, margin=margin) == []
        assert arm.check_reachable(pts, s, a - 1e-9, margin=margin) != []
        assert arm.check_reachable(pts, s, b + 1e-9, margin=margin) != []
    # and a dense grid of set points agrees with the intervals everywhere
    grid = np.linspace(-np.pi, np.pi, 1801)
    inside = np.array([any(a <= q <= b for a, b in got) for q in grid])
    passes = np.array([arm.check_reachable(pts, s, float(q), margin=margin) == [] for q in grid])
    np.testing.assert_array_equal(passes, inside)
    np.testing.assert_array_equal(arm.feasible_wrist_setpoints(pts, s, grid), grid[inside])


def test_feasible_wrist_intervals_edge_cases(arm: Arm4) -> None:
    _, pts, _ = _sample(curve_622)
    (iv,) = arm.feasible_wrist_intervals(pts)
    assert iv[0] < 0.0 < iv[1]  # reachable with the wrist locked (and symmetric in q4)
    assert iv[0] == pytest.approx(-iv[1], abs=1e-10)
    axis = np.array([[0.3, 0.0, 0.5], [0.0, 0.0, 0.5]])  # through the base axis
    assert arm.feasible_wrist_intervals(axis) == []
    far = np.array([[1.2, 0.0, 0.07]])  # beyond l2 + l3 + l4
    assert arm.feasible_wrist_intervals(far) == []
    with pytest.raises(ValueError, match="shape"):
        arm.feasible_wrist_intervals(np.zeros((3, 2)))


def test_joint_positions(odd_arm: Arm4) -> None:
    q = RNG.uniform(-np.pi, np.pi, size=(7, 4))
    P = odd_arm.joint_positions(q)
    assert P.shape == (7, 5, 3)
    np.testing.assert_array_equal(P[:, 0], 0.0)
    np.testing.assert_allclose(P[:, 1], np.tile([0.0, 0.0, odd_arm.d1], (7, 1)), atol=0)
    np.testing.assert_allclose(P[:, 4], odd_arm.forward_kinematics(q), atol=1e-15)
    links = np.linalg.norm(np.diff(P[:, 1:], axis=1), axis=2)
    np.testing.assert_allclose(links, np.tile(odd_arm.lengths, (7, 1)), rtol=1e-14)
    # links 2-4 lie in the vertical plane of azimuth q1
    horiz = P[:, 2:, :2] - P[:, 1:2, :2]
    normal = np.column_stack([-np.sin(q[:, 0]), np.cos(q[:, 0])])
    np.testing.assert_allclose(np.einsum("nkc,nc->nk", horiz, normal), 0.0, atol=1e-15)
    assert odd_arm.joint_positions(q[0]).shape == (5, 3)


def test_curve_622_nonlinear_reachable_with_locked_wrist(arm: Arm4) -> None:
    _, pts, s = _sample(curve_622)
    assert arm.check_reachable(pts, s, 0.0) == []
    arm.require_reachable(pts, s, 0.0)
    q = arm.inverse_kinematics(pts, q4=0.0)
    np.testing.assert_allclose(arm.forward_kinematics(q), pts, atol=1e-12)


def test_base_axis_and_boundary_are_flagged(arm: Arm4) -> None:
    # a vertical segment through the base axis, then a point at full stretch
    pts = np.array([[0.3, 0.0, 0.5], [0.0, 0.0, 0.5], [0.3, 0.0, 0.5], [1.004, 0.0, 0.07]])
    s = np.array([0.0, 0.3, 0.6, 1.3])
    bad = arm.check_reachable(pts, s, 0.0)
    assert [(iv.start, iv.end) for iv in bad] == [(0.3, 0.3), (1.3, 1.3)]
    assert "base axis" in bad[0].reason
    assert "shell boundary" in bad[1].reason
