"""The MuJoCo plant: the same URDF in an independent physics engine."""

import tomllib
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("pinocchio")

from syncpath.plants.mujoco_plant import MujocoPlant, run_continuous, run_zoh
from syncpath.plants.urdf import ROBOTS, UrdfError, find_robot, load_urdf
from syncpath.scenario import bundled
from syncpath.scenario.build import build
from syncpath.sim.integrate import integrate, new_stats
from syncpath.sim.systems import held_record

DATA = Path(__file__).parent / "data"


def _robots() -> bool:
    try:
        find_robot("ur5")
    except UrdfError:
        return False
    return True


needs_robots = pytest.mark.skipif(not _robots(), reason="example-robot-data not installed")


def _arm(robot):
    _, ee, joints, locked = ROBOTS[robot]
    return load_urdf(find_robot(robot), ee, list(joints), locked)


@pytest.mark.parametrize(("robot", "tol"), [
    # the thesis arm's rods and tool have zero principal inertias, which MuJoCo refuses:
    # they get 1e-14 kg m^2 (MIN_INERTIA), which moves accelerations by about 1e-9
    ("arm4", 1e-8),
    # Panda and UR5: MuJoCo's own URDF import and dynamics against the kernels; observed
    # about 1e-11 (rad/s^2, with torques of tens of N m)
    pytest.param("panda", 1e-9, marks=needs_robots),
    pytest.param("ur5", 1e-9, marks=needs_robots),
])
def test_mujoco_dynamics_equal_the_model(robot, tol):
    if robot == "arm4":
        arm = load_urdf(DATA / "arm4.urdf", "tool", ["q1", "q2", "q3", "q4"])
    else:
        arm = _arm(robot)
    plant = MujocoPlant(arm)
    rng = np.random.default_rng(2)
    lo = np.where(np.isfinite(arm.lower), arm.lower, -np.pi)
    hi = np.where(np.isfinite(arm.upper), arm.upper, np.pi)
    for _ in range(30):
        x = np.concatenate([rng.uniform(lo, hi), rng.uniform(-2, 2, arm.n_dof)])
        u = rng.normal(size=arm.n_dof) * 5.0
        np.testing.assert_allclose(plant.acceleration(x, u), arm.f(0.0, x, u)[arm.n_dof:],
                                   rtol=0, atol=tol)


def test_protocol_reset_advance_state():
    arm = load_urdf(DATA / "arm4.urdf", "tool", ["q1", "q2", "q3", "q4"])
    plant = MujocoPlant(arm)
    x0 = np.array([0.3, 0.8, -1.2, 0.4, 0.1, -0.2, 0.3, 0.0])
    plant.reset(x0)
    np.testing.assert_array_equal(plant.state(), x0)
    assert plant.dt == pytest.approx(1e-3)
    # holding the gravity torque of a state at rest keeps it at rest (to RK4 accuracy)
    xr = np.concatenate([x0[:4], np.zeros(4)])
    plant.reset(xr)
    plant.advance(arm.gravity_vector(x0[:4]), 0.0, 0.2)
    np.testing.assert_allclose(plant.state(), xr, rtol=0, atol=1e-12)
    # a span that is not a multiple of the step: against the adaptive integrator
    # (DOP853 at rtol 1e-12) under the same held torque: 1e-8 (RK4 at 1 ms is far more
    # accurate here; the difference is the 1e-14 kg m^2 inertia floor of the thesis arm's
    # rods, ~1e-9 rad/s^2 in the accelerations of a motion reaching 7 rad/s)
    u = np.array([0.1, 0.5, -0.2, 0.05])
    plant.reset(x0)
    plant.advance(u, 0.0, 0.0125)
    plant.advance(u, 0.0125, 0.3)
    agent = _held_agent(arm, x0)
    x = x0.copy()
    _integrate_held(agent, 0.0, 0.3, x, u.copy(), 1e-12, 1e-14, 0.0, new_stats(10**8))
    np.testing.assert_allclose(plant.state(), x, rtol=0, atol=1e-8)


def _held_agent(arm, x0):
    import syncpath
    from syncpath.agent.definitions import EulerLagrangeAgent

    c = syncpath.curve({"type": "expression",
                        "components": ["0.4*cos(t)", "0.4*sin(t)", "0.2*cos(t)+0.07"]})
    return EulerLagrangeAgent("a", c, x0, plant=arm, extra_joints=[3])


def _integrate_held(agent, t0, t1, x, u, rtol, atol, h, stats):
    """The agent's plant under the held input u from t0 to t1 (the simulator's mode 2)."""
    none = np.zeros((0, 1))
    h, _, _ = integrate(held_record(agent.packed), t0, t1, x, u, rtol, atol, h, stats,
                        np.zeros(0), none, none, 0)
    return h


def _ur5_agent(payload=0.0, t_final=40.0):
    d = tomllib.loads(bundled.text("ur5"))
    ag = d["agents"]["ur5"]
    ag["speed"] = 0.05
    sc = {"name": "u", "simulation": {"t_final": t_final}, "agents": {"ur5": ag}}
    return build(sc).system.agents[0]


@needs_robots
def test_continuous_loop_on_mujoco_reaches_the_path():
    # the controller (Pinocchio-checked model) in continuous time on MuJoCo's dynamics:
    # RK4 at 2 ms with the law at every stage; from 5 cm off, the transversal error decays
    # as exp(-t/2) (gains -1, -1) to the integration accuracy
    agent = _ur5_agent()
    plant = MujocoPlant(agent.plant)
    r = run_continuous(agent, plant, 40.0, dt=2e-3, every=50)
    assert r["dist"][0] > 0.03
    assert r["dist"][-1] < 1e-6


@needs_robots
def test_zero_order_hold_mujoco_equals_builtin_plant():
    # the same zero-order hold at 1 kHz on MuJoCo (RK4, 1 ms) and on the built-in plant
    # (DOP853, rtol 1e-10): the states agree to 1e-9 after 5 s (observed 4e-12 after 20 s);
    # both carry the same sampled-data path error, of order the control period
    agent = _ur5_agent()
    plant = MujocoPlant(agent.plant)
    r = run_zoh(agent, plant, 5.0, 1000.0)
    x = agent.x0.copy()
    par = agent.initial_par()
    h = 0.0
    st = new_stats(10**8)
    for i in range(5000):
        u, _, _, _ = agent.control(x, par)
        h = _integrate_held(agent, i * 1e-3, (i + 1) * 1e-3, x, u.copy(), 1e-10, 1e-12, h, st)
    np.testing.assert_allclose(r["x"][-1], x, rtol=0, atol=1e-9)


@needs_robots
def test_payload_error_keeps_a_bounded_path_error():
    # a 20 % payload error: the controller's model carries 1.0 kg at the UR5's flange, the
    # MuJoCo arm 1.2 kg. Exact linearization is then no longer exact: z_dd = v + delta(x),
    # and the transversal error settles where the feedback balances delta, about
    # |delta| / |K1|. With stiff gains (K = -25, -10) it settles at 1.6 cm (docs/urdf.md;
    # 0.23 m with the default -1, -1, outside the tube); with the payload known exactly
    # the same loop converges (1.4e-8 m at 30 s)
    from syncpath.agent.definitions import EulerLagrangeAgent
    from syncpath.control import TransversalPD

    base = _ur5_agent()
    model = base.plant.with_payload(1.0)
    agent = EulerLagrangeAgent("ur5", base.curve, base.x0, plant=model,
                               transversal=TransversalPD(np.tile([-25.0, -10.0], (2, 1))),
                               extra_joints=base.extra_joints,
                               extra_setpoints=base.extra_setpoints, extra_gains=(25.0, 10.0),
                               speed=0.05)
    tails = []
    for truth in (1.0, 1.2):
        r = run_continuous(agent, MujocoPlant(base.plant, payload=truth), 30.0, dt=2e-3,
                           every=50)
        tails.append(float(r["dist"][r["t"] >= 27.0].max()))
    assert tails[0] < 1e-6
    assert 5e-3 < tails[1] < 0.03


def _ur5_scenario(**plant):
    d = tomllib.loads(bundled.text("ur5"))
    d["simulation"]["t_final"] = 12.0
    d["agents"]["ur5"].update(plant=plant, transversal_gains=[-4.0, -4.0],
                              extra_joint_gains=[4.0, 4.0])
    return d


@needs_robots
def test_scenario_on_mujoco_continuous_control_reaches_the_path():
    # syncpath run with [agents.ur5] plant = {engine = "mujoco"} and no control_rate: the
    # law at every RK4 stage (1 ms) on MuJoCo's forward dynamics, synchronized with the
    # vehicle; from 5 cm off with poles at -2 the path error falls below 1e-6 well within
    # 12 s (observed 5e-11; the floor is MuJoCo's 1e-14 kg m^2 inertia floor and RK4)
    import syncpath

    res = syncpath.simulate(_ur5_scenario(engine="mujoco"))
    assert res.signals["ur5.dist"][0] > 0.03
    assert res.summary["agents"]["ur5"]["dist_final"] < 1e-6
    assert abs(res.summary["sync"]["error_final"]) < 1e-6


@needs_robots
def test_scenario_on_mujoco_sampled_equals_the_builtin_plant_sampled():
    # with control_rate both plants get the same held torques: MuJoCo (RK4, 1 ms) and the
    # built-in plant (DOP853, rtol 1e-10) agree to 1e-9 over 5 s (observed 3e-13 at 20 s),
    # and both carry the sampled-data path error of order the control period
    import syncpath

    out = []
    for engine in ("mujoco", "builtin"):
        d = _ur5_scenario(engine=engine)
        d["simulation"].update(t_final=5.0, control_rate=1000.0)
        out.append(syncpath.simulate(d))
    for k in ("ur5.q1", "ur5.q2", "ur5.dq3", "ur5.dist"):
        np.testing.assert_allclose(out[0].signals[k], out[1].signals[k], rtol=0, atol=1e-9)


def test_divergence_is_reported_not_reset_silently(tmp_path, monkeypatch, capfd):
    # MuJoCo used to reset a diverged state to the origin and go on (printing a WARNING
    # and writing MUJOCO_LOG.TXT into the current folder): the run continued from a made-up
    # state. Now the plant is marked unstable, its state reads NaN, nothing is printed.
    monkeypatch.chdir(tmp_path)
    arm = load_urdf(DATA / "arm4.urdf", "tool", ["q1", "q2", "q3", "q4"])
    plant = MujocoPlant(arm)
    x0 = np.array([0.3, 0.8, -1.2, 0.4, 0.0, 0.0, 0.0, 0.0])
    plant.reset(x0)
    assert plant.unstable is None
    plant.advance(np.full(4, 1e14), 0.0, 0.05)
    assert plant.unstable is not None and "unstable" in plant.unstable
    assert np.all(np.isnan(plant.state()))
    assert np.all(np.isnan(plant.acceleration(x0, np.zeros(4))))
    out = capfd.readouterr()
    assert out.out == "" and out.err == ""
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    plant.reset(x0)  # a reset starts afresh
    assert plant.unstable is None
    np.testing.assert_array_equal(plant.state(), x0)


def test_unphysical_inertia_is_explained(tmp_path):
    # principal moments violating A + B >= C: MuJoCo's message named 'balanceinertia', an
    # option the scenario cannot set; now it names the link and what to change
    text = (DATA / "arm4.urdf").read_text().replace(
        'ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.01"',
        'ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.01"')
    path = tmp_path / "tri.urdf"
    path.write_text(text)
    arm = load_urdf(path, "tool", ["q1", "q2", "q3", "q4"])
    with pytest.raises(ValueError, match="link 'link1' violate the triangle inequality") as e:
        MujocoPlant(arm)
    assert "balanceinertia" not in str(e.value)


def _arm4_on_mujoco(tmp_path, plant: dict, **simulation) -> dict:
    """The thesis's arm from tests/data/arm4.urdf on MuJoCo, 2 s (a scenario dict)."""
    return {
        "name": "mujoco-arm4",
        "simulation": {"t_final": 2.0, "output_dt": 0.01, **simulation},
        "agents": {"arm": {
            "model": "urdf", "urdf": str(DATA / "arm4.urdf"), "end_effector": "tool",
            "joints": ["q1", "q2", "q3", "q4"], "extra_joint_setpoints": {"q4": 0.0},
            "initial_joints": [1.5708, 2.2383, -2.6176, 0.0],
            "curve": {"type": "expression",
                      "components": ["0.4*cos(t)", "0.4*sin(t)", "0.2*cos(t)+0.07"]},
            "plant": {"engine": "mujoco", **plant}}},
    }


@pytest.mark.parametrize(("plant", "simulation", "words"), [
    ({}, {"output_dt": 0.0025}, "0.0025 s must be a multiple of the MuJoCo step 0.001 s"),
    ({"timestep": 0.0007}, {}, "0.01 s must be a multiple of the MuJoCo step 0.0007 s"),
])
def test_output_step_must_be_a_multiple_of_the_engine_step(tmp_path, plant, simulation,
                                                            words):
    """Without control_rate the stepped driver ticks at MuJoCo's step: an output step (or
    a synchronization period) that is not a multiple of it passed check and failed the run
    with an internal error (exit 1)."""
    from syncpath.scenario.schema import ScenarioError

    with pytest.raises(ScenarioError) as info:
        build(_arm4_on_mujoco(tmp_path, plant, **simulation))
    assert info.value.key == "simulation.output_dt"
    assert words in str(info.value) and "agents.arm.plant.timestep" in str(info.value)


def test_sampled_run_on_a_diverging_engine_stops(tmp_path):
    """With control_rate, a closed loop that MuJoCo cannot follow (a 0.2 kg payload the
    controller does not know, RK4 at 1 ms) diverges: the run stops when the end effector
    leaves its tube, as on the built-in plant (it ran on to the horizon on NaN states and
    exited 0)."""
    import syncpath
    from syncpath.sim import status as st
    from syncpath.sim.result import SimulationError

    with pytest.raises(SimulationError) as info:
        syncpath.simulate(_arm4_on_mujoco(tmp_path, {"payload": 0.2}, control_rate=1000.0))
    res = info.value.result
    assert res.status in (st.LEFT_TUBE, st.NON_FINITE)
    assert 0.0 < res.t[-1] < 2.0
    assert np.all(np.isfinite(res.signals["arm.q1"][:-1]))
