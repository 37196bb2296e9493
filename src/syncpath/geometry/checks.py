"""Geometric checks of closed curves: closed, regular, simple, Frenet condition, reach.

:func:`check_curve` samples a curve densely, refines every suspicious sample with a local
solver and returns a :class:`CurveReport`; by default it raises :class:`CurveError` when
the curve cannot be used by the path-following controllers. ``Curve.check(**kwargs)``
calls it.

Algorithms
----------
* **Sampling.** ``n`` parameter values ``lam_i = i P / n``, uniform in the parameter, with
  ``n = max(1024, ...)`` chosen from a pilot pass so that the tangent turns by at most
  0.03 rad and the arc-length step is at most ``L / 1024`` between samples.
* **Regularity.** Local minima of ``|sigma'|^2`` are refined by a bounded Brent search and
  Newton polishing (``d/dlam |sigma'|^2 / 2 = <sigma', sigma''>``). The curve is regular if
  ``min |sigma'| > 1e-8 * mean |sigma'|``.
* **Curvature.** ``kappa = |sigma' ^ sigma''| / |sigma'|^3``; the largest sampled maxima
  are refined by Brent.
* **Frenet condition** (``p >= 3``): ``sigma', ..., sigma^(p-1)`` linearly independent. The
  indicator is the Gram determinant ``G`` of the dimensionless vectors
  ``u_k = l^(k-1) sigma^(k) / |sigma'|^k`` (``l = L / 2 pi``), which is invariant under
  scaling and reparametrization; in R^3, ``G = (l kappa)^2``. Minima are refined by Brent;
  the condition fails where ``G < 1e-8`` (in R^3: ``kappa < 1e-4 / l``).
* **Self-intersections and bottlenecks.** Local minima of the sampled squared distance
  ``|sigma(lam_i) - sigma(lam_j)|^2`` over the pairs whose arc-length separation exceeds
  ``0.9 pi / kappa_max`` are refined by Newton's method on the gradient of
  ``|sigma(a) - sigma(b)|^2 / 2``, i.e. on ``<sigma'(a), r> = 0 = <sigma'(b), r>`` with
  ``r = sigma(a) - sigma(b)``. The band is safe: by Fenchel's theorem (applied to the arc
  closed by the chord) the arc between the ends of a doubly normal chord, or between the two
  passes through a crossing, has total curvature at least pi, hence arc length at least
  ``pi / kappa_max``. A refined pair with ``|r| < 1e-9 * size`` (size = diagonal of the
  bounding box) is a crossing; otherwise a doubly normal chord (a bottleneck).
* **Reach** (radius of the largest tubular neighbourhood in which the closest point is
  unique, Federer): ``min(1 / kappa_max, |shortest doubly normal chord| / 2)``, and 0 for a
  self-intersecting or non-regular curve. Bottlenecks are searched among the local minima
  of the distance; a shortest doubly normal chord that is a saddle can only lie below the
  curvature bound by less than the band margin (the descent from it ends on the band,
  where chords are at least ``(2 / kappa) sin(0.45 pi)`` long).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import CurveError
from .chords import _pair_candidates, _refine_pair
from .periodic_samples import _local_minima, _pdist, _refine_min, _runs, _wrap
from .sampled_curvature import _abs_curvature, _curvature_terms, _gram

if TYPE_CHECKING:
    from .curve_base import Curve

__all__ = [
    "CLOSED_TOL",
    "CROSSING_TOL",
    "FRENET_TOL",
    "N_SAMPLES_LIMIT",
    "REGULAR_TOL",
    "CurveReport",
    "check_curve",
]

#: relative tolerance on sigma^(k)(lam + P) - sigma^(k)(lam), k = 0, 1, 2
CLOSED_TOL = 1e-9
#: a curve is not regular where |sigma'| < REGULAR_TOL * mean |sigma'|
REGULAR_TOL = 1e-8
#: the Frenet condition fails where the normalized Gram determinant is below this
FRENET_TOL = 1e-8
#: a refined pair of points closer than CROSSING_TOL * size is a crossing
CROSSING_TOL = 1e-9

_N_MIN = 1024
_N_MAX = 16384
#: most samples an explicit ``n_samples`` may ask for (the search for self-intersections
#: grows faster than n: about 10 s at this size on a laptop core)
N_SAMPLES_LIMIT = 65536
_TURN_PER_SAMPLE = 0.03  # rad
_MAX_PAIR_CANDIDATES = 256


@dataclass(frozen=True)
class CurveReport:
    """Result of :func:`check_curve`.

    Parameter values ``lam`` are wrapped into ``[0, P)``; lengths are in the units of the
    curve (m).

    Attributes
    ----------
    closed : bool
        sigma, sigma', sigma'' are P-periodic (to ``CLOSED_TOL``).
    regular : bool
        ``|sigma'| > 0`` everywhere (``min_speed > REGULAR_TOL * mean speed``).
    min_speed : float
        Minimum of ``|sigma'|`` over the period (m per unit of lam).
    min_speed_at : float
        Parameter where it is attained.
    simple : bool
        No self-intersection.
    crossings : list of (float, float, ndarray of shape (p,))
        Self-intersections ``(lam_a, lam_b, point)`` with ``lam_a < lam_b``.
    frenet : bool or None
        ``sigma', ..., sigma^(p-1)`` linearly independent everywhere (p >= 3); ``None`` in
        the plane, where regularity suffices for the frame.
    frenet_fail_at : list of float
        Parameters where the Frenet condition fails (in R^3: curvature 0, sigma'' parallel
        to sigma'). An interval of failure contributes its sampled point of smallest Gram
        determinant; ``messages`` gives the extent of the interval.
    max_curvature : float
        Maximum of the curvature (1/m); ``inf`` if the curve is not regular.
    reach : float
        Reach, the radius of the largest tubular neighbourhood with unique closest points
        (m); 0 for a self-intersecting or non-regular curve.
    reach_reason : str
        ``"curvature at lam=..."``, ``"bottleneck between lam=... and lam=..."``,
        ``"self-intersection between lam=... and lam=..."`` or ``"not regular at lam=..."``.
    messages : list of str
        Readable errors and warnings (warnings start with ``"warning: "``), each naming
        the parameter, arc length and point concerned.
    length : float
        Length of the curve (m).
    n_samples : int
        Number of samples used.
    """

    closed: bool
    regular: bool
    min_speed: float
    min_speed_at: float
    simple: bool
    crossings: list[tuple[float, float, np.ndarray]]
    frenet: bool | None
    frenet_fail_at: list[float]
    max_curvature: float
    reach: float
    reach_reason: str
    messages: list[str] = field(default_factory=list)
    length: float = float("nan")
    n_samples: int = 0

    @property
    def ok(self) -> bool:
        """True if the curve is closed, regular, simple and (p >= 3) satisfies Frenet."""
        return self.closed and self.regular and self.simple and self.frenet is not False


# --------------------------------------------------------------------------- helpers


def _fmt(x: float) -> str:
    return f"{x:.7g}"


def _fmt_point(x: np.ndarray, size: float) -> str:
    vals = [0.0 if abs(v) < 1e-12 * max(size, 1e-300) else float(v) for v in x]
    return "(" + ", ".join(f"{v:.6g}" for v in vals) + ")"


def _require_finite(c: Curve, lam: np.ndarray, D: np.ndarray) -> None:
    """CurveError unless sigma and its derivatives are finite and their squares too."""
    with np.errstate(all="ignore"):
        ok = np.isfinite(np.einsum("kij,kij->ki", D, D))
    if not ok.all():
        k, i = np.argwhere(~ok)[0]
        what = "sigma" if k == 0 else f"its derivative of order {k}"
        raise CurveError(f"the curve is not finite or too large: {what} overflows at t = "
                         f"{_fmt(float(lam[i]))}", c.where)


# --------------------------------------------------------------------------- main entry


def check_curve(c: Curve, *, n_samples: int | None = None, raise_on_error: bool = True,
                require_frenet: bool | None = None,
                allow_self_intersection: bool = False) -> CurveReport:
    """Check that a curve is closed, regular, simple and Frenet, and estimate its reach.

    Parameters
    ----------
    c : Curve
        The curve, ``sigma: R -> R^p`` with period ``P``.
    n_samples : int, optional
        Number of samples over one period (default: adaptive, at least 1024, at most 16384).
    raise_on_error : bool
        Raise :class:`CurveError` if the curve is not closed, not regular, self-intersecting
        (unless ``allow_self_intersection``) or fails the Frenet condition (if
        ``require_frenet``).
    require_frenet : bool, optional
        Treat a failure of the Frenet condition as an error (default: True for p >= 3).
        In the plane the condition reduces to regularity.
    allow_self_intersection : bool
        Report crossings as warnings instead of errors.

    Returns
    -------
    CurveReport

    Raises
    ------
    CurveError
        (key ``c.where``) for the failures listed under ``raise_on_error``; the message
        names the parameter, arc length and point of every failure.
    """
    P = float(c.period)
    p = int(c.p)
    if require_frenet is None:
        require_frenet = p >= 3
    errors: list[str] = []
    warnings: list[str] = []
    order = max(2, p - 1)

    # ---- closed
    closed = True
    probe = np.linspace(0.0, P, 7)[:-1]
    d0 = c.derivatives(probe, 2)
    d1 = c.derivatives(probe + P, 2)
    gap = np.max(np.abs(d1 - d0), axis=(1, 2)) / (1.0 + np.max(np.abs(d0), axis=(1, 2)))
    if np.max(gap) > CLOSED_TOL:
        closed = False
        k = 0 if gap[0] > CLOSED_TOL else int(np.argmax(gap))
        i = int(np.argmax(np.max(np.abs(d1[k] - d0[k]), axis=1)))
        what = ("sigma(t + P) != sigma(t)" if k == 0
                else f"sigma is continuous but its derivative {k} is not P-periodic")
        errors.append(f"not closed: {what} at t = {_fmt(probe[i])} (relative gap "
                      f"{gap[k]:.3g}, period P = {P:.12g})")

    # ---- samples
    if n_samples is None:
        lam = np.arange(_N_MIN) * (P / _N_MIN)
        D = c.derivatives(lam, order)
        _require_finite(c, lam, D)
        sp2, wedge = _curvature_terms(D[1], D[2])
        spd = np.sqrt(sp2)
        with np.errstate(divide="ignore", invalid="ignore"):
            turn = np.abs(wedge) / sp2  # d(tangent angle) / dlam
        turn = turn[np.isfinite(turn)]
        max_turn = float(np.max(turn)) if turn.size else 0.0
        mean_spd = float(np.mean(spd))
        n = max(_N_MIN, math.ceil(P * max_turn / _TURN_PER_SAMPLE),
                math.ceil(_N_MIN * float(np.max(spd)) / max(mean_spd, 1e-300)))
        n = 256 * math.ceil(n / 256)
        if n > _N_MAX:
            warnings.append(f"warning: the curve would need {n} samples; checked with {_N_MAX}")
            n = _N_MAX
        if n != _N_MIN:
            lam = np.arange(n) * (P / n)
            D = c.derivatives(lam, order)
    else:
        if isinstance(n_samples, bool) or not isinstance(n_samples, numbers.Integral) \
                or not 16 <= n_samples <= N_SAMPLES_LIMIT:
            raise ValueError(f"n_samples must be an integer in [16, {N_SAMPLES_LIMIT}], got "
                             f"{n_samples!r}")
        n = int(n_samples)
        lam = np.arange(n) * (P / n)
        D = c.derivatives(lam, order)
    _require_finite(c, lam, D)
    h = P / n
    X = D[0]
    size = float(np.linalg.norm(np.max(X, axis=0) - np.min(X, axis=0)))
    sp2, wedge = _curvature_terms(D[1], D[2])
    spd = np.sqrt(sp2)
    mean_spd = float(np.mean(spd))  # periodic trapezoid rule: spectrally accurate

    def speed2(x: float) -> float:
        v = c.derivatives(np.array([x]), 1)[1, 0]
        return float(v @ v)

    # ---- regularity
    cand = _local_minima(sp2)
    cand = cand[spd[cand] < 0.05 * mean_spd]
    cand = np.unique(np.concatenate([cand, [int(np.argmin(sp2))]]))
    cand = cand[np.argsort(sp2[cand])][:32]
    minima: list[tuple[float, float]] = []
    for i in cand:
        x, f = _refine_min(speed2, float(lam[i]), h, float(sp2[i]))
        # Newton polishing of the stationary point of |sigma'|^2 / 2
        for _ in range(6):
            Dx = c.derivatives(np.array([x]), 3)[:, 0]
            g = float(Dx[1] @ Dx[2])
            H = float(Dx[2] @ Dx[2] + Dx[1] @ Dx[3])
            if H <= 0.0 or g == 0.0:
                break
            xn = x - g / H
            if abs(xn - float(lam[i])) > h:
                break
            fn = speed2(xn)
            if fn >= f:
                break
            x, f = xn, fn
        minima.append((x, math.sqrt(max(f, 0.0))))
    minima.sort(key=lambda m: m[1])
    min_speed_at, min_speed = _wrap(minima[0][0], P), float(minima[0][1])
    cusps: list[float] = []
    for x, v in minima:
        x = _wrap(x, P)
        if v < REGULAR_TOL * mean_spd and all(_pdist(x, y, P) > 1e-9 * P for y in cusps):
            cusps.append(x)
    cusps.sort()
    regular = not cusps

    # ---- arc length
    if regular:
        L = float(c.length)
        s = np.asarray(c.arc_length(lam), dtype=float)

        def arc(x: float) -> float:
            return float(c.arc_length(_wrap(x, P)))
    else:  # the arc-length table of the curve needs sigma' != 0: cumulative trapezoid
        s = np.concatenate([[0.0], np.cumsum(0.5 * h * (spd + np.roll(spd, -1)))])
        L = float(s[-1])
        grid = np.append(lam, P)
        s_grid = s
        s = s[:-1]

        def arc(x: float) -> float:
            return float(np.interp(_wrap(x, P), grid, s_grid))

    def where(x: float) -> str:
        x = _wrap(x, P)
        return (f"t = {_fmt(x)} (arc length {_fmt(arc(x))} m, point "
                f"{_fmt_point(c(x), size)})")

    if not regular:
        parts = [where(x) for x in cusps[:8]]
        more = f" and {len(cusps) - 8} more" if len(cusps) > 8 else ""
        errors.append("not regular: sigma' = 0 at " + "; at ".join(parts) + more)
    elif min_speed < 1e-3 * mean_spd:
        warnings.append(f"warning: nearly singular parametrization: |sigma'| = "
                        f"{min_speed:.3g} (mean {mean_spd:.3g}) at {where(min_speed_at)}")

    # ---- curvature
    kap = _abs_curvature(D[1], D[2])
    finite = kap[np.isfinite(kap)]
    kap_band = float(np.max(finite)) if finite.size else 1.0 / max(size, 1e-300)
    if regular:

        def neg_k2(x: float) -> float:
            Dx = c.derivatives(np.array([x]), 2)
            return -float(_abs_curvature(Dx[1], Dx[2])[0]) ** 2

        kmaxs = np.nonzero((kap >= np.roll(kap, 1)) & (kap >= np.roll(kap, -1)))[0]
        kmaxs = kmaxs[kap[kmaxs] >= 0.5 * np.max(kap)]
        kmaxs = kmaxs[np.argsort(-kap[kmaxs])][:8]
        best = (float(lam[int(np.argmax(kap))]), float(np.max(kap)))
        for i in kmaxs:
            x, f = _refine_min(neg_k2, float(lam[i]), h, -float(kap[i]) ** 2)
            if math.sqrt(-f) > best[1]:
                best = (x, math.sqrt(-f))
        max_curvature_at, max_curvature = _wrap(best[0], P), best[1]
        kap_band = max(kap_band, max_curvature)
    else:
        max_curvature_at, max_curvature = cusps[0], math.inf

    # ---- Frenet condition
    frenet: bool | None = None
    frenet_fail: list[float] = []
    if p >= 3:
        ell = L / (2.0 * math.pi)
        G = _gram(D, ell)

        def gram_at(x: float) -> float:
            return float(_gram(c.derivatives(np.array([x]), order), ell)[0])

        low = G < FRENET_TOL
        intervals = [(st, ln) for st, ln in _runs(low) if ln >= 3]
        in_interval = np.zeros(n, dtype=bool)
        for st, ln in intervals:
            idx = (st + np.arange(ln)) % n
            in_interval[idx] = True
            j = int(idx[np.argmin(G[idx])])
            frenet_fail.append(float(lam[j]))
            a_, b_ = float(lam[st]), float(lam[(st + ln - 1) % n])
            if ln == n:
                frenet_fail_msg = f"everywhere, e.g. at {where(a_)}"
            else:
                frenet_fail_msg = (f"on the interval t in [{_fmt(a_)}, {_fmt(b_)}] (arc length "
                                   f"{_fmt(arc(a_))} to {_fmt(arc(b_))} m), e.g. at "
                                   f"{where(a_)}")
            (errors if require_frenet else warnings).append(
                _frenet_text(p, require_frenet) + frenet_fail_msg)
        cand = _local_minima(G)
        cand = cand[(G[cand] < 1e-2) & ~in_interval[cand]]
        cand = cand[np.argsort(G[cand])][:32]
        points: list[tuple[float, float]] = []
        for i in cand:
            x, f = _refine_min(gram_at, float(lam[i]), h, float(G[i]))
            if f < FRENET_TOL:
                x = _wrap(x, P)
                if in_interval[round(x / h) % n]:
                    continue  # already reported with its interval
                if all(_pdist(x, y, P) > 1e-7 * P for y, _ in points):
                    points.append((x, f))
        for x, f in sorted(points):
            frenet_fail.append(x)
            (errors if require_frenet else warnings).append(
                _frenet_text(p, require_frenet) + f"at {where(x)} (normalized Gram "
                f"determinant {f:.2g})")
        frenet_fail.sort()
        frenet = not frenet_fail

    # ---- self-intersections and bottlenecks
    if not kap_band > 0.0:  # no curvature at all (a closed curve must turn): a degenerate
        kap_band = 1.0 / max(size, 1e-300)  # curve, the band only has to be finite
    sep = math.pi / kap_band
    hs = float(np.max(spd)) * h  # largest arc-length step
    d_max = max(2.1 / kap_band, 4.0 * hs)
    ii, jj, dd = _pair_candidates(X, s, L, 0.9 * sep, d_max**2)
    # Crossing candidates (sampled distance below a few steps) are all refined. A sampled
    # local minimum bounds the minimum of its basin from above, so the bottleneck search
    # stops at the first candidate longer than the shortest chord found so far (this also
    # keeps plateaus of equal distances, e.g. of symmetric curves, cheap).
    order_ = np.argsort(dd)
    found: list[tuple[float, float, float]] = []  # (a, b, distance)
    best_chord = math.inf
    n_refined = 0
    for k in order_:
        if dd[k] >= (4.0 * hs) ** 2 and dd[k] >= best_chord**2:
            break
        if n_refined == _MAX_PAIR_CANDIDATES:
            warnings.append(f"warning: {dd.size} candidate chords; refined the "
                            f"{_MAX_PAIR_CANDIDATES} shortest")
            break
        n_refined += 1
        a, b = _refine_pair(c, float(lam[ii[k]]), float(lam[jj[k]]), 4.0 * h)
        a, b = _wrap(a, P), _wrap(b, P)
        if a > b:
            a, b = b, a
        Dab = c.derivatives(np.array([a, b]), 1)
        r = Dab[0, 0] - Dab[0, 1]
        dist = float(np.linalg.norm(r))
        if not math.isfinite(dist):
            continue
        ds = abs(arc(a) - arc(b))
        if min(ds, L - ds) < 0.999 * sep or _pdist(a, b, P) < 2.0 * h:
            continue  # converged into the band (or to the diagonal)
        if dist >= CROSSING_TOL * size:
            na, nb = np.linalg.norm(Dab[1, 0]), np.linalg.norm(Dab[1, 1])
            if (abs(Dab[1, 0] @ r) > 1e-7 * na * dist
                    or abs(Dab[1, 1] @ r) > 1e-7 * nb * dist):
                continue  # not converged to a doubly normal chord
        if any(_pdist(a, a2, P) < 1e-7 * P and _pdist(b, b2, P) < 1e-7 * P
               for a2, b2, _ in found):
            continue
        found.append((a, b, dist))
        if dist >= CROSSING_TOL * size:
            best_chord = min(best_chord, dist)
    crossings = [(a, b, 0.5 * (c(a) + c(b))) for a, b, d in found if d < CROSSING_TOL * size]
    crossings.sort(key=lambda t: (t[0], t[1]))
    chords = sorted((d, a, b) for a, b, d in found if d >= CROSSING_TOL * size)
    simple = not crossings
    for a, b, pt in crossings:
        text = (f"self-intersecting: the curve crosses itself at point {_fmt_point(pt, size)}, "
                f"reached at t = {_fmt(a)} (arc length {_fmt(arc(a))} m) and at "
                f"t = {_fmt(b)} (arc length {_fmt(arc(b))} m)")
        if allow_self_intersection:
            warnings.append("warning: " + text)
        else:
            errors.append(text + "; pass allow_self_intersection=True to accept it")

    # ---- reach
    if not regular:
        reach, reach_reason = 0.0, f"not regular at lam={_fmt(cusps[0])}"
    elif crossings:
        a, b, _ = crossings[0]
        reach, reach_reason = 0.0, f"self-intersection between lam={_fmt(a)} and lam={_fmt(b)}"
    else:
        reach, reach_reason = 1.0 / max_curvature, f"curvature at lam={_fmt(max_curvature_at)}"
        if chords and 0.5 * chords[0][0] < reach:
            d, a, b = chords[0]
            reach, reach_reason = 0.5 * d, f"bottleneck between lam={_fmt(a)} and lam={_fmt(b)}"
            if d < 1e-6 * size:
                warnings.append(f"warning: near self-contact: the points at {where(a)} and "
                                f"{where(b)} are {d:.3g} m apart")

    report = CurveReport(
        closed=closed, regular=regular, min_speed=min_speed, min_speed_at=min_speed_at,
        simple=simple, crossings=crossings, frenet=frenet, frenet_fail_at=frenet_fail,
        max_curvature=float(max_curvature), reach=float(reach), reach_reason=reach_reason,
        messages=errors + warnings, length=L, n_samples=n,
    )
    if raise_on_error and errors:
        raise CurveError("; ".join(errors), c.where)
    return report


def _frenet_text(p: int, error: bool) -> str:
    vecs = "sigma' and sigma'' are parallel (curvature 0)" if p == 3 else (
        f"sigma', ..., sigma^({p - 1}) are linearly dependent")
    head = "Frenet condition fails: " if error else "warning: Frenet condition fails: "
    return head + vecs + " "
