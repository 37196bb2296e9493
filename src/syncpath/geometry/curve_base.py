"""The base class of closed curves, :class:`Curve`, and the path-coordinate jet it returns.

Every curve is a smooth ``P``-periodic map ``sigma: R -> R^p`` with compiled derivatives
of the orders the geometry needs (a subclass supplies them through the curve record,
:mod:`.curve_record`); on top of it :class:`Curve` provides the arc-length map and its
inverse, curvature and torsion, Frenet frames, the exact closest-point map (global and
tracked), the implicit form ``s(y)`` (with an optional user-supplied implicit function)
and the path-coordinate jet used by the feedback linearization (:class:`PathJet`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import sympy as sp

from ..codegen import values_callback_source
from ..errors import CurveError, SpecError
from ..kernel_types import address
from . import arc_length as _arc
from . import curve_record as _rec
from . import derivatives as _der
from . import path_jet as _jet
from . import projection as _proj
from .expression_limits import MAX_IMPLICIT_OPS, N_IMPLICIT_CHECK
from .expressions import parse_expression
from .symbolic import generated, small_derivatives
from .tape import build_tape
from .tape_callbacks import compile_callback
from .tape_interpreter import polarize, tape_values

__all__ = ["Curve", "PathJet"]

TWO_PI = 2.0 * math.pi
#: Work budget of the arc-length table: 32 evaluations per panel times the operations of
#: one evaluation (about 0.1 ns per operation). It allows the full 2^17 panels to curves
#: of up to 8 operations (circles, ellipses, splines, small expressions), fewer to longer
#: expressions.
ARC_TABLE_BUDGET = 32 * 2**17 * 8
#: Largest turn of the tangent (rad) between consecutive coarse samples of the global
#: projection; and the most samples it takes.
COARSE_TURN = 0.05
COARSE_MAX = 2**20
_NO_BREAKS = np.zeros(2)
_NO_COEFS = np.zeros((1, 1, 1))
_X = sp.Symbol("x", real=True)
_Y = sp.Symbol("y", real=True)


@dataclass(frozen=True)
class PathJet:
    """Path coordinates of a point and their time derivatives.

    Attributes
    ----------
    lam : float
        Curve parameter of the closest point (not wrapped when tracked).
    eta : float
        Arc length of the closest point, wrapped into [0, L) (m).
    xi : ndarray, shape (p-1,)
        Transversal outputs s(y) (m, or the units of the implicit function).
    eta_dot : float
        d eta / dt (m/s).
    xi_dot : ndarray, shape (p-1,)
        d xi / dt.
    A : ndarray, shape (p, p)
        ``[eta_dd; xi_dd] = A @ y_dd + c``.
    c : ndarray, shape (p,)
        See ``A``.
    """

    lam: float
    eta: float
    xi: np.ndarray
    eta_dot: float
    xi_dot: np.ndarray
    A: np.ndarray
    c: np.ndarray


# --------------------------------------------------------------------------- base class


class Curve:
    """A closed, regular, smooth curve ``sigma: R -> R^p`` with period ``P``.

    Subclasses set ``p``, ``period``, ``spec``, ``kmax`` and the data of the curve record
    (:mod:`.curve_record`): ``_kind`` (0 ellipse, 1 piecewise polynomial, 2 compiled
    callback), ``_fn``, ``_prm``, ``_breaks``, ``_coefs``.

    Notes
    -----
    Orientation: increasing ``lam``. Arc length ``s = p(lam)`` is 0 at ``lam = 0`` and is
    wrapped into ``[0, L)``. The transversal outputs are ``xi_k = <v_{k+1}, y - sigma>``
    with ``v`` the Frenet frame; in the plane ``v_2 = R(pi/2) v_1`` (left of travel), so
    ``xi_1`` is the signed offset, positive to the left.
    """

    p: int
    period: float
    spec: dict[str, Any]
    kmax: int
    _kind: int
    _fn: Any
    _prm: np.ndarray
    _breaks: np.ndarray
    _coefs: np.ndarray
    #: fewest coarse samples of the global projection (see ``_coarse``)
    n_coarse: int = 512
    #: operations of one evaluation of the derivatives (the tape's for expression curves)
    eval_cost: int = 8
    where: str = "curve"

    # ---- construction helpers -------------------------------------------------------

    def _finish(self) -> None:
        """Build the tables and the implicit override; called at the end of __init__."""
        self._implicit = None
        imp = self.spec.get("implicit")
        if imp is not None:
            self._setup_implicit(imp)

    def _base_record(self, cum=None, spd=None, dspd=None, coarse=None) -> tuple:
        """The curve record of :mod:`.curve_record` (tables replaced by placeholders if None).

        The arrays it points to are kept in ``self._record_arrays``.
        """
        z1 = np.zeros(2)
        cl, cp = coarse if coarse is not None else (np.zeros(1), np.zeros((1, self.p)))
        cum = z1 if cum is None else cum
        spd = z1 if spd is None else spd
        dspd = z1 if dspd is None else dspd
        arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in
                  (self._prm, self._breaks, self._coefs, cl, cp, cum, spd, dspd)]
        prm, br, co, cl, cp, cum, spd, dspd = arrays
        self.__dict__.setdefault("_record_arrays", []).append(arrays)
        imp = getattr(self, "_implicit", None)
        i64 = int  # plain Python numbers: numba types them fastest
        return (
            i64(self._kind), i64(self._fn.address), i64(self.p), float(self.period),
            float(cum[-1]) if cum.shape[0] > 2 else 1.0,
            address(prm), address(br), i64(br.shape[0]), address(co), i64(co.shape[0]),
            i64(co.shape[1]), address(cl), address(cp), i64(cl.shape[0]),
            address(cum), address(spd), address(dspd), i64(cum.shape[0]),
            i64(0 if imp is None else 1),
            i64(_rec.no_implicit.address if imp is None else imp.address),
        )

    @cached_property
    def record(self) -> tuple:
        """The complete curve record passed to the compiled kernels."""
        cum, spd, dspd = self._arc_table
        return self._base_record(cum, spd, dspd, self._coarse)

    def derivatives(self, lam: Any, order: int = 0) -> np.ndarray:
        """sigma and its derivatives with respect to the parameter.

        Parameters
        ----------
        lam : array_like, shape (n,) or scalar
            Parameter values (finite; an array of any shape gives ``(order+1, *shape, p)``).
        order : int
            Highest derivative order (0 <= order <= ``kmax``).

        Returns
        -------
        ndarray, shape (order+1, n, p)
            ``out[k]`` is the k-th derivative at every parameter value.
        """
        if isinstance(order, bool) or not isinstance(order, int | np.integer) \
                or not 0 <= order <= self.kmax:
            raise ValueError(f"order must be an integer in [0, {self.kmax}], got {order!r}")
        flat, shape = _flat_parameters(lam, self.period)
        out = np.empty((order + 1, flat.shape[0], self.p))
        rec = self.__dict__.get("record") or self._placeholder_record
        _der.eval_many(rec, flat, int(order), out)
        return out if len(shape) <= 1 else out.reshape(order + 1, *shape, self.p)

    def __call__(self, lam: Any) -> np.ndarray:
        """Points sigma(lam), shape (n, p) (or (p,) for a scalar)."""
        pts = self.derivatives(lam, 0)[0]
        return pts[0] if np.ndim(lam) == 0 else pts  # (*shape, p) for an array lam

    # ---- arc length -----------------------------------------------------------------

    @cached_property
    def _placeholder_record(self) -> tuple:
        return self._base_record()

    @cached_property
    def _arc_table(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(cum, spd, dspd) at lam_j = j P / M, refined until the quintic Hermite
        interpolant of p(lam) matches 16-point Gauss-Legendre at the panel midpoints to
        1e-14 L, or until M reaches 2^17 or the work budget :data:`ARC_TABLE_BUDGET`
        (operations of the curve's derivatives times evaluations; a curve of many
        oscillations given by a long expression then gets a less accurate table instead
        of taking minutes). The reached accuracy is ``arc_table_error`` (m)."""
        base = self._placeholder_record
        M = 256
        m_max = 2**17
        while m_max > 256 and 32 * m_max * max(self.eval_cost, 8) > ARC_TABLE_BUDGET:
            m_max //= 2
        while True:
            h = self.period / M
            nodes = np.arange(M + 1) * h
            d = self.derivatives(nodes, 2)
            spd = np.linalg.norm(d[1], axis=1)
            if np.min(spd) <= 0.0:
                raise CurveError("the curve is not regular (sigma' = 0)", self.where)
            dspd = np.einsum("ij,ij->i", d[1], d[2]) / spd
            gl = np.ascontiguousarray((nodes[:-1, None] + h * _arc.GL_X[None, :]).ravel())
            sp_gl = np.empty(gl.shape[0])
            _der.speeds(base, gl, sp_gl)
            cum = np.concatenate([[0.0], np.cumsum(h * (sp_gl.reshape(M, -1) @ _arc.GL_W))])
            if not math.isfinite(cum[-1]):
                raise CurveError(f"the curve's length is not a finite number ({cum[-1]}): "
                                 "its coordinates or their derivatives overflow float64 "
                                 "(keep them below about 1e150 m)", self.where)
            mid = nodes[:-1] + 0.5 * h
            glm = np.ascontiguousarray((nodes[:-1, None] + 0.5 * h * _arc.GL_X[None, :]).ravel())
            sp_m = np.empty(glm.shape[0])
            _der.speeds(base, glm, sp_m)
            exact = cum[:-1] + 0.5 * h * (sp_m.reshape(M, -1) @ _arc.GL_W)
            herm = np.array(
                [
                    _arc.arc_length_table(self.period, cum[-1], cum, spd, dspd, x)
                    for x in mid[:: max(1, M // 512)]
                ]
            )
            err = np.max(np.abs(herm - exact[:: max(1, M // 512)]))
            if err <= 1e-14 * cum[-1] or M >= m_max:
                self.arc_table_error = float(err)
                return cum, spd, dspd
            M *= 2

    @property
    def length(self) -> float:
        """Length L of the curve (m)."""
        return float(self._arc_table[0][-1])

    def arc_length(self, lam: Any) -> np.ndarray:
        """Arc length p(lam) from lam = 0, not wrapped (m); same shape as ``lam``."""
        flat, shape = _flat_parameters(lam, self.period)
        out = np.empty(flat.shape[0])
        _arc.arc_length_many(self.record, flat, out)
        return out.reshape(shape) if shape else float(out[0])

    def parameter_at(self, s: Any) -> np.ndarray:
        """Inverse arc-length map: lam with p(lam) = s (any real s); same shape as ``s``."""
        flat, shape = _flat_parameters(s, self.length, "s", "curve lengths")
        out = np.empty(flat.shape[0])
        _arc.arc_inverse_many(self.record, flat, out)
        return out.reshape(shape) if shape else float(out[0])

    # ---- differential geometry ------------------------------------------------------

    def frame(self, lam: Any) -> np.ndarray:
        """Frenet frame, shape (n, p, p): ``F[i, :, k]`` is v_{k+1} at lam[i].

        Positively oriented (det = +1) and orthonormal. In the plane v_2 = R(pi/2) v_1.
        """
        return np.swapaxes(self.frame_jet(lam)[..., 0, :, :], -1, -2)

    def frame_jet(self, lam: Any) -> np.ndarray:
        """Frame vectors and their first two lam-derivatives, shape (n, 3, p, p).

        ``out[i, j, k]`` is the j-th derivative of v_{k+1} at lam[i].
        """
        flat, shape = _flat_parameters(lam, self.period)
        out = np.empty((flat.shape[0], 3, self.p, self.p))
        _jet.frames_many(self.record, flat, out)
        return out if len(shape) <= 1 else out.reshape(*shape, 3, self.p, self.p)

    def curvature(self, lam: Any) -> np.ndarray:
        """Curvature (1/m); signed in the plane (positive turning left), >= 0 in R^p."""
        d = self.derivatives(np.ravel(lam), 2)
        d1, d2 = d[1], d[2]
        n1 = np.linalg.norm(d1, axis=1)
        if self.p == 2:
            k = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / n1**3
        else:
            g = np.einsum("ij,ij->i", d1, d2)
            perp = d2 - (g / n1**2)[:, None] * d1
            k = np.linalg.norm(perp, axis=1) / n1**2
        return k.reshape(np.shape(lam)) if np.ndim(lam) else float(k[0])

    def torsion(self, lam: Any) -> np.ndarray:
        """Torsion of a curve in R^3 (1/m): det(s', s'', s''') / |s' x s''|^2."""
        if self.p != 3:
            raise ValueError(f"torsion is defined for curves in R^3, this curve is in R^{self.p}")
        d = self.derivatives(np.ravel(lam), 3)
        cr = np.cross(d[1], d[2])
        tau = np.einsum("ij,ij->i", cr, d[3]) / np.einsum("ij,ij->i", cr, cr)
        return tau.reshape(np.shape(lam)) if np.ndim(lam) else float(tau[0])

    # ---- projection -----------------------------------------------------------------

    @cached_property
    def _coarse(self) -> tuple[np.ndarray, np.ndarray]:
        """The coarse samples of the global projection (:func:`.projection.closest_into`).

        At least :attr:`n_coarse` of them, and enough that the tangent turns by at most
        :data:`COARSE_TURN` between consecutive samples: the total turning is measured on
        a pilot grid, doubled until no step of it turns by more than 0.5 rad (a curve of
        many small wiggles needs thousands of samples; capped at :data:`COARSE_MAX`).
        """
        m = 4096
        while True:
            d1 = self.derivatives(np.arange(m) * (self.period / m), 1)[1]
            t = d1 / np.linalg.norm(d1, axis=1)[:, None]
            cos = np.einsum("ij,ij->i", t, np.roll(t, -1, axis=0))
            # a zero speed (a non-regular curve, rejected by its checks) counts as no turn
            turn = np.nan_to_num(np.arccos(np.clip(cos, -1.0, 1.0)), nan=0.0)
            if np.max(turn) <= 0.5 or m >= COARSE_MAX:
                break
            m *= 2
        n = int(min(COARSE_MAX, max(self.n_coarse, math.ceil(np.sum(turn) / COARSE_TURN))))
        lam = np.arange(n) * (self.period / n)
        return lam, np.ascontiguousarray(self.derivatives(lam, 0)[0])

    def _as_point(self, y: Any, name: str) -> np.ndarray:
        """One point of R^p as a contiguous float64 array (the kernels read p entries)."""
        y = np.ascontiguousarray(np.asarray(y, dtype=float))
        if y.shape != (self.p,):
            raise ValueError(f"expected {name} of shape ({self.p},), got shape {y.shape}")
        if not np.all(np.isfinite(y)):
            raise ValueError(f"expected a finite {name}, got {y.tolist()}")
        return y

    def _as_points(self, Y: Any) -> tuple[np.ndarray, bool]:
        Y = np.asarray(Y, dtype=float)
        single = Y.ndim == 1
        Y2 = Y.reshape(1, -1) if single else Y
        if Y2.ndim != 2 or Y2.shape[1] != self.p:
            raise ValueError(f"expected points of shape (n, {self.p}), got shape {Y.shape}")
        if not np.all(np.isfinite(Y2)):
            bad = int(np.argmin(np.all(np.isfinite(Y2), axis=1)))
            raise ValueError(f"expected finite points, got {Y2[bad].tolist()}"
                             + ("" if single else f" (row {bad})"))
        return np.ascontiguousarray(Y2), single

    def closest_parameter(self, Y: Any) -> tuple[np.ndarray, np.ndarray]:
        """Global closest point: parameters in [0, P) and distances (m).

        Parameters
        ----------
        Y : array_like, shape (n, p) or (p,)

        Returns
        -------
        lam, dist : ndarray, shape (n,) (floats for a single point)
        """
        Y2, single = self._as_points(Y)
        if single:
            return _proj.closest(self.record, Y2[0])
        lam = np.empty(Y2.shape[0])
        dist = np.empty(Y2.shape[0])
        _proj.closest_many(self.record, Y2, lam, dist)
        return lam, dist

    def closest(self, Y: Any) -> tuple[np.ndarray, np.ndarray]:
        """Closest point of the curve: arc-length positions in [0, L) and distances (m).

        Parameters
        ----------
        Y : array_like, shape (n, p) or (p,)
            Points.

        Returns
        -------
        s, dist : ndarray, shape (n,) (floats for a single point)
            ``s = p(varpi(y))`` wrapped into [0, L), ``dist = |y - sigma(varpi(y))|``.
        """
        if type(Y) is np.ndarray and Y.ndim == 1 and Y.dtype == np.float64 \
                and Y.shape[0] == self.p and np.isfinite(Y).all():
            return _proj.closest_arc(self.record, Y)  # single point: one compiled call
        Y2, single = self._as_points(Y)
        if single:
            return _proj.closest_arc(self.record, Y2[0])
        s = np.empty(Y2.shape[0])
        dist = np.empty(Y2.shape[0])
        _proj.closest_arc_many(self.record, Y2, s, dist)
        return s, dist

    def track(self, y: Any, lam_prev: float, window: float | None = None) -> tuple[float, float]:
        """Closest point continued from a previous parameter (for running controllers).

        Searches ``lam_prev +- window`` (default: 1/16 of the period) for the strict local
        minimum of the distance and returns it unwrapped, so that the parameter of a
        self-intersecting curve follows the branch it is on.

        Returns
        -------
        lam, dist : float
            Parameter (continuous with ``lam_prev``) and distance (m).

        Raises
        ------
        CurveError
            If no local minimum of the distance lies in the window.
        """
        y = self._as_point(y, "y")
        lam_prev = _finite_scalar(lam_prev, "lam_prev")
        w = self.default_window if window is None else _finite_scalar(window, "window")
        if not w > 0.0:
            raise ValueError(f"expected a window > 0, got {w:g}")
        lam, d, ok = _proj.track(self.record, y, lam_prev, w)
        if not ok:
            raise CurveError(
                f"tracked projection lost the curve near lam = {lam_prev:.6g} "
                f"(no local minimum of the distance within +-{w:.3g})",
                self.where,
            )
        return lam, d

    @property
    def default_window(self) -> float:
        """Default tracking window in the parameter (P/16)."""
        return self.period / 16.0

    # ---- implicit form and jet ------------------------------------------------------

    def transversal(self, Y: Any) -> np.ndarray:
        """The implicit form s(y), shape (n, p-1): s = 0 exactly on the curve."""
        Y2, single = self._as_points(Y)
        lam, _ = self.closest_parameter(Y2)
        out = np.empty((Y2.shape[0], self.p - 1))
        z = np.empty(self.p)
        zd = np.empty(self.p)
        A = np.empty((self.p, self.p))
        c = np.empty(self.p)
        zero = np.zeros(self.p)
        for i in range(Y2.shape[0]):
            _jet.path_jet(self.record, Y2[i], zero, float(lam[i]), z, zd, A, c)
            out[i] = z[1:]
        return out[0] if single else out

    def _setup_implicit(self, text: str) -> None:
        if self.p != 2:
            raise SpecError(
                f"an implicit form is supported for planar curves only (p = {self.p})",
                f"{self.where}.implicit",
            )
        where = f"{self.where}.implicit"
        F = parse_expression(text, ["x", "y"], where=where, symbols={"x": _X, "y": _Y})
        tape = build_tape([F], [_X, _Y], where=where, max_ops=MAX_IMPLICIT_OPS)
        # check before compiling: F = 0 and grad F != 0 on the curve
        lam = np.linspace(0.0, self.period, N_IMPLICIT_CHECK, endpoint=False)
        pts = self(lam)
        a, b, c = (tape_values(tape, pts, 2, d)[0] for d in ((1, 0), (0, 1), (1, 1)))
        vals = np.stack([a[0], a[1], b[1], a[2], polarize(a[2], b[2], c[2]), b[2]], axis=1)
        scale = max(1.0, float(np.max(np.abs(pts))))
        if not np.all(np.isfinite(vals)):
            raise CurveError(
                f"implicit function {text!r} or its first two derivatives are not finite on "
                "the curve", where
            )
        # scale-free tests (F's units and scale are the user's): F / |grad F| is the
        # distance from the curve to first order, and the gradient must not vanish
        # relative to its largest value along the curve
        gn = np.hypot(vals[:, 1], vals[:, 2])
        off = np.abs(vals[:, 0]) / np.where(gn > 0.0, gn, np.inf)
        if np.max(off) > 1e-9 * scale:
            i = int(np.argmax(off))
            raise CurveError(
                f"implicit function {text!r} is not zero on the curve: "
                f"{vals[i, 0]:.3g} at lam = {lam[i]:.4g} (F / |grad F| = {off[i]:.3g} m)",
                where,
            )
        if np.min(gn) <= 1e-9 * np.max(gn):
            i = int(np.argmin(gn))
            raise CurveError(
                f"the gradient of {text!r} vanishes on the curve at lam = {lam[i]:.4g}",
                where,
            )
        module = None
        if small_derivatives([F], [_X, _Y], 2):  # as generated code (see .symbolic)
            def source() -> str:
                Fx, Fy = sp.diff(F, _X), sp.diff(F, _Y)
                return _implicit_source([F, Fx, Fy, sp.diff(Fx, _X), sp.diff(Fx, _Y),
                                         sp.diff(Fy, _Y)])
            module = generated("implicit", source)
        self._implicit = (compile_callback(tape, "implicit") if module is None
                          else module.implicit)

    def jet(self, y: Any, ydot: Any, lam: float | None = None) -> PathJet:
        """Path-coordinate jet at (y, ydot), exact everywhere in the tubular neighbourhood.

        Parameters
        ----------
        y, ydot : array_like, shape (p,)
            Output and its time derivative.
        lam : float, optional
            Parameter of the closest point if already known (e.g. tracked); otherwise the
            global closest point is used.

        Returns
        -------
        PathJet
            eta, xi and their rates, and A, c with ``[eta_dd; xi_dd] = A @ y_dd + c``.
        """
        y = self._as_point(y, "y")
        ydot = self._as_point(ydot, "ydot")
        rec = self.record
        lam = _proj.closest(rec, y)[0] if lam is None else _finite_scalar(lam, "lam")
        p = self.p
        z = np.empty(p)
        zd = np.empty(p)
        A = np.empty((p, p))
        c = np.empty(p)
        try:
            _jet.path_jet(rec, y, ydot, lam, z, zd, A, c)
        except ZeroDivisionError:  # m = 0: y at a centre of curvature of the foot
            raise CurveError(f"the path coordinates of y = {y.tolist()} are not defined: it "
                             "lies at the centre of curvature of its closest point (outside "
                             "the tube)", self.where) from None
        eta = z[0] % self.length
        eta = 0.0 if eta >= self.length else eta  # -tiny % L rounds to L
        return PathJet(float(lam), float(eta), z[1:].copy(), float(zd[0]), zd[1:].copy(), A, c)

    # ---- misc -----------------------------------------------------------------------

    def check(self, **kwargs: Any):
        """Geometric checks (closed, regular, simple, Frenet, reach); see :mod:`.checks`."""
        from .checks import check_curve

        return check_curve(self, **kwargs)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.spec!r})"


def _implicit_source(exprs: list[sp.Expr]) -> str:
    """Module text of the implicit callback (IMPLICIT_SIG) and a Python-callable twin."""
    return values_callback_source("implicit", ["x", "y"], exprs, "IMPLICIT_SIG")


def _finite_scalar(value: Any, name: str) -> float:
    """A finite real number, or a ValueError naming ``name``."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"expected {name} as a number, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"expected a finite {name}, got {x}")
    return x


def _flat_parameters(lam: Any, period: float | None = None, name: str = "lam",
                     unit: str = "periods") -> tuple[np.ndarray, tuple[int, ...]]:
    """Parameter values as a contiguous 1-D float64 array, with the shape they came in.

    Raises
    ------
    ValueError
        For values that are not numbers, not finite (the kernels would return NaN), or
        beyond 2^52 periods (where consecutive float64 values are more than a period
        apart, so the point on the curve is undefined).
    """
    try:
        arr = np.asarray(lam, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"expected {name} as a number or an array of numbers, got {lam!r}"
                         ) from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"expected finite values of {name}, got NaN or infinity")
    if period is not None and arr.size and np.max(np.abs(arr)) > 2.0**52 * period:
        raise ValueError(f"expected |{name}| <= 2^52 {unit} ({2.0**52 * period:.4g}), got "
                         f"{np.max(np.abs(arr)):.4g}: beyond it consecutive float64 values "
                         f"are more than one of those {unit} apart")
    return np.ascontiguousarray(arr.ravel()), arr.shape
