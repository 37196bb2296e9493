"""The rigid-body model of the thesis's 4-DOF arm: its parameters and its Lagrangian.

The model (documented in ``docs/plants.md`` and in :mod:`.arm4`): a base column turning
about z with inertia ``I1``, links 2-4 as uniform slender rods, a point mass at the end
effector, gravity along ``-z``. The Lagrangian is built symbolically once per process and
compiled through the generic route of :mod:`.lagrangian` (cached on disk by the codegen
layer).
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from .lagrangian import _compile_lagrangian, _CompiledModel

__all__ = ["ARM4_PARAM_NAMES"]

#: Order of :attr:`Arm4.params_array`.
ARM4_PARAM_NAMES: tuple[str, ...] = (
    "d1",
    "l2",
    "l3",
    "l4",
    "m2",
    "m3",
    "m4",
    "m_tool",
    "I1",
    "g",
)


def _arm4_lagrangian() -> tuple[
    list[sp.Symbol], list[sp.Symbol], sp.Expr, list[sp.Expr], list[sp.Symbol]
]:
    q = list(sp.symbols("q1:5", real=True))
    dq = list(sp.symbols("dq1:5", real=True))
    d1, l2, l3, l4, m2, m3, m4, mt, I1, g = sp.symbols(" ".join(ARM4_PARAM_NAMES), real=True)
    params = [d1, l2, l3, l4, m2, m3, m4, mt, I1, g]
    th2 = q[1]
    th3 = q[1] + q[2]
    th4 = q[1] + q[2] + q[3]

    def rate(expr: sp.Expr) -> sp.Expr:
        return sum(sp.diff(expr, qi) * vi for qi, vi in zip(q, dq, strict=True))

    # points in the vertical arm plane: (horizontal distance from the z axis, height)
    def point(frac2: sp.Expr, frac3: sp.Expr, frac4: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        rho = frac2 * l2 * sp.cos(th2) + frac3 * l3 * sp.cos(th3) + frac4 * l4 * sp.cos(th4)
        z = d1 + frac2 * l2 * sp.sin(th2) + frac3 * l3 * sp.sin(th3) + frac4 * l4 * sp.sin(th4)
        return rho, z

    half = sp.Rational(1, 2)
    centres = [
        (m2, l2, th2, point(half, 0, 0)),
        (m3, l3, th3, point(1, half, 0)),
        (m4, l4, th4, point(1, 1, half)),
    ]
    w1 = dq[0]
    T = I1 * w1**2 / 2
    V = sp.Integer(0)
    for mass, length, theta, (rho, z) in centres:
        # translation of the centre: in-plane velocity plus the azimuthal rho * dq1
        T += mass * (rate(rho) ** 2 + rate(z) ** 2 + rho**2 * w1**2) / 2
        # rotation about the centre: omega = dq1 e_z + dtheta n, n perpendicular to the plane;
        # a slender rod along a = (cos theta e_r + sin theta e_z) has inertia m l^2/12 (1 - a a^T)
        T += mass * length**2 / 24 * (rate(theta) ** 2 + sp.cos(theta) ** 2 * w1**2)
        V += mass * g * z
    rho_e, z_e = point(1, 1, 1)
    T += mt * (rate(rho_e) ** 2 + rate(z_e) ** 2 + rho_e**2 * w1**2) / 2
    V += mt * g * z_e
    output = [sp.cos(q[0]) * rho_e, sp.sin(q[0]) * rho_e, z_e]
    return q, dq, T - V, output, params


@lru_cache(maxsize=1)
def _arm4_model() -> _CompiledModel:
    q, dq, L, output, params = _arm4_lagrangian()
    return _compile_lagrangian(q, dq, L, output, None, tuple(params))


def compile_arm4_kernels() -> None:
    """Generate and compile the arm's kernels (or load them from the caches).

    The kernels take the parameters at run time, so they are the same for every arm4; this
    makes them ahead of the first :class:`~syncpath.plants.arm4.Arm4` (in the process that
    :mod:`syncpath.sim.compile_ahead` starts).
    """
    _arm4_model()
