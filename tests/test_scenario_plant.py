"""``[agents.NAME] plant = {...}``: the integrated plant differs from the controller's model."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from syncpath.plants.arm4 import ARM4_PARAM_NAMES
from syncpath.plants.unicycle import UNICYCLE_PARAM_NAMES
from syncpath.scenario.build import build, run
from syncpath.scenario.schema import ScenarioError, load_scenario
from syncpath.scenario.schema.agents import PLANT_PARAMS

ARM = {"name": "arm", "simulation": {"t_final": 2.0},
       "agents": {"arm": {"model": "arm4", "initial_joints": [1.5708, 2.2383, -2.6176, 0.0],
                          "curve": {"type": "expression", "components": [
                              "0.4*cos(t)", "0.4*sin(t)", "0.2*cos(t)+0.07"]},
                          "transversal_gains": [-25.0, -10.0], "wrist_gains": [25.0, 10.0]}}}
VEHICLE = {"name": "v", "simulation": {"t_final": 5.0},
           "agents": {"v": {"model": "unicycle", "initial_state": [0.7, 0.0, 1.5707963, 0.1],
                            "curve": {"type": "ellipse", "a": 0.6, "b": 0.3}}}}


def _with(base, name, plant):
    d = copy.deepcopy(base)
    d["agents"][name]["plant"] = plant
    return d


def test_the_names_are_the_plants_parameters():
    assert tuple(PLANT_PARAMS["arm4"]) == ARM4_PARAM_NAMES
    assert tuple(PLANT_PARAMS["unicycle"]) == UNICYCLE_PARAM_NAMES


@pytest.mark.parametrize(("plant", "message"), [
    ({"m_tol": 0.6}, 'agents.arm.plant.m_tol: unknown arm4 plant parameter; did you mean "m_tool"? '
                     "(parameters: d1, l2, l3, l4, m2, m3, m4, m_tool, I1, g)"),
    ({"m2": math.nan}, "agents.arm.plant.m2: expected a positive number, got nan"),
    ({"m2": math.inf}, "agents.arm.plant.m2: expected a positive number, got inf"),
    ({"m3": 0.0}, "agents.arm.plant.m3: expected a positive number, got 0.0"),
    ({"m_tool": -0.1}, "agents.arm.plant.m_tool: expected a number >= 0, got -0.1"),
    ({"g": "9.81"}, 'agents.arm.plant.g: expected a finite number, got "9.81"'),
    ({"m2": True}, "agents.arm.plant.m2: expected a positive number, got true"),
    (0.6, "agents.arm.plant: expected a table of arm4 plant parameters, e.g. {d1 = ...}"),
])
def test_invalid_plant_overrides_name_the_key(plant, message):
    with pytest.raises(ScenarioError) as exc:
        load_scenario(_with(ARM, "arm", plant))
    assert str(exc.value).startswith(message)


def test_unicycle_plant_names():
    with pytest.raises(ScenarioError, match=r'agents\.v\.plant\.trak: unknown unicycle plant '
                                            r'parameter; did you mean "track"\?'):
        load_scenario(_with(VEHICLE, "v", {"trak": 0.4}))


def _figures(res):
    s = copy.deepcopy(res.summary)
    s.pop("wall_time_s")
    return s


def test_arm_controller_keeps_the_nominal_model_and_the_plant_is_perturbed():
    nominal = run(build(ARM))
    same = build(_with(ARM, "arm", {"m2": 0.5}))  # the nominal value: the same run
    agent = same.system.agents[0]
    assert agent.true_plant is not None and agent.true_plant is not agent.plant
    assert _figures(run(same)) == _figures(nominal)  # bit for bit
    b = build(_with(ARM, "arm", {"m2": 0.6, "m4": 0.24}))
    agent = b.system.agents[0]
    i2, i4 = ARM4_PARAM_NAMES.index("m2"), ARM4_PARAM_NAMES.index("m4")
    assert agent.plant.params_array[i2] == 0.5 and agent.plant.params_array[i4] == 0.3
    assert agent.true_plant.params_array[i2] == 0.6 and agent.true_plant.params_array[i4] == 0.24
    res = run(b)
    # the model error shows in the path error: with the exact model the 2 cm start error has
    # decayed by ~1e-3 (poles at -5 1/s, 2 s) while the mismatch keeps it at the mm level
    d_nom = nominal.summary["agents"]["arm"]["dist_final"]
    d_err = res.summary["agents"]["arm"]["dist_final"]
    assert d_nom < 1e-3 and d_err > 10 * d_nom


def test_unicycle_plant_changes_only_the_wheels():
    nominal = run(build(VEHICLE))
    res = run(build(_with(VEHICLE, "v", {"track": 1.0})))
    a, b = nominal.summary["agents"]["v"], res.summary["agents"]["v"]
    assert a["dist_final"] == b["dist_final"]  # (2.1) has no physical parameter
    np.testing.assert_array_equal(nominal["v.x1"], res["v.x1"])
    # wheel speeds v +- (track / 2) w: a wider track gives a larger peak
    assert b["wheel_speed_peak"] > a["wheel_speed_peak"]
    limited = run(build(_with(VEHICLE, "v", {"wheel_speed_limit": 0.05})))
    assert any(w.startswith("agents.v.plant.wheel_speed_limit: exceeded from t = ")
               for w in limited.warnings)
