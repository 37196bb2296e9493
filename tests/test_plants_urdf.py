"""URDF arms: the compiled rigid-body kernels against Pinocchio and against the thesis arm."""

from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from syncpath.plants.arm4 import Arm4  # noqa: E402
from syncpath.plants.urdf import ROBOTS, UrdfError, find_robot, load_urdf  # noqa: E402

DATA = Path(__file__).parent / "data"
ARM4_URDF = DATA / "arm4.urdf"
KEYS = ("M", "C", "G", "h", "J", "Jdot")


@pytest.fixture(scope="module")
def arm4_urdf():
    return load_urdf(ARM4_URDF, "tool", ["q1", "q2", "q3", "q4"])


@pytest.fixture(scope="module")
def arm4():
    return Arm4()


def _robot_data_available() -> bool:
    try:
        find_robot("panda")
    except UrdfError:
        return False
    return True


needs_robots = pytest.mark.skipif(not _robot_data_available(),
                                  reason="example-robot-data (syncpath[robots]) not installed")


def test_arm4_urdf_equals_builtin_model_and_pinocchio(arm4_urdf, arm4):
    # 100 random states; every term of the URDF model against the symbolic Arm4 model and
    # against Pinocchio. 1e-12: the terms are O(1) (kg m^2, N m, m) and both sides are
    # exact formulas evaluated in float64 (the observed differences are about 4e-15).
    rng = np.random.default_rng(12)
    for _ in range(100):
        q = rng.uniform(-np.pi, np.pi, 4)
        dq = rng.uniform(-3.0, 3.0, 4)
        ours = arm4_urdf._terms(q, dq)
        ref = arm4._terms(q, dq)
        pinr = arm4_urdf.pinocchio_terms(q, dq)
        for key in KEYS:
            np.testing.assert_allclose(ours[key], ref[key], rtol=0, atol=1e-12, err_msg=key)
            np.testing.assert_allclose(ours[key], pinr[key], rtol=0, atol=1e-12, err_msg=key)
        np.testing.assert_allclose(ours["Jdot"] @ dq, ref["Jdot"] @ dq, rtol=0, atol=1e-12)
        # the compiled jet (what the controller uses) against the symbolic one
        x = np.concatenate([q, dq])
        y, yd, a, b = (np.empty(3), np.empty(3), np.empty(3), np.empty((3, 4)))
        arm4_urdf.output_jet_kernel(x, arm4_urdf.params_array, y, yd, a, b)
        jet = arm4.output_jet(x)
        # a and b involve M^-1 (condition number up to ~1e3 here): 1e-10
        np.testing.assert_allclose(a, jet.a, rtol=0, atol=1e-10)
        np.testing.assert_allclose(b, jet.b, rtol=0, atol=1e-10)
        np.testing.assert_allclose(yd, jet.ydot, rtol=0, atol=1e-12)
        # with link 1's mass on the axis at the origin the potentials agree too
        assert abs(arm4_urdf.energy(x) - arm4.energy(x)) < 1e-12


def test_every_joint_type_against_pinocchio():
    # revolute, prismatic, continuous about an unaligned axis, a locked branch (at a
    # nonzero value), rotated placements and full inertias; joints listed out of tree order
    arm = load_urdf(DATA / "rpcr.urdf", "tip", ["turn", "yaw", "wrist", "slide"],
                    {"fold": 0.4})
    assert arm.joint_kinds == ("continuous", "revolute", "revolute", "prismatic")
    rng = np.random.default_rng(3)
    for _ in range(100):
        q = rng.uniform(-2.0, 2.0, 4)
        q[3] = rng.uniform(0.0, 0.4)
        dq = rng.uniform(-2.0, 2.0, 4)
        ours = arm._terms(q, dq)
        ref = arm.pinocchio_terms(q, dq)
        for key in KEYS:
            # 1e-12 absolute: terms of order 1 computed exactly on both sides
            np.testing.assert_allclose(ours[key], ref[key], rtol=0, atol=1e-12, err_msg=key)
        # dM/dt - 2C is skew-symmetric (Christoffel form)
        S = arm.mass_matrix_dot(q, dq) - 2.0 * ours["C"]
        np.testing.assert_allclose(S, -S.T, rtol=0, atol=1e-12)
        # dM/dt against a central difference along dq (step 1e-6: error ~1e-12 + 1e-10)
        e = 1e-6
        Md = (arm.mass_matrix(q + e * dq) - arm.mass_matrix(q - e * dq)) / (2 * e)
        np.testing.assert_allclose(arm.mass_matrix_dot(q, dq), Md, rtol=0, atol=1e-8)


def test_payload_and_damping_enter_the_dynamics(arm4_urdf, arm4):
    # a tool mass of 0.1 kg in the URDF plus 0.2 kg payload = Arm4 with m_tool = 0.3
    heavy = arm4_urdf.with_payload(0.2)
    ref = arm4.with_params(m_tool=0.3)
    rng = np.random.default_rng(5)
    q, dq = rng.uniform(-2, 2, 4), rng.uniform(-1, 1, 4)
    for key in ("M", "C", "G"):
        np.testing.assert_allclose(heavy._terms(q, dq)[key], ref._terms(q, dq)[key],
                                   rtol=0, atol=1e-12)
    damped = arm4_urdf.with_damping(0.5)
    x, u = np.concatenate([q, dq]), rng.normal(size=4)
    M = arm4_urdf.mass_matrix(q)
    np.testing.assert_allclose(damped.f(0, x, u)[4:], arm4_urdf.f(0, x, u - 0.5 * dq)[4:],
                               rtol=0, atol=1e-10)
    assert np.linalg.cond(M) < 1e6


@needs_robots
@pytest.mark.parametrize("robot", ["panda", "ur5", "kinova"])
def test_example_robots_against_pinocchio(robot):
    _, ee, joints, locked = ROBOTS[robot]
    arm = load_urdf(find_robot(robot), ee, list(joints), locked)
    rng = np.random.default_rng(7)
    lo = np.where(np.isfinite(arm.lower), arm.lower, -np.pi)
    hi = np.where(np.isfinite(arm.upper), arm.upper, np.pi)
    for _ in range(100):
        q = rng.uniform(lo, hi)
        dq = rng.uniform(-2.0, 2.0, arm.n_dof)
        ours = arm._terms(q, dq)
        ref = arm.pinocchio_terms(q, dq)
        scale = max(1.0, float(np.abs(ref["G"]).max()))
        for key in KEYS:
            # relative to the largest term (gravity torques of tens of N m): 1e-12
            np.testing.assert_allclose(ours[key], ref[key], rtol=0, atol=1e-12 * scale,
                                       err_msg=f"{robot} {key}")


def _arm4_text() -> str:
    return ARM4_URDF.read_text()


@pytest.mark.parametrize(("edit", "args", "field", "words"), [
    (None, ("tool", ["q1", "q2", "q3"]), "joints", "neither actuated"),
    (None, ("tool", ["q1", "q2", "q3", "q5"]), "joints[3]", "unknown joint"),
    (None, ("tool", ["q1", "q2", "q3", "tool_joint"]), "joints[3]", "fixed joint"),
    (None, ("tool", ["q1", "q2", "q2", "q4"]), "joints[2]", "twice"),
    (None, ("tol", ["q1", "q2", "q3", "q4"]), "end_effector", "did you mean"),
    (None, ("base", ["q1", "q2", "q3", "q4"]), "end_effector", "fixed to the base"),
    (("<joint name=\"q4\" type=\"continuous\">",
      "<joint name=\"q4\" type=\"continuous\"><mimic joint=\"q3\"/>"),
     ("tool", ["q1", "q2", "q3", "q4"]), "joints[3]", "mimic"),
    (("<joint name=\"q1\" type=\"continuous\">", "<joint name=\"q1\" type=\"floating\">"),
     ("tool", ["q1", "q2", "q3", "q4"]), "urdf", "floating"),
    (("<robot name=\"arm4\">", "<robot name=\"arm4\"><oops>"),
     ("tool", ["q1", "q2", "q3", "q4"]), "urdf", "not valid XML"),
])
def test_bad_input_names_the_field(tmp_path, edit, args, field, words):
    path = tmp_path / "a.urdf"
    text = _arm4_text()
    if edit is not None:
        text = text.replace(*edit)
    path.write_text(text)
    with pytest.raises(UrdfError) as info:
        load_urdf(path, *args)
    assert info.value.field == field
    assert words in info.value.detail


def test_missing_file_and_unknown_robot(tmp_path):
    with pytest.raises(UrdfError, match="file not found") as info:
        load_urdf(tmp_path / "none.urdf", "tool", ["q1"])
    assert info.value.field == "urdf"
    with pytest.raises(UrdfError, match="unknown robot") as info:
        find_robot("pandas")
    assert info.value.field == "robot"


def test_robot_data_missing_gives_a_clear_error(monkeypatch, tmp_path):
    import syncpath.plants.urdf as mod

    monkeypatch.setattr(mod, "_robot_data_roots", lambda: [tmp_path])
    with pytest.raises(UrdfError, match=r"syncpath\[robots\]"):
        mod.find_robot("ur5")


# --------------------------------------------------------------------------- malformed URDFs
# Each of these used to pass silently with a wrong model (urdfdom drops an <inertial> it
# cannot parse, Pinocchio accepts negative masses and inertias), print urdfdom's C++ errors
# on stderr with an uninformative message, or crash the process (a kinematic loop).

_LINK2_MASS = '<mass value="0.5"/>'
_Q4 = '<joint name="q4" type="continuous">'


@pytest.mark.parametrize(("edit", "words"), [
    ((_LINK2_MASS, '<mass value="nan"/>'), 'link \'link2\': <mass value="nan"> is not a finite'),
    ((_LINK2_MASS, '<mass value="heavy"/>'), "is not a finite number"),
    ((_LINK2_MASS, '<mass value="-0.5"/>'), "negative mass"),
    (('ixx="0.005"', 'ixx="-0.005"'), "not positive semi-definite"),
    (('<origin xyz="0.335 0 0" rpy="0 0 0"/>\n    <axis', '<origin xyz="0.335 inf 0"/>\n    <axis'),
     "is not 3 finite numbers"),
    (('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>'), "zero axis"),
    ((_Q4, '<joint name="q4" type="revolut">'), 'unknown type \'revolut\''),
    ((_Q4, '<joint name="q3" type="continuous">'), "joint 'q3' is defined twice"),
    (('<parent link="link3"/>', '<parent link="link33"/>'), 'did you mean "link3"'),
    (("</robot>", '<link name="orphan"/></robot>'), "2 root links"),
    (("</robot>", '<joint name="loop" type="fixed"><parent link="tool"/>'
                  '<child link="link2"/></joint></robot>'), "child of two joints"),
    ((_Q4, '<joint name="q4" type="revolute"><limit lower="1" upper="-1" effort="1" '
           'velocity="1"/>'), "lower limit 1 above its upper limit -1"),
    (('<robot name="arm4">', '<robot name="arm4" xmlns:xacro="http://www.ros.org/wiki/xacro">'
                             '<xacro:property name="l" value="1"/>'), "xacro"),
])
def test_malformed_urdf_is_rejected_before_pinocchio(tmp_path, edit, words):
    # run in a subprocess: a kinematic loop crashed Pinocchio's parser (segfault)
    import subprocess
    import sys

    text = _arm4_text()
    assert edit[0] in text
    path = tmp_path / "bad.urdf"
    path.write_text(text.replace(edit[0], edit[1], 1))
    code = ("import sys\nfrom syncpath.plants.urdf import UrdfError, load_urdf\n"
            f"try:\n    load_urdf({str(path)!r}, 'tool', ['q1', 'q2', 'q3', 'q4'])\n"
            "except UrdfError as e:\n    print(e.field + '|' + e.detail)\n"
            "else:\n    print('accepted')\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    field, _, detail = proc.stdout.strip().partition("|")
    assert field == "urdf" and words in detail, proc.stdout
    assert proc.stderr == ""  # nothing of urdfdom's C++ error output


def test_urdfdom_errors_are_captured_into_the_message(tmp_path, capfd):
    # a revolute joint without <limit>: urdfdom refuses it on stderr; the message says why
    text = _arm4_text().replace(_Q4, '<joint name="q4" type="revolute">')
    path = tmp_path / "nolimit.urdf"
    path.write_text(text)
    with pytest.raises(UrdfError, match="does not specify limits") as info:
        load_urdf(path, "tool", ["q1", "q2", "q3", "q4"])
    assert info.value.field == "urdf"
    out = capfd.readouterr()
    assert "Error" not in out.err and "Error" not in out.out


@pytest.mark.parametrize(("text", "words"), [
    ("", "is empty"),
    ('<robot name="r"><link name="base"/></robot>', "has no movable joint"),
])
def test_empty_and_jointless_urdfs(tmp_path, text, words):
    path = tmp_path / "r.urdf"
    path.write_text(text)
    with pytest.raises(UrdfError, match=words) as info:
        load_urdf(path, "base", ["q1", "q2", "q3"])
    assert info.value.field == "urdf"


def test_mass_matrix_defect_names_the_joint_that_moves_no_mass(tmp_path):
    # the tool and the last link massless: q4 moves nothing, M is singular everywhere
    text = _arm4_text()
    text = text.replace('<mass value="0.3"/>', '<mass value="0"/>').replace(
        '<mass value="0.1"/>', '<mass value="0"/>').replace(
        'iyy="0.0028056250000000003" iyz="0" izz="0.0028056250000000003"',
        'iyy="0" iyz="0" izz="0"')
    path = tmp_path / "massless.urdf"
    path.write_text(text)
    arm = load_urdf(path, "tool", ["q1", "q2", "q3", "q4"])
    assert arm.mass_matrix_defect([0.1, 0.2, 0.3, 0.4]) == ["q4"]
    assert load_urdf(ARM4_URDF, "tool", ["q1", "q2", "q3", "q4"]).mass_matrix_defect(
        [0.1, 0.2, 0.3, 0.4]) is None


def test_locked_joints_keep_their_limits():
    arm = load_urdf(DATA / "rpcr.urdf", "tip", ["yaw", "slide", "turn", "wrist"],
                    {"fold": 0.4})
    assert arm.locked_limits == {"fold": (-1.0, 1.0)}
