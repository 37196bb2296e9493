"""What a robot publishes and takes, as ROS 2 messages: plant states and commands.

Two kinds of robot (CONTRACT.md part 2):

* a **differential-drive base** (the unicycle) publishes ``nav_msgs/Odometry`` (pose in the
  plane: ``position.x, .y`` (m), heading as the quaternion ``(0, 0, sin(x3/2), cos(x3/2))``;
  ``twist.linear.x`` its forward speed x4 (m/s), ``twist.angular.z`` its turn rate (rad/s))
  and takes ``geometry_msgs/Twist`` (``linear.x`` the speed to reach (m/s), ``angular.z``
  the turn rate (rad/s)). The controller integrates its acceleration command u1 into that
  speed, ``linear.x = x4 + u1 T`` for the command period T, and the base's driver ramps its
  speed linearly to it over the period (acceleration ``(linear.x - x4) / T``): the dynamic
  unicycle (2.1) under a held input, which is what ``syncpath run`` integrates;
* an **arm** publishes ``sensor_msgs/JointState`` (positions (rad), velocities (rad/s), the
  efforts it applies (N m)) and takes ``std_msgs/Float64MultiArray`` of joint torques (N m),
  held until the next command.

The heading in the quaternion is wrapped to (-pi, pi]; :class:`OdometryDecoder` unwraps it
against the previous measurement, so the controller sees the continuous heading the
integrator has.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import SpecError
from ..runtime.ros_types import (
    Float64MultiArray,
    Header,
    JointState,
    MultiArrayDimension,
    MultiArrayLayout,
    Odometry,
    Point,
    Pose,
    PoseWithCovariance,
    Quaternion,
    Twist,
    TwistWithCovariance,
    Vector3,
    time_from_seconds,
)

__all__ = [
    "OdometryDecoder",
    "arm_command",
    "arm_input",
    "joint_state",
    "joint_state_to_x",
    "odometry",
    "twist_command",
    "unicycle_input",
]

#: Frames of the odometry (REP 105).
ODOM_FRAME = "odom"
BASE_FRAME = "base_link"


def odometry(x: np.ndarray, turn_rate: float, t: float) -> Odometry:
    """The odometry a base at state ``x = (x1, x2, x3, x4)`` publishes at time t (s)."""
    half = 0.5 * float(x[2])
    pose = Pose(position=Point(x=float(x[0]), y=float(x[1]), z=0.0),
                orientation=Quaternion(x=0.0, y=0.0, z=math.sin(half), w=math.cos(half)))
    twist = Twist(linear=Vector3(x=float(x[3]), y=0.0, z=0.0),
                  angular=Vector3(x=0.0, y=0.0, z=float(turn_rate)))
    return Odometry(header=Header(stamp=time_from_seconds(t), frame_id=ODOM_FRAME),
                    child_frame_id=BASE_FRAME, pose=PoseWithCovariance(pose=pose),
                    twist=TwistWithCovariance(twist=twist))


class OdometryDecoder:
    """Plant state of a base from its odometry, with the heading unwrapped.

    Parameters
    ----------
    heading : float, optional
        The heading (rad) the first message is unwrapped against (default: none, the
        first heading is taken as it is).
    """

    def __init__(self, heading: float | None = None) -> None:
        self._last = heading

    def __call__(self, msg: Odometry) -> np.ndarray:
        p = msg.pose.pose
        q = p.orientation
        theta = 2.0 * math.atan2(q.z, q.w)
        if self._last is not None:
            theta = self._last + math.remainder(theta - self._last, 2.0 * math.pi)
        self._last = theta
        x = np.array([p.position.x, p.position.y, theta, msg.twist.twist.linear.x])
        if not np.all(np.isfinite(x)):
            raise SpecError("odometry with a non-finite pose or speed")
        return x


def twist_command(x: np.ndarray, u: np.ndarray, period: float) -> Twist:
    """The Twist that applies ``u = (u1, u2)`` over one period T (s) from state x."""
    return Twist(linear=Vector3(x=float(x[3]) + float(u[0]) * period, y=0.0, z=0.0),
                 angular=Vector3(x=0.0, y=0.0, z=float(u[1])))


def unicycle_input(msg: Twist, x: np.ndarray, period: float) -> np.ndarray:
    """The held input (u1, u2) of the base's driver for a Twist received at state x."""
    u = np.array([(msg.linear.x - float(x[3])) / period, msg.angular.z])
    if not np.all(np.isfinite(u)):
        raise SpecError("a Twist command with a non-finite speed or turn rate")
    return u


def joint_state(x: np.ndarray, effort: np.ndarray, names: Sequence[str], t: float) -> JointState:
    """The joint state an arm at ``x = (q, qdot)`` publishes at time t (s)."""
    n = len(x) // 2
    return JointState(header=Header(stamp=time_from_seconds(t), frame_id=""), name=list(names),
                      position=[float(v) for v in x[:n]], velocity=[float(v) for v in x[n:]],
                      effort=[float(v) for v in effort])


def joint_state_to_x(msg: JointState, n: int) -> np.ndarray:
    """The plant state (q, qdot) of an n-joint arm from its joint state."""
    if len(msg.position) != n or len(msg.velocity) != n:
        raise SpecError(f"joint state with {len(msg.position)} positions and "
                        f"{len(msg.velocity)} velocities, expected {n} of each")
    x = np.array([*msg.position, *msg.velocity], dtype=float)
    if not np.all(np.isfinite(x)):
        raise SpecError("joint state with a non-finite position or velocity")
    return x


def arm_command(u: np.ndarray) -> Float64MultiArray:
    """The torque command (N m) of an arm."""
    n = len(u)
    layout = MultiArrayLayout(dim=[MultiArrayDimension(label="effort", size=n, stride=n)],
                              data_offset=0)
    return Float64MultiArray(layout=layout, data=[float(v) for v in u])


def arm_input(msg: Float64MultiArray, n: int) -> np.ndarray:
    """The held torques of an n-joint arm from its command."""
    if len(msg.data) != n:
        raise SpecError(f"torque command with {len(msg.data)} values, expected {n}")
    u = np.array(msg.data, dtype=float)
    if not np.all(np.isfinite(u)):
        raise SpecError("a torque command with a non-finite value")
    return u
