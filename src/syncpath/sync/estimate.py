"""What a receiver makes of a neighbour's newest message: the estimators.

A message ``(seq, stamp, eta, eta_dot, v)`` describes its sender at ``stamp``; its *age* at
the receiver's sampling instant ``t`` is ``a = t - stamp``. The estimators turn the newest
message (and the one before it) into the neighbour's tangential state at ``t``:

``hold``
    the message as it is: ``(eta, eta_dot, v)``.
``extrapolate``
    the sender's double integrator ``eta'' = v`` advanced by the age. The sender holds the
    ``v`` of its message for one period ``T`` of the laws (zero-order hold), so for
    ``a <= T`` the advance is exact: ``eta + a eta' + a^2 v / 2``, ``eta' + a v``. Beyond one
    period the sender's later inputs are unknown; they are estimated by its mean
    acceleration since an older message ``prev`` (the *base*, between one and two baselines
    older, :func:`syncpath.sync.network.baseline`),
    ``vbar = (eta'_new - eta'_prev) / (stamp_new - stamp_prev)`` (exact for the average of
    whatever it did there), and the advance continues with ``vbar``, which is also the
    estimate of the input. The finite-time law's input flips sign from sample to sample near
    the synchronized set; over a baseline of many periods ``vbar`` averages that out, so
    that a follower extrapolating its parent does not pass the chatter down the tree (over
    one period it would amplify it: a velocity ripple ``dv`` becomes an acceleration
    ``dv / T``).

A message of the current instant (``a = 0``) is used as it is by both, so that a network
without delay gives the same numbers as ideal communication.
"""

from __future__ import annotations

from numba import njit

from .tables import M_ETA, M_ETA_DOT, M_STAMP, M_V

__all__ = ["ESTIMATORS", "EXTRAPOLATE", "HOLD", "estimate"]

HOLD = 0
EXTRAPOLATE = 1
#: Estimator names (scenario key ``estimator``) and their codes.
ESTIMATORS = {"hold": HOLD, "extrapolate": EXTRAPOLATE}


@njit(cache=True)
def estimate(kind, newest, prev, has_prev, t, period, out):
    """out[M_ETA], out[M_ETA_DOT], out[M_V] <- the sender's state at t; returns the age (s).

    ``newest`` and ``prev`` are message rows (:mod:`.tables` ``M_*``), ``has_prev`` whether
    ``prev`` holds a message, ``period`` the laws' period T (s). Other fields of ``out`` are
    copied from ``newest``.
    """
    for i in range(newest.shape[0]):
        out[i] = newest[i]
    a = t - newest[M_STAMP]
    if kind == HOLD or a <= 0.0:
        return a
    eta = newest[M_ETA]
    etad = newest[M_ETA_DOT]
    v = newest[M_V]
    if a <= period:
        out[M_ETA] = eta + a * etad + 0.5 * a * a * v
        out[M_ETA_DOT] = etad + a * v
        return a
    vbar = v
    if has_prev:
        dt = newest[M_STAMP] - prev[M_STAMP]
        if dt > 0.0:
            vbar = (etad - prev[M_ETA_DOT]) / dt
    r = a - period
    eta1 = eta + period * etad + 0.5 * period * period * v
    etad1 = etad + period * v
    out[M_ETA] = eta1 + r * etad1 + 0.5 * r * r * vbar
    out[M_ETA_DOT] = etad1 + r * vbar
    out[M_V] = vbar
    return a
