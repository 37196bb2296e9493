"""Delay margin of one position edge under the linear law (5.12) through a delayed network.

The loop
--------
Two agents, the root ``R`` (the pacer of a leader tree) and the follower ``F``, share one
position edge ``eta_to = c eta_from`` (a linear constraint ``f(s) = c s``, e.g.
``L2/L1 s``); after transverse feedback linearization each tangential dynamics is a double
integrator ``eta'' = v``. Every message is ``tau`` seconds old when it is used; each agent
uses its own state undelayed. With ``e1 = eta_to - c eta_from`` the laws of
:func:`syncpath.sync.laws.node_input` are

* root: ``v_R = -g (eta_R' - pacer_speed) - k_c e1_R`` where ``e1_R`` is the edge error
  computed from the root's own state and its estimate of the follower;
* follower: the linear law (5.12) on ``e1_F``, ``e2_F`` computed from its own state and its
  estimate of the root, ``u_e = k_e1 e1_F + k_e2 e2_F``
  (as ``to``: ``v_F = u_e + c v_R``; as ``from``: ``v_F = (v_R - u_e) / c``).

With ``hold`` the follower's estimate of the root is the root's exact state ``tau`` ago, so
the follower's *perceived* error ``eps = eta_F - c eta_R(t - tau)`` (root ``from``; with the
root ``to``, ``eps = eta_R(t - tau) - c eta_F``) obeys the undelayed error law
``eps'' = k_e2 eps' + k_e1 eps`` whatever the delay. Substituting it into the root's law
closes a loop through the network with the round-trip delay ``2 tau``; in the Laplace
domain (the homogeneous part, the pacer speed is a constant input)

    ``q(s) = s^2 + g s + kappa (1 - exp(-2 s tau))``,

    ``kappa = k_c`` (root ``to``), ``kappa = -k_c c`` (root ``from``),

and the characteristic quasi-polynomial of the loop is ``p(s) q(s)`` with
``p(s) = s^2 - k_e2 s - k_e1`` (the follower's error poles). ``q`` has the root ``s = 0`` for
every ``tau``: the common translation of both agents along the constraint, which the errors
do not see. *Convergence* here means: every other root in the open left half plane, so that
the errors and the root's speed converge to their steady state (with ``hold`` a moving root is
seen ``tau`` late: ``e1`` converges to a constant offset, not to 0; the steady speed is
``g pacer_speed / (g + 2 kappa tau)``).

Margins
-------
* :func:`continuous_margin`: the smallest ``tau`` at which a root of ``q`` reaches the
  imaginary axis. For ``P(s) + Q(s) exp(-s h)`` (:func:`delay_crossings`) the crossings
  ``s = i w`` solve ``|P(i w)| = |Q(i w)|`` (a polynomial in ``w^2``) and then
  ``h = arg(-Q(i w) / P(i w)) / w`` (mod ``2 pi / w``); the structural root ``s = 0`` turns
  into a right-half-plane root where it becomes double, ``P'(0) + Q'(0) - h Q(0) = 0``.
  For ``q``: with ``kappa > g^2 / 2`` the crossing is at ``w = sqrt(2 kappa - g^2)``; with
  ``kappa < 0`` only the double zero root, at ``tau = g / (2 |kappa|)``, ``w = 0``; with
  ``0 <= kappa <= g^2 / 2`` the loop is stable for every delay.
* :func:`sampled_margin`: the simulator samples the laws at ``1/T`` with a zero-order hold,
  and a message sent at ``k T`` is used from the first sampling instant at least ``tau``
  later: ``d = ceil(tau / T)`` periods old. The exact sampled-data loop is a discrete-time
  linear system on the agents' states and the history of their messages (a shift register
  of ``d`` samples, and for ``extrapolate`` the base of the mean acceleration, up to
  ``2 m - 1`` samples further back). With ``hold`` it is time-invariant (spectral radius of
  one step); with ``extrapolate`` the base is renewed every ``m = ceil(W / T)`` samples,
  ``W = max(10 T, tau)`` (:func:`syncpath.sync.network.baseline`), so the loop is
  ``m``-periodic and its stability is that of the monodromy matrix (the product of the ``m``
  step matrices), spectral radius < 1. The translation mode is removed by the choice of
  coordinates (the edge error ``e1`` instead of the two positions).

Everything here is numpy/scipy: no compiled kernels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg, sparse

from ..errors import SpecError

__all__ = ["DelayMargin", "EdgeLoop", "continuous_margin", "delay_crossings", "delay_margin",
           "growth_rate", "loop_kappa", "quasi_polynomial", "sampled_margin",
           "sampled_profile", "sampled_steps", "spectral_radius"]


@dataclass(frozen=True)
class EdgeLoop:
    """One position edge with a pacing root, the linear law (5.12) at the follower.

    Parameters
    ----------
    error_gains : (float, float)
        ``(k_e1, k_e2)`` of (5.12), both negative (1/s^2, 1/s).
    pacer_gain : float
        ``g`` (1/s) of the root's speed regulation, > 0.
    pacer_coupling : float
        ``k_c`` (1/s^2) of the root's coupling to the edge error, >= 0.
    slope : float
        ``c = f'`` of the constraint ``f(s) = c s`` (e.g. ``L2 / L1``), > 0.
    root : {"from", "to"}
        The side of the edge the root is on.
    """

    error_gains: tuple[float, float] = (-1.0, -1.0)
    pacer_gain: float = 1.0
    pacer_coupling: float = 1.0
    slope: float = 1.0
    root: str = "to"

    def __post_init__(self) -> None:
        k1, k2 = self.error_gains
        if not (k1 < 0 and k2 < 0):
            raise SpecError(f"expected two negative numbers, got {self.error_gains!r}",
                            "error_gains")
        if not self.pacer_gain > 0:
            raise SpecError(f"expected a positive number (1/s), got {self.pacer_gain!r}",
                            "pacer_gain")
        if not self.pacer_coupling >= 0:
            raise SpecError(f"expected a number >= 0 (1/s^2), got {self.pacer_coupling!r}",
                            "pacer_coupling")
        if not self.slope > 0:
            raise SpecError(f"expected a positive number, got {self.slope!r}", "slope")
        if self.root not in ("from", "to"):
            raise SpecError(f'expected "from" or "to", got {self.root!r}', "root")


@dataclass(frozen=True)
class DelayMargin:
    """Delay margins of an :class:`EdgeLoop` (s, rad/s).

    Attributes
    ----------
    tau : float
        Continuous-time margin (s): the smallest delay at which a root of the quasi-polynomial
        ``q`` reaches the imaginary axis (``inf``: stable for every delay). ``nan`` for
        ``extrapolate``, whose loop has no time-invariant continuous model.
    omega : float
        Crossing frequency (rad/s) at ``tau`` (0: a real root through 0).
    tau_sampled : float
        Exact sampled-data margin (s): the loop at rate ``1/period`` converges for every
        constant delay ``<= tau_sampled`` and diverges just above it (``d_sampled + 1``
        periods). ``inf`` if stable up to ``max_delay``.
    d_sampled : int
        ``tau_sampled / period``: the largest stable message age in periods.
    rho_above : float
        Spectral radius of the step (``hold``) or monodromy (``extrapolate``) matrix at
        ``d_sampled + 1`` periods (> 1).
    estimator : str
    period : float
        The laws' period T (s).
    """

    tau: float
    omega: float
    tau_sampled: float
    d_sampled: int
    rho_above: float
    estimator: str
    period: float


def loop_kappa(loop: EdgeLoop) -> float:
    """``kappa`` of ``q(s) = s^2 + g s + kappa (1 - exp(-2 s tau))`` (1/s^2)."""
    if loop.root == "to":
        return float(loop.pacer_coupling)
    return -float(loop.pacer_coupling) * float(loop.slope)


def quasi_polynomial(loop: EdgeLoop, tau: float):
    """The loop's characteristic function ``s -> p(s) q(s)`` under ``hold`` at delay tau (s).

    Returns a function of complex ``s`` (1/s, scalar or array).
    """
    k1, k2 = loop.error_gains
    g = loop.pacer_gain
    kappa = loop_kappa(loop)

    def chi(s):
        s = np.asarray(s, dtype=complex)
        return (s * s - k2 * s - k1) * (s * s + g * s + kappa * (1.0 - np.exp(-2.0 * s * tau)))

    return chi


def delay_crossings(P, Q, structural_zero: bool = False) -> list[tuple[float, float]]:
    """Imaginary-axis crossings of ``P(s) + Q(s) exp(-s h) = 0`` over ``h > 0``.

    Parameters
    ----------
    P, Q : array_like
        Polynomial coefficients, highest power first (``numpy.polyval`` order), real, with
        ``deg Q < deg P`` (a retarded system).
    structural_zero : bool
        Whether ``P(0) + Q(0) = 0``: ``s = 0`` is a root for every ``h``; its crossing into
        the right half plane is where it is double.

    Returns
    -------
    list of (omega, h)
        Crossing frequencies (rad/s, >= 0) and the smallest delay (s) of each; a crossing at
        ``omega > 0`` recurs at ``h + 2 pi n / omega``. Sorted by ``h``.
    """
    P = np.atleast_1d(np.asarray(P, dtype=float))
    Q = np.atleast_1d(np.asarray(Q, dtype=float))
    # |P(i w)|^2 - |Q(i w)|^2 as a polynomial in w: P(i w) P(-i w) has real coefficients
    def mod2(c):
        pc = np.poly1d(c)
        n = len(c) - 1
        neg = np.poly1d(c * (-1.0) ** np.arange(n, -1, -1))  # P(-s)
        return pc * neg  # in s; at s = i w it is |P(i w)|^2

    diff = mod2(P) - mod2(Q)
    out: list[tuple[float, float]] = []
    # as a polynomial in s it is even; substitute s = i w: the coefficient of s^(2j) gets (-1)^j
    c = diff.coeffs[::-1]  # lowest power first
    wpoly = np.array([c[k] * (1j) ** k for k in range(len(c))]).real[::-1]
    for r in np.roots(np.trim_zeros(wpoly, "f")) if np.any(wpoly) else []:
        if abs(r.imag) > 1e-9 * max(1.0, abs(r)) or r.real <= 1e-12:
            continue
        w = float(r.real)
        ratio = -np.polyval(Q, 1j * w) / np.polyval(P, 1j * w)  # = exp(i w h)
        phase = math.atan2(ratio.imag, ratio.real) % (2.0 * math.pi)
        if phase == 0.0:
            phase = 2.0 * math.pi
        out.append((w, phase / w))
    if structural_zero:
        dP = np.polyval(np.polyder(P), 0.0) if len(P) > 1 else 0.0
        dQ = np.polyval(np.polyder(Q), 0.0) if len(Q) > 1 else 0.0
        q0 = np.polyval(Q, 0.0)
        if q0 != 0.0:
            h = (dP + dQ) / q0
            if h > 0:
                out.append((0.0, float(h)))
    # one entry per frequency (a double root of the polynomial in w appears twice)
    uniq: dict[float, float] = {}
    for w, h in out:
        key = round(w, 12)
        uniq[key] = min(h, uniq.get(key, math.inf))
    return sorted(((w, h) for w, h in uniq.items()), key=lambda x: x[1])


def continuous_margin(loop: EdgeLoop) -> tuple[float, float]:
    """Continuous-time delay margin of the ``hold`` loop: ``(tau, omega)`` (s, rad/s).

    The smallest one-way delay ``tau`` at which a root of
    ``q(s) = s^2 + g s + kappa (1 - exp(-2 s tau))`` other than the structural ``s = 0``
    reaches the imaginary axis, at ``s = i omega`` (``omega = 0``: the zero root becomes
    double and a real root enters the right half plane). ``(inf, nan)`` if none does. The
    follower's factor ``p(s)`` does not depend on the delay. At ``tau = 0`` the roots are
    ``0``, ``-g`` and those of ``p``: the loop starts stable, so the first crossing is
    destabilizing.
    """
    g = loop.pacer_gain
    kappa = loop_kappa(loop)
    if kappa == 0.0:
        return math.inf, math.nan
    found = delay_crossings([1.0, g, kappa], [-kappa], structural_zero=True)
    if not found:
        return math.inf, math.nan
    w, h = found[0]
    return h / 2.0, w


# --------------------------------------------------------------------------- sampled data


class _Layout:
    """Indices of the sampled loop's state.

    ``[e1, V_X[0..H], U_X[1..H], V_Y[0..H], U_Y[1..H]]``: the true edge error
    ``e1 = eta_Y - c eta_X`` at the sampling instant, each agent's speeds ``V[l]`` and held
    inputs ``U[l]`` of ``l`` samples ago (X: from, Y: to).
    """

    def __init__(self, H: int) -> None:
        self.H = H
        self.n = 1 + 2 * (2 * H + 1)

    def V(self, agent: int, lag: int) -> int:
        return 1 + agent * (2 * self.H + 1) + lag

    def U(self, agent: int, lag: int) -> int:
        return 1 + agent * (2 * self.H + 1) + self.H + lag  # lag >= 1


def _estimate(lay: _Layout, agent: int, d: int, base: int, estimator: str, T: float, v_now):
    """Linear functionals (rows over the state) of a receiver's estimate of ``agent`` from
    its message ``d`` samples old: (eta_hat - eta_agent[k], eta_hat', v_hat). ``v_now`` is
    the functional of the agent's input of this instant (used when d = 0); ``base`` the lag
    in samples from the message to the base of the mean acceleration."""
    n = lay.n
    dpos = np.zeros(n)
    for lag in range(1, d + 1):  # eta[k - d] - eta[k] = -sum (T V + T^2/2 U) over the gap
        dpos[lay.V(agent, lag)] -= T
        dpos[lay.U(agent, lag)] -= 0.5 * T * T
    speed = np.zeros(n)
    speed[lay.V(agent, d)] = 1.0
    if d == 0:
        return dpos, speed, v_now
    vin = np.zeros(n)
    vin[lay.U(agent, d)] = 1.0
    if estimator == "hold":
        return dpos, speed, vin
    # extrapolate: the exact first period ...
    pos1 = dpos.copy()
    pos1[lay.V(agent, d)] += T
    pos1[lay.U(agent, d)] += 0.5 * T * T
    spd1 = speed.copy()
    spd1[lay.U(agent, d)] += T
    if d == 1:
        return pos1, spd1, vin
    # ... then the mean acceleration since the base, over the remaining (d - 1) T
    vbar = np.zeros(n)
    vbar[lay.V(agent, d)] += 1.0 / (base * T)
    vbar[lay.V(agent, d + base)] -= 1.0 / (base * T)
    r = (d - 1) * T
    return pos1 + r * spd1 + 0.5 * r * r * vbar, spd1 + r * vbar, vbar


#: :data:`syncpath.sync.network.BASELINE_PERIODS`, repeated so that this module does not
#: load the compiled network (a test checks that the two agree).
BASELINE_PERIODS = 10


def _rebase_period(tau: float, T: float) -> int:
    """Samples m between two renewals of the extrapolation base (exact arithmetic)."""
    w = max(BASELINE_PERIODS * T, tau)
    return max(1, math.ceil(w / T - 1e-9))


def sampled_steps(loop: EdgeLoop, estimator: str, period: float, d: int,
                  tau: float | None = None) -> list[sparse.csr_matrix]:
    """Step matrices of the exact sampled-data loop (ZOH, laws at rate 1/period).

    Parameters
    ----------
    loop : EdgeLoop
    estimator : {"hold", "extrapolate"}
    period : float
        T (s).
    d : int
        Age of the messages in periods (``ceil(tau / T)`` for a constant delay tau).
    tau : float, optional
        The delay (s), for the baseline of ``extrapolate`` (default ``d T``).

    Returns
    -------
    list of scipy.sparse.csr_matrix (n, n)
        One matrix (``hold``) or the ``m`` matrices of one rebase period (``extrapolate``),
        in order: ``z[k + 1] = A_k z[k]``. Their product is the monodromy matrix.
    """
    if estimator not in ("hold", "extrapolate"):
        raise SpecError(f'expected "hold" or "extrapolate", got {estimator!r}', "estimator")
    if d < 0:
        raise SpecError(f"expected a whole number >= 0, got {d!r}", "d")
    T = float(period)
    if estimator == "hold":
        phases = [0]
        m = 1
    else:
        m = _rebase_period(d * T if tau is None else tau, T)
        phases = list(range(m))
    H = max(d + (2 * m if estimator == "extrapolate" else 0), 1)
    lay = _Layout(H)
    k1, k2 = loop.error_gains
    g, kc, c = loop.pacer_gain, loop.pacer_coupling, loop.slope
    X, Y = 0, 1
    R, F = (X, Y) if loop.root == "from" else (Y, X)
    e1 = np.zeros(lay.n)
    e1[0] = 1.0
    out = []
    for ph in phases:
        base = m + ph  # samples from the newest message back to its base
        # the root's law, on its own state and its estimate of the follower
        dF, _, _ = _estimate(lay, F, d, base, estimator, T, None)
        vR = np.zeros(lay.n)
        vR[lay.V(R, 0)] = -g
        e1R = e1 + dF if R == X else e1 - c * dF
        vR -= kc * e1R
        # the follower's law, on its own state and its estimate of the root
        dR, sR, uR = _estimate(lay, R, d, base, estimator, T, vR)
        own = np.zeros(lay.n)
        own[lay.V(F, 0)] = 1.0
        if F == Y:
            e1F = e1 - c * dR
            e2F = own - c * sR
            vF = k1 * e1F + k2 * e2F + c * uR
        else:
            e1F = e1 + dR
            e2F = sR - c * own
            vF = (uR - k1 * e1F - k2 * e2F) / c
        v = {R: vR, F: vF}
        # dense rows: e1 and each agent's newest speed and input; the rest shifts
        rows = [e1 + T * (np.eye(1, lay.n, lay.V(Y, 0))[0] - c * np.eye(1, lay.n, lay.V(X, 0))[0])
                + 0.5 * T * T * (v[Y] - c * v[X])]
        idx = [0]
        si, sj = [], []
        for a in (X, Y):
            rows.append(np.eye(1, lay.n, lay.V(a, 0))[0] + T * v[a])
            idx.append(lay.V(a, 0))
            rows.append(v[a])
            idx.append(lay.U(a, 1))
            si += [lay.V(a, lag) for lag in range(1, H + 1)]
            sj += [lay.V(a, lag - 1) for lag in range(1, H + 1)]
            si += [lay.U(a, lag) for lag in range(2, H + 1)]
            sj += [lay.U(a, lag - 1) for lag in range(2, H + 1)]
        dense = np.array(rows)
        nz = np.nonzero(dense)
        ii = np.concatenate([np.array(idx)[nz[0]], si]).astype(np.int64)
        jj = np.concatenate([nz[1], sj]).astype(np.int64)
        vals = np.concatenate([dense[nz], np.ones(len(si))])
        out.append(sparse.csr_matrix((vals, (ii, jj)), shape=(lay.n, lay.n)))
    return out


def spectral_radius(steps: list[sparse.csr_matrix]) -> float:
    """Spectral radius of the product ``A_{m-1} ... A_1 A_0`` of the step matrices."""
    M = steps[0].toarray()
    for A in steps[1:]:
        M = A @ M
    return float(np.max(np.abs(linalg.eigvals(M, overwrite_a=True, check_finite=False))))


#: A loop converges when its spectral radius is below ``1 - RHO_TOL``: a double eigenvalue at
#: 1 (the margin of a real crossing) is computed only to about ``sqrt(eps)``, ~1e-8.
RHO_TOL = 1e-6


def _rho(loop, estimator, period, d):
    return spectral_radius(sampled_steps(loop, estimator, period, d))


def sampled_margin(loop: EdgeLoop, estimator: str, period: float, max_delay: float = 5.0,
                   guess: int | None = None) -> tuple[int, float]:
    """Largest stable message age of the exact sampled-data loop.

    Walks from ``guess`` (default: 1), doubling its steps, until the ages ``lo`` (stable:
    spectral radius ``< 1 - RHO_TOL``) and ``hi`` (not) bracket the margin, then bisects.
    This assumes the stable ages form an interval ``[0, d*]``. It is true of the loops
    studied here (``tests/test_delay_margin.py`` evaluates :func:`sampled_profile` at every
    age up to ``d* + 5``), not of every delay system: a loop can regain stability at larger
    delays; :func:`sampled_profile` shows the whole picture.

    Parameters
    ----------
    loop : EdgeLoop
    estimator : {"hold", "extrapolate"}
    period : float
        T (s).
    max_delay : float
        The search stops at ``max_delay / period`` periods (s).
    guess : int, optional
        A first age to try (e.g. the continuous margin in periods).

    Returns
    -------
    (int, float)
        ``d*`` (``-1`` if unstable without delay; ``2**62`` if stable up to ``max_delay``)
        and the spectral radius at ``d* + 1``.
    """
    limit = max(1, math.ceil(max_delay / period))

    def stable(d):
        rho = _rho(loop, estimator, period, d)
        return rho < 1.0 - RHO_TOL, rho

    ok0, rho0 = stable(0)
    if not ok0:
        return -1, rho0
    d = min(max(1, guess or 1), limit)
    ok, rho = stable(d)
    step = 1
    if ok:
        lo = d
        while True:
            if lo >= limit:
                return 2**62, math.nan
            hi = min(lo + step, limit)
            ok, rho_hi = stable(hi)
            if not ok:
                break
            lo, step = hi, 2 * step
    else:
        hi, rho_hi = d, rho
        while True:
            lo = max(hi - step, 0)
            ok, _ = stable(lo)
            if ok:
                break
            hi, rho_hi, step = lo, _, 2 * step
    while hi - lo > 1:
        mid = (lo + hi) // 2
        ok, rho = stable(mid)
        if ok:
            lo = mid
        else:
            hi, rho_hi = mid, rho
    return lo, rho_hi


def sampled_profile(loop: EdgeLoop, estimator: str, period: float, ages) -> np.ndarray:
    """Spectral radius of the sampled loop (per step for ``hold``, of the monodromy matrix
    for ``extrapolate``) at each message age in ``ages`` (periods)."""
    return np.array([_rho(loop, estimator, period, int(d)) for d in ages])


def growth_rate(loop: EdgeLoop, estimator: str, period: float, d: int) -> float:
    """Exponential rate (1/s) of the slowest mode of the sampled loop at message age d:
    ``ln(rho) / (m T)`` (negative: converging), ``m`` = 1 (hold) or the rebase period."""
    steps = sampled_steps(loop, estimator, period, d)
    return math.log(spectral_radius(steps)) / (len(steps) * period)


def delay_margin(loop: EdgeLoop, estimator: str = "hold", period: float = 0.01,
                 max_delay: float = 5.0) -> DelayMargin:
    """Delay margins of one edge: continuous-time (``hold``) and exact sampled-data.

    Parameters
    ----------
    loop : EdgeLoop
        Gains, constraint slope and the root's side.
    estimator : {"hold", "extrapolate"}
        What the receivers make of a message (:mod:`.estimate`).
    period : float
        The laws' period T (s) = 1 / ``[sync] rate``.
    max_delay : float
        Largest delay (s) searched for the sampled margin.

    Returns
    -------
    DelayMargin
    """
    if not period > 0:
        raise SpecError(f"expected a positive number (s), got {period!r}", "period")
    if estimator == "hold":
        tau, omega = continuous_margin(loop)
    elif estimator == "extrapolate":
        tau, omega = math.nan, math.nan
    else:
        raise SpecError(f'expected "hold" or "extrapolate", got {estimator!r}', "estimator")
    guess = None
    if estimator == "hold" and math.isfinite(tau):
        guess = max(1, math.floor(tau / period))
    d, rho = sampled_margin(loop, estimator, period, max_delay, guess)
    tau_s = math.inf if d >= 2**62 else d * period
    return DelayMargin(tau=tau, omega=omega, tau_sampled=tau_s, d_sampled=d, rho_above=rho,
                       estimator=estimator, period=float(period))
