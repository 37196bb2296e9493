"""The compiled kernels of Euler-Lagrange plants: source templates and their compilation.

The kernels of an :class:`~syncpath.plants.euler_lagrange.EulerLagrangeSystem` (output jet,
configuration jet, dynamics, and their C callbacks) are written once, as the source
templates below, over two functions that fill the model's terms: ``fill_dyn`` (``M``,
``C dq``, ``G``, ``B``) and ``fill_out`` (``h``, ``J``, ``Jdot dq``). A model derived from a
Lagrangian (:mod:`.lagrangian`) gets them as generated code printed from SymPy; a model
given as jitted callables gets the wrappers of :data:`_CALLABLE_FILL_SOURCE`
(:func:`_kernels_from_callables`). :func:`_sized` fixes the dimensions in the source.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from ..scratch import local1, local2

# --------------------------------------------------------------------------------------------
# Kernel templates. The same source is used for generated modules (written to disk, cached by
# numba) and, through exec, for systems built from user-supplied jitted callables.
# --------------------------------------------------------------------------------------------

_CHOLESKY_SOURCE = '''
@njit(cache=CACHE)
def chol_solve(A, R):
    """Solve A X = R in place for SPD A (n, n); A <- its Cholesky factor, R (n, k) <- X.

    A matrix that is not positive definite (or not finite) gives X = NaN: these kernels
    run inside compiled callbacks, which must never raise (the integrator rejects a step
    with non-finite values and shrinks it).
    """
    n = A.shape[0]
    k = R.shape[1]
    for j in range(n):
        s = A[j, j]
        for l in range(j):
            s -= A[j, l] * A[j, l]
        if not s > 0.0:
            for i in range(n):
                for c in range(k):
                    R[i, c] = math.nan
            return
        d = math.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for l in range(j):
                s -= A[i, l] * A[j, l]
            A[i, j] = s / d
    for c in range(k):
        for i in range(n):
            s = R[i, c]
            for l in range(i):
                s -= A[i, l] * R[l, c]
            R[i, c] = s / A[i, i]
        for i in range(n - 1, -1, -1):
            s = R[i, c]
            for l in range(i + 1, n):
                s -= A[l, i] * R[l, c]
            R[i, c] = s / A[i, i]
'''

_WRAPPER_SOURCE = '''
@njit(cache=CACHE)
def config_jet(x, p, aq, bq):
    """qdd = aq + bq @ tau."""
    M = local2(NDOF, NDOF)
    Cdq = local1(NDOF)
    G = local1(NDOF)
    B = local2(NDOF, NIN)
    fill_dyn(x, p, M, Cdq, G, B)
    R = local2(NDOF, NIN + 1)
    for i in range(NDOF):
        R[i, 0] = -Cdq[i] - G[i]
        for j in range(NIN):
            R[i, j + 1] = B[i, j]
    chol_solve(M, R)
    for i in range(NDOF):
        aq[i] = R[i, 0]
        for j in range(NIN):
            bq[i, j] = R[i, j + 1]


@njit(cache=CACHE)
def output_jet(x, p, y, ydot, a, b):
    """y = h(q), ydot = J dq, yddot = a + b @ tau."""
    M = local2(NDOF, NDOF)
    Cdq = local1(NDOF)
    G = local1(NDOF)
    B = local2(NDOF, NIN)
    fill_dyn(x, p, M, Cdq, G, B)
    J = local2(NOUT, NDOF)
    Jdq = local1(NOUT)
    fill_out(x, p, y, J, Jdq)
    R = local2(NDOF, NIN + 1)
    for i in range(NDOF):
        R[i, 0] = -Cdq[i] - G[i]
        for j in range(NIN):
            R[i, j + 1] = B[i, j]
    chol_solve(M, R)
    for r in range(NOUT):
        s = Jdq[r]
        sd = 0.0
        for i in range(NDOF):
            s += J[r, i] * R[i, 0]
            sd += J[r, i] * x[NDOF + i]
        a[r] = s
        ydot[r] = sd
        for j in range(NIN):
            t = 0.0
            for i in range(NDOF):
                t += J[r, i] * R[i, j + 1]
            b[r, j] = t


@njit(cache=CACHE)
def dynamics(x, u, p, xdot):
    """xdot = (dq, M^-1 (B u - C dq - G))."""
    M = local2(NDOF, NDOF)
    Cdq = local1(NDOF)
    G = local1(NDOF)
    B = local2(NDOF, NIN)
    fill_dyn(x, p, M, Cdq, G, B)
    R = local2(NDOF, 1)
    for i in range(NDOF):
        s = -Cdq[i] - G[i]
        for j in range(NIN):
            s += B[i, j] * u[j]
        R[i, 0] = s
    chol_solve(M, R)
    for i in range(NDOF):
        xdot[i] = x[NDOF + i]
        xdot[NDOF + i] = R[i, 0]


@njit(cache=CACHE)
def output(x, p, y):
    """y = h(q)."""
    J = local2(NOUT, NDOF)
    Jdq = local1(NOUT)
    fill_out(x, p, y, J, Jdq)
'''

_CALLABLE_FILL_SOURCE = """
@njit
def fill_dyn(x, p, M, Cdq, G, B):
    q = x[:NDOF].copy()
    dq = x[NDOF:].copy()
    M[:, :] = user_M(q, p)
    Cm = user_C(q, dq, p)
    for i in range(NDOF):
        s = 0.0
        for j in range(NDOF):
            s += Cm[i, j] * dq[j]
        Cdq[i] = s
    G[:] = user_G(q, p)
    B[:, :] = user_B(q, p)


@njit
def fill_out(x, p, h, J, Jdq):
    q = x[:NDOF].copy()
    dq = x[NDOF:].copy()
    h[:] = user_h(q, p)
    J[:, :] = user_J(q, p)
    Jd = user_Jdot(q, dq, p)
    for i in range(NOUT):
        s = 0.0
        for j in range(NDOF):
            s += Jd[i, j] * dq[j]
        Jdq[i] = s
"""


_CALLBACK_SOURCE = '''
from numba import carray, cfunc
from syncpath.kernel_types import PLANT_CFGJET_SIG, PLANT_DYN_SIG, PLANT_OUTJET_SIG


@cfunc(PLANT_OUTJET_SIG, cache=CACHE)
def output_jet_cb(xp, pp, yp, ydp, ap, bp):
    output_jet(carray(xp, (2 * NDOF,)), carray(pp, (NPAR,)), carray(yp, (NOUT,)),
               carray(ydp, (NOUT,)), carray(ap, (NOUT,)), carray(bp, (NOUT, NIN)))


@cfunc(PLANT_CFGJET_SIG, cache=CACHE)
def config_jet_cb(xp, pp, ap, bp):
    config_jet(carray(xp, (2 * NDOF,)), carray(pp, (NPAR,)), carray(ap, (NDOF,)),
               carray(bp, (NDOF, NIN)))


@cfunc(PLANT_DYN_SIG, cache=CACHE)
def dynamics_cb(xp, up, pp, xdp):
    dynamics(carray(xp, (2 * NDOF,)), carray(up, (NIN,)), carray(pp, (NPAR,)),
             carray(xdp, (2 * NDOF,)))
'''


def _sized(source: str, n_dof: int, n_inputs: int, n_outputs: int, cache: bool,
           n_params: int = 0) -> str:
    return (
        source.replace("NPAR", str(n_params))
        .replace("NDOF", str(n_dof))
        .replace("NIN", str(n_inputs))
        .replace("NOUT", str(n_outputs))
        .replace("CACHE", "True" if cache else "False")
    )




@dataclass(frozen=True)
class _Kernels:
    output_jet: Callable[..., None] | None
    config_jet: Callable[..., None] | None
    dynamics: Callable[..., None] | None
    output: Callable[..., None] | None
    callbacks: tuple[Any, Any, Any] | None = None  # cfuncs (output_jet, config_jet, dynamics)
    fill_terms: Callable[..., None] | None = None  # (x, p, M, C, G, B, h, J, Jd)
    fill_mdot: Callable[..., None] | None = None  # (x, p, Mdot)
    energy: Callable[..., None] | None = None  # (x, p, e) with e = (T, V)



def _kernels_from_callables(
    callables: Mapping[str, Callable[..., Any]], n_dof: int, n_inputs: int, n_outputs: int,
    n_params: int = 0,
) -> _Kernels:
    namespace: dict[str, Any] = {"np": np, "math": math, "njit": njit, "local1": local1,
                                 "local2": local2}
    namespace.update({f"user_{k}": v for k, v in callables.items()})
    source = "\n".join(
        _sized(s, n_dof, n_inputs, n_outputs, cache=False, n_params=n_params)
        for s in (_CALLABLE_FILL_SOURCE, _CHOLESKY_SOURCE, _WRAPPER_SOURCE, _CALLBACK_SOURCE)
    )
    # safe: the source is this module's template text; user code enters only as the
    # already-compiled callables placed in the namespace
    code = compile(source, "<syncpath.plants.euler_lagrange callable kernels>", "exec")
    exec(code, namespace)  # safe: template text, no user strings
    return _Kernels(
        callbacks=(namespace["output_jet_cb"], namespace["config_jet_cb"],
                   namespace["dynamics_cb"]),
        output_jet=namespace["output_jet"],
        config_jet=namespace["config_jet"],
        dynamics=namespace["dynamics"],
        output=namespace["output"],
    )
