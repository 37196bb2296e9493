"""Synchronization laws in closed loop (thesis section 5.3, MATH_NOTES.md 6-7).

Tolerances: the continuous runs integrate at rtol = atol = 1e-12 and the velocity error
has a closed form, so 1e-8 leaves four orders of margin. The position errors are the
contract's acceptance levels (1e-7 continuous linear law, 1e-6 finite-time law sampled at
1 kHz, whose velocity error chatters at about 1e-6 by MATH_NOTES.md 7).
"""

from __future__ import annotations

import numpy as np
import pytest

from curves_fixtures import ARM_ELLIPSE, ARM_TILTED, ELLIPSE
from syncpath.agent.definitions import EulerLagrangeAgent, UnicycleAgent
from syncpath.control.constraints import Constraint
from syncpath.control.sync import finite_time_input
from syncpath.errors import SpecError
from syncpath.geometry import curve
from syncpath.plants.arm4 import Arm4
from syncpath.sim.simulator import System, simulate_system
from syncpath.sync import tables as tb
from syncpath.sync.graph import SyncGraph
from syncpath.sync.laws import node_input
from syncpath.sync.topology import EdgeSpec, GraphSpec
from test_closed_loop_exact import arm_state_near_curve, off_path_unicycle_state

ARM = Arm4()


def agents(
    off_path=True, arm_spec=ARM_TILTED, q4=0.0, lam_v=0.4, lam_a=2.0, rate_a=0.05, speed_v=0.15
):
    cv = curve(ELLIPSE)
    ca = curve(arm_spec)
    xv = off_path_unicycle_state(
        cv, lam_v, 0.05 if off_path else 0.0, 0.3 if off_path else 0.0, speed_v
    )
    xa = arm_state_near_curve(
        ARM, ca, lam_a, (0.02, -0.015) if off_path else (0.0, 0.0), rate_a, q4=q4
    )
    if not off_path:
        q = xa[:4]
        J = ARM.jacobian(q)
        T = ca.frame(lam_a)[0][:, 0]
        xa[4:7] = np.linalg.solve(J[:, :3], rate_a * T)
        xa[7] = 0.0
    veh = UnicycleAgent("vehicle", cv, xv)
    arm = EulerLagrangeAgent("arm", ca, xa, plant=ARM, extra_joints=[3], extra_setpoints=[q4])
    return veh, arm


def pair(agents_, kind="position", **edge):
    """The one-edge graph vehicle -> arm of the thesis (the arm paces, as in 6.2.2)."""
    veh, arm = agents_
    rate = edge.pop("rate", None)
    top = {k: edge.pop(k) for k in ("pacer_speed", "pacer_coupling") if k in edge}
    e = EdgeSpec("vehicle", "arm", **edge)
    if kind == "velocity":
        spec = GraphSpec("velocity", "leaderless", (e,), rate=rate, **top)
    else:
        spec = GraphSpec("position", "leader", (e,), leader="arm", rate=rate, **top)
    return SyncGraph(spec, ["vehicle", "arm"], {"vehicle": veh.length, "arm": arm.length})


def test_velocity_synchronization_error_is_exponential():
    veh, arm = agents(arm_spec=ARM_ELLIPSE, q4=1.2)
    graph = pair((veh, arm), "velocity", gains=(-1.0, -0.7))
    res = simulate_system(
        System([veh, arm], graph), 15.0, output_dt=0.01, rtol=1e-12, atol=1e-12
    )
    ev = res["vehicle.eta_dot"] - res["arm.eta_dot"]
    ref = ev[0] * np.exp(-1.7 * res.t)
    assert abs(ev[0]) > 0.01
    assert np.max(np.abs(ev - ref)) <= 1e-8  # Lemma 5.3.2
    assert np.max(np.abs(res["sync.error"] - ev)) <= 1e-12


CIRCLE_MAP = "L2/L1*s + 0.05*sin(2*pi*s/L1)"


@pytest.mark.parametrize("constraint", ["L2/L1*s", CIRCLE_MAP], ids=["linear", "circle-map"])
@pytest.mark.parametrize("controller", ["linear", "finite-time"])
def test_position_synchronization_from_unsynchronized_off_path_starts(constraint, controller):
    veh, arm = agents()
    f = Constraint(constraint, veh.length, arm.length)
    assert f.is_circle_map
    graph = pair((veh, arm), constraint=constraint, controller=controller, alpha=0.5,
                 pacer_speed=0.1, rate=None if controller == "linear" else 1000.0)
    res = simulate_system(System([veh, arm], graph), 60.0, output_dt=0.01)
    s = res.summary
    assert abs(res["sync.error"][0]) > 0.1  # really unsynchronized at the start
    for name in ("vehicle", "arm"):
        assert s["agents"][name]["dist_final"] < 1e-8
    limit = 1e-7 if controller == "linear" else 1e-6
    assert abs(s["sync"]["error_final"]) < limit
    # the constraint holds on the unwrapped positions too (mod L2)
    L2 = arm.length
    eta1 = res["vehicle.eta"]
    resid = np.array([f(x)[0] for x in eta1[-10:]]) - res["arm.eta"][-10:]
    resid = (resid + 0.5 * L2) % L2 - 0.5 * L2
    assert np.max(np.abs(resid)) < limit


def test_finite_time_law_does_not_undo_a_full_lap():
    # a synchronized state with e1 = L2 is the same physical state as e1 = 0 (the cylinder)
    L2 = 2.663667
    assert finite_time_input(L2, 0.0, 1.0 / 3.0, L2) == pytest.approx(0.0, abs=1e-15)
    assert finite_time_input(-2 * L2, 0.0, 0.5, L2) == pytest.approx(0.0, abs=1e-14)
    # whereas the raw linear law on an unwrapped error would push back a whole lap: the
    # follower (the vehicle, the edge's `from`) sees its parent a whole lap ahead, no error
    f = Constraint("L2/L1*s", 2.906534, L2)
    spec = GraphSpec("position", "leader", (EdgeSpec("vehicle", "arm", controller="finite-time",
                                                     alpha=1 / 3),), leader="arm", rate=1000.0)
    graph = SyncGraph(spec, ["vehicle", "arm"], {"vehicle": 2.906534, "arm": L2})
    s1 = 1.0
    view = np.zeros((2, tb.N_M))
    view[1, tb.M_ETA] = f(s1)[0] + L2
    view[1, tb.M_ETA_DOT] = f(s1)[1] * 0.2
    view[1, tb.M_V] = 0.0
    out = np.zeros(1)
    v = node_input(graph.record, 0, s1, 0.2, view, np.ones(2, dtype=np.int64), out)
    assert abs(v) <= 1e-12 and out[0] == 0.0
    # in closed loop, started synchronized with eta2 a full lap "ahead", e1 stays put
    veh, arm = agents(off_path=False)
    f = Constraint("L2/L1*s", veh.length, arm.length)
    xv = veh.x0.copy()
    eta1 = veh.coordinates(xv, veh.initial_par())["eta"]
    lam_a = arm.curve.parameter_at(float(f(eta1)[0]))  # synchronized position on the arm curve
    veh2, arm2 = agents(off_path=False, lam_a=lam_a, rate_a=f(eta1)[1] * 0.15)
    graph = pair((veh2, arm2), controller="finite-time", alpha=1 / 3, rate=1000.0)
    res = simulate_system(System([veh2, arm2], graph), 20.0, output_dt=0.01)
    assert np.max(np.abs(res["sync.error"])) <= 1e-9


@pytest.mark.parametrize("controller", ["linear", "finite-time"])
def test_started_synchronized_on_the_manifolds_stays_synchronized(controller):
    veh, arm = agents(off_path=False)
    f = Constraint("L2/L1*s", veh.length, arm.length)
    eta1 = veh.coordinates(veh.x0, veh.initial_par())["eta"]
    etad1 = 0.15
    lam_a = arm.curve.parameter_at(float(f(eta1)[0]))
    veh, arm = agents(off_path=False, lam_a=lam_a, rate_a=f(eta1)[1] * etad1, speed_v=etad1)
    graph = pair((veh, arm), controller=controller, alpha=0.5, pacer_speed=0.1,
                 rate=None if controller == "linear" else 1000.0)
    res = simulate_system(System([veh, arm], graph), 30.0, output_dt=0.01)
    assert np.max(np.abs(res["sync.error"])) <= 1e-9
    assert np.max(res["vehicle.dist"]) <= 1e-9 and np.max(res["arm.dist"]) <= 1e-9


def test_non_circle_map_constraint_warns_and_error_jumps_only_at_the_wrap():
    with pytest.warns(UserWarning, match="not a smooth circle map"):
        f = Constraint("L2/L1^2*s^2", 2.906534, 2.663667)
    assert not f.is_circle_map
    # f'(0) = 0 but f'(L1) = 2 L2 / L1
    assert f(0.0)[1] == 0.0 and f(2.906534)[1] == pytest.approx(2 * 2.663667 / 2.906534)


def _graph(L1=2.0, L2=1.5, leader="arm", constraint="L2/L1*s", **edge):
    top = {k: edge.pop(k) for k in ("pacer_coupling", "rate") if k in edge}
    spec = GraphSpec("position", "leader", (EdgeSpec("vehicle", "arm", constraint=constraint,
                                                     key="sync", **edge),),
                     leader=leader, **top)
    return SyncGraph(spec, ["vehicle", "arm"], {"vehicle": L1, "arm": L2})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"communication": "none"}, "communication 'none'"),
        ({"communication": "none", "leader": "vehicle"}, "constant constraint"),
        ({"controller": "finite-time", "alpha": 1.0}, "sync.alpha"),
        ({"controller": "finite-time", "alpha": 0.0}, "sync.alpha"),
        ({"error_gains": (1.0, -1.0)}, "sync.error_gains"),
        ({"controller": "pid"}, "sync.controller"),
        ({"pacer_coupling": -1.0}, "sync.pacer_coupling"),
        ({"communication": "radio"}, "sync.communication"),
    ],
)
def test_infeasible_or_invalid_position_laws_are_rejected(kwargs, match):
    with pytest.raises(SpecError, match=match):
        _graph(**kwargs)


def test_pacer_second_agent_requires_nonvanishing_slope():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(SpecError, match=r"make the first agent the pacer"):
            _graph(constraint="L2/L1^2*s^2")
        _graph(constraint="L2/L1^2*s^2", leader="vehicle")  # the thesis's choice: feasible
    with pytest.raises(SpecError, match=r"Prop\. 5\.3\.6 \(ii\)"):
        _graph(constraint="L2/L1*s + 0.1*sin(2*pi*s/L1)", communication="input")
    _graph(communication="input")


def test_velocity_gains_must_be_negative():
    e = EdgeSpec("vehicle", "arm", gains=(-1.0, 0.5), key="sync")
    with pytest.raises(SpecError, match=r"sync\.gains"):
        SyncGraph(GraphSpec("velocity", "leaderless", (e,)), ["vehicle", "arm"],
                  {"vehicle": 1.0, "arm": 1.0})
