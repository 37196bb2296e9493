"""Bundled scenarios load and build (no simulation); the default one simulates briefly."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import syncpath
from syncpath.agent.definitions import EulerLagrangeAgent, UnicycleAgent
from syncpath.scenario import Scenario, build, build_system, bundled, load_scenario
from syncpath.scenario.output import trajectory_columns
from syncpath.scenario.schema import ScenarioError
from syncpath.sim.simulator import System
from syncpath.sync.graph import SyncGraph

ALL = bundled.names()

# lengths computed independently (MATH_NOTES.md 3)
LENGTHS = {
    "default": {"vehicle": 2.906534, "arm": 2.663667},
    "circle-regular": {"vehicle": 2.0 * math.pi},
    "circle-singular": {"vehicle": 2.0 * math.pi},
    "velocity-sync": {"vehicle": 2.906534, "arm": 3.162220},
    "linear-constraint": {"vehicle": 2.101004, "arm": 1.689115},
    "linear-constraint-on-manifold": {"vehicle": 2.101004, "arm": 1.689115},
    "nonlinear-constraint": {"vehicle": 2.906534, "arm": 2.663667},
    "nonlinear-constraint-on-manifold": {"vehicle": 2.906534, "arm": 2.663667},
    # scipy.integrate.quad of |sigma'| over [0, 2 pi]
    "panda": {"vehicle": 2.906534, "panda": 0.652744},
    "ur5": {"vehicle": 2.906534, "ur5": 0.785712},
    "delay-margin": {"arm": 2.663667, "pacer": 1.689115},
    # a circle of radius 0.5 (pi); the second arm's curve is linear-constraint's (1.689115)
    "team-tree": {"vehicle": 2.906534, "arm": 2.663667, "vehicle2": math.pi},
    "team-ring": {"v1": 2.906534, "a1": 2.663667, "v2": math.pi},
    "network-tree": {"v1": 2.906534, "a1": 2.663667, "v2": math.pi, "a2": 1.689115},
}
WARNINGS = {
    "linear-constraint": "self-intersecting: the curve crosses itself at point (0, 0)",
    "linear-constraint-on-manifold": "self-intersecting: the curve crosses itself at point (0, 0)",
    "nonlinear-constraint": "is not a smooth circle map",
    "nonlinear-constraint-on-manifold": "is not a smooth circle map",
}


def test_every_documented_scenario_is_bundled():
    assert set(ALL) == set(LENGTHS)
    assert ALL[0] == "default"


@pytest.mark.parametrize("name", ALL)
def test_bundled_scenario_loads_and_builds(name):
    sc = load_scenario(name)
    assert sc.name == name
    assert sc.description and "\n" not in sc.description
    b = build(sc)
    system = b.system
    assert isinstance(system, System) and system.name == name
    assert [a.name for a in system.agents] == list(sc.agents)
    for a in system.agents:
        assert a.model == sc.agents[a.name].model
        assert isinstance(a, UnicycleAgent | EulerLagrangeAgent)
        assert a.length == pytest.approx(LENGTHS[name][a.name], abs=1e-6)
    for info in b.agents.values():
        assert 0.0 <= info.start_distance < info.tube_radius
    if name in WARNINGS:
        assert any(WARNINGS[name] in w for w in b.warnings), b.warnings
    else:
        assert b.warnings == []
    assert system.warnings == b.warnings
    cols = trajectory_columns(system)
    assert cols[0] == "t"
    edges = sc.sync.edges or ()
    if len(edges) > 1:  # a graph: one pair of error columns per edge, no single sync.error
        assert "sync.error" not in cols
        assert all(f"sync.{e.from_}-{e.to}.e1" in cols for e in edges)
    else:
        assert ("sync.error" in cols) == (sc.sync.type != "none")


def test_bundled_scenario_choices():
    d = build("default")
    graph = d.system.graph
    edge = graph.spec.edges[0]
    assert isinstance(graph, SyncGraph) and graph.spec.kind == "position"
    assert edge.controller == "finite-time" and graph.rate == 1000.0
    assert graph.spec.leader == "arm" and (edge.frm, edge.to) == ("vehicle", "arm")
    con = graph.constraints[0]
    assert con.is_circle_map and con.winding == 1
    assert graph.names == ["vehicle", "arm"]
    # the start is inside the ellipse's tube: reach b^2 / a = 0.15 m, 0.1 m away
    assert d.agents["vehicle"].tube_radius == pytest.approx(0.15, rel=1e-9)
    assert d.agents["vehicle"].start_distance == pytest.approx(0.1, rel=1e-9)
    assert d.agents["arm"].start_distance == pytest.approx(0.0202, abs=5e-4)

    v = build("velocity-sync")
    assert v.system.graph.spec.kind == "velocity"
    assert v.system.graph.spec.topology == "leaderless"
    assert v.scenario.agents["arm"].wrist_setpoint == 1.4

    lin = build("linear-constraint")
    assert lin.agents["vehicle"].self_intersecting
    assert lin.agents["vehicle"].tube_radius == pytest.approx(1.0 / 40.0, rel=1e-6)
    assert lin.system.graph.rate is None
    assert lin.system.graph.spec.edges[0].controller == "linear"

    nl = build("nonlinear-constraint")
    assert nl.system.graph.spec.leader == "vehicle"
    assert not nl.system.graph.constraints[0].is_circle_map

    for name in ("linear-constraint-on-manifold", "nonlinear-constraint-on-manifold"):
        on = build(name)
        assert all(i.start_distance < 1e-9 for i in on.agents.values())

    sing = build("circle-singular")
    assert sing.agents["vehicle"].singular_start
    assert not build("circle-regular").agents["vehicle"].singular_start
    assert sing.system.graph is None


def test_load_scenario_from_dict_file_and_name_are_equal(tmp_path):
    text = bundled.text("default")
    path = tmp_path / "copy.toml"
    path.write_text(text)
    from_file = load_scenario(path)
    from_str_path = load_scenario(str(path))
    from_dict = load_scenario(tomllib.loads(text))
    from_name = load_scenario("default")
    assert from_file == from_dict == from_name == from_str_path
    assert isinstance(from_file, Scenario)
    assert load_scenario(from_file) is from_file
    assert from_file.simulation.output_dt == 0.01 and from_file.simulation.t_final == 60.0


def test_a_file_with_a_byte_order_mark_loads_as_without(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + bundled.text("default").encode())
    assert load_scenario(path) == load_scenario("default")


def test_a_name_too_long_for_the_file_system_is_a_scenario_error():
    with pytest.raises(ScenarioError, match=r"cannot read scenario file .*File name too long"):
        load_scenario("x" * 5000)


def test_defaults_and_with_t_final():
    d = bundled.read("circle-regular")
    d["agents"]["vehicle"] = {"model": "unicycle", "initial_state": [1.2, 0.0, 0.7853982, 0.1],
                              "curve": {"type": "circle", "radius": 1.0}}
    sc = load_scenario(d)
    v = sc.agents["vehicle"]
    assert v.transversal_gains == (-1.0, -1.0)
    assert v.singular_band == 0.01 and v.singular_gains == (1.0, math.sqrt(2.0))
    assert v.speed == 0.2 and v.speed_gain == 1.0 and v.track == 0.5
    assert sc.sync.type == "none"
    assert sc.simulation.rtol == 1e-10 and sc.simulation.atol == 1e-12
    short = sc.with_t_final(2.5)
    assert short.simulation.t_final == 2.5 and short.agents == sc.agents
    assert sc.simulation.t_final == 60.0  # frozen original unchanged


def test_build_system_returns_the_system():
    system = build_system("circle-regular")
    assert isinstance(system, System) and system.graph is None and system.warnings == []


def test_simulate_default_briefly():
    from syncpath.control import linear_response

    res = syncpath.simulate("default", t_final=2.0)
    s = res.summary
    assert set(s) >= {"name", "t_final", "wall_time_s", "agents", "sync"}
    assert s["name"] == "default" and s["t_final"] == 2.0
    assert set(s["agents"]) == {"vehicle", "arm"}
    common = {"model", "curve_length", "dist_final", "dist_max_tail", "settling_time"}
    assert set(s["agents"]["vehicle"]) >= common | {"chart_switches"}
    assert set(s["agents"]["arm"]) >= common
    assert s["agents"]["vehicle"]["model"] == "unicycle" and s["agents"]["arm"]["model"] == "arm4"
    assert s["agents"]["vehicle"]["curve_length"] == pytest.approx(2.906534, abs=1e-6)
    assert set(s["sync"]) >= {"type", "error_final", "error_max_tail", "settling_time"}
    assert s["sync"]["type"] == "position"
    assert s["agents"]["vehicle"]["chart_switches"] == 0
    t = res.t
    assert len(t) == 201 and t[-1] == pytest.approx(2.0)
    # the start: 0.1 m outside the ellipse, e1(0) = eta_arm(0) - (L2/L1) eta_vehicle(0)
    assert res["vehicle.dist"][0] == pytest.approx(0.1, rel=1e-9)
    assert res["vehicle.xi1"][0] == pytest.approx(-0.1, rel=1e-9)
    L1, L2 = res.system.agents[0].length, res.system.agents[1].length
    e0 = res["arm.eta"][0] - L2 / L1 * res["vehicle.eta"][0]
    assert res["sync.error"][0] == pytest.approx(e0, abs=1e-12)
    assert e0 == pytest.approx(0.659, abs=2e-3)
    assert abs(res["sync.error"][-1]) < 0.1 * abs(e0)
    # exact transverse feedback linearization: xi'' = -xi' - xi for every channel
    for key in ("vehicle.xi1", "arm.xi1", "arm.xi2"):
        ref = linear_response(-1.0, -1.0, res[key][0], res[f"{key}_dot"][0], t)
        assert np.max(np.abs(res[key] - ref)) < 1e-7, key
    df = res.to_pandas()
    assert set(trajectory_columns(res.system)) <= set(df.columns) and len(df) == 201
    assert res.warnings == [] and s["warnings"] == []


def test_every_key_is_documented():
    from syncpath.scenario import schema

    text = (Path(__file__).resolve().parents[1] / "docs" / "scenarios.md").read_text()
    models = (schema.Scenario, schema.SimulationSpec, schema.UnicycleSpec, schema.Arm4Spec,
              schema.UrdfSpec,
              schema.SyncSpec, schema.CircleCurve, schema.EllipseCurve,
              schema.ExpressionCurveSpec, schema.WaypointsCurve)
    for model in models:
        for key in model.model_fields:
            documented = f"`{key}`" in text or f"`[{key}]`" in text or f"`[{key}." in text
            assert documented, f"{model.__name__}.{key} is not in docs/scenarios.md"
    for name in bundled.names():
        assert f"`{name}`" in text


@pytest.mark.parametrize("x, warned", [(0.455, True), (0.745, False), (0.7, False)])
def test_a_start_near_a_centre_of_curvature_is_warned_about(x, warned):
    """The ellipse's reach is 0.15 m; inside, 0.145 m from the vertex (0.6, 0), the start
    lies near the centre of curvature (0.45, 0), where the closest-point map degenerates
    (1 - kappa d = 0.033); 0.145 m outside is as far from the curve but well conditioned."""
    d = bundled.read("default")
    del d["agents"]["arm"], d["sync"]
    d["agents"]["vehicle"]["initial_state"] = [x, 0.0, 1.5707963, 0.1]
    warns = [w for w in build(d).warnings if "centre of curvature" in w]
    assert bool(warns) == warned, warns
    if warned:
        assert warns[0].startswith("agents.vehicle.initial_state: the start position (0.455, 0)")
        assert "(1 - kappa d = 0.0333)" in warns[0]


def _stop_time(d: dict) -> float:
    from syncpath.sim.result import SimulationError

    with pytest.raises(SimulationError) as info:
        syncpath.simulate(d)
    assert "left the tube" in str(info.value)
    return float(info.value.result.t[-1])


@pytest.mark.parametrize("case", ["vehicle", "arm elbow", "arm shoulder"])
def test_a_start_the_normal_form_carries_out_of_the_tube_is_predicted(case):
    """In the tube the transversal coordinates follow xi'' = K2 xi' + K1 xi exactly, and the
    distance to the curve is |xi|: from the start's (xi, xi') the instant at which the run
    leaves its tube is known in closed form. The check warns with that instant, and the run
    indeed stops at the first output row at or after it (rows every 1 ms: the stop row
    lies in [t_exit, t_exit + 1 ms))."""
    import re

    d = bundled.read("default")
    d["simulation"].update(t_final=5.0, output_dt=0.001)
    if case == "vehicle":  # 0.14 m outside the ellipse (reach 0.15 m), heading away at 0.3 m/s
        del d["agents"]["arm"], d["sync"]
        d["agents"]["vehicle"]["initial_state"] = [0.74, 0.0, 0.0, 0.3]
    else:  # the arm's start, with its elbow or shoulder swinging away from the curve
        del d["agents"]["vehicle"], d["sync"]
        d["agents"]["arm"]["initial_joint_rates"] = ([0, 0, 3, 0] if case == "arm elbow"
                                                     else [0, 2, 0, 0])
    name = next(iter(d["agents"]))
    warns = [w for w in build(d).warnings if "tube's radius" in w]
    assert len(warns) == 1 and warns[0].startswith(f"agents.{name}: from its start"), warns
    t_exit = float(re.search(r"at t = ([0-9.e+-]+) s", warns[0]).group(1))
    t_stop = _stop_time(d)
    # the warning's 4 digits round t_exit by at most 5e-4 relative
    assert t_exit * (1 - 5e-4) <= t_stop < t_exit * (1 + 5e-4) + 1e-3


def test_no_tube_exit_is_predicted_for_the_bundled_scenarios():
    for name in bundled.names():
        d = bundled.read(name)
        if any(a.get("model") == "urdf" for a in d["agents"].values()):
            continue  # their robots come from example-robot-data (tests/test_scenario_urdf.py)
        assert not [w for w in build(d).warnings if "tube's radius" in w], name


@pytest.mark.parametrize("k1", [-1e-12, -1e-24, -1e-300])
def test_tube_exit_prediction_with_a_pole_near_zero(k1):
    """A gain K1 so small that a closed-loop pole rounds to 0: the prediction looks up to
    the horizon (it divided by the pole's decay rate: ZeroDivisionError, found by the
    scenario fuzzer)."""
    d = bundled.read("default")
    d["simulation"].update(t_final=5.0)
    d["agents"]["arm"]["transversal_gains"] = [k1, -1.0]
    b = build(d)
    assert not [w for w in b.warnings if "tube's radius" in w]


def test_tube_exit_of_a_drift_with_poles_near_zero_is_predicted():
    """With gains near 0 the transversal motion is a drift at the start's speed, which the
    prediction samples only a few times over the horizon (its step follows the poles):
    the bisection between the last sample inside and the first outside still finds the
    instant at which the run stops."""
    import re

    d = bundled.read("default")
    d["simulation"].update(t_final=100.0, output_dt=0.01)
    del d["agents"]["vehicle"], d["sync"]
    d["agents"]["arm"].update(transversal_gains=[-1e-300, -1e-300],
                              initial_joint_rates=[0.0, 0.05, 0.0, 0.0])
    warns = [w for w in build(d).warnings if "tube's radius" in w]
    assert len(warns) == 1, warns
    t_exit = float(re.search(r"at t = ([0-9.e+-]+) s", warns[0]).group(1))
    t_stop = _stop_time(d)
    assert t_exit * (1 - 5e-4) <= t_stop < t_exit * (1 + 5e-4) + 0.01


def test_tube_exit_under_a_sampled_law_is_said_as_a_prediction():
    """With control_rate the held law only approximates the continuous normal form, and a
    start at the margin may stay inside: the warning says "about" and "likely", not that the
    run will stop there."""
    d = bundled.read("default")
    d["simulation"].update(t_final=5.0, output_dt=0.01, control_rate=100.0)
    del d["agents"]["arm"], d["sync"]
    d["agents"]["vehicle"]["initial_state"] = [0.74, 0.0, 0.0, 0.3]
    warns = [w for w in build(d).warnings if "tube's radius" in w]
    assert len(warns) == 1 and "at about t = 0.03419 s under continuous control" in warns[0]
    assert "will stop there" not in warns[0]


def test_a_singular_chart_start_across_the_curve_is_refused():
    """At speed 0.005 m/s (inside the 0.01 m/s band) the start is in the singular chart,
    whose law divides by cos(theta_tilde): heading straight away from the ellipse
    (theta_tilde = -pi/2) it passed check and stopped at t = 0 with a non-finite closed
    loop (exit 1). Heading along the curve, the same start is fine."""
    d = bundled.read("default")
    del d["agents"]["arm"], d["sync"]
    d["agents"]["vehicle"]["initial_state"] = [0.7, 0.0, 0.0, 0.005]
    with pytest.raises(ScenarioError) as info:
        build(d)
    assert info.value.key == "agents.vehicle.initial_state"
    assert "singular chart" in str(info.value) and "cos(theta_tilde) = 0" in str(info.value)
    d["agents"]["vehicle"]["initial_state"] = [0.7, 0.0, 1.5707963, 0.005]
    build(d)
