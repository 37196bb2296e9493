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
                   "nonlinear_constraint", "curve_lengths"]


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
    assert lines[2].startswith("[3/7] velocity synchronization (6.2.1) ... ")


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
    for name in ("fig_5_1.png", "fig_5_2.png", "fig_5_3.png", "fig_5_6.png", "fig_6_2.png",
                 "fig_6_3.png", "fig_6_4.png", "fig_6_5.png", "fig_6_6.png", "fig_6_7.png",
                 "fig_6_8.png"):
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
    assert re.search(r"^\[3/7\] velocity synchronization \(6\.2\.1\) \.\.\. \d+\.\d s$", cap.err,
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
