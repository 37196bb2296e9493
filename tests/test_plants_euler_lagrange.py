"""Tests of the generic Euler-Lagrange layer on a planar two-link arm."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from numba import njit
from sympy.physics.mechanics import dynamicsymbols

from syncpath.plants import EulerLagrangeSystem, derive_lagrangian_terms, resolve_params

RNG = np.random.default_rng(7)

# Non-unit, non-symmetric parameters (SI): masses, lengths, centre-of-mass distances,
# centroidal inertias and gravity.
VALUES = {
    "m1": 1.3,
    "m2": 0.7,
    "l1": 0.9,
    "l2": 0.55,
    "lc1": 0.41,
    "lc2": 0.23,
    "I1": 0.11,
    "I2": 0.047,
    "g": 9.81,
}
P = sp.symbols("m1 m2 l1 l2 lc1 lc2 I1 I2 g", real=True)
m1, m2, l1, l2, lc1, lc2, I1, I2, g = P
PARAMS = dict(zip(P, VALUES.values(), strict=True))


def two_link_lagrangian(q, dq):
    """Planar two-link arm in a vertical plane (gravity along -y), links with centroidal inertia."""

    def rate(expr):
        return sum(sp.diff(expr, qi) * vi for qi, vi in zip(q, dq, strict=True))

    x1, y1 = lc1 * sp.cos(q[0]), lc1 * sp.sin(q[0])
    x2 = l1 * sp.cos(q[0]) + lc2 * sp.cos(q[0] + q[1])
    y2 = l1 * sp.sin(q[0]) + lc2 * sp.sin(q[0] + q[1])
    T = (
        m1 * (rate(x1) ** 2 + rate(y1) ** 2) / 2
        + m2 * (rate(x2) ** 2 + rate(y2) ** 2) / 2
        + I1 * dq[0] ** 2 / 2
        + I2 * (dq[0] + dq[1]) ** 2 / 2
    )
    V = m1 * g * y1 + m2 * g * y2
    out = [
        l1 * sp.cos(q[0]) + l2 * sp.cos(q[0] + q[1]),
        l1 * sp.sin(q[0]) + l2 * sp.sin(q[0] + q[1]),
    ]
    return T - V, out


Q = list(sp.symbols("q1 q2", real=True))
DQ = list(sp.symbols("dq1 dq2", real=True))
LAGRANGIAN, OUTPUT = two_link_lagrangian(Q, DQ)
# A configuration-dependent, non-identity input matrix (2 inputs).
B_SYM = sp.Matrix([[1.2, 0.3 * sp.sin(Q[1])], [0.0, 0.8 + 0.1 * sp.cos(Q[0])]])


@pytest.fixture(scope="module")
def arm2() -> EulerLagrangeSystem:
    return EulerLagrangeSystem.from_lagrangian(Q, DQ, LAGRANGIAN, OUTPUT, B=B_SYM, params=PARAMS)


@pytest.fixture(scope="module")
def arm2_identity() -> EulerLagrangeSystem:
    return EulerLagrangeSystem.from_lagrangian(Q, DQ, LAGRANGIAN, OUTPUT, params=PARAMS)


def textbook(q, dq, p=VALUES):
    """Closed-form M, C, G of the two-link arm (e.g. Spong, Hutchinson & Vidyasagar, 7.4)."""
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    M = np.array(
        [
            [
                p["m1"] * p["lc1"] ** 2
                + p["m2"] * (p["l1"] ** 2 + p["lc2"] ** 2 + 2 * p["l1"] * p["lc2"] * c2)
                + p["I1"]
                + p["I2"],
                p["m2"] * (p["lc2"] ** 2 + p["l1"] * p["lc2"] * c2) + p["I2"],
            ],
            [
                p["m2"] * (p["lc2"] ** 2 + p["l1"] * p["lc2"] * c2) + p["I2"],
                p["m2"] * p["lc2"] ** 2 + p["I2"],
            ],
        ]
    )
    hh = -p["m2"] * p["l1"] * p["lc2"] * s2
    C = np.array([[hh * dq[1], hh * (dq[0] + dq[1])], [-hh * dq[0], 0.0]])
    c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
    G = np.array(
        [
            (p["m1"] * p["lc1"] + p["m2"] * p["l1"]) * p["g"] * c1
            + p["m2"] * p["lc2"] * p["g"] * c12,
            p["m2"] * p["lc2"] * p["g"] * c12,
        ]
    )
    return M, C, G


def random_state(scale=(1.7, 2.3, 1.1, 0.9)):
    return RNG.uniform(-1.0, 1.0, size=4) * np.asarray(scale)


def test_matches_textbook_closed_forms(arm2: EulerLagrangeSystem) -> None:
    for _ in range(20):
        x = random_state()
        q, dq = x[:2], x[2:]
        M, C, G = textbook(q, dq)
        np.testing.assert_allclose(arm2.mass_matrix(q), M, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(arm2.coriolis_matrix(q, dq), C, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(arm2.gravity_vector(q), G, rtol=1e-13, atol=1e-13)
        Bn = np.array([[1.2, 0.3 * math.sin(q[1])], [0.0, 0.8 + 0.1 * math.cos(q[0])]])
        np.testing.assert_allclose(arm2.input_matrix(q), Bn, atol=1e-15)


def test_symbolic_terms_available(arm2: EulerLagrangeSystem) -> None:
    terms = arm2.symbolic
    assert terms.M.shape == (2, 2) and terms.C.shape == (2, 2) and terms.J.shape == (2, 2)
    # M from the Hessian does not depend on the velocities
    assert not terms.M.free_symbols & set(DQ)
    assert arm2.param_names == tuple(VALUES)
    np.testing.assert_array_equal(arm2.params_array, list(VALUES.values()))
    assert arm2.state_names == ("q1", "q2", "dq1", "dq2")
    assert arm2.input_names == ("tau1", "tau2")


def test_f_satisfies_euler_lagrange_equations(arm2: EulerLagrangeSystem) -> None:
    """d/dt dL/d(dq) - dL/dq = B tau, formed independently with time-dependent symbols."""
    t = sp.Symbol("t")
    qt = dynamicsymbols("qa qb")
    dqt = [sp.diff(qi, t) for qi in qt]
    ddqt = [sp.diff(qi, t, 2) for qi in qt]
    L_t, _ = two_link_lagrangian(qt, dqt)
    L_t = L_t.subs(PARAMS)
    el = [sp.diff(sp.diff(L_t, dqt[k]), t) - sp.diff(L_t, qt[k]) for k in range(2)]
    a_syms = sp.symbols("A1 A2")
    v_syms = sp.symbols("V1 V2")
    q_syms = sp.symbols("P1 P2")
    el = [
        e.xreplace(dict(zip(ddqt, a_syms, strict=True)))
        .xreplace(dict(zip(dqt, v_syms, strict=True)))
        .xreplace(dict(zip(qt, q_syms, strict=True)))
        for e in el
    ]
    el_fun = sp.lambdify([q_syms, v_syms, a_syms], el, modules="math")
    for _ in range(10):
        x = random_state()
        tau = RNG.normal(size=2) * np.array([2.1, 0.6])
        xdot = arm2.f(0.0, x, tau)
        np.testing.assert_allclose(xdot[:2], x[2:], atol=0)
        lhs = np.array(el_fun(x[:2], x[2:], xdot[2:]))
        B = arm2.input_matrix(x[:2])
        np.testing.assert_allclose(lhs, B @ tau, rtol=1e-10, atol=1e-10)


def test_christoffel_coriolis_skew_symmetry(arm2: EulerLagrangeSystem) -> None:
    for _ in range(20):
        x = random_state()
        q, dq = x[:2], x[2:]
        S = arm2.mass_matrix_dot(q, dq) - 2 * arm2.coriolis_matrix(q, dq)
        np.testing.assert_allclose(S, -S.T, atol=1e-12)
        # dM/dt by central differences along dq (step 1e-6: truncation ~ 1e-12 |M'''|,
        # rounding ~ 1e-16 |M| / 1e-6 ~ 1e-10)
        hstep = 1e-6
        Md = (arm2.mass_matrix(q + hstep * dq) - arm2.mass_matrix(q - hstep * dq)) / (2 * hstep)
        np.testing.assert_allclose(arm2.mass_matrix_dot(q, dq), Md, atol=1e-8)


def test_output_jet_definition(arm2: EulerLagrangeSystem) -> None:
    for _ in range(10):
        x = random_state()
        q, dq = x[:2], x[2:]
        tau = RNG.normal(size=2)
        jet = arm2.output_jet(x)
        qdd = arm2.f(0.0, x, tau)[2:]
        J = arm2.task_jacobian(q)
        np.testing.assert_allclose(jet.ydot, J @ dq, atol=1e-14)
        np.testing.assert_allclose(
            jet.yddot(tau), J @ qdd + arm2.task_jacobian_dot(q, dq) @ dq, rtol=1e-12, atol=1e-12
        )
        cj = arm2.configuration_jet(x)
        np.testing.assert_allclose(cj.qddot(tau), qdd, rtol=1e-12, atol=1e-12)


def _scaled_close(got, want, tol=1e-13):
    scale = max(1.0, float(np.max(np.abs(want))))
    np.testing.assert_allclose(got, want, rtol=0, atol=tol * scale)


def test_kernels_agree_with_python(arm2: EulerLagrangeSystem) -> None:
    p = arm2.params_array
    y, yd, a = np.empty(2), np.empty(2), np.empty(2)
    b = np.empty((2, 2))
    aq, bq = np.empty(2), np.empty((2, 2))
    xdot = np.empty(4)
    for _ in range(20):
        x = random_state()
        u = RNG.normal(size=2)
        arm2.output_jet_kernel(x, p, y, yd, a, b)
        jet = arm2.output_jet(x)
        for got, want in ((y, jet.y), (yd, jet.ydot), (a, jet.a), (b, jet.b)):
            _scaled_close(got, want)
        arm2.config_jet_kernel(x, p, aq, bq)
        cj = arm2.configuration_jet(x)
        _scaled_close(aq, cj.aq)
        _scaled_close(bq, cj.bq)
        arm2.dynamics_kernel(x, u, p, xdot)
        t = arm2._terms(x[:2], x[2:])
        qdd = np.linalg.solve(t["M"], t["B"] @ u - t["C"] @ x[2:] - t["G"])
        _scaled_close(xdot, np.concatenate([x[2:], qdd]))


def test_from_callables_jitted_and_plain(arm2_identity: EulerLagrangeSystem) -> None:
    """Hand-written closed forms, parameters read from params_array (order of VALUES)."""

    @njit
    def M(q, p):
        m1, m2, l1, _, lc1, lc2, i1, i2, _ = p
        c2 = math.cos(q[1])
        m11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + i1 + i2
        m12 = m2 * (lc2**2 + l1 * lc2 * c2) + i2
        return np.array([[m11, m12], [m12, m2 * lc2**2 + i2]])

    @njit
    def C(q, dq, p):
        hh = -p[1] * p[2] * p[5] * math.sin(q[1])
        return np.array([[hh * dq[1], hh * (dq[0] + dq[1])], [-hh * dq[0], 0.0]])

    @njit
    def G(q, p):
        m1, m2, l1, _, lc1, lc2, _, _, gg = p
        c12 = math.cos(q[0] + q[1])
        g1 = (m1 * lc1 + m2 * l1) * gg * math.cos(q[0])
        return np.array([g1 + m2 * lc2 * gg * c12, m2 * lc2 * gg * c12])

    @njit
    def B(q, p):
        return np.eye(2)

    @njit
    def h(q, p):
        a, b = p[2], p[3]
        return np.array(
            [
                a * math.cos(q[0]) + b * math.cos(q[0] + q[1]),
                a * math.sin(q[0]) + b * math.sin(q[0] + q[1]),
            ]
        )

    @njit
    def J(q, p):
        a, b = p[2], p[3]
        s1, s12 = math.sin(q[0]), math.sin(q[0] + q[1])
        c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
        return np.array([[-a * s1 - b * s12, -b * s12], [a * c1 + b * c12, b * c12]])

    @njit
    def Jdot(q, dq, p):
        a, b = p[2], p[3]
        w1, w12 = dq[0], dq[0] + dq[1]
        s1, s12 = math.sin(q[0]), math.sin(q[0] + q[1])
        c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
        return np.array(
            [
                [-a * c1 * w1 - b * c12 * w12, -b * c12 * w12],
                [-a * s1 * w1 - b * s12 * w12, -b * s12 * w12],
            ]
        )

    fns = (M, C, G, B, h, J, Jdot)
    kw = {"n_dof": 2, "n_inputs": 2, "n_outputs": 2, "params": VALUES}
    jit_sys = EulerLagrangeSystem(*fns, **kw, name="closed")
    plain = EulerLagrangeSystem(*(f.py_func for f in fns), **kw, name="plain")
    assert jit_sys.has_kernels and not plain.has_kernels
    assert plain.output_jet_kernel is None
    ref = arm2_identity
    y, yd, a = np.empty(2), np.empty(2), np.empty(2)
    b = np.empty((2, 2))
    y2, yd2, a2 = np.empty(2), np.empty(2), np.empty(2)
    b2 = np.empty((2, 2))
    for _ in range(10):
        x = random_state()
        u = RNG.normal(size=2)
        jit_sys.output_jet_kernel(x, jit_sys.params_array, y, yd, a, b)
        ref.output_jet_kernel(x, ref.params_array, y2, yd2, a2, b2)
        for got, want in ((y, y2), (yd, yd2), (a, a2), (b, b2)):
            _scaled_close(got, want, 1e-12)
        _scaled_close(plain.f(0.0, x, u), ref.f(0.0, x, u), 1e-12)
        _scaled_close(jit_sys.f(0.0, x, u), ref.f(0.0, x, u), 1e-12)
        jp = plain.output_jet(x)
        for got, want in zip(jp, ref.output_jet(x), strict=True):
            _scaled_close(got, want, 1e-12)


def test_underactuated_single_input() -> None:
    """Acrobot-like: only the elbow is actuated (N = 2, m = 1)."""
    sys1 = EulerLagrangeSystem.from_lagrangian(
        Q, DQ, LAGRANGIAN, OUTPUT, B=sp.Matrix([[0], [1]]), params=PARAMS
    )
    assert sys1.n_inputs == 1
    x = np.array([0.4, -0.9, 0.3, 1.1])
    aq, bq = np.empty(2), np.empty((2, 1))
    sys1.config_jet_kernel(x, sys1.params_array, aq, bq)
    cj = sys1.configuration_jet(x)
    _scaled_close(aq, cj.aq)
    _scaled_close(bq, cj.bq)
    M = sys1.mass_matrix(x[:2])
    np.testing.assert_allclose(M @ bq[:, 0], [0.0, 1.0], atol=1e-13)


def test_params_override_and_with_params(arm2_identity: EulerLagrangeSystem) -> None:
    x = np.array([0.2, 0.5, -0.1, 0.3])
    heavy = arm2_identity.with_params(m2=1.9)
    assert heavy.params["m2"] == 1.9 and arm2_identity.params["m2"] == 0.7
    vals = dict(VALUES, m2=1.9)
    M, _, _ = textbook(x[:2], x[2:], vals)
    np.testing.assert_allclose(heavy.mass_matrix(x[:2]), M, rtol=1e-13)
    np.testing.assert_allclose(
        arm2_identity.f(0, x, [0.1, 0.2], params={"m2": 1.9}),
        heavy.f(0, x, [0.1, 0.2]),
        rtol=1e-14,
    )
    with pytest.raises(KeyError, match="unknown parameter"):
        resolve_params(arm2_identity.params_array, arm2_identity.param_names, {"mass": 1.0})
    with pytest.raises(ValueError, match="shape"):
        arm2_identity.f(0, x[:3], [0.0, 0.0])


def test_energy_is_T_plus_V(arm2_identity: EulerLagrangeSystem) -> None:
    x = np.array([0.7, -0.4, 0.9, -1.3])
    M, _, _ = textbook(x[:2], x[2:])
    T = 0.5 * x[2:] @ M @ x[2:]
    p = VALUES
    V = p["g"] * (
        p["m1"] * p["lc1"] * math.sin(x[0])
        + p["m2"] * (p["l1"] * math.sin(x[0]) + p["lc2"] * math.sin(x[0] + x[1]))
    )
    assert arm2_identity.kinetic_energy(x) == pytest.approx(T, rel=1e-13)
    assert arm2_identity.potential_energy(x) == pytest.approx(V, rel=1e-13)
    assert arm2_identity.energy(x) == pytest.approx(T + V, rel=1e-13)


def test_rejects_bad_lagrangians() -> None:
    k = sp.Symbol("k")
    with pytest.raises(ValueError, match="free symbols"):
        derive_lagrangian_terms(Q, DQ, k * DQ[0] ** 2, [Q[0]])
    with pytest.raises(ValueError, match="linear in dq1"):
        derive_lagrangian_terms(Q, DQ, DQ[0] ** 2 + sp.cos(Q[1]) * DQ[0], [Q[0]])
    with pytest.raises(ValueError, match="not quadratic"):
        derive_lagrangian_terms(Q, DQ, DQ[0] ** 4 + DQ[1] ** 2, [Q[0]])
    with pytest.raises(ValueError, match="depend on q only"):
        derive_lagrangian_terms(Q, DQ, DQ[0] ** 2 + DQ[1] ** 2, [DQ[0]])
