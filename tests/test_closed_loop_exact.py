"""Exactness of the transverse feedback linearization in closed loop (issue: normal forms).

Our correctness proof: from off-path starts inside the tube, every transversal output of
the nonlinear closed loop follows the linear normal form ``xi'' = K2 xi' + K1 xi`` and the
tangential output follows ``eta'' = v_par``, to integration accuracy. The integrator runs
at rtol = atol = 1e-12, so agreement to 1e-8 leaves four orders of margin for the
accumulated error of 30 s of integration.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from curves_fixtures import (
    ARM_LIMACON,
    ARM_TILTED,
    ARM_WAYPOINTS,
    ELLIPSE,
    LIMACON,
    TREFOIL,
    WAYPOINTS_2D,
)
from syncpath.agent.definitions import EulerLagrangeAgent, UnicycleAgent
from syncpath.control import SingularChartLaw, TransversalPD, linear_response
from syncpath.geometry import curve
from syncpath.plants.arm4 import Arm4
from syncpath.sim.closed_loop import simulate_agent

TOL = 1e-8


def off_path_unicycle_state(c, lam0, offset, heading_error, speed):
    F = c.frame(lam0)[0]
    p = c(lam0) + offset * F[:, 1]
    theta = math.atan2(F[1, 0], F[0, 0]) + heading_error
    return np.array([p[0], p[1], theta, speed])


def eta_speed_regulation(eta0, etad0, speed, k, t):
    etad = speed + (etad0 - speed) * np.exp(-k * t)
    eta = eta0 + speed * t + (etad0 - speed) * (1.0 - np.exp(-k * t)) / k
    return eta, etad


UNICYCLE_CASES = [
    # (curve, lam0, offset (m), heading error (rad), x4 (m/s), gains, tracked-only?)
    (ELLIPSE, 0.4, 0.08, 0.5, 0.15, (-1.0, -1.5)),
    (TREFOIL, 2.0, -0.1, -0.4, 0.3, (-2.0, -2.5)),
    (WAYPOINTS_2D, 1.3, 0.07, 0.3, 0.25, (-1.0, -1.2)),
    (LIMACON, 0.8, 0.02, 0.2, 0.12, (-1.5, -2.0)),
]


@pytest.mark.parametrize("case", UNICYCLE_CASES, ids=["ellipse", "trefoil", "waypoints", "limacon"])
def test_unicycle_transversal_dynamics_are_exactly_linear(case):
    spec, lam0, off, dth, v0, gains = case
    c = curve(spec)
    x0 = off_path_unicycle_state(c, lam0, off, dth, v0)
    agent = UnicycleAgent(
        "v",
        c,
        x0,
        transversal=TransversalPD.from_gains(gains, 1),
        singular=SingularChartLaw(band=0.01),
        speed=0.2,
        speed_gain=0.8,
        tracked=True,
    )
    run = simulate_agent(agent, 30.0, 0.05, rtol=1e-12, atol=1e-12)
    assert run.stats["events"] == 0  # the speed stays away from the singular band
    assert (
        np.max(run["dist"]) < 0.9 * c.check(allow_self_intersection=True).reach or spec is LIMACON
    )
    xi_ref = linear_response(gains[0], gains[1], run["xi1"][0], run["xi1_dot"][0], run["t"])
    assert np.max(np.abs(run["xi1"] - xi_ref)) <= TOL
    eta_ref, etad_ref = eta_speed_regulation(
        run["eta_unwrapped"][0], run["eta_dot"][0], 0.2, 0.8, run["t"]
    )
    assert np.max(np.abs(run["eta_unwrapped"] - eta_ref)) <= TOL
    assert np.max(np.abs(run["eta_dot"] - etad_ref)) <= TOL
    # it did converge to the path
    assert run["dist"][-1] < 1e-4 * run["dist"][0]


def test_unicycle_tangential_output_follows_held_input():
    c = curve(ELLIPSE)
    x0 = off_path_unicycle_state(c, 1.0, 0.05, -0.3, 0.2)
    agent = UnicycleAgent("v", c, x0, transversal=TransversalPD.from_gains([-1.0, -1.0], 1))
    dt = 0.1
    v_seq = lambda t, row: 0.05 * math.sin(0.7 * t) + 0.01  # noqa: E731
    run = simulate_agent(agent, 20.0, dt, rtol=1e-12, atol=1e-12, v_held=v_seq)
    t = run["t"]
    # exact piecewise-quadratic eta for the held input
    eta = [run["eta_unwrapped"][0]]
    etad = [run["eta_dot"][0]]
    for i in range(len(t) - 1):
        v = v_seq(t[i], None)
        eta.append(eta[-1] + etad[-1] * dt + 0.5 * v * dt * dt)
        etad.append(etad[-1] + v * dt)
    assert np.max(np.abs(run["eta_unwrapped"] - np.array(eta))) <= TOL
    assert np.max(np.abs(run["eta_dot"] - np.array(etad))) <= TOL


def arm_state_near_curve(arm, c, lam0, offset, rate, q4=0.0):
    F = c.frame(lam0)[0]
    y = c(lam0) + offset[0] * F[:, 1] + offset[1] * F[:, 2]
    q = arm.inverse_kinematics(y, q4=q4, elbow="up")
    J = arm.jacobian(q)
    tangent = F[:, 0]
    dq123 = np.linalg.solve(J[:, :3], rate * tangent + np.array([0.02, -0.03, 0.01]))
    dq = np.concatenate([dq123, [0.05]])
    return np.concatenate([q, dq])


ARM_CASES = [
    (ARM_TILTED, 0.6, (0.03, -0.02), 0.1, (-1.0, -1.5)),
    (ARM_LIMACON, 2.5, (-0.02, 0.015), 0.08, (-2.0, -2.0)),
    (ARM_WAYPOINTS, 0.3, (0.01, 0.02), 0.1, (-1.2, -1.8)),
]


@pytest.mark.parametrize("case", ARM_CASES, ids=["tilted-ellipse", "limacon-3d", "waypoints-3d"])
def test_arm_transversal_dynamics_are_exactly_linear(case):
    spec, lam0, off, rate, gains = case
    c = curve(spec)
    arm = Arm4()
    x0 = arm_state_near_curve(arm, c, lam0, off, rate, q4=0.1)
    agent = EulerLagrangeAgent(
        "arm",
        c,
        x0,
        plant=arm,
        transversal=TransversalPD.from_gains(gains, 2),
        extra_joints=[3],
        extra_setpoints=[0.0],
        extra_gains=(1.5, 2.0),
        speed=0.1,
        speed_gain=1.2,
    )
    run = simulate_agent(agent, 30.0, 0.05, rtol=1e-12, atol=1e-12)
    t = run["t"]
    for k in (1, 2):
        ref = linear_response(gains[0], gains[1], run[f"xi{k}"][0], run[f"xi{k}_dot"][0], t)
        assert np.max(np.abs(run[f"xi{k}"] - ref)) <= TOL, f"xi{k}"
    eta_ref, etad_ref = eta_speed_regulation(
        run["eta_unwrapped"][0], run["eta_dot"][0], 0.1, 1.2, t
    )
    assert np.max(np.abs(run["eta_unwrapped"] - eta_ref)) <= TOL
    assert np.max(np.abs(run["eta_dot"] - etad_ref)) <= TOL
    # the wrist follows q4'' = -1.5 (q4 - 0) - 2.0 q4'
    q4_ref = linear_response(-1.5, -2.0, run["q4"][0], run["dq4"][0], t)
    assert np.max(np.abs(run["q4"] - q4_ref)) <= TOL
    assert run["dist"][-1] < 1e-4 * run["dist"][0]


def test_unicycle_stays_on_path_through_stops_reversals_and_chart_switches():
    c = curve(ELLIPSE)
    # starts at rest (in the singular chart); x4 = 0.2 sin(0.6 t) stops it 11 times
    x0 = off_path_unicycle_state(c, 0.3, 0.0, 0.0, 0.0)
    agent = UnicycleAgent("v", c, x0, singular=SingularChartLaw(band=0.01))
    run = simulate_agent(
        agent, 60.0, 0.01, rtol=1e-12, atol=1e-12, v_held=lambda t, row: 0.12 * math.cos(0.6 * t)
    )
    assert np.max(run["dist"]) < 1e-9
    assert np.max(np.abs(run["xi1"])) < 1e-9
    assert run.stats["events"] >= 8  # every stop enters and leaves the singular chart
    assert np.any(run["x4"] < -0.05) and np.any(run["x4"] > 0.05)
    assert set(np.unique(run["chart"])) == {0.0, 1.0}


def test_arm_stays_on_path_for_60_s():
    c = curve(ARM_TILTED)
    arm = Arm4()
    x0 = arm_state_near_curve(arm, c, 1.0, (0.0, 0.0), 0.0)
    # on the manifold: remove the transversal part of the initial rate, keep q4 at rest
    q = x0[:4]
    J = arm.jacobian(q)
    T = c.frame(c.closest_parameter(arm.forward_kinematics(q))[0])[0][:, 0]
    x0[4:7] = np.linalg.solve(J[:, :3], 0.12 * T)
    x0[7] = 0.0
    agent = EulerLagrangeAgent("arm", c, x0, plant=arm, extra_joints=[3], speed=-0.1)
    run = simulate_agent(agent, 60.0, 0.05, rtol=1e-12, atol=1e-12)
    assert np.max(run["dist"]) < 1e-9
    assert np.any(run["eta_dot"] < -0.05)  # it reversed


def test_true_plant_separates_the_controllers_model_from_the_integrated_plant():
    # the controller keeps the nominal model; the integrated plant may differ (model error)
    c = curve(ARM_TILTED)
    arm = Arm4()
    x0 = arm_state_near_curve(arm, c, 0.6, (0.03, -0.02), 0.1, q4=0.1)

    def run_with(true_plant):
        agent = EulerLagrangeAgent("arm", c, x0, plant=arm, extra_joints=[3],
                                   true_plant=true_plant)
        return simulate_agent(agent, 2.0, 0.05, rtol=1e-12, atol=1e-12)

    nominal = run_with(None)
    same = run_with(Arm4())  # an equal model: the same run, bit for bit
    heavier = run_with(arm.with_params(m_tool=0.12))  # +20 % tool mass
    assert np.array_equal(nominal["dist"], same["dist"])
    # exact linearization no longer holds: the path error departs from the linear decay
    assert abs(heavier["dist"][-1] - nominal["dist"][-1]) > 1e-4
    with pytest.raises(ValueError, match="sizes"):
        EulerLagrangeAgent("arm", c, x0, plant=arm, extra_joints=[3], true_plant=_TwoDofDummy())


class _TwoDofDummy:
    n_dof, n_inputs, n_outputs = 2, 2, 3
