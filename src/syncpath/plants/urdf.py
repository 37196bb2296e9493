"""Fully actuated arms read from URDF: Pinocchio as the reference, compiled kernels for speed.

:func:`load_urdf` reads a URDF with Pinocchio (``pin.buildModelFromUrdf``), holds every
joint that is not actuated at a given value (``locked_joints``, Pinocchio's
``buildReducedModel``, which merges the bodies rigidly), checks what syncpath needs (a
fixed base, one-degree-of-freedom revolute, continuous or prismatic joints, no mimic or
passive joints, an end-effector frame that moves) and packs the joint placements, axes and
inertias into the flat parameter array of :mod:`syncpath.plants.rigid_body`. The result,
:class:`UrdfArm`, is an :class:`~syncpath.plants.euler_lagrange.EulerLagrangeSystem` whose
output is the position of the end-effector frame (m, world frame), so the Euler-Lagrange
normal form and agents use it as they use :class:`~syncpath.plants.arm4.Arm4`.

Pinocchio stays available as the reference: :meth:`UrdfArm.pinocchio_terms` evaluates
``M, C, G``, the frame position, its Jacobian and the Jacobian's time derivative with
Pinocchio's own algorithms (used by the tests and by :mod:`syncpath.plants.workspace` only
through the compiled kernels).

Robot names (``robot = "panda"`` etc.) resolve to the URDFs of example-robot-data, the
optional extra ``syncpath[robots]``, see :func:`find_robot`.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import rigid_body as rb
from .el_kernels import _Kernels
from .euler_lagrange import EulerLagrangeSystem
from .rigid_body_layout import BLOCK, HEADER, LAYOUT_VERSION
from .urdf_xml import JointInfo, UrdfError, captured_stderr, read_xml, suggest, urdfdom_errors

__all__ = ["ROBOTS", "UrdfArm", "UrdfError", "find_robot", "load_urdf"]

FloatArray = np.ndarray


#: Robots of example-robot-data by name: (path under its ``robots`` folder, default end
#: effector, actuated joints in order, joints held by default {name: value}).
ROBOTS: dict[str, tuple[str, str, tuple[str, ...], dict[str, float]]] = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp",
              tuple(f"panda_joint{i}" for i in range(1, 8)),
              {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0",
            ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
             "wrist_2_joint", "wrist_3_joint"), {}),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector",
               tuple(f"j2s6s200_joint_{i}" for i in range(1, 7)), {}),
}


def _robot_data_roots() -> list[Path]:
    """Candidate ``share/example-robot-data/robots`` folders, most specific first."""
    roots: list[Path] = []
    env = os.environ.get("EXAMPLE_ROBOT_DATA_DIR")
    if env:
        roots.append(Path(env))
    try:
        from importlib import metadata

        dist = metadata.distribution("example-robot-data")
        for f in dist.files or ():
            parts = Path(str(f)).parts
            if "example-robot-data" in parts and "robots" in parts:
                i = parts.index("robots")
                if i > 0 and parts[i - 1] == "example-robot-data":
                    roots.append(Path(str(dist.locate_file(Path(*parts[: i + 1])))))
                    break
    except Exception:  # not installed, or metadata without a file list
        pass
    for entry in sys.path:
        roots.append(Path(entry) / "cmeel.prefix" / "share" / "example-robot-data" / "robots")
    roots.append(Path(sys.prefix) / "share" / "example-robot-data" / "robots")
    return roots


def find_robot(name: str) -> Path:
    """The URDF file of a robot of example-robot-data (see :data:`ROBOTS`).

    Looks in ``$EXAMPLE_ROBOT_DATA_DIR`` (a ``robots`` folder), then in the files of the
    installed ``example-robot-data`` distribution (it installs under a cmeel prefix), then
    in every ``cmeel.prefix`` on ``sys.path``.

    Raises
    ------
    UrdfError
        For an unknown name (field ``robot``) or when the data is not installed.
    """
    if name not in ROBOTS:
        raise UrdfError("robot", f"unknown robot {name!r}; expected one of "
                        f"{', '.join(repr(r) for r in ROBOTS)} (or urdf = \"path/to/robot.urdf\")")
    rel = ROBOTS[name][0]
    for root in _robot_data_roots():
        path = root / rel
        if path.is_file():
            return path
    raise UrdfError("robot", f"robot = {name!r} needs the URDFs of example-robot-data, which "
                    "are not installed (pip install 'syncpath[robots]', or set "
                    "EXAMPLE_ROBOT_DATA_DIR to its robots folder, or give urdf = "
                    "\"path/to/robot.urdf\")")


def _joint_axis(model: Any, j: int) -> tuple[str, FloatArray]:
    """('revolute' | 'prismatic', unit axis in the joint frame) from the motion subspace."""
    import pinocchio as pin

    jm = model.joints[j]
    jd = jm.createData()
    jm.calc(jd, pin.neutral(model))
    S = np.asarray(jd.S, dtype=float).reshape(6, -1)[:, 0]
    lin, ang = S[:3], S[3:]
    if np.linalg.norm(lin) < 1e-12 and abs(np.linalg.norm(ang) - 1.0) < 1e-9:
        return "revolute", ang / np.linalg.norm(ang)
    if np.linalg.norm(ang) < 1e-12 and abs(np.linalg.norm(lin) - 1.0) < 1e-9:
        return "prismatic", lin / np.linalg.norm(lin)
    return "other", S


def _param_names(joints: Sequence[str]) -> list[str]:
    names = ["layout", "n_joints", "n_params", "gx", "gy", "gz", "ee_body", "ee_x", "ee_y",
             "ee_z"]
    fields = (["parent", "q_index", "type"] + [f"R{r}{c}" for r in range(3) for c in range(3)]
              + ["px", "py", "pz", "axis_x", "axis_y", "axis_z", "mass", "com_x", "com_y",
                 "com_z", "ixx", "ixy", "ixz", "iyy", "iyz", "izz", "damping"])
    assert len(fields) == BLOCK
    for j in joints:
        names += [f"{j}.{f}" for f in fields]
    return names


class UrdfArm(EulerLagrangeSystem):
    """A fixed-base, fully actuated arm from a URDF; output = end-effector position (m).

    Build one with :func:`load_urdf`. State ``x = (q, dq)`` in the order of
    :attr:`joint_names` (named ``q1..qN, dq1..dqN``), input joint torques (N m) or forces
    (N) ``tau1..tauN``, output ``y`` = position of the frame :attr:`end_effector` in the
    world (base) frame, shape (3,).

    Attributes
    ----------
    joint_names : tuple of str
        The actuated joints, in state order.
    joint_kinds : tuple of str
        "revolute", "continuous" or "prismatic" per joint.
    lower, upper : ndarray, shape (N,)
        Position limits of the URDF (rad or m; infinite for continuous joints).
    end_effector : str
        The output frame.
    urdf : Path
    locked_joints : dict of str to float
        Joints held at fixed values (merged rigidly into their parent body).
    locked_limits : dict of str to (float, float)
        The URDF's position limits of the locked joints (infinite for continuous joints).
    payload : float
        Point mass added at the end effector (kg).
    damping : ndarray, shape (N,)
        Viscous joint damping in the model (N m s/rad), zero unless asked for.
    """

    def __init__(self, *, urdf: Path, joint_names: Sequence[str], joint_kinds: Sequence[str],
                 lower: FloatArray, upper: FloatArray, end_effector: str,
                 locked_joints: Mapping[str, float], params: FloatArray, pin_model: Any,
                 pin_frame: int, pin_q_index: Sequence[int], pin_v_index: Sequence[int],
                 payload: float, damping: FloatArray) -> None:
        self.urdf = Path(urdf)
        self.joint_names = tuple(joint_names)
        self.joint_kinds = tuple(joint_kinds)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.end_effector = end_effector
        self.locked_joints = dict(locked_joints)
        self.locked_limits: dict[str, tuple[float, float]] = {}
        self.payload = float(payload)
        self.damping = np.asarray(damping, dtype=float)
        self._pin_model = pin_model
        self._pin_data = pin_model.createData()
        self._pin_frame = int(pin_frame)
        self._pin_q = tuple(int(i) for i in pin_q_index)
        self._pin_v = tuple(int(i) for i in pin_v_index)
        self._callables = None
        self._potential = None
        N = len(self.joint_names)
        kernels = _Kernels(
            output_jet=rb.output_jet, config_jet=rb.config_jet, dynamics=rb.dynamics,
            output=rb.output, callbacks=(rb.output_jet_cb, rb.config_jet_cb, rb.dynamics_cb),
            fill_terms=rb.fill_terms, fill_mdot=rb.fill_mdot, energy=rb.energy)
        names = _param_names(self.joint_names)
        self._setup(kernels, n_dof=N, n_inputs=N, n_outputs=3,
                    params=dict(zip(names, np.asarray(params, dtype=float).tolist(),
                                    strict=True)),
                    state_names=[f"q{i}" for i in range(1, N + 1)]
                    + [f"dq{i}" for i in range(1, N + 1)],
                    input_names=[f"tau{i}" for i in range(1, N + 1)],
                    output_names=["y1", "y2", "y3"], name=self.urdf.stem)

    # -- geometry ---------------------------------------------------------------------------

    def forward_kinematics(self, q: Any) -> FloatArray:
        """End-effector position(s) (m): q (N,) -> (3,), or (n, N) -> (n, 3)."""
        q = np.asarray(q, dtype=float)
        single = q.ndim == 1
        Q = np.atleast_2d(q)
        if Q.shape[1] != self.n_dof:
            raise ValueError(f"expected q of shape ({self.n_dof},) or (n, {self.n_dof}), "
                             f"got {q.shape}")
        out = np.empty((Q.shape[0], 3))
        x = np.zeros(2 * self.n_dof)
        for i, qi in enumerate(Q):
            x[: self.n_dof] = qi
            rb.output(x, self.params_array, out[i])
        return out[0] if single else out

    def jacobian(self, q: Any) -> FloatArray:
        """Position Jacobian ``dy/dq`` (3, N) at ``q`` (N,)."""
        return self.task_jacobian(q)

    def mass_matrix_defect(self, q: Any) -> list[str] | None:
        """None if ``M(q)`` is positive definite, else the joints that move no inertia there.

        The normal form needs ``M^-1``. A joint whose subtree has no inertia about its axis
        (no mass along a prismatic one) has a zero diagonal entry of ``M``: those joints are
        listed (the list is empty when ``M`` is singular otherwise, or not finite).
        """
        M = self.mass_matrix(np.asarray(q, dtype=float))
        d = np.diag(M)
        scale = float(np.max(np.abs(d))) if np.all(np.isfinite(M)) else math.nan
        if scale > 0.0:
            eig = np.linalg.eigvalsh(0.5 * (M + M.T))
            if eig[0] > 1e-12 * scale:
                return None
        return [n for n, v in zip(self.joint_names, d, strict=True)
                if not abs(v) > 1e-12 * scale]

    def within_limits(self, q: Any, tol: float = 1e-9) -> bool:
        """Whether ``q`` (N,) lies within the URDF's position limits."""
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))

    # -- Pinocchio reference ------------------------------------------------------------------

    @property
    def pinocchio_model(self) -> Any:
        """The reduced Pinocchio model (locked joints merged)."""
        return self._pin_model

    def pinocchio_configuration(self, q: Any) -> FloatArray:
        """Pinocchio's configuration vector for joint positions ``q`` (N,)."""
        import pinocchio as pin

        q = np.asarray(q, dtype=float)
        out = pin.neutral(self._pin_model).copy()
        for i, kind in enumerate(self.joint_kinds):
            k = self._pin_q[i]
            if kind == "continuous":
                out[k], out[k + 1] = math.cos(q[i]), math.sin(q[i])
            else:
                out[k] = q[i]
        return out

    def pinocchio_terms(self, q: Any, dq: Any | None = None) -> dict[str, FloatArray]:
        """``M, C, G, h, J, Jdot`` computed by Pinocchio, in the order of :attr:`joint_names`.

        ``C`` is ``computeCoriolisMatrix``, ``G`` ``computeGeneralizedGravity``, ``J`` the
        position rows of the frame Jacobian in ``LOCAL_WORLD_ALIGNED`` and ``Jdot`` those of
        ``getFrameJacobianTimeVariation``. The model's joint damping is not included.
        """
        import pinocchio as pin

        model, data = self._pin_model, self._pin_data
        N = self.n_dof
        q = np.asarray(q, dtype=float)
        dq = np.zeros(N) if dq is None else np.asarray(dq, dtype=float)
        qp = self.pinocchio_configuration(q)
        v = np.zeros(model.nv)
        iv = list(self._pin_v)
        v[iv] = dq
        M = pin.crba(model, data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        C = pin.computeCoriolisMatrix(model, data, qp, v)
        G = pin.computeGeneralizedGravity(model, data, qp)
        pin.forwardKinematics(model, data, qp, v)
        pin.updateFramePlacements(model, data)
        h = data.oMf[self._pin_frame].translation.copy()
        pin.computeJointJacobians(model, data, qp)
        J = pin.getFrameJacobian(model, data, self._pin_frame,
                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        pin.computeJointJacobiansTimeVariation(model, data, qp, v)
        Jd = pin.getFrameJacobianTimeVariation(model, data, self._pin_frame,
                                               pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        ix = np.ix_(iv, iv)
        return {"M": M[ix], "C": C[ix], "G": G[iv], "h": h, "J": J[:, iv], "Jdot": Jd[:, iv]}

    # -- variants -------------------------------------------------------------------------------

    def with_payload(self, mass: float) -> UrdfArm:
        """A copy with a point mass ``mass`` (kg) added at the end effector."""
        return load_urdf(self.urdf, self.end_effector, self.joint_names, self.locked_joints,
                         payload=self.payload + float(mass), damping=self.damping)

    def with_damping(self, damping: float | Sequence[float]) -> UrdfArm:
        """A copy with viscous joint damping (N m s/rad per joint, or one for all)."""
        return load_urdf(self.urdf, self.end_effector, self.joint_names, self.locked_joints,
                         payload=self.payload, damping=damping)

    def __repr__(self) -> str:
        return (f"UrdfArm({self.urdf.name!r}, joints={list(self.joint_names)}, "
                f"end_effector={self.end_effector!r})")


def _combine_point_mass(mass: float, com: FloatArray, I: FloatArray, pm: float,
                        r: FloatArray) -> tuple[float, FloatArray, FloatArray]:
    """Body (mass, com, inertia about com) plus a point mass pm at r (same frame)."""
    total = mass + pm
    if total <= 0.0:
        return mass, com, I
    c = (mass * com + pm * r) / total
    d1 = com - c
    d2 = r - c
    out = (I + mass * (d1 @ d1 * np.eye(3) - np.outer(d1, d1))
           + pm * (d2 @ d2 * np.eye(3) - np.outer(d2, d2)))
    return total, c, out


def load_urdf(
    urdf: str | os.PathLike[str],
    end_effector: str,
    joints: Sequence[str],
    locked_joints: Mapping[str, float] | None = None,
    *,
    payload: float = 0.0,
    damping: float | Sequence[float] = 0.0,
) -> UrdfArm:
    """Read a URDF as a fully actuated arm whose output is a frame's position.

    Parameters
    ----------
    urdf : path
        The URDF file. Meshes are never loaded (only the kinematic and inertial tree).
    end_effector : str
        A frame of the model (a link, a joint, or a frame added by a fixed joint).
    joints : sequence of str
        The actuated joints, in state order: revolute, continuous or prismatic.
    locked_joints : mapping of str to float, optional
        Every other movable joint, held at a value (rad or m), e.g. a gripper's fingers.
    payload : float
        Point mass (kg) added at the end effector (for model-error studies).
    damping : float or sequence of float
        Viscous joint damping (N m s/rad), one value for all joints or one per joint.

    Returns
    -------
    UrdfArm

    Raises
    ------
    UrdfError
        Naming the setting: ``urdf`` (missing or malformed file, floating or multi-DOF
        joints), ``joints`` / ``joints[i]`` (unknown, fixed, duplicated, mimic or passive
        joints), ``locked_joints.NAME``, ``end_effector`` (unknown frame, or a frame fixed to
        the base).
    """
    import pinocchio as pin

    path = Path(urdf)
    xml = read_xml(path)
    failure = ""
    with captured_stderr() as printed:
        try:
            full = pin.buildModelFromUrdf(str(path))
        except Exception as exc:  # Pinocchio raises several types for bad files
            full = None
            failure = " ".join(str(exc).split()) or type(exc).__name__
    # urdfdom reports on stderr, and drops what it cannot parse (an <inertial> with a bad
    # number becomes a massless link): any report is an error
    reports = urdfdom_errors("".join(printed))
    if full is None or reports:
        msg = "; ".join(reports) if reports else failure
        raise UrdfError("urdf", f"Pinocchio cannot read {path}: {msg}")
    if full.njoints <= 1:
        raise UrdfError("urdf", f"{path.name} has no movable joint (revolute, continuous or "
                        "prismatic); an arm needs at least 3")
    movable = [full.names[j] for j in range(1, full.njoints)]
    locked = dict(locked_joints or {})
    joints = list(joints)
    if not joints:
        raise UrdfError("joints", "expected at least one actuated joint")
    for j in range(1, full.njoints):
        jm = full.joints[j]
        if jm.nv != 1:
            kind = xml.get(full.names[j], JointInfo("", "multi-DOF", None)).kind
            raise UrdfError("urdf", f"joint {full.names[j]!r} is a {kind} joint with {jm.nv} "
                            "degrees of freedom; syncpath supports fixed-base arms with "
                            "revolute, continuous and prismatic joints")
        if _joint_axis(full, j)[0] == "other":
            raise UrdfError("urdf", f"joint {full.names[j]!r} is neither a revolute nor a "
                            "prismatic joint (helical?); not supported")

    def check_name(name: str, field: str) -> None:
        if name in movable:
            return
        info = xml.get(name)
        if info is not None and info.kind == "fixed":
            raise UrdfError(field, f"{name!r} is a fixed joint of {path.name}; expected a "
                            f"movable joint ({', '.join(movable)})")
        raise UrdfError(field, f"unknown joint {name!r}{suggest(name, movable)} (movable "
                        f"joints of {path.name}: {', '.join(movable)})")

    seen: set[str] = set()
    for i, name in enumerate(joints):
        check_name(name, f"joints[{i}]")
        if name in seen:
            raise UrdfError(f"joints[{i}]", f"joint {name!r} is listed twice")
        seen.add(name)
        info = xml.get(name)
        if info is not None and info.mimic is not None:
            raise UrdfError(f"joints[{i}]", f"{name!r} is a mimic joint (it follows "
                            f"{info.mimic!r}): an actuated joint must be independent; hold it "
                            f"with locked_joints = {{{name} = value}}")
    for name, value in locked.items():
        check_name(name, f"locked_joints.{name}")
        if name in seen:
            raise UrdfError(f"locked_joints.{name}", f"{name!r} is also in joints; a joint is "
                            "either actuated or locked")
        if not math.isfinite(float(value)):
            raise UrdfError(f"locked_joints.{name}", f"expected a finite value, got {value!r}")
    passive = [n for n in movable if n not in seen and n not in locked]
    if passive:
        listing = ", ".join(f"{n} = 0.0" for n in passive)
        raise UrdfError("joints", f"the joint{'s' * (len(passive) > 1)} "
                        f"{', '.join(repr(n) for n in passive)} of {path.name} "
                        f"{'are' if len(passive) > 1 else 'is'} neither actuated (joints) nor "
                        f"held (locked_joints): syncpath needs a fully actuated arm; list "
                        f"{'them' if len(passive) > 1 else 'it'} in joints or hold "
                        f"{'them' if len(passive) > 1 else 'it'} with locked_joints = "
                        f"{{{listing}}}")
    # lock: Pinocchio merges the held bodies into their parents
    qref = pin.neutral(full).copy()
    lock_ids = []
    locked_limits: dict[str, tuple[float, float]] = {}
    for name, value in locked.items():
        j = full.getJointId(name)
        lock_ids.append(j)
        k = full.idx_qs[j]
        if full.joints[j].nq == 2:
            qref[k], qref[k + 1] = math.cos(value), math.sin(value)
            locked_limits[name] = (-math.inf, math.inf)
        else:
            qref[k] = float(value)
            locked_limits[name] = (float(full.lowerPositionLimit[k]),
                                   float(full.upperPositionLimit[k]))
    model = pin.buildReducedModel(full, lock_ids, qref) if lock_ids else full
    N = model.njoints - 1
    index = {name: i for i, name in enumerate(joints)}
    # the end effector
    if not model.existFrame(end_effector):
        frames = [f.name for f in model.frames if f.name != "universe"]
        raise UrdfError("end_effector", f"unknown frame {end_effector!r}"
                        f"{suggest(end_effector, frames)} (frames of {path.name} include "
                        f"{', '.join(frames[-6:])})")
    fid = model.getFrameId(end_effector)
    frame = model.frames[fid]
    if frame.parentJoint == 0:
        raise UrdfError("end_effector", f"frame {end_effector!r} is fixed to the base (no "
                        "actuated joint moves it)")
    dvec = np.broadcast_to(np.asarray(damping, dtype=float), (len(joints),)).copy()
    if not np.all(np.isfinite(dvec)) or np.any(dvec < 0):
        raise UrdfError("damping", f"expected damping >= 0, got {damping!r}")
    if not (math.isfinite(payload) and payload >= 0.0):
        raise UrdfError("payload", f"expected a payload mass >= 0 (kg), got {payload!r}")
    # pack the tree (Pinocchio's joint order is topological: parents[j] < j)
    g = np.asarray(model.gravity.linear, dtype=float)
    header = [LAYOUT_VERSION, float(N), float(HEADER + BLOCK * N), g[0], g[1], g[2],
              float(frame.parentJoint - 1), *frame.placement.translation.tolist()]
    blocks: list[float] = []
    kinds, lower, upper = [""] * N, np.empty(N), np.empty(N)
    q_index, v_index = [0] * N, [0] * N
    ee_r = np.asarray(frame.placement.translation, dtype=float)
    for j in range(1, model.njoints):
        name = model.names[j]
        qi = index[name]
        kind, axis = _joint_axis(model, j)
        jm = model.joints[j]
        if kind == "revolute" and jm.nq == 2:
            kinds[qi] = "continuous"
            lower[qi], upper[qi] = -math.inf, math.inf
        else:
            kinds[qi] = kind
            lower[qi] = float(model.lowerPositionLimit[jm.idx_q])
            upper[qi] = float(model.upperPositionLimit[jm.idx_q])
        q_index[qi], v_index[qi] = jm.idx_q, jm.idx_v
        place = model.jointPlacements[j]
        inert = model.inertias[j]
        mass = float(inert.mass)
        com = np.asarray(inert.lever, dtype=float)
        I = np.asarray(inert.inertia, dtype=float)
        if payload > 0.0 and j == frame.parentJoint:
            mass, com, I = _combine_point_mass(mass, com, I, payload, ee_r)
        blocks += [float(model.parents[j] - 1), float(qi), 0.0 if kind == "revolute" else 1.0]
        blocks += np.asarray(place.rotation, dtype=float).ravel().tolist()
        blocks += np.asarray(place.translation, dtype=float).tolist()
        blocks += axis.tolist()
        blocks += [mass, *com.tolist()]
        blocks += [I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2]]
        blocks += [float(dvec[qi])]
    params = np.asarray(header + blocks, dtype=np.float64)
    # joint names in body order for the parameter names
    body_joints = [model.names[j] for j in range(1, model.njoints)]
    arm = UrdfArm(urdf=path, joint_names=joints, joint_kinds=kinds, lower=lower, upper=upper,
                  end_effector=end_effector, locked_joints=locked, params=params,
                  pin_model=model, pin_frame=fid, pin_q_index=q_index, pin_v_index=v_index,
                  payload=payload, damping=dvec)
    # parameter names follow the bodies' order, not the state order
    arm.param_names = tuple(_param_names(body_joints))
    arm.locked_limits = locked_limits
    return arm
