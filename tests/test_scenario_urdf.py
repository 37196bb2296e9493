"""model = "urdf" scenarios: bad input through the CLI, path resolution, reachability, and
the thesis arm as URDF giving the numbers of model = "arm4"."""

import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pinocchio")

import syncpath
from syncpath.cli import main
from syncpath.scenario import bundled
from syncpath.scenario.build import build

DATA = Path(__file__).parent / "data"


def _arm4_as_urdf(name: str, t_final: float | None = None) -> tuple[dict, dict]:
    """A bundled arm4 scenario and the same with every arm4 agent as model = "urdf"."""
    from syncpath.plants.arm4 import Arm4

    base = bundled.read(name)
    if t_final is not None:
        base["simulation"]["t_final"] = t_final
    data = tomllib.loads(bundled.text(name))
    if t_final is not None:
        data["simulation"]["t_final"] = t_final
    for key, spec in data["agents"].items():
        if spec["model"] != "arm4":
            continue
        q4 = float(spec.get("wrist_setpoint", 0.0))
        if "initial_joints" in spec:
            q0 = list(spec["initial_joints"])
        else:
            q0 = Arm4().inverse_kinematics(np.array(spec["initial_position"]), q4,
                                           spec.get("elbow", "up")).tolist()
            # the arm4 scenario itself with the same joints, so both start identically
            b = base["agents"][key]
            b.pop("initial_position")
            b.pop("elbow", None)
            b["initial_joints"] = q0
        new = {"model": "urdf", "urdf": str(DATA / "arm4.urdf"), "end_effector": "tool",
               "joints": ["q1", "q2", "q3", "q4"], "extra_joint_setpoints": {"q4": q4},
               "initial_joints": q0, "curve": spec["curve"]}
        for k_old, k_new in (("initial_joint_rates", "initial_joint_rates"),
                             ("transversal_gains", "transversal_gains"),
                             ("wrist_gains", "extra_joint_gains"), ("speed", "speed"),
                             ("speed_gain", "speed_gain")):
            if k_old in spec:
                new[k_new] = spec[k_old]
        data["agents"][key] = new
    return base, data


ARM4_SCENARIOS = [n for n in bundled.names()
                  if any(a["model"] == "arm4" for a in bundled.read(n)["agents"].values())]


@pytest.mark.parametrize("name", ARM4_SCENARIOS)
def test_thesis_arm_as_urdf_reproduces_arm4_summaries(name):
    # the same scenario with the arm as URDF: the compiled rigid-body kernels agree with the
    # symbolic model to ~1e-13 per evaluation, so the adaptive integration takes the same
    # steps and every summary figure agrees to 1e-9 (observed: about 1e-13). 15 s of each
    # scenario (the transients; the full horizons are in docs/urdf.md). Stepped from output
    # to output (interpolate = false): with long interpolated steps an accept/reject or an
    # event location near its threshold can branch on a 1e-15 difference of the models,
    # and the two runs then differ at the integration tolerance (4.6e-9 in the sync error
    # of nonlinear-constraint-on-manifold), which says nothing about the models.
    a_data, u_data = _arm4_as_urdf(name, t_final=15.0)
    for d in (a_data, u_data):
        d["simulation"]["interpolate"] = False
    a = syncpath.simulate(a_data).summary
    u = syncpath.simulate(u_data).summary
    for agent, sa in a["agents"].items():
        su = u["agents"][agent]
        for k, v in sa.items():
            if k == "model":
                continue
            if v is None:
                assert su[k] is None
            else:
                assert su[k] == pytest.approx(v, rel=0, abs=1e-9), (agent, k)
    for k, v in a["sync"].items():
        if isinstance(v, float):
            assert u["sync"][k] == pytest.approx(v, rel=0, abs=1e-9), k


def _robots() -> bool:
    from syncpath.plants.urdf import UrdfError, find_robot

    try:
        find_robot("panda")
        find_robot("ur5")
    except UrdfError:
        return False
    return True


@pytest.mark.skipif(not _robots(), reason="example-robot-data not installed")
@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_panda_and_ur5_follow_their_curves_from_off_path(name):
    res = syncpath.simulate(name)
    agent = res.summary["agents"][name]
    # exact linearization: the distance decays to the integrator's accuracy (rtol 1e-10)
    assert agent["dist_final"] < 1e-8
    d = np.asarray(res.signals[f"{name}.dist"])
    assert d[0] > 0.03  # it did start off the path
    assert abs(res.summary["sync"]["error_final"]) < 1e-8


def _scenario(tmp_path: Path, agent: dict, extra: str = "") -> Path:
    lines = ['name = "u"', "[simulation]", "t_final = 1.0", extra, "[agents.arm]"]
    for k, v in agent.items():
        lines.append(f"{k} = {_toml(v)}")
    path = tmp_path / "s.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _toml(v) -> str:
    if isinstance(v, str):
        return '"' + v + '"'
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return repr(v)


GOOD = {"model": "urdf", "urdf": "arm4.urdf", "end_effector": "tool",
        "joints": ["q1", "q2", "q3", "q4"], "extra_joint_setpoints": {"q4": 0.0},
        "initial_joints": [1.5708, 2.2383, -2.6176, 0.0],
        "curve": {"type": "expression",
                  "components": ["0.4*cos(t)", "0.4*sin(t)", "0.2*cos(t)+0.07"]}}


def _check(tmp_path, capsys, agent, extra=""):
    (tmp_path / "arm4.urdf").write_text((DATA / "arm4.urdf").read_text())
    path = _scenario(tmp_path, agent, extra)
    code = main(["check", str(path)])
    err = capsys.readouterr().err.strip().splitlines()
    return code, err


def test_good_scenario_passes_with_a_path_relative_to_its_folder(tmp_path, capsys,
                                                                 monkeypatch):
    monkeypatch.chdir(DATA.parent)  # not the scenario's folder
    code, err = _check(tmp_path, capsys, GOOD)
    assert code == 0, err


@pytest.mark.parametrize(("change", "key", "words"), [
    ({"urdf": "missing.urdf"}, "agents.arm.urdf", "file not found"),
    ({"end_effector": "tol"}, "agents.arm.end_effector", 'did you mean "tool"'),
    ({"joints": ["q1", "q2", "q9", "q4"]}, "agents.arm.joints[2]", "unknown joint"),
    ({"joints": ["q1", "q2", "q3"], "extra_joint_setpoints": {},
      "initial_joints": [0.0, 0.5, -1.0]}, "agents.arm.joints", "neither actuated"),
    ({"extra_joint_setpoints": {}}, "agents.arm.extra_joint_setpoints", "need 1 of them"),
    ({"extra_joint_setpoints": {"q5": 0.0}}, "agents.arm.extra_joint_setpoints.q5",
     "not one of the actuated joints"),
    ({"initial_joints": [0.0, 0.5, -1.0]}, "agents.arm.initial_joints", "expected 4 numbers"),
    ({"initial_joint_rates": [0.0]}, "agents.arm.initial_joint_rates", "expected 4 numbers"),
    ({"robot": "panda"}, "agents.arm.robot", "not both"),
    ({"plant": {"engine": "builtin", "joint_friction": {"frictionloss": 0.1}}},
     "agents.arm.plant.joint_friction.frictionloss", "needs engine"),
    ({"plant": {"engine": "bullet"}}, "agents.arm.plant.engine", '"builtin" or "mujoco"'),
])
def test_bad_input_exits_2_with_one_error_line(tmp_path, capsys, change, key, words):
    agent = {**GOOD, **change}
    code, err = _check(tmp_path, capsys, agent)
    assert code == 2
    assert len(err) == 1 and err[0].startswith(f"error: {key}: "), err
    assert words in err[0], err


@pytest.mark.parametrize(("edit", "key", "words"), [
    (('<joint name="q4" type="continuous">',
      '<joint name="q4" type="continuous"><mimic joint="q3"/>'), "agents.arm.joints[3]",
     "mimic"),
    (('<joint name="q1" type="continuous">', '<joint name="q1" type="floating">'),
     "agents.arm.urdf", "floating"),
])
def test_bad_urdf_exits_2(tmp_path, capsys, edit, key, words):
    text = (DATA / "arm4.urdf").read_text().replace(*edit)
    (tmp_path / "bad.urdf").write_text(text)
    path = _scenario(tmp_path, {**GOOD, "urdf": "bad.urdf"})
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {key}: ") and words in err[0], err


def test_unreachable_curve_is_rejected_with_its_interval_and_a_set_point(tmp_path, capsys):
    # thesis 6.2.1's curve comes within 0.300 m of the shoulder; with q4 = 0 the arm
    # reaches no closer than 0.335 m: rejected for s in about [0.625, 0.956] m, as Arm4's
    # closed-form check finds ([0.624, 0.958] at 20001 samples, docs/plants.md)
    from syncpath.plants.arm4 import Arm4

    q0 = Arm4().inverse_kinematics(np.array([0.6, 0.0, 0.39]), 0.0, "up").tolist()
    agent = {**GOOD, "initial_joints": q0,
             "curve": {"type": "expression",
                       "components": ["0.6*cos(t)", "0.3*sin(t)", "0.3*cos(t)+0.07"]}}
    code, err = _check(tmp_path, capsys, agent)
    assert code == 2 and len(err) == 1
    line = err[0]
    assert line.startswith("error: agents.arm.curve: curve unreachable for arc length in [")
    lo, hi = (float(v) for v in line.split("[", 1)[1].split("]", 1)[0].split(","))
    assert lo == pytest.approx(0.625, abs=0.01) and hi == pytest.approx(0.956, abs=0.01)
    assert "it is reachable with extra_joint_setpoints = {q4 = " in line


def test_cli_subprocess_reports_one_line(tmp_path):
    (tmp_path / "arm4.urdf").write_text((DATA / "arm4.urdf").read_text())
    path = _scenario(tmp_path, {**GOOD, "end_effector": "nowhere"})
    proc = subprocess.run([sys.executable, "-m", "syncpath", "check", str(path)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: agents.arm.end_effector: ")
    assert "Traceback" not in proc.stderr


def test_dict_scenarios_resolve_against_the_current_directory(monkeypatch):
    monkeypatch.chdir(DATA)
    data = {"name": "d", "simulation": {"t_final": 1.0}, "agents": {"arm": dict(GOOD)}}
    b = build(data)
    assert b.system.agents[0].plant.urdf == DATA / "arm4.urdf"


def test_initial_position_by_inverse_kinematics(monkeypatch):
    # sigma(pi/2) of the default arm curve, from a guess on the elbow-up branch: the joints
    # of Arm4's closed-form inverse kinematics (Newton to 1e-10 m: joints to ~1e-9 rad)
    from syncpath.plants.arm4 import Arm4

    monkeypatch.chdir(DATA)
    target = [0.0, 0.4, 0.07]
    data = {"name": "d", "simulation": {"t_final": 1.0},
            "agents": {"arm": {**GOOD, "initial_joints": [1.5, 1.0, -1.5, 0.3],
                               "initial_position": target}}}
    b = build(data)
    q0 = b.system.agents[0].x0[:4]
    np.testing.assert_allclose(q0, Arm4().inverse_kinematics(np.array(target), 0.0, "up"),
                               rtol=0, atol=1e-8)
    assert b.agents["arm"].start_distance < 1e-9


@pytest.mark.parametrize(("change", "key", "words"), [
    # was "2 joints need -1 of them held at set points"
    ({"joints": ["q1", "q2"], "extra_joint_setpoints": {}, "initial_joints": [0.0, 0.5]},
     "agents.arm.joints", "needs at least 3 actuated joints, got 2"),
    # was reported as extra_joint_setpoints.q4 "not one of the actuated joints"
    ({"joints": ["q1", "q2", "q2", "q3"]}, "agents.arm.joints[2]", "listed twice"),
    ({"extra_joint_setpoints": {}}, "agents.arm.extra_joint_setpoints",
     "e.g. extra_joint_setpoints = {q4 = 0.0}"),
])
def test_joint_count_errors_say_what_is_expected(tmp_path, capsys, change, key, words):
    code, err = _check(tmp_path, capsys, {**GOOD, **change})
    assert code == 2
    assert len(err) == 1 and err[0].startswith(f"error: {key}: "), err
    assert words in err[0], err


def test_massless_joint_is_named_not_a_singular_normal_form(tmp_path, capsys):
    # the last link and the tool massless: M(q) is singular; this used to be reported as
    # "the normal form is singular along the curve (condition number inf)"
    text = (DATA / "arm4.urdf").read_text()
    text = text.replace('<mass value="0.3"/>', '<mass value="0"/>').replace(
        '<mass value="0.1"/>', '<mass value="0"/>').replace(
        'iyy="0.0028056250000000003" iyz="0" izz="0.0028056250000000003"',
        'iyy="0" iyz="0" izz="0"')
    (tmp_path / "massless.urdf").write_text(text)
    path = _scenario(tmp_path, {**GOOD, "urdf": "massless.urdf"})
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: agents.arm.urdf: "), err
    assert "joint q4 moves no mass or inertia" in err[0], err


@pytest.mark.parametrize(("edit", "words"), [
    (('<mass value="0.5"/>', '<mass value="nan"/>'), "not a finite number"),
    (('<mass value="0.5"/>', '<mass value="-0.5"/>'), "negative mass"),
])
def test_bad_inertial_values_exit_2_with_one_line(tmp_path, capfd, edit, words):
    # a NaN mass used to be dropped by urdfdom (printing its C++ errors) and the run went on
    # with a massless link; a negative one was accepted
    text = (DATA / "arm4.urdf").read_text().replace(*edit, 1)
    (tmp_path / "bad.urdf").write_text(text)
    path = _scenario(tmp_path, {**GOOD, "urdf": "bad.urdf"})
    assert main(["check", str(path)]) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: agents.arm.urdf: ") and words in err[0]


def test_values_outside_the_joint_limits_are_warned(tmp_path, capsys):
    # q1 and q4 revolute with limits: q1 = pi/2 + 4 pi is the same pose but outside them, a
    # set point in degrees is outside too; both used to pass without a word
    text = (DATA / "arm4.urdf").read_text()
    for j in ("q1", "q4"):
        text = text.replace(f'<joint name="{j}" type="continuous">',
                            f'<joint name="{j}" type="revolute"><limit lower="-3" upper="3" '
                            'effort="10" velocity="2"/>')
    (tmp_path / "lim.urdf").write_text(text)
    q0 = list(GOOD["initial_joints"])
    q0[0] += 4 * np.pi
    path = _scenario(tmp_path, {**GOOD, "urdf": "lim.urdf", "initial_joints": q0,
                                "extra_joint_setpoints": {"q4": 0.0}})
    assert main(["check", str(path)]) == 0
    err = capsys.readouterr().err
    assert ("warning: agents.arm.initial_joints: q1 = 14.14 rad (limits [-3, 3]) outside the "
            "URDF's joint limits") in err
    assert "angles are in radians" in err
    path = _scenario(tmp_path, {**GOOD, "urdf": "lim.urdf",
                                "extra_joint_setpoints": {"q4": 5.0}})
    main(["check", str(path)])
    err = capsys.readouterr().err
    assert "warning: agents.arm.extra_joint_setpoints.q4: q4 = 5 rad (limits [-3, 3])" in err


def test_an_edited_urdf_is_read_again(tmp_path, monkeypatch):
    # the per-process cache of arms was keyed by the path only: after editing the URDF a
    # second build in the same process silently used the old model
    import os

    monkeypatch.chdir(tmp_path)
    path = tmp_path / "arm4.urdf"
    text = (DATA / "arm4.urdf").read_text()
    path.write_text(text)
    data = {"name": "d", "simulation": {"t_final": 1.0}, "agents": {"arm": dict(GOOD)}}
    m1 = build(data).system.agents[0].plant.params_array.copy()
    path.write_text(text.replace('<mass value="0.3"/>', '<mass value="0.35"/>'))
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))  # a coarse clock aside
    m2 = build(data).system.agents[0].plant.params_array
    assert not np.array_equal(m1, m2)
