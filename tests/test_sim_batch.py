"""The batch driver (syncpath.sim.batch): many runs in one compiled call equal each run alone.

Equality is exact (``np.array_equal``, step counts, status and message): a run in a batch
goes through the same compiled loop, chunk for chunk, as the run alone, so not even the
last bit of a recorded value may differ.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from sweep_helpers import N_RUNS, SEED, VARY, ellipse_data
from syncpath.scenario.build import build, run, run_many
from syncpath.scenario.schema import validate_scenario
from syncpath.sim import status as st
from syncpath.sim.batch import batchable, simulate_many
from syncpath.sim.simulator import SimulationError, new_run, simulate_system
from syncpath.sweep.api import plan
from syncpath.sweep.bundled import study
from syncpath.sweep.keys import apply


def _same(a, b) -> None:
    assert a.status == b.status
    assert a.message == b.message
    assert a.stats == b.stats
    assert a.signals.keys() == b.signals.keys()
    for k in a.signals:
        assert np.array_equal(a.signals[k], b.signals[k], equal_nan=True), k
    np.testing.assert_array_equal(a.t, b.t)
    strip = {"wall_time_s"}
    assert ({k: v for k, v in a.summary.items() if k not in strip}
            == {k: v for k, v in b.summary.items() if k not in strip})


def _ellipse_builds(n: int, t_final: float, **simulation) -> list:
    data = ellipse_data(t_final)
    data["simulation"].update(simulation)
    p = plan(data, VARY, random=n, seed=SEED)
    out = []
    for values in p["points"]:
        sc = validate_scenario(apply(p["data"], p["base"], dict(zip(p["keys"], values,
                                                                    strict=True))))
        try:
            out.append(build(sc))
        except Exception:  # a start the build refuses is not a run
            continue
    return out


def _study_build(name: str, t_final: float, **changes):
    data = copy.deepcopy(study(name)["scenario"])
    data["simulation"]["t_final"] = t_final
    for key, value in changes.items():
        agent, field, *rest = key.split(".")
        target = data["agents"][agent]
        if rest:
            target = target.setdefault(field, {})
            field = rest[0]
        target[field] = value
    return build(validate_scenario(data))


def _alone(b):
    try:
        return run(b)
    except SimulationError as exc:
        return exc


def _compare(batched, alone) -> None:
    assert type(batched) is type(alone)
    if isinstance(alone, SimulationError):
        assert str(batched) == str(alone)
        _same(batched.result, alone.result)
    else:
        _same(batched, alone)
        assert batched.warnings == alone.warnings


def test_vehicle_starts_in_one_call_equal_each_run_alone():
    builds = _ellipse_builds(N_RUNS, 8.0)
    assert len(builds) >= 16
    runs = [new_run(b.system, 8.0) for b in builds]
    assert all(batchable(r) for r in runs)
    batched = run_many(builds)
    alone = [_alone(b) for b in builds]
    for x, y in zip(batched, alone, strict=True):
        _compare(x, y)
    # the sample holds runs that reach the horizon and runs that leave the tube
    assert any(isinstance(y, SimulationError) for y in alone)
    assert any(not isinstance(y, Exception) for y in alone)


def test_mixed_plants_and_a_team_are_grouped_and_equal_alone():
    t_final = 3.0
    builds = _ellipse_builds(4, t_final)
    builds += [_study_build("arm-mass-sensitivity", t_final, **{"arm.plant.m2": m})
               for m in (0.4, 0.5, 0.6)]
    builds.append(_study_build("sync-gains", t_final))  # a team: not batchable, run alone
    team = new_run(builds[-1].system, t_final, output_dt=0.01)
    assert not batchable(team)
    batched = run_many(builds)
    for b, x in zip(builds, batched, strict=True):
        _compare(x, _alone(b))


def test_runs_longer_than_a_chunk_and_step_budgets():
    # about 20 accepted steps per simulated second here: 1100 s take two chunks of 20 000
    long = _ellipse_builds(3, 1100.0, output_dt=1.0)
    batched = run_many(long)
    for b, x in zip(long, batched, strict=True):
        y = _alone(b)
        _compare(x, y)
    ok = [x for x in batched if not isinstance(x, Exception)]
    assert ok and all(sum(s["steps"] for s in x.stats.values()) > 20_000 for x in ok)
    small = _ellipse_builds(6, 20.0, max_steps=150)
    batched = run_many(small)
    for b, x in zip(small, batched, strict=True):
        _compare(x, _alone(b))
        assert isinstance(x, SimulationError)
    # a start that leaves the tube early stops for that before its budget
    assert st.MAX_STEPS in {x.result.status for x in batched}


def test_wall_clock_budget_is_checked_after_each_call_as_alone():
    builds = _ellipse_builds(6, 5.0, max_wall_time=1e-9)
    batched = run_many(builds)
    for b, x in zip(builds, batched, strict=True):
        _compare(x, _alone(b))
        assert isinstance(x, SimulationError)
    assert st.WALL_TIME in {x.result.status for x in batched}


def test_simulate_many_reports_a_run_it_cannot_plan_as_that_runs_error():
    b = _ellipse_builds(1, 2.0)[0]
    good, bad = simulate_many([b.system, b.system], 2.0, output_dt=0.01)[0], None
    _same(good.result(), simulate_system(b.system, 2.0, output_dt=0.01))
    # an output period that is no multiple of the control period is the run's own error
    with pytest.raises(ValueError) as alone:
        simulate_system(b.system, 2.0, output_dt=0.0015, control_rate=1000.0)
    bad = simulate_many([b.system], 2.0, output_dt=0.0015, control_rate=1000.0)[0]
    with pytest.raises(ValueError) as batched:
        bad.result()
    assert str(batched.value) == str(alone.value)
    assert math.isfinite(good.wall) and good.wall >= 0.0


def test_a_run_stopped_for_its_wall_clock_budget_is_not_advanced_further():
    # two chunks each alone; stopped after the first, as alone (its rows end there)
    builds = _ellipse_builds(3, 1100.0, output_dt=1.0, max_wall_time=1e-9)
    batched = run_many(builds)
    stopped = 0
    for b, x in zip(builds, batched, strict=True):
        _compare(x, _alone(b))
        if x.result.status == st.WALL_TIME:
            stopped += 1
            assert x.result.t[-1] < 1100.0
    assert stopped


def test_a_horizon_of_no_output_step_records_its_first_row():
    b = _ellipse_builds(1, 2.0)[0]
    fin = simulate_many([b.system], 0.001, output_dt=0.01)[0]
    _same(fin.result(), simulate_system(b.system, 0.001, output_dt=0.01))
    assert fin.result().t.shape == (1,)
