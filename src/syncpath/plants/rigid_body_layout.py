"""The parameter layout of a fixed-base kinematic tree: one flat float64 array per robot.

The compiled rigid-body kernels (:mod:`.rigid_body`, :mod:`.rigid_body_algorithms`) read
the tree from this array, the plant's ``params_array``; :mod:`.urdf` writes it and
:mod:`.workspace` reads the joint blocks.

``params[0:HEADER]`` = ``(LAYOUT_VERSION, N, total length, gx, gy, gz, ee body, rx, ry,
rz)``: number of joints (= bodies), gravity vector (m/s^2), the body carrying the end
effector and the point's position ``r`` in that body's joint frame (m). Then one block of
``BLOCK`` numbers per body, bodies in topological order (every parent before its
children)::

    parent (-1: the fixed base), q index (position in the state), joint type (0 revolute,
    1 prismatic), R (3x3 row-major) and p (3): the joint frame's placement in the parent's
    joint frame at q = 0, axis (3, unit, joint frame), mass (kg), centre of mass (3, joint
    frame, m), inertia about the centre of mass (xx, xy, xz, yy, yz, zz; kg m^2), viscous
    joint damping (N m s/rad or N s/m)
"""

from __future__ import annotations

__all__ = ["BLOCK", "HEADER", "LAYOUT_VERSION"]

#: Version of the parameter layout (``params[0]``).
LAYOUT_VERSION = 1.0
#: Length of the header.
HEADER = 10
#: Numbers per body.
BLOCK = 29
# offsets inside a block
_PARENT, _QI, _TYPE, _ROT, _POS, _AXIS, _MASS, _COM, _INER, _DAMP = (
    0, 1, 2, 3, 12, 15, 18, 19, 22, 28)
