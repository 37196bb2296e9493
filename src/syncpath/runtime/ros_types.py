"""ROS 2 message types as Cyclone DDS IDL structs, with their ROS names and definitions.

Every class here is an :class:`cyclonedds.idl.IdlStruct` dataclass whose DDS type name is the
one a ROS 2 node uses for the same message (``pkg/msg/Name`` is ``pkg::msg::dds_::Name_``),
with final extensibility, no key and the fields of the ROS 2 ``.msg`` file in the same order
and with the same IDL types. A ROS 2 node (any RMW) and these classes therefore exchange the
same bytes (XCDR1, see :mod:`syncpath.runtime.wire`).

Field types (ROS 2 -> IDL -> Python):

======================  ==========================  ==================================
ROS 2                   IDL                         Python value
======================  ==========================  ==================================
``int32``, ``uint32``   ``long``, ``unsigned long``  ``int``
``float64``             ``double``                  ``float``
``string``              unbounded ``string``        ``str`` (UTF-8 on the wire)
``float64[36]``         ``double covariance[36]``   a sequence of 36 ``float``
``uint8[16]``           ``uint8 tag[16]``           ``bytes`` of length 16
``T[]``                 ``sequence<T>``             ``list``
======================  ==========================  ==================================

The module also holds the message definitions in ``.msg`` form (:func:`definition`, and
:func:`full_definition` for the concatenated form that ``ros2 bag`` stores), and the
conversions between :class:`Time` and integer nanoseconds or seconds.
"""

# No ``from __future__ import annotations``: cyclonedds resolves the field annotations at
# run time and cannot resolve postponed (string) annotations of builtins such as ``str``.
import math
import re
from dataclasses import dataclass, field
from functools import cache
from importlib import resources

from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types as t
from cyclonedds.idl.annotations import final

from syncpath.errors import SpecError

__all__ = [
    "MESSAGE_TYPES",
    "Float64MultiArray",
    "Header",
    "JointState",
    "MultiArrayDimension",
    "MultiArrayLayout",
    "Odometry",
    "Point",
    "Pose",
    "PoseWithCovariance",
    "Quaternion",
    "TangentialState",
    "Time",
    "Twist",
    "TwistWithCovariance",
    "Vector3",
    "dds_type_name",
    "definition",
    "full_definition",
    "message_type",
    "ros_type_name",
    "time_from_ns",
    "time_from_seconds",
    "time_to_ns",
    "time_to_seconds",
]

NS_PER_S = 1_000_000_000
TAG_SIZE = 16
COVARIANCE_SIZE = 36


def dds_type_name(ros_name: str) -> str:
    """DDS type name of a ROS 2 message type: ``pkg/msg/Name`` -> ``pkg::msg::dds_::Name_``.

    Parameters
    ----------
    ros_name : str
        ROS 2 type name with its ``msg`` part, e.g. ``"nav_msgs/msg/Odometry"``.

    Raises
    ------
    SpecError
        If the name is not of the form ``pkg/msg/Name``.
    """
    m = re.fullmatch(r"([a-z][a-z0-9_]*)/msg/([A-Z][A-Za-z0-9]*)", ros_name)
    if m is None:
        raise SpecError(
            f"ROS 2 message type name {ros_name!r}: expected 'package/msg/Name' "
            "(package in lower case, Name in CamelCase)"
        )
    return f"{m.group(1)}::msg::dds_::{m.group(2)}_"


# --- builtin_interfaces, std_msgs -------------------------------------------------------------


@final
@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    """``builtin_interfaces/msg/Time``: ``sec`` (s, int32) + ``nanosec`` (ns, in [0, 1e9))."""

    sec: t.int32 = 0
    nanosec: t.uint32 = 0


@final
@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    """``std_msgs/msg/Header``: time stamp and coordinate frame of the data."""

    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@final
@dataclass
class MultiArrayDimension(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayDimension_"):
    """``std_msgs/msg/MultiArrayDimension``: label, size and stride of one dimension."""

    label: str = ""
    size: t.uint32 = 0
    stride: t.uint32 = 0


@final
@dataclass
class MultiArrayLayout(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayLayout_"):
    """``std_msgs/msg/MultiArrayLayout``: the dimensions and the offset of the first element."""

    dim: t.sequence[MultiArrayDimension] = field(default_factory=list)
    data_offset: t.uint32 = 0


@final
@dataclass
class Float64MultiArray(IdlStruct, typename="std_msgs::msg::dds_::Float64MultiArray_"):
    """``std_msgs/msg/Float64MultiArray``: a layout and the data (the arm's joint torques)."""

    layout: MultiArrayLayout = field(default_factory=MultiArrayLayout)
    data: t.sequence[t.float64] = field(default_factory=list)


# --- geometry_msgs ----------------------------------------------------------------------------


@final
@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    """``geometry_msgs/msg/Point`` (m)."""

    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0


@final
@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    """``geometry_msgs/msg/Quaternion``; the default is the identity, as in ROS 2 (w = 1)."""

    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0
    w: t.float64 = 1.0


@final
@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    """``geometry_msgs/msg/Pose``: position (m) and orientation."""

    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


def _zeros36() -> list[float]:
    return [0.0] * COVARIANCE_SIZE


@final
@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    """``geometry_msgs/msg/PoseWithCovariance``: a pose and its 6x6 covariance, row major."""

    pose: Pose = field(default_factory=Pose)
    covariance: t.array[t.float64, COVARIANCE_SIZE] = field(default_factory=_zeros36)


@final
@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    """``geometry_msgs/msg/Vector3``."""

    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0


@final
@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    """``geometry_msgs/msg/Twist``: linear (m/s) and angular (rad/s) velocity.

    On ``/syncpath/NAME/cmd_vel`` the unicycle's command: ``linear.x`` = speed (m/s),
    ``angular.z`` = turn rate (rad/s).
    """

    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@final
@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    """``geometry_msgs/msg/TwistWithCovariance``: a twist and its 6x6 covariance, row major."""

    twist: Twist = field(default_factory=Twist)
    covariance: t.array[t.float64, COVARIANCE_SIZE] = field(default_factory=_zeros36)


# --- nav_msgs, sensor_msgs --------------------------------------------------------------------


@final
@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    """``nav_msgs/msg/Odometry``: pose in ``header.frame_id``, twist in ``child_frame_id``."""

    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@final
@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    """``sensor_msgs/msg/JointState``: names, positions (rad), velocities (rad/s), efforts (N m)."""

    header: Header = field(default_factory=Header)
    name: t.sequence[str] = field(default_factory=list)
    position: t.sequence[t.float64] = field(default_factory=list)
    velocity: t.sequence[t.float64] = field(default_factory=list)
    effort: t.sequence[t.float64] = field(default_factory=list)


# --- syncpath_msgs ----------------------------------------------------------------------------


def _zero_tag() -> bytes:
    return bytes(TAG_SIZE)


@final
@dataclass
class TangentialState(IdlStruct, typename="syncpath::msg::dds_::TangentialState_"):
    """``syncpath/msg/TangentialState``: what a controller sends its neighbours.

    Attributes
    ----------
    stamp : Time
        Time of the sampling instant ``k``, ``t = k / rate``.
    sender : str
        Name of the sending agent.
    seq : int
        ``k``, the index of the sampling instant (uint32); strictly increasing.
    eta, eta_dot : float
        Arc-length position along the sender's curve (m) and its rate (m/s).
    v : float
        The sender's tangential input (m/s^2).
    length : float
        Length of the sender's curve (m).
    tag : bytes
        16 bytes: HMAC-SHA256 over the other fields, truncated
        (:mod:`syncpath.runtime.security`).
    """

    stamp: Time = field(default_factory=Time)
    sender: str = ""
    seq: t.uint32 = 0
    eta: t.float64 = 0.0
    eta_dot: t.float64 = 0.0
    v: t.float64 = 0.0
    length: t.float64 = 0.0
    tag: t.array[t.uint8, TAG_SIZE] = field(default_factory=_zero_tag)


# --- names and definitions --------------------------------------------------------------------

#: ROS 2 type name -> class, for every message type the runtime knows.
MESSAGE_TYPES: dict[str, type[IdlStruct]] = {
    "builtin_interfaces/msg/Time": Time,
    "std_msgs/msg/Header": Header,
    "std_msgs/msg/MultiArrayDimension": MultiArrayDimension,
    "std_msgs/msg/MultiArrayLayout": MultiArrayLayout,
    "std_msgs/msg/Float64MultiArray": Float64MultiArray,
    "geometry_msgs/msg/Point": Point,
    "geometry_msgs/msg/Quaternion": Quaternion,
    "geometry_msgs/msg/Pose": Pose,
    "geometry_msgs/msg/PoseWithCovariance": PoseWithCovariance,
    "geometry_msgs/msg/Vector3": Vector3,
    "geometry_msgs/msg/Twist": Twist,
    "geometry_msgs/msg/TwistWithCovariance": TwistWithCovariance,
    "nav_msgs/msg/Odometry": Odometry,
    "sensor_msgs/msg/JointState": JointState,
    "syncpath/msg/TangentialState": TangentialState,
}
_ROS_NAMES: dict[type, str] = {cls: name for name, cls in MESSAGE_TYPES.items()}
for _name, _cls in MESSAGE_TYPES.items():  # the table and the classes must agree
    assert _cls.__idl_typename__ == dds_type_name(_name), _name

# The fields of the ROS 2 .msg files (comments left out; they carry no meaning for a decoder).
# A type inside the same package may be named without its package, as in the ROS 2 files.
_DEFINITIONS: dict[str, str] = {
    "builtin_interfaces/msg/Time": "int32 sec\nuint32 nanosec\n",
    "std_msgs/msg/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "std_msgs/msg/MultiArrayDimension": "string label\nuint32 size\nuint32 stride\n",
    "std_msgs/msg/MultiArrayLayout": "MultiArrayDimension[] dim\nuint32 data_offset\n",
    "std_msgs/msg/Float64MultiArray": "MultiArrayLayout layout\nfloat64[] data\n",
    "geometry_msgs/msg/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/msg/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    "geometry_msgs/msg/Pose": "Point position\nQuaternion orientation\n",
    "geometry_msgs/msg/PoseWithCovariance": "Pose pose\nfloat64[36] covariance\n",
    "geometry_msgs/msg/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/msg/Twist": "Vector3  linear\nVector3  angular\n",
    "geometry_msgs/msg/TwistWithCovariance": "Twist twist\nfloat64[36] covariance\n",
    "nav_msgs/msg/Odometry": (
        "std_msgs/Header header\nstring child_frame_id\n"
        "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n"
    ),
    "sensor_msgs/msg/JointState": (
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
        "float64[] effort\n"
    ),
}

_PRIMITIVES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 "
    "string wstring".split()
)


def _check_known(msg_type: object) -> str:
    try:
        name = _ROS_NAMES.get(msg_type)  # type: ignore[call-overload]
    except TypeError:  # unhashable
        name = None
    if name is None:
        known = ", ".join(sorted(MESSAGE_TYPES))
        raise SpecError(f"unknown message type {msg_type!r}: expected one of {known}")
    return name


def ros_type_name(msg_type: type[IdlStruct]) -> str:
    """ROS 2 name (``pkg/msg/Name``) of one of the classes of this module.

    Raises
    ------
    SpecError
        If ``msg_type`` is not one of the message types of :data:`MESSAGE_TYPES`.
    """
    return _check_known(msg_type)


def message_type(ros_name: str) -> type[IdlStruct]:
    """The class of a ROS 2 message type name such as ``"nav_msgs/msg/Odometry"``.

    Raises
    ------
    SpecError
        If the name is not one of :data:`MESSAGE_TYPES`.
    """
    try:
        return MESSAGE_TYPES[ros_name]
    except (KeyError, TypeError):
        known = ", ".join(sorted(MESSAGE_TYPES))
        raise SpecError(f"unknown message type {ros_name!r}: expected one of {known}") from None


@cache
def _definition_by_name(ros_name: str) -> str:
    if ros_name == "syncpath/msg/TangentialState":
        return (
            resources.files("syncpath.runtime")
            .joinpath("msg/TangentialState.msg")
            .read_text(encoding="utf-8")
        )
    return _DEFINITIONS[ros_name]


def definition(msg_type: type[IdlStruct]) -> str:
    """The ``.msg`` text of one message type (``TangentialState``: the shipped file)."""
    return _definition_by_name(_check_known(msg_type))


def _dependencies(ros_name: str) -> list[str]:
    """Message types named by the fields of ``ros_name``, in order of first use."""
    package = ros_name.split("/")[0]
    out: list[str] = []
    for line in _definition_by_name(ros_name).splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        base = re.sub(r"\[.*\]$", "", line.split()[0])
        if base in _PRIMITIVES or "=" in line.split()[1]:
            continue
        pkg, _, name = base.rpartition("/")
        full = f"{pkg or package}/msg/{name}"
        if full not in out:
            out.append(full)
    return out


@cache
def _full_definition_by_name(ros_name: str) -> str:
    order: list[str] = []
    stack = list(reversed(_dependencies(ros_name)))
    while stack:  # depth first, each type once, in order of first use
        dep = stack.pop()
        if dep in order:
            continue
        order.append(dep)
        stack.extend(reversed(_dependencies(dep)))
    parts = [_definition_by_name(ros_name).rstrip("\n") + "\n"]
    for dep in order:
        parts.append("=" * 80 + f"\nMSG: {dep}\n" + _definition_by_name(dep).rstrip("\n") + "\n")
    return "".join(parts)


def full_definition(msg_type: type[IdlStruct]) -> str:
    """The complete definition in ``ros2msg`` form, as ``ros2 bag`` stores it in MCAP files.

    The type's own ``.msg`` text first, then for each type it uses (recursively, each once) a
    line of 80 ``=``, a line ``MSG: pkg/msg/Name`` and that type's ``.msg`` text.
    """
    return _full_definition_by_name(_check_known(msg_type))


# --- time -------------------------------------------------------------------------------------


def time_from_ns(ns: int) -> Time:
    """:class:`Time` of an integer number of nanoseconds (floor division, as ROS 2 does).

    Raises
    ------
    SpecError
        If the time does not fit ``int32`` seconds.
    """
    sec, nanosec = divmod(int(ns), NS_PER_S)
    if not -(2**31) <= sec < 2**31:
        raise SpecError(f"time {ns} ns: expected seconds within int32 range")
    return Time(sec=sec, nanosec=nanosec)


def time_from_seconds(seconds: float) -> Time:
    """:class:`Time` of a time in seconds, rounded to the nearest nanosecond.

    Raises
    ------
    SpecError
        If ``seconds`` is not finite or out of the int32 range of seconds.
    """
    if not math.isfinite(seconds):
        raise SpecError(f"time {seconds!r} s: expected a finite number")
    return time_from_ns(round(seconds * NS_PER_S))


def time_to_ns(stamp: Time) -> int:
    """Integer nanoseconds of a :class:`Time`."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def time_to_seconds(stamp: Time) -> float:
    """Seconds of a :class:`Time` (float; exact to the nanosecond for |t| < 104 days)."""
    return stamp.sec + stamp.nanosec * 1e-9
