"""Pole placement, the Lemma 3.2.2 check, the compiled integrator, zero-order hold."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from curves_fixtures import ARM_TILTED, ELLIPSE
from syncpath.agent import kernels as ak
from syncpath.agent.definitions import EulerLagrangeAgent, UnicycleAgent
from syncpath.control import TransversalPD, linear_response, pd_gains_from_poles
from syncpath.errors import SpecError
from syncpath.geometry import curve
from syncpath.plants.arm4 import Arm4
from syncpath.sim.closed_loop import simulate_agent
from syncpath.sim.simulator import System, simulate_system
from test_closed_loop_exact import arm_state_near_curve, off_path_unicycle_state


@pytest.mark.parametrize("poles", [(-1.0, -2.5), (-0.7 + 1.3j, -0.7 - 1.3j), (-2.0, -2.0)])
def test_pole_placement_round_trip(poles):
    K1, K2 = pd_gains_from_poles(*poles)
    assert K1 < 0 and K2 < 0
    got = np.sort_complex(TransversalPD.from_poles(poles, 2).poles()[1])
    assert np.allclose(got, np.sort_complex(np.array(poles, dtype=complex)), atol=1e-12)
    # and the closed-form response decays with the slowest pole
    t = np.linspace(0.0, 10.0, 5)
    x = linear_response(K1, K2, 1.0, 0.0, t)
    assert abs(x[-1]) <= 20 * np.exp(max(p.real for p in np.atleast_1d(poles)) * 10.0) * 10


@pytest.mark.parametrize("poles", [(1.0, -1.0), (-1.0 + 1j, -2.0 - 1j), (0.0, -1.0)])
def test_pole_placement_rejects_unstable_or_unpaired_poles(poles):
    with pytest.raises(SpecError):
        pd_gains_from_poles(*poles)


def test_decoupling_matrix_checked_along_the_curve():
    arm = Arm4()
    c = curve(ARM_TILTED)
    x0 = arm_state_near_curve(arm, c, 0.3, (0.0, 0.0), 0.0)
    agent = EulerLagrangeAgent("arm", c, x0, plant=arm, extra_joints=[3])
    # the arm's own inverse kinematics: regular everywhere on this curve
    assert agent.nf.check_along(lambda y: arm.inverse_kinematics(y, 0.0), n=128) == []

    # a configuration map that stretches the elbow (q3 = 0) on part of the curve: reported
    def stretched(y):
        q = arm.inverse_kinematics(y, 0.0)
        if y[0] > 0.3:
            q = q.copy()
            q[2] = 0.0
        return q

    bad = agent.nf.check_along(stretched, n=128)
    assert bad and all(s0 <= s1 for s0, s1, _ in bad) and bad[0][2] > 1e8


def test_compiled_integrator_agrees_with_scipy_dop853():
    c = curve(ELLIPSE)
    agent = UnicycleAgent("v", c, off_path_unicycle_state(c, 0.7, 0.06, 0.4, 0.18))
    r = agent.packed
    par = agent.initial_par()

    def f(t, x):
        xdot = np.empty(4)
        ak.agent_rhs(r, t, np.ascontiguousarray(x), par, xdot)
        return xdot

    ref = solve_ivp(f, (0.0, 5.0), agent.x0, method="DOP853", rtol=1e-12, atol=1e-12)
    run = simulate_agent(agent, 5.0, 5.0, rtol=1e-12, atol=1e-12)
    x = np.array([run[n][-1] for n in agent.state_names])
    # both at 1e-12 tolerances over 5 s: agreement to 1e-9 leaves a wide margin
    assert np.max(np.abs(x - ref.y[:, -1])) <= 1e-9


def test_zero_order_hold_of_the_agents_inputs():
    arm = Arm4()
    cv, ca = curve(ELLIPSE), curve(ARM_TILTED)
    veh = UnicycleAgent("vehicle", cv, off_path_unicycle_state(cv, 0.4, 0.05, 0.3, 0.15))
    ag = EulerLagrangeAgent("arm", ca, arm_state_near_curve(arm, ca, 2.0, (0.02, -0.01), 0.05),
                            plant=arm, extra_joints=[3])
    cont = simulate_system(System([veh, ag]), 20.0, output_dt=0.01)
    zoh = simulate_system(System([veh, ag]), 20.0, output_dt=0.01, control_rate=500.0)
    for name in ("vehicle", "arm"):
        d_c = cont[f"{name}.dist"]
        d_z = zoh[f"{name}.dist"]
        # sampled at 500 Hz the loop still converges, close to the continuous one
        # (holding the input for 2 ms perturbs the loop by O(2 ms) relative to its state)...
        assert d_z[-1] < 1e-3 * d_z[0]
        assert np.max(np.abs(d_z - d_c)) < 0.2 * d_z[0]
        # ...but it is not the continuous loop: held inputs leave a visible difference
        assert np.max(np.abs(d_z - d_c)) > 1e-9
        u = zoh[f"{name}.u1" if name == "vehicle" else f"{name}.tau1"]
        assert np.all(np.isfinite(u))
