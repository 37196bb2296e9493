"""Packed agent records: an agent's whole description in one float64 array.

The compiled closed loop reaches an agent's control law through the address of a C
callback (:func:`~syncpath.agent.kernels.control_callback`) and the address of this array,
never by linking the law's code into its own. numba optimizes the code of every function a
compiled function calls again with it, so a loop that linked the control law (projection,
path jet, both normal forms) would pay for its compilation once per caller; behind a
callback it is compiled once. The array also makes every system record a tuple of a few
integers, whatever the team's size.

Layout (:data:`SIZE` entries; integers are stored exactly: addresses are below 2^53)::

    CONTROL_CB   address of the control callback
    KIND         0 unicycle, 1 Euler-Lagrange
    N_X, N_U, N_Z, N_INFO, N_EXTRA
    DYN_CB, DYN_PARAMS   dynamics callback and parameters of the integrated plant (Q)
    CURVE..      the 20 fields of the curve record (geometry.curve_record)
    PLANT..      the 8 fields of the plant record the controller uses (P)
    EXTRA        address of the extra joints (int64)
    WINDOW       tracking window of the projection (0: global)
    TRUE_PLANT.. the 8 fields of the integrated plant's record (Q)
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["SIZE", "pack", "unpack"]

CONTROL_CB = 0
KIND = 1
N_X = 2
N_U = 3
N_Z = 4
N_INFO = 5
N_EXTRA = 6
DYN_CB = 7
DYN_PARAMS = 8
CURVE = 9  # 20 fields
PLANT = 29  # 8 fields
EXTRA = 37
WINDOW = 38
TRUE_PLANT = 39  # 8 fields
SIZE = 47


def pack(A: tuple, control_cb: int) -> np.ndarray:
    """The packed array of agent record ``A`` (see the module docstring)."""
    kind, C, P, extra, window, n_z, n_info, n_extra, Q = A
    if len(C) != 20 or len(P) != 8 or len(Q) != 8:
        raise ValueError("unexpected record layout")
    out = np.zeros(SIZE)
    out[CONTROL_CB] = control_cb
    out[KIND] = kind
    out[N_X], out[N_U] = P[0], P[1]
    out[N_Z], out[N_INFO], out[N_EXTRA] = n_z, n_info, n_extra
    out[DYN_CB], out[DYN_PARAMS] = Q[7], Q[3]
    out[CURVE : CURVE + 20] = C
    out[PLANT : PLANT + 8] = P
    out[EXTRA] = extra
    out[WINDOW] = window
    out[TRUE_PLANT : TRUE_PLANT + 8] = Q
    for value in (*C, *P, *Q, extra, control_cb):
        if isinstance(value, int) and value != int(float(value)):
            raise ValueError("an integer of the record is not exact in float64")
    return out


@njit(cache=True, inline="always")
def _i(r, k):
    return np.int64(r[k])


@njit(cache=True, inline="always")
def _plant(r, b):
    return (_i(r, b), _i(r, b + 1), _i(r, b + 2), _i(r, b + 3), _i(r, b + 4), _i(r, b + 5),
            _i(r, b + 6), _i(r, b + 7))


@njit(cache=True, inline="always")
def unpack(r):
    """The agent record tuple of the kernels from its packed array ``r``."""
    c = CURVE
    C = (_i(r, c), _i(r, c + 1), _i(r, c + 2), r[c + 3], r[c + 4], _i(r, c + 5), _i(r, c + 6),
         _i(r, c + 7), _i(r, c + 8), _i(r, c + 9), _i(r, c + 10), _i(r, c + 11), _i(r, c + 12),
         _i(r, c + 13), _i(r, c + 14), _i(r, c + 15), _i(r, c + 16), _i(r, c + 17),
         _i(r, c + 18), _i(r, c + 19))
    return (_i(r, KIND), C, _plant(r, PLANT), _i(r, EXTRA), r[WINDOW], _i(r, N_Z),
            _i(r, N_INFO), _i(r, N_EXTRA), _plant(r, TRUE_PLANT))
