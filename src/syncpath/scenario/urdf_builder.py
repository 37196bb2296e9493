"""The builder of ``model = "urdf"`` agents: load, check the workspace, build the agent.

Checks, before anything is simulated (all errors name the key):

* the URDF and its joints (:func:`syncpath.plants.urdf.load_urdf`): file, fixed base, joint
  types, mimic and passive joints, the end-effector frame;
* the curve (R^3) and its reachability with the extra joints at their set points: inverse
  kinematics of the three moving joints by continuation along 1024 samples, starting from
  the initial configuration; unreachable or singular arc-length intervals are rejected
  with set points that work when the search finds some; joint-limit excursions are warned;
* the decoupling matrix of the normal form along the curve (Lemma 3.2.2);
* the start: inside the tube around the curve, not kinematically singular.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .checks import AgentInfo, agent_curve, check_start, fmt_point, keyed
from .schema import ScenarioError, UrdfSpec

__all__ = ["build_urdf", "load_arm"]

#: Samples of the curve for the inverse-kinematics continuation.
N_IK_SAMPLES = 1024
#: Samples of the curve for the decoupling-matrix check.
N_DECOUPLING_SAMPLES = 256
#: Largest accepted condition number of the decoupling matrix.
COND_MAX = 1e8

_ARMS: dict[tuple, Any] = {}


def load_arm(spec: UrdfSpec, base: str, **variant: Any) -> Any:
    """The UrdfArm of a spec (cached per process and file version); errors name the key."""
    from ..plants.urdf import UrdfError, find_robot, load_urdf

    try:
        path = find_robot(spec.robot) if spec.robot is not None else spec.urdf
        try:  # an edited file is read again (same path, new contents)
            st = Path(path).stat()
            stamp: tuple = (st.st_mtime_ns, st.st_size)
        except OSError:
            stamp = ()
        key = (str(path), stamp, spec.end_effector, tuple(spec.joints or ()),
               tuple(sorted((spec.locked_joints or {}).items())),
               tuple(sorted(variant.items())))
        if key not in _ARMS:
            _ARMS[key] = load_urdf(path, spec.end_effector, list(spec.joints or ()),
                                   spec.locked_joints or {}, **variant)
        return _ARMS[key]
    except UrdfError as exc:
        raise ScenarioError(exc.detail, f"{base}.{exc.field}") from None


def _fmt_setpoints(names: list[str], values: np.ndarray) -> str:
    return "{" + ", ".join(f"{n} = {v:.3f}" for n, v in zip(names, values, strict=True)) + "}"


def _check_mass_matrix(arm: Any, q0: np.ndarray, base: str, qkey: str) -> None:
    """M(q) must be positive definite: at the start, and then at a generic configuration."""
    bad = arm.mass_matrix_defect(q0)
    if bad is None:
        return
    generic = q0 + 0.3 + 0.1 * np.arange(arm.n_dof)
    still = arm.mass_matrix_defect(generic)
    who = (f" (joint{'s' * (len(bad) > 1)} {', '.join(bad)} move{'s' * (len(bad) == 1)} no "
           "mass or inertia)") if bad else ""
    if still is not None:
        raise ScenarioError(
            f"the mass matrix of {arm.urdf.name} is singular{who}; a fully actuated arm needs "
            "M(q) positive definite: give the links moved by every joint a mass and an "
            "inertia", f"{base}.urdf")
    raise ScenarioError(
        f"the mass matrix is singular at the initial configuration {fmt_point(q0)}{who}; "
        "start elsewhere (the normal form needs M(q) positive definite)", qkey)


def _warn_limits(arm: Any, spec: UrdfSpec, q0: np.ndarray, base: str, qkey: str,
                 warns: list[str]) -> None:
    """Warn for joint values outside the URDF's limits (the controller's model has none)."""
    kinds = dict(zip(arm.joint_names, arm.joint_kinds, strict=True))
    limits = {n: (float(lo), float(hi))
              for n, lo, hi in zip(arm.joint_names, arm.lower, arm.upper, strict=True)}
    limits.update(getattr(arm, "locked_limits", {}))

    def outside(items: list[tuple[str, float]]) -> str:
        out, degrees = [], False
        for n, v in items:
            lo, hi = limits.get(n, (-np.inf, np.inf))
            if lo - 1e-9 <= v <= hi + 1e-9:
                continue
            unit = "m" if kinds.get(n) == "prismatic" else "rad"
            degrees |= unit == "rad" and abs(v) > 2.0 * np.pi
            out.append(f"{n} = {v:.4g} {unit} (limits [{lo:.4g}, {hi:.4g}])")
        if not out:
            return ""
        return (", ".join(out) + " outside the URDF's joint limits (the controller's model "
                "has no limits" + ("; angles are in radians" if degrees else "") + ")")

    msg = outside(list(zip(arm.joint_names, q0.tolist(), strict=True)))
    if msg:
        warns.append(f"{qkey}: {msg}")
    for table, values in (("extra_joint_setpoints", spec.extra_joint_setpoints),
                          ("locked_joints", arm.locked_joints)):
        for n, v in values.items():
            msg = outside([(n, float(v))])
            if msg:
                warns.append(f"{base}.{table}.{n}: {msg}")


def build_urdf(name: str, spec: UrdfSpec, warns: list[str]) -> tuple[Any, AgentInfo]:
    from ..agent.definitions import EulerLagrangeAgent
    from ..control import TransversalPD
    from ..plants import workspace as ws

    base = f"agents.{name}"
    arm = load_arm(spec, base)
    joints = list(arm.joint_names)
    extra_names = list(spec.extra_joint_setpoints)
    extra = [joints.index(n) for n in extra_names]
    setpoints = np.array([spec.extra_joint_setpoints[n] for n in extra_names], dtype=float)
    c, report = agent_curve(name, spec, 3, "urdf", warns)
    q0 = np.asarray(spec.initial_joints, dtype=float)
    dq0 = (np.zeros(arm.n_dof) if spec.initial_joint_rates is None
           else np.asarray(spec.initial_joint_rates, dtype=float))
    qkey = f"{base}.initial_joints"
    if spec.initial_position is not None:
        # the start position, by inverse kinematics of the moving joints from initial_joints
        # (the seed, which picks the branch) with the extra joints at their set points
        seed = q0.copy()
        seed[extra] = setpoints
        target = np.asarray(spec.initial_position, dtype=float)
        q0, ok = ws.ik_point(arm, target, seed, extra)
        qkey = f"{base}.initial_position"
        if not ok:
            raise ScenarioError(
                f"{fmt_point(target)} m is not reached by inverse kinematics from "
                f"initial_joints with extra_joint_setpoints = "
                f"{_fmt_setpoints(extra_names, setpoints)} (out of reach, or try another "
                "initial_joints as the starting guess)", qkey)
    _check_mass_matrix(arm, q0, base, qkey)
    _warn_limits(arm, spec, q0, base, qkey, warns)
    y0 = arm.forward_kinematics(q0)
    # the start: not singular, inside the tube
    tol = 1e-3 * ws.arm_scale(arm)
    moving = [j for j in range(arm.n_dof) if j not in extra]
    Jm = arm.task_jacobian(q0)[:, moving]
    smin = float(np.linalg.svd(Jm, compute_uv=False)[-1])
    if smin < tol:
        raise ScenarioError(
            f"the initial configuration {fmt_point(q0)} is kinematically singular for the "
            f"moving joints {', '.join(joints[j] for j in moving)} (smallest singular value "
            f"of their Jacobian {smin:.3g} < {tol:.3g} m/rad)", qkey)
    dist, radius, reason = check_start(name, qkey, c, report, y0,
                                        "the initial end-effector position", warns)
    # reachability along the curve with the extra joints held (continuation from the start)
    lam = np.linspace(0.0, c.period, N_IK_SAMPLES, endpoint=False)
    with keyed(f"{base}.curve", rekey=True):
        pts = c(lam)
        s = np.asarray(c.arc_length(lam), dtype=float)
    start = int(np.argmin(np.linalg.norm(pts - y0, axis=1)))
    seeds = [q0]
    fails, limits, ik = ws.check_curve(arm, pts, s, extra, setpoints, seeds, start=start)
    if fails:
        iv = fails[0]
        more = f" (and {len(fails) - 1} more interval(s))" if len(fails) > 1 else ""
        found = ws.suggest_setpoints(arm, pts, extra, setpoints, seeds, start=start)
        if found:
            hint = ("; it is reachable with extra_joint_setpoints = "
                    + " or ".join(_fmt_setpoints(extra_names, f) for f in found))
        elif extra:
            hint = "; the search over the extra joints' set points found none that works"
        else:
            hint = ""
        raise ScenarioError(
            f"curve unreachable for arc length in [{iv.start:.4g}, {iv.end:.4g}] m with "
            f"extra_joint_setpoints = {_fmt_setpoints(extra_names, setpoints)}: {iv.reason}"
            f"{more}{hint}", f"{base}.curve")
    for iv in limits[:1]:
        warns.append(f"{base}.curve: the inverse kinematics along the curve leaves the URDF's "
                     f"joint limits for arc length in [{iv.start:.4g}, {iv.end:.4g}] m (the "
                     "controller's model has no limits)")
    with keyed(base):
        transversal = TransversalPD.from_gains([list(p) for p in spec.transversal_gains], 2,
                                               key=f"{base}.transversal_gains")
    ps = spec.plant
    true_plant = None
    if ps.engine == "builtin" and (ps.payload > 0.0 or ps.joint_friction.damping > 0.0):
        true_plant = load_arm(spec, base, payload=ps.payload,
                              damping=ps.joint_friction.damping)
    agent = EulerLagrangeAgent(name, c, np.concatenate([q0, dq0]), plant=arm,
                               transversal=transversal, extra_joints=extra,
                               extra_setpoints=list(setpoints),
                               extra_gains=tuple(spec.extra_joint_gains), speed=spec.speed,
                               speed_gain=spec.speed_gain, tracked=True, true_plant=true_plant)
    agent.model = "urdf"
    agent.external_plant = None
    # relative degree {2, ..., 2} along the curve (Lemma 3.2.2) at the IK configurations
    step = max(1, N_IK_SAMPLES // N_DECOUPLING_SAMPLES)
    worst, bad = 0.0, []
    for i in range(0, N_IK_SAMPLES, step):
        x = np.concatenate([ik.q[i], np.zeros(arm.n_dof)])
        D, _ = agent.nf.decoupling(x, lam_hint=float(lam[i]))
        cond = float(np.linalg.cond(D)) if np.all(np.isfinite(D)) else np.inf
        if not cond <= COND_MAX:
            bad.append(i)
            worst = max(worst, cond)
    if bad:
        raise ScenarioError(
            f"the normal form is singular along the curve for arc length in "
            f"[{s[bad[0]]:.4g}, {s[bad[-1]]:.4g}] m (condition number of the decoupling "
            f"matrix {worst:.3g}; Lemma 3.2.2 fails with the extra joints at their set "
            "points)", f"{base}.curve")
    if ps.engine == "mujoco":
        from ..plants.mujoco_plant import MujocoPlant

        try:
            agent.external_plant = MujocoPlant(
                arm, timestep=ps.timestep, integrator=ps.integrator,
                damping=ps.joint_friction.damping, frictionloss=ps.joint_friction.frictionloss,
                payload=ps.payload)
        except (ValueError, RuntimeError) as exc:
            raise ScenarioError(f"MuJoCo cannot load the model: {exc}",
                                f"{base}.plant") from None
    info = AgentInfo(name, "urdf", float(c.length), radius, reason, dist, y0,
                     self_intersecting=not report.simple)
    return agent, info
