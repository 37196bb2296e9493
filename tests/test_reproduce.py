"""syncpath reproduce: a quick run's report, JSON and figures; the CLI's exit codes."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from syncpath import reproduce
from syncpath.control.transversal import linear_response
from syncpath.reproduce import experiments as xp
from syncpath.reproduce import thesis_values as tv
from syncpath.sim.metrics import settling_time as contract_settling_time

PNG = b"\x89PNG\r\n\x1a\n"

#: MATH_NOTES.md 3, "actual length" column.
MATH_NOTES_LENGTHS = {
    "6.2.1 velocity sync, vehicle": 2.906534,
    "6.2.1 velocity sync, arm": 3.162220,
    "6.2.2 linear constraint, vehicle (L_u)": 2.101004,
    "6.2.2 linear constraint, arm (L_r)": 1.689115,
    "6.2.2 nonlinear constraint, vehicle (L_u)": 2.906534,
    "6.2.2 nonlinear constraint, arm (L_r)": 2.663667,
}

EXPERIMENT_KEYS = ["path_following", "phase_portrait", "velocity_sync", "linear_constraint",
                   "nonlinear_constraint", "curve_lengths", "limacons"]


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    lines: list[str] = []
    data = reproduce.run(out, quick=True, progress=lines.append)
    return out, data, lines


def _links(md: str) -> list[str]:
    return re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", md)


def _without_timing(d: dict) -> dict:
    return {k: v for k, v in d.items() if k != "timing_s"}


def _github_anchors(md: str) -> set[str]:
    """The anchors GitHub gives the headings of ``md``: the heading text without inline
    markup, lower case, characters other than letters, digits, ``_``, ``-`` and spaces
    dropped, spaces as ``-``; a repeated anchor gets ``-1``, ``-2``, ... appended."""
    seen: dict[str, int] = {}
    out: set[str] = set()
    fenced = False
    for line in md.splitlines():
        if line.startswith("```"):
            fenced = not fenced
            continue
        m = re.match(r"^#{1,6}\s+(.*?)\s*$", line)
        if fenced or m is None:
            continue
        text = re.sub(r"[`*]", "", m.group(1)).lower()
        slug = re.sub(r"[^\w\- ]", "", text).replace(" ", "-")
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def test_progress_lines(quick):
    _, _, lines = quick
    n = len(xp.EXPERIMENTS) + 1
    assert len(lines) == n
    for k, line in enumerate(lines, start=1):
        assert re.fullmatch(rf"\[{k}/{n}\] .+ \.\.\. \d+\.\d s", line), line
    assert lines[2].startswith("[3/8] velocity synchronization (6.2.1) ... ")


def test_report_has_a_section_per_experiment_and_the_tables(quick):
    out, data, _ = quick
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "**Quick run.**" in md
    assert list(data["experiments"]) == EXPERIMENT_KEYS
    for k, e in enumerate(data["experiments"].values(), start=1):
        assert f"\n## {k}. {e['title']} (thesis {e['thesis_section']})\n" in md
        for table in e["tables"]:
            assert f"**{table['title']}**" in md
            header = "| " + " | ".join(c.replace("|", "\\|") for c in table["columns"]) + " |"
            assert header in md
        for d in e["differences"]:
            assert d["explanation"] in md
    for title in ("Table 5.1, path error: 2% settling time",
                  "Table 5.1, path error: steady-state error",
                  "Table 5.2, orientation error: 2% settling time",
                  "Table 5.2, orientation error: steady-state error"):
        block = md.split(f"**{title}**", 1)[1].split("\n\n", 2)[1]
        rows = [ln for ln in block.splitlines() if ln.startswith("| (")]
        assert len(rows) == 5, title
    # every number of Tables 5.1 and 5.2, as printed in the thesis, is in the report
    for row in (*tv.TABLE_5_1, *tv.TABLE_5_2):
        assert row.initial_condition in md
        for x in (row.settling_regular, row.settling_singular):
            assert f"{x:.2f} s" in md
        for x in (row.steady_regular, row.steady_singular):
            assert f"{x:.2e}" in md


def test_every_figure_referenced_exists_and_is_png(quick):
    out, data, _ = quick
    md = (out / "report.md").read_text(encoding="utf-8")
    links = _links(md)
    assert len(links) == len(set(links)) >= 12
    assert set(links) == set(data["figures"])
    for name in ("fig_4_2.png", "fig_5_1.png", "fig_5_2.png", "fig_5_3.png", "fig_5_6.png",
                 "fig_6_2.png", "fig_6_3.png", "fig_6_4.png", "fig_6_5.png", "fig_6_6.png",
                 "fig_6_7.png", "fig_6_8.png"):
        assert name in links
    for link in links:
        assert "/" not in link  # relative, next to report.md
        assert (out / link).read_bytes()[:8] == PNG


def test_every_internal_link_of_the_report_resolves(quick):
    out, data, _ = quick
    md = (out / "report.md").read_text(encoding="utf-8")
    anchors = _github_anchors(md)
    targets = re.findall(r"\]\(([^)\s]+)\)", md)
    internal = [t for t in targets if t.startswith("#")]
    # the contents list links every experiment's section
    assert len(internal) >= len(data["experiments"])
    for target in targets:
        assert "://" not in target, target  # the report links nothing outside its directory
        if target.startswith("#"):
            assert target[1:] in anchors, target
        else:
            assert (out / target).is_file(), target


def test_json_parses_and_holds_every_thesis_number(quick):
    out, data, _ = quick
    js = json.loads((out / "reproduce.json").read_text(encoding="utf-8"))
    assert js == data
    assert js["quick"] is True and js["horizon_factor"] == pytest.approx(0.1)
    th = js["experiments"]["path_following"]["thesis"]
    for key, table in (("table_5_1", tv.TABLE_5_1), ("table_5_2", tv.TABLE_5_2)):
        for got, row in zip(th[key], table, strict=True):
            assert got["initial_condition"] == row.initial_condition
            assert got["x0"] == pytest.approx(list(row.x0))
            for field in ("settling_regular", "settling_singular", "steady_regular",
                          "steady_singular"):
                assert got[field] == getattr(row, field)
        assert js["thesis_values"][key] == th[key]
    stated = [s.value for s in tv.STATED_LENGTHS]
    assert stated == [2.1010, 1.6891, 2.9065, 3.1622]
    assert [s["value"] for s in js["thesis_values"]["stated_lengths"]] == stated
    curves = js["experiments"]["curve_lengths"]["results"]["curves"]
    assert [c["stated"] for c in curves if c["stated"] is not None] == stated
    # our numbers beside them: every table row has our settling times and steady states
    rows = js["experiments"]["path_following"]["results"]["rows"]
    assert len(rows) == 5
    for r in rows:
        for law in ("regular", "singular"):
            for err in ("path_error", "orientation_error"):
                m = r[law][err]
                assert math.isfinite(m["steady_state"]["final"])
                assert "settling_time" in m
    for e in js["experiments"].values():
        assert e["summary"] and e["differences"]
        for d in e["differences"]:
            assert d["topic"] and len(d["explanation"]) > 80
        for s in e["scenarios"]:
            assert s["settings"]["name"] == s["name"]


def test_computed_lengths_match_math_notes(quick):
    _, data, _ = quick
    curves = data["experiments"]["curve_lengths"]["results"]["curves"]
    assert [c["curve"] for c in curves] == list(MATH_NOTES_LENGTHS)
    for c in curves:
        assert abs(c["length"] - MATH_NOTES_LENGTHS[c["curve"]]) < 1e-6, c["curve"]
        assert abs(c["quadrature"] - c["length"]) < 1e-9, c["curve"]
    arm621 = curves[1]["length"]
    assert abs(arm621 - 3.1622) < 5e-5  # the stated 3.1622 belongs to the 6.2.1 curve
    assert abs(curves[5]["length"] - 3.1622) > 0.4


def _circle_errors(x0):
    x1, x2, x3, x4 = x0
    return x1 * x1 + x2 * x2 - 1.0, 2.0 * x4 * (x1 * math.cos(x3) + x2 * math.sin(x3))


@pytest.mark.parametrize("row", tv.TABLE_5_1, ids=[r.initial_condition for r in tv.TABLE_5_1])
def test_analytic_settling_time_equals_linear_response(row):
    K1 = K2 = -1.0
    xi0, xid0 = _circle_errors(row.x0)
    t = np.linspace(0.0, 40.0, 400001)
    y = linear_response(K1, K2, xi0, xid0, t)
    ts = xp.analytic_settling_time(K1, K2, xi0, xid0)
    assert ts is not None
    assert abs(ts - contract_settling_time(t, y)) < 1e-6
    assert abs(ts - xp.settling_time(t, y)) < 1e-6
    assert abs(float(linear_response(K1, K2, xi0, xid0, ts))) == pytest.approx(
        0.02 * np.max(np.abs(y)), rel=1e-9)
    # the orientation error: the derivative, which solves the same equation
    yd = linear_response(K1, K2, xid0, K1 * xi0 + K2 * xid0, t)
    assert np.allclose(np.gradient(y, t)[1:-1], yd[1:-1], atol=1e-7)
    td = xp.analytic_settling_time(K1, K2, xi0, xid0, derivative=True)
    assert abs(td - xp.settling_time(t, yd)) < 1e-6


def test_table_rows_use_the_analytic_settling_times(quick):
    _, data, _ = quick
    rows = data["experiments"]["path_following"]["results"]["rows"]
    for r, th in zip(rows, tv.TABLE_5_1, strict=True):
        xi0, xid0 = _circle_errors(th.x0)
        assert r["xi1_0"] == pytest.approx(xi0, abs=1e-15)
        a = r["regular"]["path_error"]["analytic_settling_time"]
        assert a == pytest.approx(xp.analytic_settling_time(-1.0, -1.0, xi0, xid0), abs=1e-12)
        # the simulated (5.1) loop is exactly linear: it settles at the analytic time
        assert r["regular"]["path_error"]["settling_time"] == pytest.approx(a, abs=1e-3)
        assert r["regular"]["path_error"]["max_deviation_from_analytic"] < 1e-8


def test_settling_time_of_peak():
    t = np.linspace(0.0, 10.0, 1001)
    assert xp.settling_time(t, np.zeros_like(t)) is None
    assert xp.settling_time(t, np.ones_like(t)) is None  # never enters the band
    s = t * np.exp(-t)  # starts at 0, peaks at t = 1
    ts = xp.settling_time(t, s)
    assert abs(ts * math.exp(-ts) - 0.02 * math.exp(-1.0)) < 1e-5
    ss = xp.steady_state(t, s)
    assert ss["final"] == s[-1] and ss["tail_start"] == pytest.approx(9.0)


def test_cli_quick_writes_into_dir_and_keeps_other_files(tmp_path, capsys, quick):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine", encoding="utf-8")
    (out / "report.md").write_text("old", encoding="utf-8")
    assert reproduce.main(["--out", str(out), "--quick"]) == 0
    cap = capsys.readouterr()
    assert "error:" not in cap.err
    assert re.search(r"^\[3/8\] velocity synchronization \(6\.2\.1\) \.\.\. \d+\.\d s$", cap.err,
                     re.MULTILINE)
    assert cap.out.startswith(f"wrote {out}/report.md")
    assert (out / "notes.txt").read_text(encoding="utf-8") == "mine"
    md = (out / "report.md").read_text(encoding="utf-8")
    assert md.startswith("# Reproduction")
    for link in _links(md):
        assert (out / link).read_bytes()[:8] == PNG
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no temporary directory left
    # reruns give identical numbers, a byte-identical report.md and identical figures
    js = json.loads((out / "reproduce.json").read_text(encoding="utf-8"))
    assert _without_timing(js) == _without_timing(quick[1])
    first = quick[0]
    assert md == (first / "report.md").read_text(encoding="utf-8")
    for link in _links(md):
        assert (out / link).read_bytes() == (first / link).read_bytes(), link


def test_cli_creates_a_new_dir(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(xp, "EXPERIMENTS", xp.EXPERIMENTS[-1:])  # lengths only: fast
    out = tmp_path / "a" / "b"
    assert reproduce.main(["--out", str(out)]) == 0
    assert (out / "report.md").is_file() and (out / "reproduce.json").is_file()
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["b"]
    assert "[2/2] report.md and reproduce.json" in capsys.readouterr().err


def test_cli_out_is_a_file_exits_2_and_leaves_it(tmp_path, capsys):
    f = tmp_path / "results"
    f.write_text("keep me", encoding="utf-8")
    assert reproduce.main(["--out", str(f)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")
    assert "--out" in err[0] and "not a directory" in err[0]
    assert f.read_text(encoding="utf-8") == "keep me"
    assert [p.name for p in tmp_path.iterdir()] == ["results"]


@pytest.mark.parametrize("argv", [["--out"], ["--bogus"], ["extra"], ["--out", ""]])
def test_cli_usage_errors_exit_2(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert reproduce.main(argv) == 2
    assert list(tmp_path.iterdir()) == []
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")


def test_cli_under_a_file_exits_2(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x", encoding="utf-8")
    assert reproduce.main(["--out", str(f / "sub")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: --out: ")


def test_cli_failure_leaves_dir_untouched(tmp_path, monkeypatch, capsys):
    def boom(out_dir, *, quick=False):
        (Path(out_dir) / "fig_5_1.png").write_bytes(b"partial")
        raise RuntimeError("broken")

    monkeypatch.setattr(xp, "EXPERIMENTS", (("failing", boom),))
    out = tmp_path / "out"
    out.mkdir()
    (out / "fig_5_1.png").write_bytes(b"old")
    assert reproduce.main(["--out", str(out)]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err[-1] == "error: internal error: RuntimeError: broken"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert [p.name for p in out.iterdir()] == ["fig_5_1.png"]
    assert (out / "fig_5_1.png").read_bytes() == b"old"


def test_run_requires_an_existing_directory(tmp_path):
    with pytest.raises(NotADirectoryError):
        reproduce.run(tmp_path / "missing", quick=True, progress=None)


# --------------------------------------------------------------------------- corrections


def _experiment(data, key):
    return data["experiments"][key]


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def test_table_5_1_discussion_shows_what_reproduces_the_thesis(quick):
    out, data, _ = quick
    e = _experiment(data, "path_following")
    search = e["results"]["settling_search"]
    cands = {c["key"]: c for c in search["candidates"]}
    rows = e["results"]["rows"]
    # the thesis's on-curve tangential row leaves the loop exactly linear: the times are
    # the analytic ones (1e-3 s: linear interpolation between 0.01 s samples of a loop that
    # follows the linear response to 1e-10 m^2)
    assert search["max_deviation_thesis_row"] < 1e-8
    for k, r in enumerate(rows):
        a = r["regular"]["path_error"]["analytic_settling_time"]
        assert cands["thesis_row"]["path"][k] == pytest.approx(a, abs=1e-3)
        assert cands["exact"]["path"][k] == pytest.approx(a, abs=1e-12)
    # a 1% band: exact values of the analytic response (8.78 s / 8.17 s, 1e-2 s as printed)
    assert cands["band_0.01"]["path"] == pytest.approx([8.78, 8.17, 8.78, 8.78, 8.78], abs=6e-3)
    # the loose solver leaves a bias of the thesis's sign and size (thesis 1.85-1.88e-5) for
    # every start; the exact loop decays to 0
    assert all(1e-5 < x < 3e-5 for x in cands["loose_solver"]["final_xi1"])
    # the sampled controller shortens the times (the opposite of the thesis)
    assert all(z < a for z, a in zip(cands["zoh"]["path"], cands["exact"]["path"], strict=True))
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "**What could produce the thesis's (5.1) settling times**" in md
    texts = " ".join(d["explanation"] for d in e["differences"])
    # the refuted cause is named as refuted, and no longer offered as the explanation
    assert "erratum 1) is not the cause" in texts
    assert "makes the normal form only approximately linear" not in md
    first = next(t for t in e["tables"] if t["title"].startswith("What could produce"))["rows"][0]
    assert first[1:6] == [f"{a.settling_regular:.2f} / {b.settling_regular:.2f}"
                          for a, b in zip(tv.TABLE_5_1, tv.TABLE_5_2, strict=True)]


def test_on_manifold_figures_zoom_on_the_switches(quick):
    out, data, _ = quick
    for key, name in (("linear_constraint", "fig_6_4.png"),
                      ("nonlinear_constraint", "fig_6_7.png")):
        e = _experiment(data, key)
        om = e["results"]["on_manifold"]
        fig = next(f for f in e["figures"] if f["file"] == name)
        lo, hi = fig["zoom"]
        t_end = e["results"]["horizon"]
        assert om["switches"] >= 2
        assert lo <= min(om["switch_times"]) and max(om["switch_times"]) <= hi
        assert hi - lo < 0.5 * t_end  # a zoom, not the whole run (6 s in a quick run)
        assert "zoomed on the chart switches" in fig["caption"]
        assert _png_size(out / name) == (1440, 1020)  # 12 x 8.5 in at 120 dpi: 2 x 2 panels


def test_arm_panels_draw_the_arm(quick):
    _, data, _ = quick
    for key, name in (("velocity_sync", "fig_6_2.png"), ("linear_constraint", "fig_6_3.png"),
                      ("nonlinear_constraint", "fig_6_6.png")):
        fig = next(f for f in _experiment(data, key)["figures"] if f["file"] == name)
        assert fig["arm_postures_at"][0] == 0.0
        assert "links (dots: base and joints)" in fig["caption"]


def test_plane_view_of_the_621_arm_curve():
    from syncpath import curve
    from syncpath.reproduce import figures as rf

    c = curve({"type": "expression",
               "components": ["0.6*cos(t)", "0.3*sin(t)", "0.3*cos(t)+0.07"]})
    centre, u, v, n = rf.plane_frame(rf.curve_points(c))
    # y3 = y1 / 2 + 0.07: the normal is (-1, 0, 2) / sqrt 5 (SVD of exact points: 1e-12)
    np.testing.assert_allclose(n, np.array([-1.0, 0.0, 2.0]) / math.sqrt(5.0), atol=1e-12)
    np.testing.assert_allclose(np.cross(n, u), v, atol=1e-12)
    np.testing.assert_allclose(centre, [0.0, 0.0, 0.07], atol=1e-12)
    # projected, the curve is the ellipse of semi-axes 0.6 sqrt(1.25) and 0.3 (true shape)
    pu, pv = rf.plane_coordinates(rf.curve_points(c), (centre, u, v, n))
    assert np.ptp(pu) == pytest.approx(2 * 0.6 * math.sqrt(1.25), abs=1e-6)
    assert np.ptp(pv) == pytest.approx(0.6, abs=1e-6)


def test_report_gives_the_exact_wrist_interval(quick):
    out, data, _ = quick
    e = _experiment(data, "velocity_sync")
    feasible = e["results"]["reachability"]["feasible_setpoints"]
    # closed form of tests/test_plants_arm4.py (the ends are roots found to 1e-12 rad)
    assert feasible == [pytest.approx([-2.056893, -0.737183], abs=1e-6),
                        pytest.approx([0.737183, 2.056893], abs=1e-6)]
    assert "[0.737183, 2.056893] rad" in (out / "report.md").read_text(encoding="utf-8")


def test_singular_hysteresis_is_declared(quick):
    _, data, _ = quick
    for key in ("linear_constraint", "nonlinear_constraint"):
        e = _experiment(data, key)
        choice = next(d for d in e["design_choices"]
                      if d["choice"] == "leaving the singular chart")
        assert "2 delta" in choice["value"] and "singular_hysteresis = 2" in choice["value"]
        assert tv.cell("switching_rule") in choice["reason"] and "Zeno" in choice["reason"]
        leave = e["results"]["on_manifold"]["leave_at_delta"]
        assert leave["hysteresis"] == 2.0 and leave["near_single"] == pytest.approx(1.0001)
        # the speed crosses the band once each way: the same number of switches either way
        assert len(leave["switch_times_near_single"]) == len(leave["switch_times"])
        assert leave["max_abs_xi1_near_single"] < 1e-9  # still on the path


def test_figure_4_2_limacon_violates_assumption_3(quick):
    out, data, _ = quick
    e = _experiment(data, "limacons")
    a, b = e["results"]["curves"]["a"], e["results"]["curves"]["b"]
    assert a["frenet"] is False and b["frenet"] is True
    # the inflection points of r = 0.2 + 0.15 cos t: cos t = -17/18 (checker: 1e-9 rad)
    t = math.acos(-17.0 / 18.0)
    assert a["fails_at"] == pytest.approx([t, 2 * math.pi - t], abs=1e-9)
    assert a["fails_at"] == pytest.approx([2.806696, 3.476489], abs=1e-6)
    assert max(a["sin_angle_at_failures"]) < 1e-9
    assert b["min_curvature"] > 1.0
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "Figure 4.2(a) is not a Frenet curve" in md


def _thesis_cells_allowed() -> set[str]:
    allowed = {"not stated"} | {tv.cell(k) for k in tv.CLAIMS}
    for r in (*tv.TABLE_5_1, *tv.TABLE_5_2):
        allowed |= {f"{r.settling_regular:.2f} s", f"{r.settling_singular:.2f} s",
                    f"{r.steady_regular:.2e}", f"{r.steady_singular:.2e}"}
    allowed |= {f"{s.value:.4f}" for s in tv.STATED_LENGTHS}
    allowed.add(f"{tv.SINGULAR_BAND:g}")
    allowed |= {", ".join(f"{n} = {v:g}" for n, v in p.items()) for p in tv.FIGURE_4_2.values()}
    return allowed


def test_thesis_columns_hold_only_thesis_values(quick):
    _, data, _ = quick
    allowed = _thesis_cells_allowed()
    checked = 0
    for e in data["experiments"].values():
        for table in e["tables"]:
            cols = [k for k, c in enumerate(table["columns"]) if "thesis" in c.lower()]
            for row in table["rows"]:
                for k in cols:
                    assert row[k] in allowed, (table["title"], row[0], row[k])
                    checked += 1
    assert checked > 60
    assert tv.WHERE.keys() >= {"TABLE_5_1", "TABLE_5_2", "STATED_LENGTHS", "SINGULAR_BAND",
                               "FIGURE_4_2", "FIGURE_5_6", "SECTION_5_2"}
    assert all(q.text and q.where for q in tv.CLAIMS.values())



def test_settling_search_hold_is_the_exact_unicycle_motion():
    from scipy.integrate import solve_ivp

    from syncpath.reproduce import settling_search as ss

    rng = np.random.default_rng(7)
    for _ in range(5):
        x0 = np.array([rng.normal(), rng.normal(), rng.uniform(-3, 3), rng.uniform(-0.5, 0.5)])
        u1, u2 = rng.normal(size=2)
        for u2_ in (u2, 1e-9):  # a turn and (nearly) straight: the closed form and the series
            sol = solve_ivp(lambda t, x, u1=u1, u2_=u2_: [x[3] * math.cos(x[2]),
                                                   x[3] * math.sin(x[2]), u2_, u1],
                            (0.0, 0.3), x0, method="DOP853", rtol=1e-12, atol=1e-14)
            # both are exact; 1e-11 m covers the integrator's error over 0.3 s
            np.testing.assert_allclose(ss._hold(x0, u1, u2_, 0.3), sol.y[:, -1], atol=1e-11)


def test_first_sample_settling_reads_samples():
    from syncpath.reproduce.settling_search import first_sample_settling

    t = np.arange(0.0, 10.0, 1.0)
    y = np.array([1.0, 0.5, -0.3, 0.05, 0.01, 0.03, 0.015, 0.001, 0.0, 0.0])
    # the last sample above 2% of the peak is t = 5 (0.03 > 0.02): settled at the next sample
    assert first_sample_settling(t, y) == 6.0
    assert first_sample_settling(t, np.ones(10)) is None
