"""An independent plant: the same URDF simulated by MuJoCo.

:class:`MujocoPlant` loads the URDF of a :class:`~syncpath.plants.urdf.UrdfArm` into MuJoCo
(its own URDF importer, its own rigid-body algorithms and integrators) so that a controller
built on the Pinocchio-checked model can be run against a physics engine that is not its own
model. What the import needs and what is changed:

* visual and collision geometry are removed before the import (meshes may be absent, and
  the arm is simulated without contacts, as the controller's model is);
* joints held by the model (``locked_joints``) become fixed joints at their values, mimic
  tags are dropped with them;
* joint limits are disabled, and the URDF's ``<dynamics>`` damping and friction are
  replaced by the ones asked for (zero by default), armature is zero: the nominal plant is
  then the controller's model;
* inputs are generalized forces (``qfrc_applied``), one per actuated joint;
* an optional payload is a small sphere of the given mass (radius 1 cm) welded at the end
  effector, and optional viscous damping / dry friction (``frictionloss``) act at every
  joint: model errors the controller does not know about.

Integrator and step: ``RK4`` with a step of at most 1 ms that divides the control period.
The closed loop is smooth between control instants (no contacts, no limits), where a
4th-order method is accurate far below the sampled-data error; with dry friction or large
damping ``implicitfast`` is the robust choice (integrator = "implicitfast").

Protocol used by the simulator (the engine integrates with its own steps)::

    plant.reset(x0)                # x0 = (q, dq), shape (2N,), in the agent's joint order
    plant.advance(u, t0, t1)       # constant input u (N,) from t0 to t1 (s)
    plant.state() -> (2N,)
    plant.dt                       # the engine's step (s)

:func:`run_zoh` is a zero-order-hold driver (one agent, no synchronization):
at every control instant ``u = agent.control(x, par)`` is computed and held.
:meth:`MujocoPlant.acceleration` exposes MuJoCo's forward dynamics for continuous-time
comparisons (:func:`run_continuous`).
"""

from __future__ import annotations

import contextlib
import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

__all__ = ["MAX_STEP", "MujocoPlant", "run_continuous", "run_zoh"]

#: Longest MuJoCo step chosen by default (s).
MAX_STEP = 1e-3
#: Radius of the payload sphere (m).
PAYLOAD_RADIUS = 0.01
#: MuJoCo's warnings that mean the simulation diverged (mjtWarning values: a singular
#: inertia matrix, bad qpos, qvel, qacc).
_DIVERGENCE = (0, 3, 4, 5)


def _rpy_matrix(rpy: Sequence[float]) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _matrix_rpy(R: np.ndarray) -> tuple[float, float, float]:
    p = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    if abs(math.cos(p)) > 1e-9:
        return math.atan2(R[2, 1], R[2, 2]), p, math.atan2(R[1, 0], R[0, 0])
    return math.atan2(-R[1, 2], R[1, 1]), p, 0.0


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _floats(text: str | None, default: Sequence[float]) -> np.ndarray:
    return np.array([float(v) for v in text.split()]) if text else np.array(default, float)


#: Smallest principal inertia given to MuJoCo (kg m^2): it needs positive ones, while the
#: thesis arm's slender rods and a point-mass tool have zeros.
MIN_INERTIA = 1e-14


def _fix_inertia(link: ET.Element) -> None:
    """Massless links lose their <inertial>; degenerate inertias get MIN_INERTIA."""
    inertial = link.find("inertial")
    if inertial is None:
        return
    mass_el = inertial.find("mass")
    mass = float(mass_el.get("value", "0")) if mass_el is not None else 0.0
    inertia = inertial.find("inertia")
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    vals = {k: float(inertia.get(k, "0")) if inertia is not None else 0.0 for k in keys}
    if mass <= 0.0 and all(v == 0.0 for v in vals.values()):
        link.remove(inertial)
        return
    I = np.array([[vals["ixx"], vals["ixy"], vals["ixz"]],
                  [vals["ixy"], vals["iyy"], vals["iyz"]],
                  [vals["ixz"], vals["iyz"], vals["izz"]]])
    low = float(np.linalg.eigvalsh(I)[0])
    if low < MIN_INERTIA:
        if inertia is None:
            inertia = ET.SubElement(inertial, "inertia")
        for k, v in vals.items():
            inertia.set(k, repr(v + (MIN_INERTIA - low if k in ("ixx", "iyy", "izz") else 0.0)))


def prepare_urdf(arm: Any, payload: float = 0.0) -> str:
    """The URDF text MuJoCo loads (see the module docstring for what changes)."""
    root = ET.fromstring(arm.urdf.read_bytes())
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
        _fix_inertia(link)
    for el in root.findall("transmission") + root.findall("gazebo"):
        root.remove(el)
    for j in root.iter("joint"):
        name = j.get("name")
        if j.get("type") is None:
            continue
        for el in j.findall("mimic") + j.findall("dynamics") + j.findall("safety_controller"):
            j.remove(el)
        if name in arm.locked_joints:
            value = float(arm.locked_joints[name])
            origin = j.find("origin")
            if origin is None:
                origin = ET.SubElement(j, "origin")
            R = _rpy_matrix(_floats(origin.get("rpy"), (0, 0, 0)))
            p = _floats(origin.get("xyz"), (0, 0, 0))
            ax_el = j.find("axis")
            axis = _floats(None if ax_el is None else ax_el.get("xyz"), (1, 0, 0))
            if j.get("type") == "prismatic":
                p = p + R @ (axis / np.linalg.norm(axis)) * value
            else:
                R = R @ _rotation(axis, value)
            origin.set("xyz", " ".join(repr(float(v)) for v in p))
            origin.set("rpy", " ".join(repr(v) for v in _matrix_rpy(R)))
            j.set("type", "fixed")
            for el in j.findall("axis") + j.findall("limit"):
                j.remove(el)
    if payload > 0.0:
        links = {link.get("name") for link in root.iter("link")}
        parent = arm.end_effector if arm.end_effector in links else None
        if parent is None:
            for j in root.iter("joint"):
                child = j.find("child")
                if j.get("name") == arm.end_effector and child is not None:
                    parent = child.get("link")
        if parent is None:
            raise ValueError(f"cannot attach the payload: no link or joint named "
                             f"{arm.end_effector!r} in {arm.urdf.name}")
        inertia = 0.4 * payload * PAYLOAD_RADIUS**2
        link = ET.SubElement(root, "link", name="syncpath_payload")
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=repr(float(payload)))
        ET.SubElement(inertial, "inertia", ixx=repr(inertia), iyy=repr(inertia),
                      izz=repr(inertia), ixy="0", ixz="0", iyz="0")
        joint = ET.SubElement(root, "joint", name="syncpath_payload_joint", type="fixed")
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link="syncpath_payload")
        ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")
    # MuJoCo's URDF extension: keep the bodies, take inertias as given
    ext = ET.SubElement(root, "mujoco")
    ET.SubElement(ext, "compiler", discardvisual="true", fusestatic="false",
                  balanceinertia="false", strippath="true")
    return ET.tostring(root, encoding="unicode")


def _explain_mujoco_error(text: str) -> str:
    """MuJoCo's compiler error in one line, naming the link and what to change."""
    msg = " ".join(text.split())
    msg = msg.removeprefix("Error:").strip()
    m = re.search(r"Element name '([^']*)', id \d+", msg)
    link = m.group(1) if m else None
    if m:
        msg = (msg[: m.start()].rstrip(" ;,") + msg[m.end():]).strip()
    where = f" (link {link!r})" if link else ""
    if "A + B >= C" in msg:
        return (f"the principal moments of inertia of link {link!r} violate the triangle "
                "inequality A + B >= C (no rigid body has them), which MuJoCo refuses; "
                "correct its <inertia> in the URDF (the built-in engine accepts it)")
    if "mjMINVAL" in msg or "mass and inertia" in msg:
        return (f"{msg}{where}: MuJoCo needs a positive mass and inertia on every body a "
                "joint moves; give that link an <inertial>")
    msg = msg.replace("; use 'balanceinertia' to fix", "")
    return f"{msg}{where}"


class MujocoPlant:
    """The arm of a UrdfArm simulated by MuJoCo (see the module docstring).

    Parameters
    ----------
    arm : UrdfArm
        The controller's model; its URDF, joints, locked joints and end effector are used.
    timestep : float, optional
        MuJoCo's step (s); default 1 ms (:func:`run_zoh` picks one dividing the period).
    integrator : {"RK4", "implicitfast", "Euler"}
    damping : float
        Viscous damping at every actuated joint (N m s/rad), unknown to the controller.
    frictionloss : float
        Dry friction torque at every actuated joint (N m).
    payload : float
        Mass at the end effector (kg).

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
    dt : float
        The engine's step (s).
    """

    def __init__(self, arm: Any, *, timestep: float | None = None, integrator: str = "RK4",
                 damping: float = 0.0, frictionloss: float = 0.0, payload: float = 0.0) -> None:
        import mujoco

        self.arm = arm
        self.n = arm.n_dof
        try:
            self.model = mujoco.MjModel.from_xml_string(prepare_urdf(arm, payload))
        except ValueError as exc:
            raise ValueError(_explain_mujoco_error(str(exc))) from None
        m = self.model
        self._qadr = np.empty(self.n, dtype=int)
        self._vadr = np.empty(self.n, dtype=int)
        for i, name in enumerate(arm.joint_names):
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise ValueError(f"MuJoCo's model has no joint {name!r}")
            self._qadr[i] = m.jnt_qposadr[jid]
            self._vadr[i] = m.jnt_dofadr[jid]
        if m.nv != self.n:
            raise ValueError(f"MuJoCo's model has {m.nv} degrees of freedom, the arm {self.n}")
        m.jnt_limited[:] = 0
        m.dof_armature[:] = 0.0
        m.dof_damping[:] = 0.0
        m.dof_frictionloss[:] = 0.0
        m.dof_damping[self._vadr] = float(damping)
        m.dof_frictionloss[self._vadr] = float(frictionloss)
        m.opt.gravity[:] = arm.params_array[3:6]
        m.opt.integrator = {"RK4": mujoco.mjtIntegrator.mjINT_RK4,
                            "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                            "Euler": mujoco.mjtIntegrator.mjINT_EULER}[integrator]
        m.opt.timestep = MAX_STEP if timestep is None else float(timestep)
        # a diverging state must not be reset to the origin silently (MuJoCo's default):
        # it is reported (unstable) and the state becomes NaN for the driver to stop
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        self.integrator = integrator
        self.data = mujoco.MjData(m)
        self._mj = mujoco
        #: Why the simulation became unstable (MuJoCo's warning), or None.
        self.unstable: str | None = None
        self._warned: list[str] = []

    @property
    def dt(self) -> float:
        """The engine's step (s)."""
        return float(self.model.opt.timestep)

    @dt.setter
    def dt(self, value: float) -> None:
        self.model.opt.timestep = float(value)

    @contextlib.contextmanager
    def _engine(self) -> Iterator[None]:
        """Run MuJoCo with its warnings collected (not printed, no MUJOCO_LOG.TXT written).

        A warning about bad positions, velocities or accelerations (the simulation diverged)
        marks the plant :attr:`unstable`; the state then reads NaN.
        """
        mj = self._mj
        before = [int(self.data.warning[w].number) for w in _DIVERGENCE]
        previous = mj.get_mju_user_warning()
        mj.set_mju_user_warning(self._warned.append)
        try:
            yield
        finally:
            mj.set_mju_user_warning(previous)
        after = [int(self.data.warning[w].number) for w in _DIVERGENCE]
        if self.unstable is None and after != before:
            text = " ".join(" ".join(self._warned[-1:]).split()) or "bad values"
            text = text.split(" Time = ")[0]
            self.unstable = (f"MuJoCo reports the simulation unstable ({text.rstrip('.')}); "
                             "a smaller plant timestep, integrator = \"implicitfast\", or "
                             "the controller's feedback cannot hold this plant")

    def reset(self, x0: Any) -> None:
        """Set the state ``(q, dq)`` (2N,), time 0."""
        x0 = np.asarray(x0, dtype=float)
        self.unstable = None
        self._warned.clear()
        self._mj.mj_resetData(self.model, self.data)
        self.data.qpos[self._qadr] = x0[: self.n]
        self.data.qvel[self._vadr] = x0[self.n :]
        with self._engine():
            self._mj.mj_forward(self.model, self.data)

    def state(self) -> np.ndarray:
        """``(q, dq)`` (2N,) in the order of the arm's joints; NaN once :attr:`unstable`."""
        x = np.concatenate([self.data.qpos[self._qadr], self.data.qvel[self._vadr]])
        if self.unstable is not None or not np.all(np.isfinite(x)):
            x[:] = np.nan
        return x

    def advance(self, u: Any, t0: float, t1: float) -> None:
        """Integrate from ``t0`` to ``t1`` (s) under the constant input ``u`` (N,).

        Whole engine steps, and one shorter step when ``t1 - t0`` is not a multiple of
        :attr:`dt`.
        """
        span = float(t1) - float(t0)
        if span <= 0.0:
            return
        self.data.qfrc_applied[:] = 0.0
        self.data.qfrc_applied[self._vadr] = np.asarray(u, dtype=float)
        dt = self.dt
        n = math.floor(span / dt + 1e-9)
        with self._engine():
            if n > 0:
                self._mj.mj_step(self.model, self.data, nstep=n)
            rest = span - n * dt
            if rest > 1e-12 * dt:
                self.model.opt.timestep = rest
                try:
                    self._mj.mj_step(self.model, self.data)
                finally:
                    self.model.opt.timestep = dt

    def acceleration(self, x: Any, u: Any) -> np.ndarray:
        """MuJoCo's forward dynamics: ``qdd`` (N,) at the state ``x`` (2N,) under ``u``."""
        x = np.asarray(x, dtype=float)
        d = self.data
        d.qpos[self._qadr] = x[: self.n]
        d.qvel[self._vadr] = x[self.n :]
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[self._vadr] = np.asarray(u, dtype=float)
        with self._engine():
            self._mj.mj_forward(self.model, d)
        qdd = d.qacc[self._vadr].copy()
        if self.unstable is not None:
            qdd[:] = np.nan
        return qdd


def _record(agent: Any, x: np.ndarray, par: np.ndarray) -> tuple[float, float]:
    hint = par[3]
    _, z, _, info = agent.control(x, par)
    par[3] = hint
    return float(info[-1]), float(z[1])


def run_zoh(agent: Any, plant: MujocoPlant, t_final: float, control_rate: float,
            x0: Any | None = None) -> dict[str, np.ndarray]:
    """Zero-order hold: ``u = agent.control(x, par)`` at ``control_rate`` (Hz), held.

    The engine's step is set to the largest divisor of the control period not above
    :data:`MAX_STEP` unless it already divides the period.

    Returns
    -------
    dict
        ``t`` (n,), ``x`` (n, 2N), ``u`` (n, N), ``dist`` (n,) at the control instants.
    """
    T = 1.0 / float(control_rate)
    k = T / plant.dt
    if abs(k - round(k)) > 1e-9 * max(k, 1.0) or k < 1.0 - 1e-12:
        plant.dt = T / math.ceil(T / MAX_STEP - 1e-12)
    steps = round(t_final * control_rate)
    plant.reset(agent.x0 if x0 is None else x0)
    par = agent.initial_par()
    ts, xs, us, ds = [], [], [], []
    for i in range(steps + 1):
        x = plant.state()
        u, _, _, info = agent.control(x, par)
        ts.append(i * T)
        xs.append(x)
        us.append(u.copy())
        ds.append(float(info[-1]))
        if i < steps:
            plant.advance(u, i * T, (i + 1) * T)
    return {"t": np.array(ts), "x": np.array(xs), "u": np.array(us), "dist": np.array(ds)}


def run_continuous(agent: Any, plant: MujocoPlant, t_final: float, dt: float = 1e-3,
                   x0: Any | None = None, every: int = 10) -> dict[str, np.ndarray]:
    """The continuous-time closed loop with MuJoCo's forward dynamics.

    Classical RK4 with step ``dt`` (s); the control law is evaluated at every stage, so the
    only differences from the controller's model are MuJoCo's dynamics and the integration
    error (no sampling). Returns ``t``, ``x``, ``dist`` every ``every`` steps.
    """
    x = np.asarray(agent.x0 if x0 is None else x0, dtype=float).copy()
    par = agent.initial_par()
    N = plant.n

    def f(xx: np.ndarray) -> np.ndarray:
        u, _, _, _ = agent.control(xx, par)
        return np.concatenate([xx[N:], plant.acceleration(xx, u)])

    steps = round(t_final / dt)
    ts, xs, ds = [], [], []
    for i in range(steps + 1):
        if i % every == 0 or i == steps:
            d, _ = _record(agent, x, par)
            ts.append(i * dt)
            xs.append(x.copy())
            ds.append(d)
        if i == steps:
            break
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return {"t": np.array(ts), "x": np.array(xs), "dist": np.array(ds)}
