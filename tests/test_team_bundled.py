"""The bundled team scenarios: team-tree, team-ring, network-tree.

Each is run once through the CLI at a short horizon (2 s: the outputs, not the
convergence, which tests/test_teams.py and tests/test_network.py check on the same
teams at full length) and must exit 0 and write its files, the team figures included
(``--t-final`` re-validates the scenario: the edges' ``from`` must survive the round trip).
``syncpath check`` describes the graph (edges and laws).
"""

from __future__ import annotations

import json

import pytest

from syncpath.cli import main
from syncpath.scenario import bundled

TEAMS = {
    "team-tree": ({"vehicle", "arm", "vehicle2"}, {"vehicle-arm", "vehicle-vehicle2"}, False),
    "team-ring": ({"v1", "a1", "v2"}, {"v1-a1", "a1-v2", "v2-v1"}, False),
    "network-tree": ({"v1", "a1", "v2", "a2"}, {"v1-a1", "a1-v2", "v2-a2"}, True),
}


def test_the_team_scenarios_are_bundled():
    assert set(TEAMS) <= set(bundled.names())
    for name in TEAMS:
        assert dict(bundled.describe())[name]  # a one-line description


@pytest.mark.parametrize("name", sorted(TEAMS))
def test_team_scenarios_pass_check(name, capsys):
    assert main(["check", name]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"ok: {name}:")
    edges = TEAMS[name][1]
    assert f"graph of {len(edges)} edge(s)" in out
    assert all(f"    {e}" in out for e in edges)


@pytest.mark.parametrize("name", sorted(TEAMS))
def test_team_scenarios_run_and_write_their_outputs(name, tmp_path):
    agents, edges, network = TEAMS[name]
    out = tmp_path / name
    assert main(["run", name, "--out", str(out), "--t-final", "2"]) == 0
    files = {p.name for p in out.iterdir()}
    expect = {"summary.json", "trajectory.csv", "transversal.png", "tangential.png",
              "inputs.png", "graph.png", "edges.png"} | {f"path_{a}.png" for a in agents}
    if network:
        expect.add("network.png")
    assert expect <= files, expect - files
    assert ("network.png" in files) == network
    summary = json.loads((out / "summary.json").read_text())
    assert summary["t_final"] == 2.0
    assert set(summary["agents"]) == agents
    assert set(summary["sync"]["edges"]) == edges
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    for e in edges:
        assert f"sync.{e}.e1" in header
    if network:
        assert all(f"{a}.msg_age" in header and f"{a}.fallback" in header for a in agents)
        assert all(summary["agents"][a]["messages_sent"] > 0 for a in agents)
