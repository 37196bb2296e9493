"""The simulated network between the controller objects: delay, jitter, loss, outages.

Acceptance of the limited-communication issue. Tolerances: an unimpaired network delivers
every message at the instant it is sent, so the numbers are those of ideal communication
exactly (the same floating-point operations; 1e-12 is the contract's margin). The paths are
invariant whatever the messages do (the transversal loops do not read them), so
dist_final stays at integration accuracy (< 1e-8). The edge errors under delay, jitter and
loss converge because ``extrapolate`` is exact for a sender moving at constant speed (the
synchronized motion); what remains is the finite-time parent's chatter passed through the
estimate, about 1e-6 (< 1e-5).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import syncpath
from syncpath.cli import main
from test_scenario_validation import to_toml
from test_teams import ARM, ARM2, VEHICLE, VEHICLE2, scenario

TREE = {"type": "position", "leader": "vehicle", "controller": "linear",
        "error_gains": [-2.0, -3.0], "rate": 100.0,
        "edges": [{"from": "vehicle", "to": "arm"}, {"from": "vehicle", "to": "vehicle2"}]}
TREE_AGENTS = {"vehicle": VEHICLE, "arm": ARM, "vehicle2": VEHICLE2}


def _tree(t_final, network=None, **sync):
    data = scenario(TREE_AGENTS, dict(TREE, **sync), t_final=t_final)
    if network is not None:
        data["network"] = network
    return data


@pytest.mark.parametrize("estimator", ["hold", "extrapolate"])
def test_unimpaired_network_equals_ideal_communication(estimator):
    ideal = syncpath.simulate(_tree(8.0))
    net = syncpath.simulate(_tree(8.0, {"estimator": estimator, "seed": 7}))
    assert np.array_equal(ideal.t, net.t)
    for k, v in ideal.signals.items():
        assert np.max(np.abs(net.signals[k] - v)) <= 1e-12, k
    for name, a in ideal.summary["agents"].items():
        b = net.summary["agents"][name]
        for key in ("dist_final", "settling_time", "dist_max_tail"):
            assert a[key] == b[key] or abs(a[key] - b[key]) <= 1e-12, (name, key)
        assert b["messages_lost"] == 0 and b["fallback_time"] == 0.0
    for e, a in ideal.summary["sync"]["edges"].items():
        assert abs(a["error_final"] - net.summary["sync"]["edges"][e]["error_final"]) <= 1e-12
    # the network's columns exist only with a network
    assert "vehicle.msg_age" in net.signals and "vehicle.msg_age" not in ideal.signals
    assert np.all(net.signals["arm.msg_age"] == 0.0)


def test_four_agent_tree_through_a_late_lossy_network():
    # a finite-time edge upstream of two linear ones; 1 kHz, 0.1 s delay, 10 ms jitter (ten
    # periods: messages overtake each other), 30 % loss
    agents = {"v1": VEHICLE, "a1": ARM, "v2": VEHICLE2, "a2": ARM2}
    sync = {"type": "position", "leader": "v1", "rate": 1000.0, "alpha": 0.5,
            "edges": [{"from": "v1", "to": "a1", "controller": "finite-time"},
                      {"from": "a1", "to": "v2", "controller": "linear"},
                      {"from": "v2", "to": "a2", "controller": "linear"}]}
    data = scenario(agents, sync, t_final=40.0)
    data["network"] = {"delay": 0.1, "jitter": 0.01, "loss": 0.3, "seed": 1,
                       "estimator": "extrapolate"}
    res = syncpath.simulate(data)
    s = res.summary
    for name, a in s["agents"].items():
        assert a["dist_final"] < 1e-8, name
        # 30 % of the messages lost, to three standard deviations of 40,000 draws
        assert abs(a["messages_lost"] / a["messages_sent"] - 0.3) < 3 * np.sqrt(0.21 / 4e4)
        # stale only until the first message arrives (0.1-0.11 s)
        assert 0.1 <= a["fallback_time"] <= 0.111 + 1e-3, name
    for e, err in s["sync"]["edges"].items():
        assert abs(err["error_final"]) < 1e-5, e
    # after the first arrival, the newest message a follower uses is delay to delay + jitter +
    # the gaps of lost messages old, never above the timeout
    t = res.t
    age = res.signals["a2.msg_age"][t > 1.0]
    assert age.min() >= 0.1 - 1e-12 and age.max() < 0.2


def test_outage_falls_back_and_resynchronizes():
    timeout, period = 0.2, 0.01
    net = {"timeout": timeout, "estimator": "extrapolate",
           "outages": [{"agent": "arm", "from": 10.0, "to": 12.0}]}
    res = syncpath.simulate(_tree(27.5, net))
    t = res.t
    for name in ("arm", "vehicle"):  # the silent agent and its neighbour
        f = res.signals[f"{name}.fallback"]
        on = t[f > 0]
        assert on.size, name
        assert 10.0 + timeout - 1e-9 <= on.min() <= 10.0 + timeout + period + 1e-9, name
        assert on.max() < 12.0 + period, name
        assert res.summary["agents"][name]["fallback_time"] == pytest.approx(2.0 - timeout,
                                                                             abs=period)
    # the other child hears only from the vehicle, which keeps talking
    assert not np.any(res.signals["vehicle2.fallback"] > 0)
    # back under 1e-6 within 15 s after the outage
    for e in res.summary["sync"]["edges"]:
        assert np.max(np.abs(res.signals[f"sync.{e}.e1"][t >= 27.0])) < 1e-6, e
    assert np.max(np.abs(res.signals["sync.vehicle-arm.e1"][(t > 11) & (t < 13)])) > 1e-4


def _run_csv(tmp_path, name, seed):
    data = _tree(3.0, {"delay": 0.02, "jitter": 0.03, "loss": 0.4, "seed": seed,
                       "estimator": "extrapolate"})
    path = tmp_path / f"{name}.toml"
    path.write_text(to_toml(data))
    out = tmp_path / name
    assert main(["run", str(path), "--out", str(out)]) == 0
    return (out / "trajectory.csv").read_bytes()


def test_same_seed_same_bytes_other_seed_other_bytes(tmp_path):
    a = _run_csv(tmp_path, "a", 11)
    b = _run_csv(tmp_path, "b", 11)
    c = _run_csv(tmp_path, "c", 12)
    assert a == b
    assert a != c


BAD_NETWORKS = [
    ("loss-above-1", {"loss": 1.5}, "network.loss", "[0, 1]"),
    ("loss-negative", {"loss": -0.1}, "network.loss", "[0, 1]"),
    ("delay-negative", {"delay": -0.01}, "network.delay", ">= 0"),
    ("jitter-negative", {"jitter": -1.0}, "network.jitter", ">= 0"),
    ("timeout-zero", {"timeout": 0.0}, "network.timeout", "positive"),
    ("timeout-negative", {"timeout": -0.2}, "network.timeout", "positive"),
    ("estimator-unknown", {"estimator": "kalman"}, "network.estimator", '"extrapolate"'),
    ("seed-negative", {"seed": -3}, "network.seed", "in [0, 2^63 - 1]"),
    ("seed-float", {"seed": 1.5}, "network.seed", "whole number"),
    ("delay-text", {"delay": "fast"}, "network.delay", ">= 0"),
    ("key-unknown", {"dealy": 0.1}, "network.dealy", 'did you mean "delay"'),
    ("outage-unknown-agent", {"outages": [{"agent": "robot", "from": 1.0, "to": 2.0}]},
     "network.outages[0].agent", "unknown agent"),
    ("outage-from-after-to", {"outages": [{"agent": "arm", "from": 3.0, "to": 2.0}]},
     "network.outages[0].to", "from < to"),
    ("outage-empty", {"outages": [{"agent": "arm", "from": 2.0, "to": 2.0}]},
     "network.outages[0].to", "from < to"),
    ("outage-missing-to", {"outages": [{"agent": "arm", "from": 2.0}]},
     "network.outages[0].to", "missing"),
    ("outages-not-list", {"outages": {"agent": "arm", "from": 1.0, "to": 2.0}},
     "network.outages", "list of outages"),
]


@pytest.mark.parametrize(("case", "net", "key", "words"), BAD_NETWORKS,
                         ids=[c[0] for c in BAD_NETWORKS])
def test_invalid_network_exits_2_with_one_line(tmp_path, capsys, case, net, key, words):
    path = tmp_path / "s.toml"
    path.write_text(to_toml(_tree(5.0, net)))
    code = main(["check", str(path)])
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert code == 2
    assert len(err) == 1, err
    assert f"error: {key}" in err[0] and words in err[0], err[0]


@pytest.mark.parametrize(("case", "change", "key", "words"), [
    ("no-sync", {"sync": {"type": "none"}}, "network", "without synchronization"),
    ("continuous-laws", {"sync": dict(TREE, rate=None)}, "network", "sync.rate"),
    ("edge-loss", {"edge": {"loss": 2.0}}, "sync.edges[1].network.loss", "[0, 1]"),
    ("edge-outage-agent", {"edge": {"outages": [{"agent": "x", "from": 0.0, "to": 1.0}]}},
     "sync.edges[1].network.outages[0].agent", "unknown agent"),
])
def test_invalid_network_in_context(tmp_path, capsys, case, change, key, words):
    data = _tree(5.0, {"delay": 0.01})
    if "sync" in change:
        data["sync"] = {k: v for k, v in change["sync"].items() if v is not None}
        if change["sync"].get("type") == "none":
            data["agents"] = {"vehicle": VEHICLE}
    if "edge" in change:
        data = json.loads(json.dumps(data))
        data["sync"]["edges"][1]["network"] = change["edge"]
    path = tmp_path / "s.toml"
    path.write_text(to_toml(data))
    code = main(["check", str(path)])
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert code == 2
    assert len(err) == 1, err
    assert f"error: {key}" in err[0] and words in err[0], err[0]


def test_per_edge_network_overrides_only_that_edge():
    data = _tree(4.0, {"estimator": "hold"})
    data["sync"]["edges"][1]["network"] = {"loss": 1.0}  # vehicle2 never hears the vehicle
    res = syncpath.simulate(data)
    assert res.summary["agents"]["vehicle2"]["fallback_time"] == pytest.approx(4.0, abs=0.011)
    assert res.summary["agents"]["arm"]["fallback_time"] == 0.0
    assert res.summary["agents"]["arm"]["messages_lost"] == 0
