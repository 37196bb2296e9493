"""Readability of the run figures: units, log scales, zeros, aspect, colours, layout.

The figures of two short real runs (the default scenario: a vehicle and the arm on one
edge; a team of three through a network) are built and inspected as matplotlib objects,
and rendered once (Agg) so that the layout checks see the real text extents: every text
inside the figure, no legend over its axes' data area, no overlapping tick labels.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.text import Text

import syncpath
from syncpath.plots import (
    chart_figure,
    edge_errors_figure,
    graph_figure,
    inputs_figure,
    network_figure,
    path_figure,
    sync_figure,
    tangential_figure,
    transversal_figure,
)
from syncpath.plots.figures import DPI, agent_colors, log_abs
from test_teams import ARM, VEHICLE, VEHICLE2, scenario

SI = ("(m)", "(s)", "(m/s)", "(rad/s)", "(N m)", "(m/s$^2$)", "(cycles)")


@pytest.fixture(scope="module")
def one():
    """The default scenario (vehicle and arm, one edge), 1.5 s."""
    return syncpath.simulate(syncpath.load_scenario("default"), t_final=1.5)


@pytest.fixture(scope="module")
def team():
    """A leader tree of three through a lossy network, 0.5 s."""
    sync = {"type": "position", "leader": "vehicle", "controller": "linear", "rate": 100.0,
            "edges": [{"from": "vehicle", "to": "arm"}, {"from": "vehicle", "to": "vehicle2"}]}
    data = scenario({"vehicle": VEHICLE, "arm": ARM, "vehicle2": VEHICLE2}, sync, t_final=0.5)
    data["network"] = {"delay": 0.02, "loss": 0.2, "seed": 3}
    return syncpath.simulate(data)


def _stopped(result, message="the run stopped at t = 1.5 s (of 60 s): max_steps"):
    """A copy of ``result`` that says it stopped early (as a failed run's result does)."""
    res = copy.copy(result)
    res.status, res.message = 3, message
    return res


def _all_figures(res):
    figs = {f"path_{a.name}": path_figure(res, a.name) for a in res.system.agents}
    figs |= {"transversal": transversal_figure(res), "tangential": tangential_figure(res),
             "inputs": inputs_figure(res), "sync": sync_figure(res),
             "graph": graph_figure(res), "edges": edge_errors_figure(res),
             "network": network_figure(res)}
    return {k: v for k, v in figs.items() if v is not None}


def _render(fig):
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def _overlap(a, b, tol=1.0):
    return (min(a.x1, b.x1) - max(a.x0, b.x0) > tol) and (min(a.y1, b.y1) - max(a.y0, b.y0) > tol)


def _drawn_tick_labels(axis):
    """The tick labels that are drawn: the ticks inside the view interval."""
    lo, hi = sorted(axis.get_view_interval())
    eps = 1e-9 * max(abs(lo), abs(hi), 1e-300)
    return [tk.label1 for tk in axis.get_major_ticks()
            if lo - eps <= tk.get_loc() <= hi + eps and tk.label1.get_visible()
            and tk.label1.get_text()]


def _check_layout(name, fig):
    """Every text inside the figure, legends off the data, tick labels apart, >= 7 pt."""
    r = _render(fig)
    box = fig.bbox
    texts = []
    for ax in fig.axes:
        axes = [ax.xaxis, ax.yaxis] + ([ax.zaxis] if ax.name == "3d" else [])
        for axis in axes if ax.axison else []:
            labels = _drawn_tick_labels(axis)
            texts += labels
            ext = [lb.get_window_extent(r) for lb in labels]
            for k, a in enumerate(ext):
                for b in ext[k + 1:]:
                    assert not _overlap(a, b), f"{name}: tick labels overlap"
        texts += [ax.title, ax.xaxis.label, ax.yaxis.label, *ax.texts]
        if ax.name == "3d":
            texts.append(ax.zaxis.label)
        leg = ax.get_legend()
        if leg is not None:
            texts += leg.get_texts()
            if ax.name != "3d":
                assert not _overlap(leg.get_window_extent(r), ax.get_window_extent(r)), \
                    f"{name}: the legend covers the data"
    texts += [t for leg in fig.legends for t in leg.get_texts()]
    texts += list(fig.texts)
    sup = fig.get_suptitle()
    texts += [t for t in fig.findobj(Text) if sup and t.get_text() == sup]
    for t in texts:
        if not t.get_visible() or not t.get_text().strip():
            continue
        e = t.get_window_extent(r)
        assert e.x0 >= box.x0 - 1 and e.x1 <= box.x1 + 1, f"{name}: {t.get_text()!r} cut off"
        assert e.y0 >= box.y0 - 1 and e.y1 <= box.y1 + 1, f"{name}: {t.get_text()!r} cut off"
        assert t.get_fontsize() >= 7.0, f"{name}: {t.get_text()!r} at {t.get_fontsize()} pt"


def test_every_figure_is_laid_out_readably(one, team):
    for res in (one, team, _stopped(one)):
        for name, fig in _all_figures(res).items():
            _check_layout(name, fig)
            assert fig.dpi == DPI


def test_axes_carry_quantities_in_si_units_and_time_in_seconds(one, team):
    for res in (one, team):
        for name, fig in _all_figures(res).items():
            if name == "graph":
                continue
            for ax in fig.axes:
                ylabel = ax.get_ylabel()
                if ax.name != "3d" and not ylabel.startswith("fallback"):
                    assert any(u in ylabel for u in SI), f"{name}: {ylabel!r} has no unit"
                if ax.get_xlabel():
                    assert ax.get_xlabel() in {"t (s)", "x1 (m)", "y1 (m)"}, name
            if not name.startswith("path_"):
                assert fig.axes[-1].get_xlabel() == "t (s)", name
            assert fig.axes[0].get_title(), f"{name}: no title"


def test_error_panels_are_logarithmic_magnitudes(one, team):
    tr = transversal_figure(one).axes[0]
    assert tr.get_yscale() == "log"
    lines = {ln.get_gid(): ln for ln in tr.lines}
    y = lines["xi:vehicle.xi1"].get_ydata()
    assert np.allclose(y, np.abs(one["vehicle.xi1"]))
    ax1, ax2 = sync_figure(one).axes
    assert ax1.get_yscale() == "linear" and ax2.get_yscale() == "log"
    assert np.all(ax2.lines[0].get_ydata() > 0)
    assert edge_errors_figure(team).axes[0].get_yscale() == "log"
    assert network_figure(team).axes[0].get_yscale() == "log"


def test_exact_zeros_are_drawn_on_a_marked_floor_not_dropped(one):
    res = copy.copy(one)
    res.signals = dict(one.signals)
    e = np.array(one["sync.error"], dtype=float)
    e[40:60] = 0.0  # a finite-time law reaches 0 exactly
    e[70] = -abs(e[70])
    res.signals["sync.error"] = e
    ax = sync_figure(res).axes[1]
    lines = {ln.get_gid(): ln for ln in ax.lines}
    y = ax.lines[0].get_ydata()
    assert np.allclose(y[e != 0], np.abs(e[e != 0]))
    floor = lines["zero-floor"]
    assert "exactly 0" in floor.get_label()
    level = floor.get_ydata()[0]
    assert level < np.abs(e[e != 0]).min()
    zeros = lines["zeros:e1"]  # every exact zero marked, at its instant, on the floor
    assert np.array_equal(zeros.get_xdata(), one.t[40:60])
    assert np.all(zeros.get_ydata() == level) and zeros.get_color() == ax.lines[0].get_color()
    assert ax.get_ylim()[0] < level  # the floor is inside the axis
    assert "exactly 0" in [t.get_text() for t in ax.get_legend().get_texts()][-1]
    # no zero, no floor
    ax2 = sync_figure(one).axes[1]
    assert not [ln for ln in ax2.lines if ln.get_gid() == "zero-floor"]


def test_log_abs_of_identically_zero_series():
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    t = np.linspace(0, 1, 5)
    assert log_abs(ax, t, [("a", np.zeros(5), {})]) == ["a"]
    assert ax.get_yscale() == "linear" and not ax.lines
    ax = Figure().add_subplot()
    assert log_abs(ax, t, [("a", np.zeros(5), {}), ("b", [1e-12, 0, -1, 2, 3], {})]) == ["a"]
    assert ax.get_yscale() == "log"
    assert np.isnan(ax.lines[0].get_ydata()[1])
    assert ax.lines[1].get_gid() == "zeros:b" and ax.lines[1].get_ydata()[0] == pytest.approx(1e-13)


def test_paths_equal_aspect_curve_distinguishable_3d_with_true_proportions(one):
    ax = path_figure(one, "vehicle").axes[0]
    assert ax.get_aspect() == 1.0
    assert ax.get_xlabel() == "x1 (m)" and ax.get_ylabel() == "x2 (m)"
    lines = {ln.get_gid(): ln for ln in ax.lines}
    curve, traj = lines["curve"], lines["trajectory"]
    assert curve.get_linestyle() == "--" and traj.get_linestyle() == "-"
    assert curve.get_color() != traj.get_color()
    assert curve.get_zorder() > traj.get_zorder()  # the curve stays visible on top
    assert ax.get_legend() is not None
    ax3 = path_figure(one, "arm").axes[0]
    assert ax3.name == "3d"
    assert [ax3.get_xlabel(), ax3.get_ylabel(), ax3.get_zlabel()] == ["y1 (m)", "y2 (m)",
                                                                     "y3 (m)"]
    for axis in (ax3.xaxis, ax3.yaxis, ax3.zaxis):
        assert len(axis.get_major_locator()()) <= 6  # readable tick density


def test_the_same_agent_has_the_same_colour_in_every_figure(team):
    colors = agent_colors(team)
    assert len(set(colors.values())) == len(colors) == 3
    for name, c in colors.items():
        traj = [ln for ln in path_figure(team, name).axes[0].lines if ln.get_gid() == "trajectory"]
        assert traj[0].get_color() == c
        tr = transversal_figure(team).axes[0]
        assert all(ln.get_color() == c for ln in tr.lines
                   if (ln.get_gid() or "").startswith(f"xi:{name}."))
        tg = tangential_figure(team).axes[1]
        assert [ln.get_color() for ln in tg.lines if ln.get_label() == name] == [c]
        nodes = [p for p in graph_figure(team).axes[0].patches if p.get_gid() == f"node:{name}"]
        from matplotlib.colors import to_rgb

        assert to_rgb(nodes[0].get_facecolor()) == pytest.approx(to_rgb(c))
        ages = [ln for ln in network_figure(team).axes[1].lines if ln.get_gid() == f"age:{name}"]
        assert ages[0].get_color() == c
    # in a leader tree an edge is drawn in the colour of the child that enforces it
    edges = {ln.get_gid(): ln.get_color() for ln in edge_errors_figure(team).axes[0].lines}
    assert edges["edge:vehicle-arm"] == colors["arm"]
    assert edges["edge:vehicle-vehicle2"] == colors["vehicle2"]


def test_inputs_one_unit_per_panel(one):
    fig = inputs_figure(one)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert len(labels) == 3  # vehicle u1, vehicle u2, arm torques
    assert "u1" in labels[0] and "m/s$^2$" in labels[0]
    assert "u2" in labels[1] and "(rad/s)" in labels[1]
    assert "(N m)" in labels[2] and len(fig.axes[2].lines) == 4


def test_chart_figure_speed_in_agent_colour_and_singular_intervals_listed(one):
    res = copy.copy(one)
    res.signals = dict(one.signals)
    chart = np.zeros_like(one.t)
    chart[20:40] = 1.0
    res.signals["vehicle.chart"] = chart
    fig = chart_figure(res, "vehicle")
    ax, ax2 = fig.axes
    assert ax2.get_ylabel() == "speed x4 (m/s)" and ax.get_xlabel() == "t (s)"
    assert ax2.lines[0].get_color() == agent_colors(one)["vehicle"]
    assert any("singular chart: t in [0.2, 0.4) s" in t.get_text() for t in ax.texts)
    assert fig.legends  # below the axes, not over the data
    _check_layout("chart", fig)


def test_a_stopped_run_says_so_on_every_figure(one, team):
    for res in (_stopped(one), _stopped(team)):
        t_stop = float(res.t[-1])
        figs = _all_figures(res)
        for name, fig in figs.items():
            if name == "graph":
                continue
            sup = fig.get_suptitle()
            assert "STOPPED EARLY" in sup and "of 60 s" in sup, name
            if name.startswith("path_"):
                labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
                assert f"stopped at t = {t_stop:g} s" in labels, name
                continue
            for ax in fig.axes:
                stops = [ln for ln in ax.lines if ln.get_gid() == "stop"]
                assert len(stops) == 1 and stops[0].get_xdata()[0] == t_stop, name
    for name, fig in _all_figures(one).items():
        assert not fig.get_suptitle(), name


def test_a_prismatic_joint_input_is_a_force_in_newtons():
    """A URDF arm's inputs are generalized forces: N m for a revolute or continuous joint,
    N for a prismatic one (every joint input was labelled N m)."""
    from types import SimpleNamespace

    from syncpath.plots.figures import _input_panels

    arm = SimpleNamespace(name="arm", model="urdf", state_names=("q1", "q2", "q3", "q4"),
                          input_names=("tau1", "tau2", "tau3", "tau4"),
                          plant=SimpleNamespace(joint_kinds=("continuous", "revolute",
                                                             "revolute", "prismatic")))
    assert _input_panels(arm) == [("N m", ["tau1", "tau2", "tau3"]), ("N", ["tau4"])]
