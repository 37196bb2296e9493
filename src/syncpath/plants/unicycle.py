"""The dynamic unicycle (thesis (2.1)) and the differential-drive wheel maps.

State ``x = (x1, x2, x3, x4)``: position (m), heading (rad, counter-clockwise from the
x1 axis), forward speed (m/s). Input ``u = (u1, u2)``: forward acceleration (m/s^2) and turn
rate (rad/s, positive counter-clockwise). ::

    x1' = x4 cos x3,   x2' = x4 sin x3,   x3' = u2,   x4' = u1.

Output ``y = (x1, x2)``; with ``e = (cos x3, sin x3)`` and ``e_perp = (-sin x3, cos x3)``,
``ydot = x4 e`` and ``yddot = e u1 + x4 e_perp u2`` (``a = 0``, ``b = [e, x4 e_perp]``).

The vehicle's own inputs are wheel speeds; ``x4`` is a software integrator (thesis Remark
2.1.1): the commanded wheel speeds are computed from ``(v, omega) = (x4, u2)`` by
:meth:`Unicycle.wheel_speeds`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import carray, cfunc, njit

from ..kernel_types import PLANT_CFGJET_SIG, PLANT_DYN_SIG, PLANT_OUTJET_SIG, address
from .euler_lagrange import OutputJet, _as_vector, resolve_params

__all__ = [
    "UNICYCLE_PARAM_NAMES",
    "Unicycle",
    "WheelSpeedCheck",
    "unicycle_dynamics_kernel",
    "unicycle_output_jet_kernel",
    "unicycle_output_kernel",
]

FloatArray = np.ndarray

#: Order of :attr:`Unicycle.params_array` (the limit is ``inf`` when there is none).
UNICYCLE_PARAM_NAMES: tuple[str, ...] = ("track", "wheel_speed_limit")


@njit(cache=True)
def unicycle_output_jet_kernel(
    x: FloatArray,
    params: FloatArray,
    y: FloatArray,
    ydot: FloatArray,
    a: FloatArray,
    b: FloatArray,
) -> None:
    """Output jet of the dynamic unicycle, written into preallocated arrays.

    Parameters
    ----------
    x : ndarray, shape (4,)
        State.
    params : ndarray, shape (2,)
        ``Unicycle.params_array`` (unused by the jet).
    y, ydot, a : ndarray, shape (2,)
        Filled with the position (m), velocity (m/s) and drift acceleration (m/s^2, zero).
    b : ndarray, shape (2, 2)
        Filled with ``[e, x4 e_perp]``.
    """
    c = math.cos(x[2])
    s = math.sin(x[2])
    v = x[3]
    y[0] = x[0]
    y[1] = x[1]
    ydot[0] = v * c
    ydot[1] = v * s
    a[0] = 0.0
    a[1] = 0.0
    b[0, 0] = c
    b[1, 0] = s
    b[0, 1] = -v * s
    b[1, 1] = v * c


@njit(cache=True)
def unicycle_dynamics_kernel(
    x: FloatArray, u: FloatArray, params: FloatArray, xdot: FloatArray
) -> None:
    """Right-hand side of (2.1): ``xdot`` (4,) from ``x`` (4,) and ``u`` (2,)."""
    xdot[0] = x[3] * math.cos(x[2])
    xdot[1] = x[3] * math.sin(x[2])
    xdot[2] = u[1]
    xdot[3] = u[0]


@njit(cache=True)
def unicycle_output_kernel(x: FloatArray, params: FloatArray, y: FloatArray) -> None:
    """Output ``y = (x1, x2)`` (2,)."""
    y[0] = x[0]
    y[1] = x[1]


def _outjet_body(xp, pp, yp, ydp, ap, bp):  # pragma: no cover - called from compiled code
    unicycle_output_jet_kernel(carray(xp, (4,)), carray(pp, (2,)), carray(yp, (2,)),
                               carray(ydp, (2,)), carray(ap, (2,)), carray(bp, (2, 2)))


def _dyn_body(xp, up, pp, xdp):  # pragma: no cover - called from compiled code
    unicycle_dynamics_kernel(carray(xp, (4,)), carray(up, (2,)), carray(pp, (2,)),
                             carray(xdp, (4,)))


def _no_cfgjet_body(xp, pp, ap, bp):  # pragma: no cover - placeholder, never called
    return


@functools.cache
def plant_callbacks() -> tuple[int, int, int]:
    """Addresses of the unicycle's C callbacks for the generic compiled kernels (output
    jet, configuration jet (a placeholder: the unicycle has none), dynamics; see
    :mod:`syncpath.kernel_types`).

    Made on first use: numba compiles a ``cfunc`` when it is made, and a process that
    imports the plants without building a unicycle (the compile-ahead child,
    :mod:`syncpath.sim.compile_ahead`) need not compile them.
    """
    out = cfunc(PLANT_OUTJET_SIG, cache=True)(_outjet_body)
    cfg = cfunc(PLANT_CFGJET_SIG, cache=True)(_no_cfgjet_body)
    dyn = cfunc(PLANT_DYN_SIG, cache=True)(_dyn_body)
    _KEEP.extend((out, cfg, dyn))
    return int(out.address), int(cfg.address), int(dyn.address)


_KEEP: list[Any] = []  # the callbacks' objects, alive as long as their addresses are used


@njit(cache=True)
def _wheel_speed_peak(v, w, half_track):
    """max over i of |v_i -+ half_track w_i| (NaN if any is NaN; -inf for no samples)."""
    peak = -np.inf
    for i in range(v.shape[0]):
        half = half_track * w[i]
        a = max(abs(v[i] - half), abs(v[i] + half))
        if math.isnan(a):
            return math.nan
        if a > peak:
            peak = a
    return peak


@dataclass(frozen=True)
class WheelSpeedCheck:
    """Result of :meth:`Unicycle.check_wheel_speeds`.

    Attributes
    ----------
    ok : bool
        True when no sample exceeds the limit.
    first_violation_time : float or None
        Time (s) of the first sample where ``max(|v_left|, |v_right|) > limit``.
    wheel : str or None
        ``"left"``, ``"right"`` or ``"both"`` at that sample.
    peak : float
        Largest wheel speed magnitude over the series (m/s).
    limit : float
        The limit used (m/s).
    v_left, v_right : ndarray, shape (n,)
        Wheel speed series (m/s).
    """

    ok: bool
    first_violation_time: float | None
    wheel: str | None
    peak: float
    limit: float
    v_left: FloatArray
    v_right: FloatArray


class Unicycle:
    """Dynamic unicycle (2.1) of a differential-drive vehicle.

    Parameters
    ----------
    track : float
        Effective track ``ell`` (m), the distance between the wheel contact points.
    wheel_speed_limit : float, optional
        Largest admissible wheel speed magnitude (m/s); ``None`` for no limit.

    Attributes
    ----------
    state_names, input_names, output_names : tuple of str
    params_array : ndarray, shape (2,)
        ``(track, wheel_speed_limit or inf)``; see :data:`UNICYCLE_PARAM_NAMES`.
    output_jet_kernel, dynamics_kernel, output_kernel
        numba kernels (see :mod:`syncpath.plants.euler_lagrange` for the convention).
    """

    n_states = 4
    n_inputs = 2
    n_outputs = 2
    state_names: tuple[str, ...] = ("x1", "x2", "x3", "x4")
    input_names: tuple[str, ...] = ("u1", "u2")
    output_names: tuple[str, ...] = ("y1", "y2")
    param_names: tuple[str, ...] = UNICYCLE_PARAM_NAMES
    name = "unicycle"

    def __init__(self, track: float = 0.5, wheel_speed_limit: float | None = None) -> None:
        if not (math.isfinite(track) and track > 0.0):
            raise ValueError(f"expected track > 0 (m), got {track!r}")
        if wheel_speed_limit is not None and not wheel_speed_limit > 0.0:
            raise ValueError(f"expected wheel_speed_limit > 0 (m/s), got {wheel_speed_limit!r}")
        self.track = float(track)
        self.wheel_speed_limit = None if wheel_speed_limit is None else float(wheel_speed_limit)
        limit = math.inf if wheel_speed_limit is None else float(wheel_speed_limit)
        self.params_array = np.array([self.track, limit], dtype=np.float64)
        #: numba kernel ``(x, params, y, ydot, a, b) -> None``.
        self.output_jet_kernel = unicycle_output_jet_kernel
        #: numba kernel ``(x, u, params, xdot) -> None``.
        self.dynamics_kernel = unicycle_dynamics_kernel
        #: numba kernel ``(x, params, y) -> None``.
        self.output_kernel = unicycle_output_kernel

    @property
    def record(self) -> tuple:
        """Plant record for the generic compiled kernels: ``(n_x, n_u, p, params address,
        n_params, output_jet, config_jet, dynamics)`` (callback addresses); the plant keeps
        the parameter array alive."""
        self._record_params = np.ascontiguousarray(self.params_array, dtype=np.float64)
        return (4, 2, 2, address(self._record_params),
                int(self._record_params.shape[0]), *plant_callbacks())

    @property
    def params(self) -> dict[str, float]:
        """Parameters by name."""
        return dict(zip(self.param_names, self.params_array.tolist(), strict=True))

    # -- python-control style interface ----------------------------------------------------

    def f(self, t: float, x: Any, u: Any, params: Any = None) -> FloatArray:
        """State derivative (2.1).

        Parameters
        ----------
        t : float
            Time (s), unused.
        x : array-like, shape (4,)
            State ``(x1, x2, x3, x4)``.
        u : array-like, shape (2,)
            Input ``(u1, u2)``: forward acceleration (m/s^2), turn rate (rad/s).
        params : mapping, array-like or None
            Accepted for the common signature; the dynamics do not depend on them.

        Returns
        -------
        ndarray, shape (4,)
        """
        x = _as_vector("x", x, 4)
        u = _as_vector("u", u, 2)
        c, s = math.cos(x[2]), math.sin(x[2])
        return np.array([x[3] * c, x[3] * s, u[1], u[0]])

    def output(self, t: float, x: Any, u: Any = None, params: Any = None) -> FloatArray:
        """Output ``y = (x1, x2)`` (m), shape (2,)."""
        x = _as_vector("x", x, 4)
        return x[:2].copy()

    def output_jet(self, x: Any, params: Any = None) -> OutputJet:
        """Output and derivatives: ``y``, ``ydot = x4 e``, ``yddot = a + b @ u``.

        Parameters
        ----------
        x : array-like, shape (4,)

        Returns
        -------
        OutputJet
            ``y`` (2,), ``ydot`` (2,), ``a = 0`` (2,), ``b = [e, x4 e_perp]`` (2, 2).
        """
        resolve_params(self.params_array, self.param_names, params)
        x = _as_vector("x", x, 4)
        e = np.array([math.cos(x[2]), math.sin(x[2])])
        e_perp = np.array([-e[1], e[0]])
        return OutputJet(x[:2].copy(), x[3] * e, np.zeros(2), np.column_stack([e, x[3] * e_perp]))

    # -- differential drive -------------------------------------------------------------------

    def wheel_speeds(self, v: Any, omega: Any) -> tuple[Any, Any]:
        """Wheel speeds of the differential drive for a body velocity.

        ``v_left = v - omega ell / 2``, ``v_right = v + omega ell / 2`` (the inverse of
        :meth:`body_velocity`).

        Parameters
        ----------
        v : float or array-like
            Forward speed (m/s), e.g. ``x4``.
        omega : float or array-like
            Turn rate (rad/s), positive counter-clockwise, e.g. ``u2``.

        Returns
        -------
        (v_left, v_right) : floats or ndarrays (broadcast shape)
            Wheel rim speeds (m/s).
        """
        v = np.asarray(v, dtype=float)
        w = np.asarray(omega, dtype=float)
        half = 0.5 * self.track * w
        vl, vr = v - half, v + half
        if vl.ndim == 0:
            return float(vl), float(vr)
        return vl, vr

    def wheel_speed_peak(self, v: Any, omega: Any) -> float:
        """Largest wheel rim speed magnitude over a series, max |v_left|, |v_right| (m/s).

        The values of :meth:`wheel_speeds`, in one compiled pass (a run's summary takes it
        over every output row; NaN if any speed is NaN).
        """
        v = np.asarray(v, dtype=float).ravel()
        w = np.asarray(omega, dtype=float).ravel()
        if v.shape != w.shape:
            raise ValueError(f"expected v and omega of equal length, got {v.size}, {w.size}")
        return float(_wheel_speed_peak(v, w, 0.5 * self.track))

    def body_velocity(self, v_left: Any, v_right: Any) -> tuple[Any, Any]:
        """Body velocity of the differential drive from wheel speeds.

        ``v = (v_left + v_right) / 2`` and ``omega = (v_right - v_left) / ell`` (rad/s,
        counter-clockwise positive): a faster left wheel turns the vehicle clockwise. The
        thesis's matrix has the opposite sign in the second row (see ``docs/plants.md``).

        Parameters
        ----------
        v_left, v_right : float or array-like
            Wheel rim speeds (m/s).

        Returns
        -------
        (v, omega) : floats or ndarrays
            Forward speed (m/s) and turn rate (rad/s).
        """
        vl = np.asarray(v_left, dtype=float)
        vr = np.asarray(v_right, dtype=float)
        v = 0.5 * (vl + vr)
        w = (vr - vl) / self.track
        if v.ndim == 0:
            return float(v), float(w)
        return v, w

    def check_wheel_speeds(
        self, t: Any, x4: Any, u2: Any, limit: float | None = None
    ) -> WheelSpeedCheck:
        """Check a time series of ``(x4, u2)`` against the wheel-speed limit.

        Parameters
        ----------
        t : array-like, shape (n,)
            Sample times (s).
        x4 : array-like, shape (n,)
            Forward speed (m/s).
        u2 : array-like, shape (n,)
            Turn rate (rad/s).
        limit : float, optional
            Limit (m/s); defaults to the constructor's ``wheel_speed_limit``.

        Returns
        -------
        WheelSpeedCheck
            With the first violating time (or None).

        Raises
        ------
        ValueError
            If no limit is given here nor at construction, or shapes differ.
        """
        limit = self.wheel_speed_limit if limit is None else float(limit)
        if limit is None:
            raise ValueError("no wheel_speed_limit: pass limit= or construct with one")
        t = np.asarray(t, dtype=float).ravel()
        x4 = np.asarray(x4, dtype=float).ravel()
        u2 = np.asarray(u2, dtype=float).ravel()
        if not (t.shape == x4.shape == u2.shape):
            raise ValueError(
                f"expected t, x4, u2 of equal length, got {t.size}, {x4.size}, {u2.size}"
            )
        vl, vr = self.wheel_speeds(x4, u2)
        vl = np.atleast_1d(vl)
        vr = np.atleast_1d(vr)
        over_l = np.abs(vl) > limit
        over_r = np.abs(vr) > limit
        over = over_l | over_r
        peak = float(max(np.max(np.abs(vl), initial=0.0), np.max(np.abs(vr), initial=0.0)))
        if not over.any():
            return WheelSpeedCheck(True, None, None, peak, limit, vl, vr)
        k = int(np.argmax(over))
        wheel = "both" if over_l[k] and over_r[k] else ("left" if over_l[k] else "right")
        return WheelSpeedCheck(False, float(t[k]), wheel, peak, limit, vl, vr)

    def __repr__(self) -> str:
        return f"Unicycle(track={self.track!r}, wheel_speed_limit={self.wheel_speed_limit!r})"
