"""Topic names: the per-agent ROS 2 topics of a launch and their DDS names.

Under a namespace (default ``/syncpath``) every agent ``NAME`` has these topics:

=================  ==================================  ===========================================
topic              type                                written by
=================  ==================================  ===========================================
``odom``           ``nav_msgs/msg/Odometry``           the unicycle's plant
``cmd_vel``        ``geometry_msgs/msg/Twist``         the unicycle's controller (``linear.x`` =
                                                       speed, ``angular.z`` = turn rate)
``joint_states``   ``sensor_msgs/msg/JointState``      the arm's plant
``joint_effort``   ``std_msgs/msg/Float64MultiArray``  the arm's controller (torques, N m)
``tangential``     ``syncpath/msg/TangentialState``    the controller; read by its neighbours
=================  ==================================  ===========================================

ROS 2 maps topic ``/a/b`` to DDS topic ``rt/a/b`` (:func:`dds_topic_name`).
"""

from __future__ import annotations

import re

from syncpath.errors import SpecError
from syncpath.runtime.ros_types import (
    Float64MultiArray,
    JointState,
    Odometry,
    TangentialState,
    Twist,
    ros_type_name,
)

__all__ = [
    "DEFAULT_NAMESPACE",
    "TOPIC_KINDS",
    "check_name_token",
    "check_namespace",
    "check_topic",
    "dds_topic_name",
    "ros_topic_name",
    "split_topic",
    "topic_name",
]

DEFAULT_NAMESPACE = "/syncpath"

#: Per-agent topic kind -> message type (the contract's table).
TOPIC_KINDS: dict[str, type] = {
    "odom": Odometry,
    "cmd_vel": Twist,
    "joint_states": JointState,
    "joint_effort": Float64MultiArray,
    "tangential": TangentialState,
}

# A ROS 2 name token: a letter or an underscore first, then letters, digits, underscores;
# no double underscore, no trailing underscore is allowed by ROS 2 either way.
_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def check_name_token(token: str, what: str = "agent name") -> str:
    """Check that ``token`` can be one level of a ROS 2 name (an agent's name, say).

    Raises
    ------
    SpecError
        If it is empty, starts with a digit, or has characters other than letters, digits
        and underscores, or a double underscore.
    """
    if not isinstance(token, str) or not _TOKEN.fullmatch(token) or "__" in token:
        raise SpecError(
            f"{what} {token!r}: expected a ROS 2 name token (a letter or '_' first, then "
            "letters, digits and single underscores), e.g. 'vehicle2'"
        )
    return token


def check_namespace(namespace: str) -> str:
    """Normalize and check a ROS 2 namespace such as ``/syncpath`` or ``/lab/team1``.

    A trailing ``/`` is removed; ``/`` alone is the root namespace.

    Raises
    ------
    SpecError
        If it is not absolute or one of its levels is not a valid ROS 2 name token.
    """
    if not isinstance(namespace, str) or not namespace.startswith("/"):
        raise SpecError(
            f"namespace {namespace!r}: expected an absolute ROS 2 namespace like '/syncpath'"
        )
    stripped = namespace.rstrip("/")
    for token in stripped.split("/")[1:]:
        check_name_token(token, f"level {token!r} of namespace {namespace!r}:")
    return stripped or "/"


def topic_name(agent: str, kind: str, namespace: str = DEFAULT_NAMESPACE) -> str:
    """ROS 2 topic name of one of an agent's topics, ``NAMESPACE/AGENT/KIND``.

    Parameters
    ----------
    agent : str
        The agent's name (a key of ``[agents]`` in the scenario).
    kind : str
        One of ``odom``, ``cmd_vel``, ``joint_states``, ``joint_effort``, ``tangential``.
    namespace : str
        ROS 2 namespace (default ``/syncpath``).

    Raises
    ------
    SpecError
        On an invalid agent name or namespace, or an unknown kind.
    """
    if kind not in TOPIC_KINDS:
        raise SpecError(f"topic kind {kind!r}: expected one of {', '.join(TOPIC_KINDS)}")
    ns = check_namespace(namespace)
    return f"{ns.rstrip('/')}/{check_name_token(agent)}/{kind}"


def ros_topic_name(topic: str) -> str:
    """Check an absolute ROS 2 topic name (``/a/b``) and return it unchanged.

    Raises
    ------
    SpecError
        If it is not absolute, ends with ``/`` or has an invalid level.
    """
    if not isinstance(topic, str) or not topic.startswith("/") or topic.endswith("/"):
        raise SpecError(
            f"topic {topic!r}: expected an absolute ROS 2 topic name like '/syncpath/arm/odom'"
        )
    for token in topic.split("/")[1:]:
        check_name_token(token, f"level {token!r} of topic {topic!r}:")
    return topic


def dds_topic_name(topic: str) -> str:
    """DDS name of a ROS 2 topic: ``/syncpath/arm/tangential`` -> ``rt/syncpath/arm/tangential``."""
    return "rt" + ros_topic_name(topic)


def split_topic(topic: str, namespace: str = DEFAULT_NAMESPACE) -> tuple[str, str] | None:
    """``(agent, kind)`` of a per-agent topic under ``namespace``, or None for any other topic."""
    ns = check_namespace(namespace).rstrip("/")
    rest = ros_topic_name(topic)[len(ns) :] if topic.startswith(ns + "/") else None
    if rest is None:
        return None
    parts = rest.split("/")[1:]
    if len(parts) != 2 or parts[1] not in TOPIC_KINDS:
        return None
    return parts[0], parts[1]


def check_topic(topic: str, msg_type: type, namespace: str = DEFAULT_NAMESPACE) -> str:
    """Check a topic name and that ``msg_type`` is the type the contract gives that topic.

    Topics outside the per-agent table may carry any known message type.

    Returns
    -------
    str
        The topic name.

    Raises
    ------
    SpecError
        On an invalid name, an unknown message type, or a per-agent topic with another type
        than its own (e.g. a ``Twist`` on ``/syncpath/arm/odom``).
    """
    given = ros_type_name(msg_type)
    parts = split_topic(topic, namespace)
    if parts is not None:
        expected = TOPIC_KINDS[parts[1]]
        if msg_type is not expected:
            raise SpecError(
                f"topic {topic!r} carries {ros_type_name(expected)}, "
                f"got a writer or reader of {given}"
            )
    return topic
