"""Messages with non-trivial contents for the runtime tests, one or more per message type.

Strings of odd lengths (with their NUL: 2, 5, 9, 10 bytes ...), non-empty and empty sequences
and a non-ASCII string, so that every alignment and padding rule of XCDR1 is exercised: a
string followed by a float64 (padding to 8), by a uint32 (padding to 4), an empty float64
sequence followed by another (no alignment to 8 for an empty sequence), a uint8 array after
float64s (no alignment).
"""

from syncpath.runtime.ros_types import (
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
    TangentialState,
    Time,
    Twist,
    TwistWithCovariance,
    Vector3,
)
from syncpath.runtime.security import sign

KEY = bytes(range(100, 132))  # 32 bytes, a fixed test key

STAMP = Time(sec=1_700_000_123, nanosec=987_654_321)


def _cov(offset: float) -> list[float]:
    return [offset + 0.25 * i - 3.0 for i in range(36)]


def samples() -> list:
    """One list of messages covering every type of ``MESSAGE_TYPES``."""
    pose = Pose(
        Point(1.5, -2.25, 0.125), Quaternion(0.0, 0.0, 0.38268343236508984, 0.9238795325112867)
    )
    twist = Twist(Vector3(0.2, -0.01, 0.0), Vector3(1e-9, -0.0, 0.73))
    return [
        STAMP,
        Time(sec=-2, nanosec=300_000_000),  # -1.7 s in ROS's representation
        Header(stamp=STAMP, frame_id="odom"),  # 5 bytes of string: the message ends unaligned
        Header(stamp=STAMP, frame_id=""),
        Point(1.0, -2.0, 3.5),
        Quaternion(0.1, 0.2, 0.3, 0.927361849549570),
        pose,
        PoseWithCovariance(pose=pose, covariance=_cov(0.0)),
        Vector3(-1.0, 0.5, 1e300),
        twist,
        TwistWithCovariance(twist=twist, covariance=_cov(7.0)),
        Odometry(
            header=Header(stamp=STAMP, frame_id="odom"),
            child_frame_id="base_link",  # 10 bytes, then a float64: 2 bytes of padding
            pose=PoseWithCovariance(pose=pose, covariance=_cov(1.0)),
            twist=TwistWithCovariance(twist=twist, covariance=_cov(-1.0)),
        ),
        JointState(
            header=Header(stamp=STAMP, frame_id="arm_base"),
            name=["q1", "shoulder", "elbow_x", "q4"],
            position=[0.0, 0.5, -1.0, 3.14159],
            velocity=[],  # empty, between two non-empty float64 sequences
            effort=[1.25, -0.5, 0.0, 2e-3],
        ),
        JointState(header=Header(stamp=STAMP, frame_id="a")),  # all sequences empty
        MultiArrayDimension(label="joints", size=4, stride=4),
        MultiArrayLayout(
            dim=[MultiArrayDimension("rows", 2, 6), MultiArrayDimension("c", 3, 3)], data_offset=1
        ),
        Float64MultiArray(
            layout=MultiArrayLayout(dim=[MultiArrayDimension("torque", 4, 4)], data_offset=0),
            data=[0.1, -2.5, 1e-12, 4.0],
        ),
        Float64MultiArray(),
        sign(
            KEY,
            TangentialState(
                stamp=STAMP,
                sender="vehicle2",  # 9 bytes, then a uint32: 3 bytes of padding
                seq=123_456,
                eta=1.2345,
                eta_dot=-0.0625,
                v=0.3,
                length=2.906534,
            ),
        ),
        sign(
            KEY,
            TangentialState(
                stamp=Time(sec=3, nanosec=1_000),
                sender="bras_é",  # non-ASCII: 7 UTF-8 bytes
                seq=1,
                eta=0.0,
                eta_dot=0.0,
                v=-1.0,
                length=1.0,
            ),
        ),
    ]
