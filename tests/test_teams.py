"""Teams of N robots: leader trees of any depth, leaderless phases and speed consensus.

Acceptance of the team issue: from unsynchronized, off-path starts every agent reaches its
path (dist_final < 1e-8) and every edge its constraint (error_final < 1e-7 for the linear
law; 1e-6 for the finite-time law sampled at 1 kHz, whose velocity error chatters at about
1e-6, MATH_NOTES.md 7). The transversal loops are exactly linear; the vehicles here use the
gains (-2, -3), poles -1 and -2 (the default (-1, -1) has poles -0.5 +- 0.87i and leaves
3e-8 m of a 0.1 m start after 30 s), so their distance decays as e^-t, below 1e-12 after
30 s and far under integration accuracy; the edges' error
dynamics are exactly linear (the same poles, error_gains (-2, -3)) or finite-time,
independent of the parents' motions.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import syncpath
from syncpath.cli import main
from test_scenario_validation import to_toml

VEHICLE = {"model": "unicycle", "initial_state": [0.7, 0.0, 1.5707963, 0.1],
           "transversal_gains": [-2.0, -3.0],
           "curve": {"type": "ellipse", "a": 0.6, "b": 0.3}}
# on a circle of radius 0.5, a quarter lap ahead of where f(s) = L2/L1 s wants it
VEHICLE2 = {"model": "unicycle", "initial_state": [2.0, 0.55, 3.1, 0.12],
            "transversal_gains": [-2.0, -3.0],
            "curve": {"type": "circle", "radius": 0.5, "center": [2.0, 0.0]}}
VEHICLE3 = {"model": "unicycle", "initial_state": [-1.0, 1.45, 3.3, 0.15],
            "transversal_gains": [-2.0, -3.0],
            "curve": {"type": "ellipse", "a": 0.8, "b": 0.5, "center": [-1.0, 1.0]}}
ARM = {"model": "arm4", "initial_joints": [1.5708, 2.2383, -2.6176, 0.0],
       "curve": {"type": "expression",
                 "components": ["0.4*cos(t)", "0.4*sin(t)", "0.2*cos(t)+0.07"]}}
ARM2 = {"model": "arm4", "initial_position": [0.25, 0.6, 0.36],
        "curve": {"type": "expression",
                  "components": ["(0.2 + 0.05*cos(t))*cos(t)", "(0.2 + 0.05*cos(t))*sin(t) + 0.6",
                                 "(0.25 + 0.1*cos(t))*cos(t)"]}}


def scenario(agents, sync, t_final=30.0):
    return {"name": "team", "simulation": {"t_final": t_final, "output_dt": 0.01},
            "agents": agents, "sync": sync}


def edge_errors(res):
    return {k: v["error_final"] for k, v in res.summary["sync"]["edges"].items()}


@pytest.mark.parametrize("law", ["linear", "finite-time"])
def test_three_agent_leader_tree(law):
    # vehicle -> arm and vehicle -> second vehicle on another curve; the vehicle paces
    sync = {"type": "position", "topology": "leader", "leader": "vehicle", "controller": law,
            "alpha": 0.5, "error_gains": [-2.0, -3.0], "edges": [{"from": "vehicle", "to": "arm"},
                                    {"from": "vehicle", "to": "vehicle2"}]}
    if law == "finite-time":
        sync["rate"] = 1000.0
    res = syncpath.simulate(scenario({"vehicle": VEHICLE, "arm": ARM, "vehicle2": VEHICLE2},
                                     sync))
    start = {e: abs(res.signals[f"sync.{e}.e1"][0]) for e in edge_errors(res)}
    assert min(start.values()) > 0.3  # really unsynchronized
    assert all(res.signals[f"{n}.dist"][0] > 0.01 for n in ("vehicle", "arm", "vehicle2"))
    for name, a in res.summary["agents"].items():
        assert a["dist_final"] < 1e-8, name
    limit = 1e-7 if law == "linear" else 1e-6
    for e, err in edge_errors(res).items():
        assert abs(err) < limit, e
    assert res.summary["sync"]["topology"] == "leader"


@pytest.mark.parametrize(("law", "leader"), [("linear", "v1"), ("finite-time", "v2")])
def test_five_agent_chain(law, leader):
    # v1 -> a1 -> v2 -> a2 -> v3; with v2 as the root, a1 and v1 are followers on the `from`
    # side of their edges (they divide by f'), the others on the `to` side
    agents = {"v1": VEHICLE, "a1": ARM, "v2": VEHICLE2, "a2": ARM2, "v3": VEHICLE3}
    edges = [{"from": "v1", "to": "a1"}, {"from": "a1", "to": "v2"},
             {"from": "v2", "to": "a2"}, {"from": "a2", "to": "v3"}]
    sync = {"type": "position", "leader": leader, "controller": law, "alpha": 0.5,
            "error_gains": [-2.0, -3.0], "rate": 1000.0, "edges": edges}
    res = syncpath.simulate(scenario(agents, sync))
    for name, a in res.summary["agents"].items():
        assert a["dist_final"] < 1e-8, name
    limit = 1e-7 if law == "linear" else 1e-6
    errs = edge_errors(res)
    assert len(errs) == 4
    for e, err in errs.items():
        assert abs(err) < limit, e
    # the top-level figure is the worst edge's
    worst = max(errs.values(), key=abs)
    assert res.summary["sync"]["error_final"] == worst


def _phase(res, name, L):
    return (res.private[f"{name}._eta_unwrapped"] % L) / L


def test_leaderless_ring_of_three_agents_agrees_in_phase():
    # vehicle, arm and second vehicle in a ring, started within 0.2 cycles of each other;
    # the phases s/L agree (a ring of three has no stable twisted state, docs/sync.md)
    v2 = dict(VEHICLE2, initial_state=[2.5, 0.0, 1.5707963, 0.12])
    # the arm 0.02 m above its curve near t = 0.6 rad, 0.09 cycles ahead of the vehicles
    a1 = {k: v for k, v in ARM.items() if k != "initial_joints"}
    a1["initial_position"] = [0.33, 0.226, 0.25]
    agents = {"v1": VEHICLE, "a1": a1, "v2": v2}
    sync = {"type": "position", "topology": "leaderless", "phase_rate": 0.04,
            "edges": [{"from": "v1", "to": "a1"}, {"from": "a1", "to": "v2"},
                      {"from": "v2", "to": "v1"}]}
    res = syncpath.simulate(scenario(agents, sync))
    e0 = [res.signals[f"sync.{e}.e1"][0] for e in edge_errors(res)]
    assert max(abs(x) for x in e0) < 0.2 and max(abs(x) for x in e0) > 0.05
    for e, err in edge_errors(res).items():
        assert abs(err) < 1e-7, e
    lengths = {n: a["curve_length"] for n, a in res.summary["agents"].items()}
    ph = [_phase(res, n, lengths[n])[-1] for n in agents]
    spread = max(abs(math.remainder(p - ph[0], 1.0)) for p in ph)
    assert spread < 1e-7
    # the common rate is the one asked for: one cycle every 25 s
    rate = res.signals["v1.eta_dot"][-1] / lengths["v1"]
    assert rate == pytest.approx(0.04, abs=1e-8)
    assert all(res.summary["agents"][n]["dist_final"] < 1e-8 for n in agents)


def test_velocity_consensus_of_four_agents():
    agents = {"v1": VEHICLE, "a1": ARM, "v2": VEHICLE2, "a2": ARM2}
    sync = {"type": "velocity", "topology": "leaderless",
            "edges": [{"from": "v1", "to": "a1"}, {"from": "a1", "to": "v2"},
                      {"from": "v2", "to": "a2"}]}
    res = syncpath.simulate(scenario(agents, sync, t_final=40.0))
    speeds0 = [res.signals[f"{n}.eta_dot"][0] for n in agents]
    speeds = [res.signals[f"{n}.eta_dot"][-1] for n in agents]
    assert max(speeds0) - min(speeds0) > 0.02
    # a path of four: the slowest consensus mode decays as exp(-0.586 t) (Laplacian
    # eigenvalue 2 - sqrt 2 with |K| = 1), 1e-11 of its start after 40 s
    assert max(speeds) - min(speeds) < 1e-8
    # with equal gains consensus keeps the sum of the speeds (the inputs sum to zero over
    # the graph); observed drift 8e-12 over the run, integration accuracy
    assert np.mean(speeds) == pytest.approx(np.mean(speeds0), abs=1e-9)


# --------------------------------------------------------------------------- bad graphs

GRAPH = {"type": "position", "topology": "leader", "leader": "v1",
         "edges": [{"from": "v1", "to": "a1"}, {"from": "v1", "to": "v2"}]}


def _bad(**changes):
    s = json.loads(json.dumps(GRAPH))
    for k, v in changes.items():
        if v is None:
            s.pop(k, None)
        else:
            s[k] = v
    return s


BAD_GRAPHS = [
    ("unknown-from", _bad(edges=[{"from": "vx", "to": "a1"}, {"from": "v1", "to": "v2"}]),
     "sync.edges[0].from", "unknown agent"),
    ("unknown-to", _bad(edges=[{"from": "v1", "to": "a1"}, {"from": "v1", "to": "v3"}]),
     "sync.edges[1].to", "unknown agent"),
    ("self-loop", _bad(edges=[{"from": "v1", "to": "v1"}, {"from": "v1", "to": "v2"}]),
     "sync.edges[0]", "twice"),
    ("same-pair", _bad(edges=[{"from": "v1", "to": "a1"}, {"from": "a1", "to": "v1"},
                              {"from": "v1", "to": "v2"}]), "sync.edges[1]", "already joined"),
    ("not-connected", {"type": "position", "topology": "leaderless",
                       "edges": [{"from": "v1", "to": "a1"}, {"from": "v2", "to": "a2"}]},
     "sync.edges[1]", "not connected"),
    ("tree-cycle", _bad(edges=[{"from": "v1", "to": "a1"}, {"from": "a1", "to": "v2"},
                               {"from": "v2", "to": "v1"}]), "sync.edges[2]", "cycle"),
    ("no-leader", _bad(leader=None), "sync.leader", "missing required key"),
    ("leader-not-in-edges", _bad(leader="a2"), "sync.leader", "expected an agent of the edges"),
    ("leaderless-with-leader", _bad(topology="leaderless"), "sync.leader", "no leader"),
    ("offsets-disagree", {"type": "position", "topology": "leaderless",
                          "edges": [{"from": "v1", "to": "a1", "offset": 0.1},
                                    {"from": "a1", "to": "v2", "offset": 0.1},
                                    {"from": "v2", "to": "v1", "offset": 0.1}]},
     "sync.edges[2].offset", "disagree around a cycle"),
    ("leaderless-constraint", {"type": "position", "topology": "leaderless",
                               "edges": [{"from": "v1", "to": "a1", "constraint": "s"}]},
     "sync.edges[0].constraint", "phases"),
    ("velocity-constraint", {"type": "velocity", "topology": "leaderless",
                             "edges": [{"from": "v1", "to": "a1", "constraint": "s"}]},
     "sync.edges[0].constraint", "velocity edge"),
    ("position-gains", _bad(edges=[{"from": "v1", "to": "a1", "gains": [-1, -1]},
                                   {"from": "v1", "to": "v2"}]), "sync.edges[0].gains",
     "position edge"),
    ("tree-offset", _bad(edges=[{"from": "v1", "to": "a1", "offset": 0.2},
                                {"from": "v1", "to": "v2"}]), "sync.edges[0].offset",
     "leader tree"),
    ("edges-empty", _bad(edges=[]), "sync.edges", "at least one"),
    ("edges-not-list", _bad(edges={"from": "v1", "to": "a1"}), "sync.edges", "list of"),
    ("edge-missing-to", _bad(edges=[{"from": "v1"}, {"from": "v1", "to": "v2"}]),
     "sync.edges[0].to", "missing required key"),
    ("edge-misspelt", _bad(edges=[{"form": "v1", "to": "a1"}, {"from": "v1", "to": "v2"}]),
     "sync.edges[0].form", 'did you mean "from"'),
    ("agents-and-edges", _bad(agents=["v1", "a1"]), "sync.edges", "not both"),
    ("pacer-with-edges", _bad(pacer="v1"), "sync.pacer", "leader"),
    ("edge-alpha", _bad(edges=[{"from": "v1", "to": "a1", "alpha": 1.5},
                               {"from": "v1", "to": "v2"}]), "sync.edges[0].alpha",
     "(0, 1)"),
    ("from-follower-fprime-zero", _bad(
        leader="a1", edges=[{"from": "v1", "to": "a1", "constraint": "L2/L1^2*s^2"},
                            {"from": "a1", "to": "v2"}]), "sync.edges[0].constraint",
     "divides by f'"),
    ("none-from-follower", _bad(
        leader="a1", edges=[{"from": "v1", "to": "a1", "constraint": "0.5",
                             "communication": "none"}, {"from": "a1", "to": "v2"}]),
     "sync.edges[0].communication", "`to`"),
]


@pytest.mark.parametrize(("case", "sync", "key", "words"), BAD_GRAPHS,
                         ids=[c[0] for c in BAD_GRAPHS])
def test_invalid_graph_exits_2_with_one_line_naming_the_edge(tmp_path, capsys, case, sync, key,
                                                             words):
    data = scenario({"v1": VEHICLE, "a1": ARM, "v2": VEHICLE2, "a2": ARM2}, sync)
    path = tmp_path / "s.toml"
    path.write_text(to_toml(data))
    code = main(["check", str(path)])
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert code == 2
    assert len(err) == 1, err
    assert f"error: {key}" in err[0] and words in err[0], err[0]


def test_edges_whose_output_names_collide_are_refused(tmp_path, capsys):
    """Agents "a", "b-c", "a-b", "c": the edges a -> b-c and a-b -> c would both write
    sync.a-b-c.* columns (one edge's figures silently overwritten); exit 2 instead."""
    agents = {"a": VEHICLE, "b-c": VEHICLE2, "a-b": ARM, "c": ARM2}
    sync = {"type": "position", "topology": "leader", "leader": "a",
            "edges": [{"from": "a", "to": "b-c"}, {"from": "a", "to": "a-b"},
                      {"from": "a-b", "to": "c"}]}
    path = tmp_path / "s.toml"
    path.write_text(to_toml(scenario(agents, sync)))
    assert main(["check", str(path), "--no-cache"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: sync.edges[2]: the edge a-b -> c and "
                                               "sync.edges[0], a -> b-c, would both be named "
                                               "'a-b-c'"), err


def test_phase_maps_are_checked():
    base = scenario({"v1": VEHICLE, "a1": ARM},
                    {"type": "position", "topology": "leaderless",
                     "edges": [{"from": "v1", "to": "a1"}]})
    for text, words in (("s^2/L^2", "not a circle map"), ("s/L + 0.3*sin(2*pi*s/L)", "vanishes")):
        data = json.loads(json.dumps(base))
        data["agents"]["v1"]["phase"] = text
        with pytest.raises(syncpath.SpecError, match=words) as info:
            syncpath.simulate(data)
        assert str(info.value).startswith("agents.v1.phase")


# ---- found by fuzzing: misleading messages

KEY_ONCE = [
    # (case of BAD_GRAPHS, the message's start after the key)
    ("self-loop", "the edge v1 -> v1 joins 'v1' to itself; expected two different agents"),
    ("same-pair", "the edge a1 -> v1: 'a1' and 'v1' are already joined by sync.edges[0] "
                  "(v1-a1); expected one edge per pair of agents"),
    ("not-connected", "the edge v2 -> a2: the graph is not connected"),
    ("tree-cycle", "the edge v2 -> v1 closes a cycle; a leader topology needs a tree"),
    ("offsets-disagree", "the edge v2 -> v1: the phase offsets disagree around a cycle"),
    ("from-follower-fprime-zero", "on the edge v1 -> a1, the follower 'v1' is the edge's "
                                  "`from`, so it divides by f'(s)"),
    ("none-from-follower", "on the edge v1 -> a1, with communication \"none\" the follower "
                           "holds its speed"),
]


@pytest.mark.parametrize(("case", "start"), KEY_ONCE, ids=[c[0] for c in KEY_ONCE])
def test_graph_errors_name_the_edge_once(tmp_path, capsys, case, start):
    # once "error: sync.edges[2]: sync.edges[2] (v2-v1): closes a cycle; ..."
    _, sync, key, _ = next(c for c in BAD_GRAPHS if c[0] == case)
    data = scenario({"v1": VEHICLE, "a1": ARM, "v2": VEHICLE2, "a2": ARM2}, sync)
    path = tmp_path / "s.toml"
    path.write_text(to_toml(data))
    assert main(["check", str(path)]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert len(err) == 1 and err[0].startswith(f"error: {key}: {start}"), err
    edge = key[:key.index("]") + 1]  # sync.edges[2]
    assert err[0].count(edge) == 1, err[0]


def test_constraint_overflow_of_an_edge_is_named(tmp_path, capsys):
    # once "'1e308*s' is not continuous on [0, L1]"
    sync = _bad(edges=[{"from": "v1", "to": "a1", "constraint": "1e308*s"},
                       {"from": "v1", "to": "v2"}])
    path = tmp_path / "s.toml"
    path.write_text(to_toml(scenario({"v1": VEHICLE, "a1": ARM, "v2": VEHICLE2}, sync)))
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("error: sync.edges[0].constraint: '1e308*s' overflows float64 at s = "
                          "1.79813 in [0, L1] = [0, 2.90653]: f(s) is not finite"), err


def test_communication_of_a_leaderless_edge_has_no_effect(tmp_path, capsys):
    # the phase coupling reads no `communication`: warn, as for the other unused keys
    sync = {"type": "position", "topology": "leaderless",
            "edges": [{"from": "v1", "to": "v2", "communication": "full"},
                      {"from": "v2", "to": "v3", "communication": "none"}]}
    path = tmp_path / "s.toml"
    path.write_text(to_toml(scenario({"v1": VEHICLE, "v2": VEHICLE2, "v3": VEHICLE3}, sync)))
    assert main(["check", str(path)]) == 0
    warns = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("warning:")]
    assert warns == [f'warning: sync.edges[{k}].communication: has no effect with type = '
                     '"position" and topology = "leaderless"' for k in (0, 1)], warns


def test_law_keys_of_a_leaderless_edge_have_no_effect(tmp_path, capsys):
    # nor do an edge's controller and alpha: the phase coupling is one law (they were
    # accepted without a word)
    sync = {"type": "position", "topology": "leaderless",
            "edges": [{"from": "v1", "to": "v2", "controller": "finite-time", "alpha": 0.5},
                      {"from": "v2", "to": "v3"}]}
    path = tmp_path / "s.toml"
    path.write_text(to_toml(scenario({"v1": VEHICLE, "v2": VEHICLE2, "v3": VEHICLE3}, sync)))
    assert main(["check", str(path)]) == 0
    warns = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("warning:")]
    assert warns == [f'warning: sync.edges[0].{k}: has no effect with type = "position" and '
                     'topology = "leaderless"' for k in ("controller", "alpha")], warns
