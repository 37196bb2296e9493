"""Reuse of build objects (syncpath.scenario.reuse) outside a sweep: the process's memo.

Builds of one process share their curves (with the compiled callbacks and tables), the
arm's checks and the compiled constraints through a small memo: a repeated build must give
the same system, the same warnings and the same errors as a fresh one, only faster.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

import syncpath
from syncpath.errors import SpecError
from syncpath.scenario import bundled
from syncpath.scenario.build import build
from syncpath.scenario.reuse import PROCESS_MEMO, ProcessMemo, memoized, reuse


def test_the_memo_drops_the_least_recently_used_entry():
    m = ProcessMemo(2)
    m["a"], m["b"] = 1, 2
    assert m.get("a") == 1  # "a" is now the most recent
    m["c"] = 3
    assert m.get("b") is None and m.get("a") == 1 and m.get("c") == 3
    assert len(m) == 2
    m.clear()
    assert len(m) == 0


def test_repeated_builds_share_the_curve_and_a_changed_curve_gets_its_own():
    data = bundled.read("circle-regular")
    a = build(copy.deepcopy(data)).system.agents[0]
    b = build(copy.deepcopy(data)).system.agents[0]
    assert a.curve is b.curve
    data["agents"]["vehicle"]["curve"]["radius"] = 1.5
    data["agents"]["vehicle"]["curve"]["implicit"] = "x^2 + y^2 - 2.25"
    c = build(data).system.agents[0]
    assert c.curve is not a.curve and abs(c.curve.length - 3.0 * np.pi) <= 1e-12


@pytest.mark.parametrize("name", ["default", "linear-constraint", "team-tree"])
def test_a_repeated_build_reports_the_same_warnings_and_numbers(name):
    PROCESS_MEMO.clear()
    fresh = syncpath.simulate(syncpath.load_scenario(name), t_final=2.0)
    again = syncpath.simulate(syncpath.load_scenario(name), t_final=2.0)
    assert again.warnings == fresh.warnings
    for k in fresh.signals:
        assert np.array_equal(again.signals[k], fresh.signals[k]), k


def test_a_remembered_error_is_raised_again_with_its_key():
    data = bundled.read("circle-regular")
    data["agents"]["vehicle"]["curve"]["implicit"] = "x^2 + y^2 - 4"  # not zero on it
    messages = []
    for _ in range(2):
        with pytest.raises(SpecError) as info:
            build(copy.deepcopy(data))
        messages.append(str(info.value))
    assert messages[0] == messages[1]
    assert "agents.vehicle.curve.implicit" in messages[0]


def test_a_sweeps_memo_is_kept_apart_from_the_processs():
    PROCESS_MEMO.clear()
    made = []

    def make(warns):
        made.append(1)
        warns.append("warning: made")
        return object()

    w1: list[str] = []
    outside = memoized(("probe",), make, w1)
    with reuse({}) as memo:
        w2: list[str] = []
        inside = memoized(("probe",), make, w2)
        assert ("probe",) in memo
    w3: list[str] = []
    assert memoized(("probe",), make, w3) is outside
    assert inside is not outside and len(made) == 2
    assert w1 == w2 == w3 == ["warning: made"]
