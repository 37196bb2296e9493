"""Figures of team runs: the graph, the per-edge errors, message age and fallback.

The figure functions are given small hand-made results (the graph's real
:class:`GraphSpec`, a few signals) so that what they draw can be counted exactly by
inspecting the matplotlib artists (nodes and edges carry a ``gid``); one short real team
run checks that ``write_figures`` writes the files, and a one-edge run that it writes no
new ones.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.patches import Circle, FancyArrowPatch

import syncpath
from syncpath.plots import edge_errors_figure, graph_figure, network_figure, write_figures
from syncpath.plots.team import graph_layout, intervals
from syncpath.sync.network import NetworkSpec
from syncpath.sync.topology import EdgeSpec, GraphSpec
from test_teams import ARM, VEHICLE, VEHICLE2, scenario

T = np.linspace(0.0, 2.0, 201)


class _Result(SimpleNamespace):
    """What the figures read of a SimulationResult: t, signals, summary, system, [key]."""

    def __getitem__(self, key):
        return self.t if key == "t" else self.signals[key]


def _result(spec, models, *, network=False, zero_edge=None):
    """A result with the signals the team figures read: |e1| decaying over decades."""
    names = spec.members
    agents = [SimpleNamespace(name=n, model=models[n]) for n in names]
    graph = SimpleNamespace(spec=spec, names=names, edge_names=[e.name for e in spec.edges])
    signals = {}
    for k, e in enumerate(spec.edges):
        e1 = 0.3 * np.exp(-(k + 2) * T) * np.cos(5 * T)
        signals[f"sync.{e.name}.e1"] = np.zeros_like(T) if e.name == zero_edge else e1
        signals[f"sync.{e.name}.e2"] = np.gradient(e1, T)
    summary = {"agents": {n: {"model": models[n]} for n in names}}
    if network:
        for k, n in enumerate(names):
            signals[f"{n}.msg_age"] = 0.1 + 0.001 * k + 0.0 * T
            fb = np.zeros_like(T)
            if k == 0:  # two fallback intervals for the first agent, none for the others
                fb[(T >= 0.5) & (T < 0.8)] = 1.0
                fb[(T >= 1.5) & (T < 1.6)] = 1.0
            signals[f"{n}.fallback"] = fb
            summary["agents"][n]["fallback_time"] = float(k == 0)
    system = SimpleNamespace(name="small", agents=agents, graph=graph,
                             network=NetworkSpec(delay=0.1) if network else None)
    return _Result(t=T, signals=signals, summary=summary, system=system)


TREE = GraphSpec(kind="position", topology="leader", leader="v", rate=1000.0, edges=(
    EdgeSpec("v", "arm", controller="finite-time", alpha=0.5),
    # the root on the `to` side: the arrow must still go from parent v to child w
    EdgeSpec("w", "v", controller="linear", key="sync.edges[1]"),
    EdgeSpec("arm", "x", controller="linear", key="sync.edges[2]")))
TREE_MODELS = {"v": "unicycle", "arm": "arm4", "w": "unicycle", "x": "urdf"}
RING = GraphSpec(kind="position", topology="leaderless", phase_rate=0.04, edges=(
    EdgeSpec("a", "b"), EdgeSpec("b", "c"), EdgeSpec("c", "a")))
RING_MODELS = {"a": "unicycle", "b": "arm4", "c": "unicycle"}


def _by_gid(fig, kind, prefix):
    ax = fig.axes[0]
    arts = [*ax.patches, *ax.lines]
    return {a.get_gid(): a for a in arts if isinstance(a, kind) and
            (a.get_gid() or "").startswith(prefix)}


def test_graph_figure_of_a_tree_draws_every_agent_and_edge_parent_to_child():
    fig = graph_figure(_result(TREE, TREE_MODELS))
    nodes = _by_gid(fig, Circle, "node:")
    assert sorted(nodes) == ["node:arm", "node:v", "node:w", "node:x"]
    edges = _by_gid(fig, FancyArrowPatch, "edge:")
    assert sorted(edges) == ["edge:arm-x", "edge:v-arm", "edge:w-v"]
    assert all(e.get_arrowstyle().__class__.__name__ == "CurveFilledB" for e in edges.values())
    # the root is ringed, and only the root
    assert len(_by_gid(fig, Circle, "root")) == 1
    pos = graph_layout(TREE, list(TREE.members))
    # edge w-v points from v (the parent) to w: its path starts nearer v than w
    path = edges["edge:w-v"].get_path().vertices
    start = path[0]
    assert np.hypot(*(start - pos["v"])) < np.hypot(*(start - pos["w"]))
    # labels: name and model in each node, constraint and law on each edge
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert any("x\n(urdf)" == s for s in texts)
    assert any("w-v" in s and "linear" in s and "L2/L1*s" in s for s in texts)
    assert any("v-arm" in s and "finite-time, alpha = 0.5" in s for s in texts)


def test_tree_layout_is_layered_and_deterministic():
    names = list(TREE.members)
    pos = graph_layout(TREE, names)
    assert pos == graph_layout(TREE, names)
    # root in the first layer, its children in the second, the grandchild in the third
    xs = {n: p[0] for n, p in pos.items()}
    assert xs["v"] < xs["arm"] == xs["w"] < xs["x"]
    # a parent is level with the middle of its children
    assert pos["v"][1] == pytest.approx(0.5 * (pos["arm"][1] + pos["w"][1]))


def test_graph_figure_of_a_ring_is_undirected_on_a_circle():
    fig = graph_figure(_result(RING, RING_MODELS))
    assert len(_by_gid(fig, Circle, "node:")) == 3
    edges = _by_gid(fig, FancyArrowPatch, "edge:")
    assert sorted(edges) == ["edge:a-b", "edge:b-c", "edge:c-a"]
    assert all(e.get_arrowstyle().__class__.__name__ == "Curve" for e in edges.values())
    assert not _by_gid(fig, Circle, "root")
    pos = graph_layout(RING, ["a", "b", "c"])
    r = [np.hypot(*p) for p in pos.values()]
    assert max(r) - min(r) < 1e-12  # exactly on a circle (floating point only)


def test_edge_errors_one_log_line_per_edge_and_zero_edges_named():
    res = _result(TREE, TREE_MODELS, zero_edge="arm-x")
    fig = edge_errors_figure(res)
    ax = fig.axes[0]
    lines = {ln.get_gid(): ln for ln in ax.lines if (ln.get_gid() or "").startswith("edge:")}
    assert sorted(lines) == ["edge:v-arm", "edge:w-v"]  # arm-x is identically 0
    assert ax.get_yscale() == "log"
    assert ax.get_xlabel() == "t (s)" and "(m)" in ax.get_ylabel()
    assert any("identically 0: arm-x" in t.get_text() for t in ax.texts)
    # the plotted values are |e1|
    y = lines["edge:v-arm"].get_ydata()
    assert np.allclose(y, np.abs(res.signals["sync.v-arm.e1"]), equal_nan=False)
    assert len(ax.get_legend().get_texts()) == 2
    ring = edge_errors_figure(_result(RING, RING_MODELS))
    assert "(cycles)" in ring.axes[0].get_ylabel()


def test_network_figure_age_and_fallback_share_the_time_axis():
    res = _result(TREE, TREE_MODELS, network=True)
    fig = network_figure(res)
    ax1, ax2, ax3 = fig.axes
    assert ax1.get_shared_x_axes().joined(ax1, ax3)
    assert ax1.get_yscale() == "log"
    assert len([ln for ln in ax1.lines if (ln.get_gid() or "").startswith("edge:")]) == 3
    ages = [ln for ln in ax2.lines if (ln.get_gid() or "").startswith("age:")]
    assert len(ages) == 4
    bars = {c.get_gid(): c for c in ax3.collections}
    assert sorted(bars) == ["fallback:arm", "fallback:v", "fallback:w", "fallback:x"]
    # v's two intervals [0.5, 0.8) and [1.5, 1.6) (exact: the flags switch on output
    # instants); the others never fell back
    assert len(bars["fallback:v"].get_paths()) == 2
    assert len(bars["fallback:w"].get_paths()) == 0
    # (the grid's 0.8 and 1.6 are linspace values: equal to 1e-12, not bit for bit)
    got = np.array(intervals(T, res.signals["v.fallback"]))
    assert got.shape == (2, 2) and np.allclose(got, [[0.5, 0.8], [1.5, 1.6]], atol=1e-12)


def test_intervals_at_the_ends_of_the_run():
    t = np.arange(5.0)
    assert intervals(t, np.array([1, 1, 0, 0, 1])) == [(0.0, 2.0), (4.0, 4.0)]
    assert intervals(t, np.zeros(5)) == []


def test_no_figure_for_absent_data():
    res = _result(TREE, TREE_MODELS)
    assert network_figure(res) is None  # no network columns
    res.system = SimpleNamespace(name="", agents=res.system.agents, graph=None, network=None)
    assert graph_figure(res) is None
    assert edge_errors_figure(res) is None
    assert network_figure(res) is None


def test_a_team_run_writes_the_team_figures_and_a_one_edge_run_does_not(tmp_path):
    sync = {"type": "position", "leader": "vehicle", "controller": "linear", "rate": 100.0,
            "edges": [{"from": "vehicle", "to": "arm"}, {"from": "vehicle", "to": "vehicle2"}]}
    data = scenario({"vehicle": VEHICLE, "arm": ARM, "vehicle2": VEHICLE2}, sync, t_final=0.5)
    data["network"] = {"delay": 0.02, "loss": 0.2, "seed": 3}
    names = {p.name for p in write_figures(syncpath.simulate(data), tmp_path / "team")}
    assert {"graph.png", "edges.png", "network.png", "sync.png"} - names == {"sync.png"}
    for n in ("graph.png", "edges.png", "network.png"):
        assert (tmp_path / "team" / n).stat().st_size > 10_000
    one = syncpath.simulate(syncpath.load_scenario("default"), t_final=0.5)
    names = {p.name for p in write_figures(one, tmp_path / "one")}
    assert names == {"path_vehicle.png", "path_arm.png", "transversal.png", "tangential.png",
                     "inputs.png", "sync.png"}
