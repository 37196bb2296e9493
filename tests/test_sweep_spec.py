"""Sweeps without a cluster: keys, ranges, samples, rows, part files, and every invalid input
of ``syncpath sweep`` (exit 2, one ``error:`` line, before anything runs)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sweep_helpers import ellipse_data, free_port, toml_text
from syncpath.cli import main
from syncpath.errors import SpecError
from syncpath.sweep import bundled as studies
from syncpath.sweep.api import chunk_size_for, plan
from syncpath.sweep.batch import Chunk, flatten_summary, run_chunk, structure_key
from syncpath.sweep.keys import apply
from syncpath.sweep.results import PartStore, assemble
from syncpath.sweep.sampling import points
from syncpath.sweep.spec import parse_vary, vary_ranges


def _one_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    errors = [ln for ln in err if ln.startswith("error:")]
    assert len(errors) == 1, err
    assert "Traceback" not in "\n".join(err)
    return errors[0]


# --------------------------------------------------------------------------- parsing


def test_parse_vary_grid_and_random():
    r = parse_vary("agents.vehicle.initial_state[0]=0.5:0.7:3")
    assert r.key == "agents.vehicle.initial_state.0"
    assert r.grid() == [0.5, pytest.approx(0.6, abs=1e-15), 0.7]
    assert parse_vary("sync.alpha=0.3:0.3:1").grid() == [0.3]
    r = parse_vary("sync.alpha=0.2:0.8", random=True)
    assert (r.start, r.stop, r.n) == (0.2, 0.8, None)


def test_grid_order_and_random_samples_are_reproducible():
    ranges = vary_ranges({"a.x": (0.0, 1.0, 2), "a.y": [5.0, 6.0, 7.0]})
    assert points(ranges) == [(0.0, 5.0), (0.0, 6.0), (0.0, 7.0), (1.0, 5.0), (1.0, 6.0),
                              (1.0, 7.0)]  # last key fastest
    rr = vary_ranges(["a.x=0:1", "a.y=-2:-1"], random=True)
    p1, p2 = points(rr, 50, seed=3), points(rr, 50, seed=3)
    assert p1 == p2 and p1 != points(rr, 50, seed=4)
    arr = np.array(p1)
    assert np.all((arr[:, 0] >= 0) & (arr[:, 0] < 1) & (arr[:, 1] >= -2) & (arr[:, 1] < -1))


def test_a_grid_too_large_is_refused_before_it_is_built():
    """One key of 10^12 points: refused from the count alone (building the grid first
    would take all the memory)."""
    with pytest.raises(SpecError, match=r"the grid has 1000000000000 runs; at most"):
        points(vary_ranges({"sync.alpha": (0.2, 0.8, 10**12)}))
    assert len(points(vary_ranges({"sync.alpha": (0.2, 0.8, 7)}))) == 7


def test_chunk_size_depends_on_the_number_of_runs_only():
    assert chunk_size_for(10) == 1
    assert chunk_size_for(64) == 1
    assert chunk_size_for(1000) == 16
    assert chunk_size_for(10_000) == 100


def test_apply_sets_only_the_varied_keys():
    data = ellipse_data()
    sc_plan = plan(data, ["agents.vehicle.initial_state.2=0:1:2",
                          "agents.vehicle.plant.track=0.4:0.6:2"])
    out = apply(sc_plan["data"], sc_plan["base"], {"agents.vehicle.initial_state.2": 0.25,
                                                   "sync.alpha": 0.4,
                                                   "agents.vehicle.plant.track": 0.45})
    assert out["agents"]["vehicle"]["initial_state"] == [0.7, 0.0, 0.25, 0.2]
    # a table the file lacks holds only the key (plan refuses sync.alpha here: such a
    # [sync] has no type, see test_a_key_whose_table_the_scenario_lacks_is_refused_up_front)
    assert out["sync"] == {"alpha": 0.4}
    assert out["agents"]["vehicle"]["plant"] == {"track": 0.45}
    assert data["agents"]["vehicle"]["initial_state"][2] == 1.5707963  # not modified


def test_arm_gains_follow_the_files_shape():
    # an arm's transversal_gains = [K1, K2] is one pair for both channels: .0 sets K1 of both
    p = plan("default", ["agents.arm.transversal_gains.0=-2:-1:2"])
    out = apply(p["data"], p["base"], {"agents.arm.transversal_gains.0": -2.0})
    assert out["agents"]["arm"]["transversal_gains"] == [-2.0, -1.0]


def test_structure_key_ignores_what_varies_cheaply():
    from syncpath.scenario.schema import load_scenario

    data = ellipse_data()
    a = load_scenario(data)
    data["agents"]["vehicle"]["initial_state"] = [0.65, 0.0, 0.0, 0.0]
    data["agents"]["vehicle"]["transversal_gains"] = [-2.0, -3.0]
    b = load_scenario(data)
    data["agents"]["vehicle"]["curve"] = {"type": "ellipse", "a": 0.6, "b": 0.31}
    c = load_scenario(data)
    assert structure_key(a) == structure_key(b) != structure_key(c)


# --------------------------------------------------------------------------- worker side


def test_run_chunk_rows_equal_separate_runs_and_errors_are_rows():
    from syncpath.scenario.build import simulate

    data = ellipse_data(t_final=5.0)
    p = plan(data, ["agents.vehicle.initial_state.0=0.5:0.9:3",
                    "agents.vehicle.transversal_gains.0=-2:1:2"])
    runs = tuple(enumerate(p["points"]))
    res = run_chunk(Chunk(0, p["data"], p["base"], tuple(p["keys"]), runs))
    assert [r["run"] for r in res.rows] == list(range(6))
    for (_run, values), row in zip(runs, res.rows, strict=True):
        x1, k1 = values
        if k1 > 0:  # schema: transversal_gains must be negative
            assert row["status"] == "error"
            assert row["error"].startswith("agents.vehicle.transversal_gains: expected two "
                                           "negative numbers")
        elif x1 > 0.75:  # 0.3 m off the ellipse, outside its tube (reach 0.15 m)
            assert row["status"] == "error"
            assert "outside its tubular neighbourhood" in row["error"]
        else:
            assert row["status"] == "ok" and row["error"] is None
            d = json.loads(json.dumps(data))
            d["agents"]["vehicle"]["initial_state"][0] = x1
            d["agents"]["vehicle"]["transversal_gains"][0] = k1
            alone = flatten_summary(simulate(d).summary)
            got = {k: row[k] for k in alone}
            # bit for bit: the reused curve and checks change nothing (NaN = no settling)
            assert json.dumps(got) == json.dumps(alone)
    assert res.timing["runs"] == 6 and res.timing["simulate_s"] > 0


def test_flatten_summary():
    s = {"name": "x", "t_final": 20.0, "wall_time_s": 0.3, "warnings": ["w"],
         "agents": {"v": {"model": "unicycle", "dist_final": 1e-9, "settling_time": None,
                          "chart_switches": 2}},
         "sync": {"type": "none"}}
    assert flatten_summary(s) == {"t_final": 20.0, "v.dist_final": 1e-9,
                                  "v.settling_time": pytest.approx(math.nan, nan_ok=True),
                                  "v.chart_switches": 2.0}


def test_part_store_round_trip_and_refuses_another_sweep(tmp_path):
    store = PartStore(tmp_path, {"runs": 2})
    rows = [{"run": 1, "k": 0.1, "status": "ok", "error": None, "warnings": None,
             "v.settling_time": math.nan, "v.dist_final": 1.0000000000000002e-300},
            {"run": 0, "k": 0.3, "status": "error", "error": "bad", "warnings": None}]
    store.write(0, rows)
    assert store.done() == {0}
    back = store.rows([0])
    assert [r["run"] for r in back] == [0, 1]
    assert back[1]["v.dist_final"] == 1.0000000000000002e-300
    assert math.isnan(back[1]["v.settling_time"])
    table = assemble(back, ["k"])
    assert table.column_names == ["run", "k", "status", "error", "warnings",
                                  "v.settling_time", "v.dist_final"]
    assert table.column("v.dist_final").to_pylist() == [None, 1.0000000000000002e-300]
    PartStore(tmp_path, {"runs": 2})  # the same sweep: accepted (resume)
    with pytest.raises(SpecError, match="holds another sweep"):
        PartStore(tmp_path, {"runs": 3})


def test_a_damaged_manifest_is_named_as_such(tmp_path):
    PartStore(tmp_path, {"runs": 2}).ensure()
    (tmp_path / ".sweep" / "manifest.json").write_text("{bad", encoding="utf-8")
    with pytest.raises(SpecError, match=r"manifest.json is damaged \(not readable JSON\)"):
        PartStore(tmp_path, {"runs": 2})


def test_a_damaged_part_is_set_aside_and_its_chunk_runs_again(tmp_path):
    store = PartStore(tmp_path, {"runs": 2})
    store.write(0, [{"run": 0, "status": "ok"}])
    store.write(1, [{"run": 1, "status": "ok"}])
    store._part(1).write_text("{bad", encoding="utf-8")
    assert store.done() == {0}
    assert store._part(1).with_name("000001.json.corrupt").read_text() == "{bad"
    assert not store._part(1).exists()


# --------------------------------------------------------------------------- the CLI: errors


@pytest.mark.parametrize(("argv", "expected"), [
    (["--vary", "agents.vehicle.initial_stat.0=0:1:2"],
     'error: --vary agents.vehicle.initial_stat.0: unknown key \'initial_stat\' in '
     'agents.vehicle; did you mean "initial_state"? (keys there: model, initial_state,'),
    (["--vary", "agents.vehicel.speed=0:1:2"],
     "error: --vary agents.vehicel.speed: unknown agent 'vehicel'; did you mean \"vehicle\"? "
     "(agents: vehicle, arm)"),
    (["--vary", "agents.vehicle.initial_state.4=0:1:2"],
     "error: --vary agents.vehicle.initial_state.4: index 4 is out of range: "
     "agents.vehicle.initial_state has 4 values [0.7, 0.0, 1.5707963, 0.1] (indexes 0..3)"),
    (["--vary", "agents.vehicle.initial_state=0:1:2"],
     "error: --vary agents.vehicle.initial_state: agents.vehicle.initial_state is a list "
     "[0.7, 0.0, 1.5707963, 0.1], not a number; vary one of its values, e.g. "
     "agents.vehicle.initial_state.0"),
    (["--vary", "agents.vehicle.curve=0:1:2"],
     "error: --vary agents.vehicle.curve: agents.vehicle.curve is a table, not a number with "
     "keys type, a, b, center, implicit"),
    (["--vary", "sync.pacer=0:1:2"],
     "error: --vary sync.pacer: sync.pacer is \"arm\", not a number"),
    (["--vary", "agents.arm.plant.m22=0.4:0.6:3"],
     "error: --vary agents.arm.plant.m22: unknown arm4 plant parameter 'm22'; did you mean "
     "\"m2\"? (parameters: d1, l2, l3, l4, m2, m3, m4, m_tool, I1, g)"),
    (["--vary", "sync.alpha=a:1:2"],
     "error: --vary: expected START as a finite number, got 'a'"),
    (["--vary", "sync.alpha=0.1:0.9:0"],
     "error: --vary: expected N, the number of grid points, as an integer >= 1 for "
     "sync.alpha, got '0'"),
    (["--vary", "sync.alpha=0.1:0.9:2.5"],
     "error: --vary: expected N, the number of grid points, as an integer >= 1 for "
     "sync.alpha, got '2.5'"),
    (["--vary", "sync.alpha=0.9:0.1:3"],
     "error: --vary: expected START < STOP for sync.alpha, got 0.9:0.1 (write the range from "
     "low to high; a single value is V:V:1)"),
    (["--vary", "sync.alpha=0.9:0.1", "--random", "5"],
     "error: --vary: expected START < STOP for sync.alpha"),
    (["--vary", "sync.alpha=0.1:0.9"],
     "error: --vary: expected KEY=START:STOP:N for sync.alpha, got '0.1:0.9' (N = number of "
     "grid points)"),
    (["--vary", "sync.alpha"],
     "error: --vary: expected KEY=START:STOP:N, e.g. agents.vehicle.initial_state.0=0.5:0.7:11, "
     "got 'sync.alpha'"),
    (["--vary", "sync.alpha=0.1:0.9:2", "--vary", "sync.alpha=0.2:0.3:2"],
     "error: --vary: sync.alpha is varied twice"),
    ([], "error: --vary: expected at least one --vary KEY=START:STOP:N (or the name of a "
         "bundled sweep, see syncpath sweeps)"),
    (["--vary", "sync.alpha=0.1:0.9:2", "--random", "0"],
     "error: --random: expected an integer >= 1, got '0'"),
    (["--vary", "sync.alpha=0.1:0.9:2", "--seed", "3"],
     "error: --seed: --seed only applies to --random N samples"),
    (["--vary", "sync.alpha=0.1:0.9:2", "--workers", "0"],
     "error: --workers: expected an integer >= 1, got '0'"),
    (["--vary", "sync.alpha=0.1:0.9:2", "--scheduler", "not an address"],
     "error: --scheduler: expected a Dask scheduler address tcp://HOST:PORT (e.g. "
     "tcp://127.0.0.1:8786), got 'not an address'"),
    (["--vary", "sync.alpha=0.1:0.9:2", "--scheduler", "tcp://127.0.0.1:99999"],
     "error: --scheduler: port 99999 out of range 1..65535"),
    (["--vary", "sync.alpha=0.1:0.9:2", "--scheduler", "udp://127.0.0.1:8786"],
     "error: --scheduler: unsupported protocol 'udp'"),
    (["--vary", "sync.alpha=0.1:0.9:2", "--scheduler", "tcp://" + "a" * 64 + ":8786"],
     "error: --scheduler: invalid host name 'aaaa"),
    (["--vary", "sync.alpha=0.1:0.9:2", "--scheduler", "tcp://a..b:8786"],
     "error: --scheduler: invalid host name 'a..b'"),
    (["--vary", "sync.alpha=0.1:0.9:2", "--workers", "1000000"],
     "error: --workers: expected a number of worker processes in [1, 256]"),
    (["--vary", "agents.vehicle.initial_state.0=-1e308:1e308:3"],
     "error: --vary: the range -1e+308:1e+308 of agents.vehicle.initial_state.0 is too wide"),
    (["--vary", "sync.alpha=0.1:0.9:2", "--out", ""],
     "error: --out: expected a directory name, got an empty one"),
    (["--vary", "sync.alpha=0.1:0.9:5", "--random", "5"],
     "error: --vary: expected KEY=START:STOP with --random (the number of samples is --random's "
     "N), got sync.alpha=0.1:0.9:5; drop the ':5'"),
    (["--vary", "sync.alpha=0.1:0.9", "--vary", "sync.error_gains.0=-2:-1:1", "--random", "5"],
     "error: --vary: expected KEY=START:STOP with --random (the number of samples is --random's "
     "N), got sync.error_gains.0=-2:-1:1; drop the ':1'"),
    (["--vary", "sync.phase_rate=0.1:1:3"],
     "error: --vary sync.phase_rate: sync.phase_rate cannot be varied in this scenario: setting "
     "it to any value makes the scenario invalid (sync.phase_rate: phase_rate belongs to the "
     "graph form"),
])
def test_invalid_sweeps_exit_2_with_one_error_line(argv, expected, capsys, tmp_path):
    out = tmp_path / "out"
    assert main(["sweep", "default", "--out", str(out), *argv]) == 2
    assert _one_error(capsys).startswith(expected)
    assert not out.exists()  # nothing was written


@pytest.mark.parametrize(("key", "expected"), [
    ("sync.rate=100:1000:3",
     'error: --vary sync.rate: the scenario has no [sync] table, so sync.rate cannot be varied '
     '(a [sync] with only rate in it is invalid: sync.type: missing required key; expected '
     '"none", "velocity" or "position"); add a [sync] table to the scenario first'),
    ("sync.error_gains.1=-2:-1:2",
     "error: --vary sync.error_gains.1: the scenario has no [sync] table, so "
     "sync.error_gains.1 cannot be varied (a [sync] with only error_gains.1 in it is invalid: "
     "sync.type: missing required key"),
])
def test_a_key_whose_table_the_scenario_lacks_is_refused_up_front(key, expected, capsys,
                                                                   tmp_path):
    """One agent, no [sync]: every run would be an error row; refused before any run."""
    base = tmp_path / "alone.toml"
    base.write_text(toml_text(ellipse_data()), encoding="utf-8")
    out = tmp_path / "out"
    assert main(["sweep", str(base), "--vary", "agents.vehicle.initial_state.0=0.5:0.7:2",
                 "--vary", key, "--out", str(out)]) == 2
    assert _one_error(capsys).startswith(expected)
    assert not out.exists()


def test_keys_the_file_does_not_set_but_can_take_are_still_accepted():
    """The up-front check is value-independent: defaults, optional keys, tables that may be
    empty, and ranges whose first point is invalid (those stay error rows) all plan."""
    alone = ellipse_data()
    p = plan(alone, ["agents.vehicle.plant.track=0.4:0.6:2"])  # no plant table in the file
    assert apply(p["data"], p["base"], {"agents.vehicle.plant.track": 0.5})[
        "agents"]["vehicle"]["plant"] == {"track": 0.5}
    for scenario, vary in [
        ("velocity-sync", "sync.rate=100:1000:3"),         # optional, unset in the file
        ("default", "sync.error_gains.0=-2:-1:2"),         # a default list of [sync]
        ("default", "sync.alpha=0:1:5"),                   # alpha = 0 and 1: error rows
        ("default", "agents.arm.plant.m2=0.4:0.6:3"),      # a plant parameter
        ("default", "simulation.control_rate=100:200:2"),  # optional, unset
    ]:
        assert len(plan(scenario, [vary])["points"]) >= 2, vary
    with pytest.raises(SpecError, match=r"no \[sync\] table, so sync\.alpha cannot be varied"):
        plan(alone, {"sync.alpha": (0.2, 0.8, 3)})


# --------------------------------------------------------------------------- keys of edges


def _tree() -> dict:
    """team-tree's data: [sync] sets alpha = 0.5 and error_gains = [-2, -3], its two edges
    (vehicle -> arm finite-time, vehicle -> vehicle2 linear) set neither."""
    from syncpath.scenario import bundled

    return bundled.read("team-tree")


def _edges_of(data: dict) -> list:
    """The edges the schema makes of ``data`` (what the run's graph is built from)."""
    from syncpath.scenario.schema import validate_scenario

    return list(validate_scenario(data).graph_spec().edges)


def test_an_edge_key_the_file_sets_is_varied():
    from syncpath.scenario.schema import load_scenario

    data = _tree()
    data["sync"]["edges"][0]["alpha"] = 0.3
    data["sync"]["edges"][1]["error_gains"] = [-1.0, -4.0]
    # a Scenario as well as the file's data (its edges are written with "from", not "from_")
    for source in (data, load_scenario(data)):
        p = plan(source, ["sync.edges[0].alpha=0.2:0.6:3", "sync.edges.1.error_gains.0=-3:-1:2"])
        assert p["keys"] == ["sync.edges.0.alpha", "sync.edges.1.error_gains.0"]
        out = apply(p["data"], p["base"], {"sync.edges.0.alpha": 0.4,
                                           "sync.edges.1.error_gains.0": -2.5})
        assert out["sync"]["edges"][0]["alpha"] == 0.4
        assert out["sync"]["edges"][1]["error_gains"] == [-2.5, -4.0]
        e0, e1 = _edges_of(out)
        assert (e0.alpha, e1.error_gains) == (0.4, (-2.5, -4.0))


def test_an_edge_key_the_file_does_not_set_takes_syncs_value_and_sets_it_on_that_edge():
    data = _tree()
    p = plan(data, ["sync.edges.0.alpha=0.2:0.8:2"])  # was: unknown key 'alpha' in sync.edges.0
    runs = [apply(p["data"], p["base"], {"sync.edges.0.alpha": a}) for a, in p["points"]]
    assert [r["sync"]["edges"][0]["alpha"] for r in runs] == [0.2, 0.8]
    assert all("alpha" not in r["sync"]["edges"][1] and r["sync"]["alpha"] == 0.5 for r in runs)
    # the run uses it: edge 0's alpha follows the sweep, edge 1 keeps [sync]'s
    assert [[e.alpha for e in _edges_of(r)] for r in runs] == [[0.2, 0.5], [0.8, 0.5]]
    # a list the edge does not set is [sync]'s; an optional number of a leaderless ring
    p = plan(data, ["sync.edges.1.error_gains.0=-3:-1:2"])
    out = apply(p["data"], p["base"], {"sync.edges.1.error_gains.0": -1.0})
    assert [e.error_gains for e in _edges_of(out)] == [(-2.0, -3.0), (-1.0, -3.0)]
    p = plan("team-ring", ["sync.edges.2.offset=0:1:2"])
    out = apply(p["data"], p["base"], {"sync.edges.2.offset": 1.0})  # a whole lap round
    assert [e.offset for e in _edges_of(out)] == [0.0, 0.0, 1.0]


def test_apply_of_an_edge_key_changes_that_edge_only():
    data = _tree()
    p = plan(data, ["sync.edges.0.error_gains.1=-4:-1:2"])
    out = apply(p["data"], p["base"], {"sync.edges.0.error_gains.1": -1.5})
    want = _tree()
    want["sync"]["edges"][0]["error_gains"] = [-2.0, -1.5]  # k_e1 of [sync], k_e2 varied
    assert out == want
    assert data == _tree()  # not modified


@pytest.mark.parametrize(("scenario", "key", "expected"), [
    ("team-tree", "sync.edges.2.alpha",
     "error: --vary sync.edges.2.alpha: index 2 is out of range: sync.edges has 2 edges "
     "(indexes 0..1: 0 vehicle -> arm, 1 vehicle -> vehicle2)"),
    ("team-tree", "sync.edges.first.alpha",
     "error: --vary sync.edges.first.alpha: sync.edges is a list of 2 edges: expected an "
     "index 0..1 after it, got 'first'"),
    ("team-tree", "sync.edges.1.communication",
     'error: --vary sync.edges.1.communication: sync.edges.1.communication is "full", not a '
     "number"),
    ("team-tree", "sync.edges.0.from",
     'error: --vary sync.edges.0.from: sync.edges.0.from is "vehicle", not a number'),
    ("network-tree", "sync.edges.0.constraint",
     "error: --vary sync.edges.0.constraint: sync.edges.0.constraint is not a number (it is "
     'unset and takes an expression in s, L1, L2, e.g. "L2/L1*s")'),
    ("team-tree", "sync.edges.0.alfa",
     "error: --vary sync.edges.0.alfa: unknown key 'alfa' in sync.edges.0; did you mean "
     '"alpha"? (keys there: from, to, constraint, controller, error_gains, alpha, gains, '
     "offset, communication, network)"),
    ("team-tree", "sync.edges.0.offset",
     "error: --vary sync.edges.0.offset: sync.edges.0.offset cannot be varied in this "
     "scenario: setting it, even to its current value 0.0, makes the scenario invalid "
     "(sync.edges[0].offset: has no effect in a leader tree"),
])
def test_invalid_edge_keys_exit_2_with_one_error_line(scenario, key, expected, capsys,
                                                      tmp_path):
    out = tmp_path / "out"
    assert main(["sweep", scenario, "--vary", f"{key}=0.2:0.5:3", "--out", str(out)]) == 2
    assert _one_error(capsys).startswith(expected)
    assert not out.exists()


def test_random_takes_no_n_per_key():
    with pytest.raises(SpecError, match=r"expected KEY=START:STOP with --random .* got "
                                        r"sync\.alpha=0\.2:0\.8:4; drop the ':4'"):
        parse_vary("sync.alpha=0.2:0.8:4", random=True)
    with pytest.raises(SpecError, match=r"vary\['sync\.alpha'\]: expected \(START, STOP\) with "
                                        r"random \(the number of samples is random's\), got "
                                        r"\(0\.2, 0\.8, 4\)"):
        plan("default", {"sync.alpha": (0.2, 0.8, 4)}, random=3)
    with pytest.raises(SpecError, match="drop the ':4'"):
        plan("default", {"sync.alpha": "0.2:0.8:4"}, random=3)
    assert len(plan("default", {"sync.alpha": (0.2, 0.8)}, random=3)["points"]) == 3


def test_unreachable_scheduler_fails_fast(capsys, tmp_path):
    import time

    port = free_port()  # nothing listens there
    t0 = time.monotonic()
    rc = main(["sweep", "default", "--vary", "sync.alpha=0.1:0.9:2", "--out",
               str(tmp_path / "o"), "--scheduler", f"127.0.0.1:{port}"])
    elapsed = time.monotonic() - t0
    assert rc == 2
    assert not (tmp_path / "o").exists()  # nothing written
    assert _one_error(capsys).startswith(
        f"error: --scheduler: cannot reach a Dask scheduler at tcp://127.0.0.1:{port} within "
        "5 s")
    assert elapsed < 60  # bounded (the connection timeout is 5 s), not a speed assertion


def _server(reply: bytes | None):
    """A loopback server in a thread: accepts up to 4 connections (20 s at most), sends
    ``reply`` (or nothing) on each and closes it after at most 2 s."""
    import socket
    import threading

    srv = socket.create_server(("127.0.0.1", 0))
    srv.settimeout(20.0)

    def serve():
        for _ in range(4):
            try:
                conn, _ = srv.accept()
            except OSError:
                break
            with conn:
                if reply:
                    conn.sendall(reply)
                conn.settimeout(2.0)
                try:
                    conn.recv(1 << 16)
                except OSError:
                    pass
        srv.close()

    threading.Thread(target=serve, daemon=True).start()
    return srv.getsockname()[1]


def test_a_server_that_waits_for_a_request_is_not_taken_for_a_scheduler():
    """An HTTP server (the dashboard's port, say) sends nothing first: refused, instead of
    Dask's client reading its reply as frames of any length (it hung)."""
    from syncpath.sweep.runner import probe_scheduler

    port = _server(None)
    with pytest.raises(SpecError, match=r"sent nothing within 0\.5 s: not a Dask scheduler"):
        probe_scheduler(f"tcp://127.0.0.1:{port}", timeout=0.5)


@pytest.mark.parametrize(("reply", "words"), [
    ((1 << 40).to_bytes(8, "little"), "its first message announces 1099511627776 bytes"),
    ((8).to_bytes(8, "little") + b"\xff" * 7, "sent only part of a 8-byte first message"),
])
def test_a_server_that_sends_garbage_and_holds_on_is_refused_in_time(reply, words):
    """A server that sends bytes that are not a Dask handshake and then keeps the
    connection open: Dask's client read them as the length of a frame and waited as long
    as the server held on (a sweep hung). The probe reads the first message, bounded in
    size and time."""
    import time

    from syncpath.sweep.runner import probe_scheduler

    port = _server(reply)
    t0 = time.monotonic()
    with pytest.raises(SpecError, match="is not a Dask scheduler") as info:
        probe_scheduler(f"tcp://127.0.0.1:{port}", timeout=0.5)
    assert words in str(info.value)
    assert time.monotonic() - t0 < 1.9  # the server holds on for 2 s


def test_a_server_of_another_protocol_is_one_error_line(capsys, tmp_path):
    port = _server(b"SSH-2.0-OpenSSH_8.9\r\n" + b"\xff" * 64)
    rc = main(["sweep", "default", "--vary", "sync.alpha=0.1:0.9:2", "--out",
               str(tmp_path / "o"), "--scheduler", f"127.0.0.1:{port}"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(
        f"error: --scheduler: the server at tcp://127.0.0.1:{port} is not a Dask scheduler"), err


def test_bundled_sweep_with_vary_and_unknown_name(capsys, tmp_path):
    assert main(["sweep", "ellipse-roa", "--vary", "sync.alpha=0.1:0.9:2", "--out",
                 str(tmp_path / "o")]) == 2
    assert _one_error(capsys).startswith("error: --vary: 'ellipse-roa' is a bundled sweep")
    assert main(["sweep", "ellipse-ro", "--vary", "sync.alpha=0.1:0.9:2"]) == 2
    assert "did you mean" in _one_error(capsys)


def test_an_existing_table_of_another_sweep_is_not_overwritten(capsys, tmp_path):
    (tmp_path / "sweep.parquet").write_bytes(b"mine")
    assert main(["sweep", "default", "--vary", "sync.alpha=0.1:0.9:2", "--out",
                 str(tmp_path)]) == 2
    assert "was not written by this sweep" in _one_error(capsys)
    assert (tmp_path / "sweep.parquet").read_bytes() == b"mine"


def test_sweeps_lists_the_studies(capsys):
    assert main(["sweeps"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [ln.split()[0] for ln in out] == list(studies.names())
    assert set(studies.names()) >= {"ellipse-roa", "arm-reachable-starts",
                                    "arm-mass-sensitivity", "sync-gains"}


@pytest.mark.parametrize("name", studies.names())
def test_every_study_resolves(name):
    from syncpath.scenario import bundled as scenarios

    s = studies.study(name)
    p = plan(s["scenario"], s["vary"], random=s["random"], seed=s["seed"])
    assert 1 <= len(p["points"]) <= 5000
    assert name not in scenarios.names()  # one name, one meaning for `syncpath sweep NAME`


# --------------------------------------------------------------------------- figures


def _table(rows):
    import pandas as pd

    return pd.DataFrame(rows)


def test_heatmap_places_values_and_marks_failed_and_missing_cells():
    from syncpath.sweep.figures import heatmap

    rows = []
    for i, (x, y) in enumerate([(0.0, 10.0), (1.0, 10.0), (0.0, 20.0), (1.0, 20.0)]):
        rows.append({"run": i, "kx": x, "ky": y, "status": "error" if i == 3 else "ok",
                     "a.settling_time": [1.0, math.nan, 3.0, None][i]})
    fig = heatmap(_table(rows), ["kx", "ky"], "a.settling_time")
    codes, values = fig.axes[0].collections  # status layer, then the values
    # rows of the matrix are ky (10, 20), columns kx (0, 1)
    np.testing.assert_array_equal(np.ma.filled(values.get_array(), -1).reshape(2, 2),
                                  [[1.0, -1], [3.0, -1]])
    # 1 = failed run (light grey), 2 = no value (never settled, dark grey)
    np.testing.assert_array_equal(np.ma.filled(codes.get_array(), 0).reshape(2, 2),
                                  [[0, 2], [0, 1]])


def test_poles_figure_uses_the_slowest_root():
    from syncpath.sweep.figures import poles_figure

    # s^2 + 4 s + 0.5: roots -2 +- sqrt(3.5); the slowest is -0.1292 1/s
    df = _table([{"run": 0, "k1": -0.5, "k2": -4.0, "status": "ok",
                  "sync.settling_time": 30.0}])
    fig = poles_figure(df, "k1", "k2")
    est = fig.axes[0].collections[0].get_offsets()[0][0]
    assert est == pytest.approx(math.log(50.0) / (2.0 - math.sqrt(3.5)), rel=1e-12)


def test_syncpath_sweep_is_the_function():
    import syncpath

    with pytest.raises(SpecError, match=r"--vary agents\.vehicle\.initial_stat\.0: unknown key"):
        syncpath.sweep("default", vary=["agents.vehicle.initial_stat.0=0:1:2"])
    with pytest.raises(SpecError, match=r"vary\['sync.alpha'\]: expected a tuple"):
        syncpath.sweep("default", vary={"sync.alpha": (0.1, 0.2)})


@pytest.mark.parametrize("kwargs, message", [
    ({"vary": None}, r"vary: expected a mapping \{KEY: \(START, STOP, N\)\} or a list"),
    ({"vary": [3]}, "vary: expected a mapping"),
    ({"vary": {"sync.alpha": (0.2, 0.8, 2)}, "chunk_size": "a"},
     "chunk_size: expected a chunk size as an integer >= 1, got 'a'"),
    ({"vary": {"sync.alpha": (0.2, 0.8, 2)}, "chunk_size": 2.5}, "got 2.5"),
])
def test_python_sweep_arguments_of_the_wrong_kind_name_themselves(kwargs, message):
    with pytest.raises(SpecError, match=message):
        plan("default", **{"random": None, "seed": 0, "chunk_size": None, **kwargs})
