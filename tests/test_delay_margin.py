"""Delay margin of one edge under the linear law (5.12): analysis against the simulator.

The configuration (also the bundled scenario ``delay-margin``): two thesis arms, the pacer
on the ``to`` side of ``eta_pacer = (L2 / L1) eta_arm`` (the one-edge form's default),
error gains (-1, -1), pacer_gain 1, pacer_coupling 4, pacer_speed 0.1 m/s, laws at 50 Hz,
a constant one-way delay (no jitter, no loss) with a timeout above it.

Criterion of convergence: the speed error ``e2 = eta_pacer' - c eta_arm'`` (0 in the steady
state of both estimators; ``e1`` keeps an offset under ``hold``). Its envelope over the last
10 s of 50 s against the envelope over [5, 15) s. The analysis predicts a slowest mode
``exp(sigma t)``; at 0.9x the margin sigma = -0.096/s (hold), -0.19/s (extrapolate), so the
envelope shrinks by exp(35 sigma) ~ 0.03, 0.001 over the 35 s between the windows'
centres; at 1.1x sigma = +0.061/s, +0.25/s: it grows (until e1 wraps on the cylinder). We
assert ratio < 0.2 (converges) and > 3 (diverges), and that a converging ratio is within a
factor 3 of exp(35 sigma) (the windows' maxima are not exactly 35 s apart and the other
modes are not gone at 5 s: a factor 3 is e^{+-1.1}, a third of the predicted decay).
extrapolate's 0.9x and 1.1x delays, 0.36 s and 0.44 s, are whole numbers of periods (ages
18 and 22; the network counts a message due within 1e-9 T of an instant as due at it, so
every message has that age).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import syncpath
from syncpath.errors import SpecError
from syncpath.sync import delay_margin as dm

RATE = 50.0
T = 1.0 / RATE
LOOP = dm.EdgeLoop(error_gains=(-1.0, -1.0), pacer_gain=1.0, pacer_coupling=4.0,
                   slope=1.689115 / 2.663667, root="to")
ARM = {"model": "arm4", "initial_position": [0.4, 0.0, 0.27],
       "curve": {"type": "expression",
                 "components": ["0.4*cos(t)", "0.4*sin(t)", "0.2*cos(t)+0.07"]}}
PACER = {"model": "arm4", "initial_position": [0.25, 0.6, 0.35],
         "curve": {"type": "expression",
                   "components": ["(0.2 + 0.05*cos(t))*cos(t)",
                                  "(0.2 + 0.05*cos(t))*sin(t) + 0.6",
                                  "(0.25 + 0.1*cos(t))*cos(t)"]}}


def _scenario(delay, estimator, t_final=50.0):
    return {"name": "delay", "simulation": {"t_final": t_final, "output_dt": 0.1},
            "agents": {"arm": ARM, "pacer": PACER},
            "sync": {"type": "position", "agents": ["arm", "pacer"], "constraint": "L2/L1*s",
                     "controller": "linear", "error_gains": list(LOOP.error_gains),
                     "pacer": "pacer", "pacer_speed": 0.1, "pacer_gain": LOOP.pacer_gain,
                     "pacer_coupling": LOOP.pacer_coupling, "rate": RATE},
            "network": {"delay": delay, "estimator": estimator, "timeout": 5.0}}


@pytest.fixture(scope="module")
def margins():
    return {est: dm.delay_margin(LOOP, est, T) for est in ("hold", "extrapolate")}


# --------------------------------------------------------------------------- the analysis


def test_known_delay_system_has_its_closed_form_margin():
    # x' = -a x(t - h): s + a exp(-s h) = 0 crosses at w = a, h = pi / (2 a)
    for a in (0.5, 2.0):
        (w, h), = dm.delay_crossings([1.0, 0.0], [a])
        assert w == pytest.approx(a, rel=1e-12) and h == pytest.approx(math.pi / (2 * a),
                                                                       rel=1e-12)
    # x'' + x = -b x(t - h) with b < 1: |1 - w^2| = b, two frequencies
    found = dm.delay_crossings([1.0, 0.0, 1.0], [0.5])
    assert sorted(w for w, _ in found) == pytest.approx([math.sqrt(0.5), math.sqrt(1.5)])


def test_continuous_margin_is_a_root_on_the_imaginary_axis():
    tau, w = dm.continuous_margin(LOOP)
    kappa, g = LOOP.pacer_coupling, LOOP.pacer_gain
    assert w == pytest.approx(math.sqrt(2 * kappa - g * g), rel=1e-12)
    chi = dm.quasi_polynomial(LOOP, tau)
    assert abs(chi(1j * w)) < 1e-9
    # 3 pi / 4 at kappa = g = 1 (omega = 1, 2 omega tau = 3 pi / 2)
    assert dm.continuous_margin(dm.EdgeLoop(pacer_coupling=1.0))[0] == pytest.approx(
        3 * math.pi / 4, rel=1e-12)
    # 0 <= kappa <= g^2 / 2: stable for every delay
    assert dm.continuous_margin(dm.EdgeLoop(pacer_coupling=0.5))[0] == math.inf
    assert dm.continuous_margin(dm.EdgeLoop(pacer_coupling=0.0))[0] == math.inf
    # the root on the from side: the zero root doubles at tau = g / (2 k_c c)
    tau_f, w_f = dm.continuous_margin(dm.EdgeLoop(pacer_coupling=2.0, slope=0.5, root="from"))
    assert (tau_f, w_f) == (pytest.approx(0.5, rel=1e-12), 0.0)


def test_without_delay_the_sampled_loop_has_the_undelayed_poles():
    # d = 0 at T = 1 ms: the non-zero eigenvalues z of the step are exp(s T) + O(T^2) of the
    # undelayed poles -g and the roots of s^2 - k_e2 s - k_e1 (the translation mode is not
    # in the state); log(z) / T within 5e-3 (1/s) of them
    t = 1e-3
    (A,) = dm.sampled_steps(LOOP, "hold", t, 0)
    z = np.linalg.eigvals(A.toarray())
    s = np.sort_complex(np.log(z[np.abs(z) > 1e-6]) / t)
    k1, k2 = LOOP.error_gains
    want = np.sort_complex(np.concatenate([[-LOOP.pacer_gain], np.roots([1.0, -k2, -k1])]))
    assert s.shape == want.shape
    assert np.max(np.abs(s - want)) < 5e-3
    for est in ("hold", "extrapolate"):
        assert dm.spectral_radius(dm.sampled_steps(LOOP, est, T, 0)) < 1.0


def test_sampled_margin_brackets_and_approaches_the_continuous_one(margins):
    h = margins["hold"]
    tau_c = dm.continuous_margin(LOOP)[0]
    assert h.tau == tau_c
    # the neighbours of the margin: stable at d*, not at d* + 1
    assert dm.growth_rate(LOOP, "hold", T, h.d_sampled) < 0 < dm.growth_rate(
        LOOP, "hold", T, h.d_sampled + 1)
    assert h.rho_above > 1.0
    # the sample-and-hold costs about one period of the round trip (ZOH: T/2 each way)
    assert tau_c - 3 * T <= h.tau_sampled <= tau_c
    # the real crossing of the root on the from side is exact in sampled data: the steady
    # motion's gain g / (g - 2 k_c c d T) does not depend on T; marginal at d = 25
    d, _ = dm.sampled_margin(dm.EdgeLoop(root="from"), "hold", T, guess=20)
    assert d == 24
    e = margins["extrapolate"]
    assert math.isnan(e.tau)
    assert dm.growth_rate(LOOP, "extrapolate", T, e.d_sampled) < 0 < dm.growth_rate(
        LOOP, "extrapolate", T, e.d_sampled + 1)


@pytest.mark.parametrize("estimator", ["hold", "extrapolate"])
def test_stable_ages_form_an_interval(margins, estimator):
    # the search assumes it: every age up to d* converges, the five above it do not. hold's
    # spectral radius is that of the follower's error poles (exp(-0.5 T)) until the root's
    # loop takes over; extrapolate's is not monotone (its base period m = max(10, d) changes
    # with the age) but stays below 1 up to d*.
    d = margins[estimator].d_sampled
    rho = dm.sampled_profile(LOOP, estimator, T, range(d + 6))
    assert np.all(rho[: d + 1] < 1.0 - dm.RHO_TOL) and np.all(rho[d + 1 :] > 1.0)
    if estimator == "hold":
        # |exp(s T)| of the poles -0.5 +- 0.87i, to the O(T^3) = 1e-6 of the sampled law
        assert rho[0] == pytest.approx(math.exp(-0.5 * T), rel=1e-5)
        assert np.all(np.diff(rho) > -1e-9)


def test_baseline_periods_agree_with_the_network():
    from syncpath.sync.network import BASELINE_PERIODS

    assert dm.BASELINE_PERIODS == BASELINE_PERIODS


@pytest.mark.parametrize(("kw", "key"), [
    ({"error_gains": (1.0, -1.0)}, "error_gains"), ({"pacer_gain": 0.0}, "pacer_gain"),
    ({"pacer_coupling": -1.0}, "pacer_coupling"), ({"slope": 0.0}, "slope"),
    ({"root": "middle"}, "root")])
def test_invalid_loop_names_the_key(kw, key):
    with pytest.raises(SpecError, match=key):
        dm.EdgeLoop(**kw)
    with pytest.raises(SpecError, match="estimator"):
        dm.delay_margin(LOOP, "kalman", T)


# --------------------------------------------------------------------------- the simulator


def _envelopes(res):
    t = res.t
    e2 = res.signals["sync.arm-pacer.e2"]
    early = np.max(np.abs(e2[(t >= 5.0) & (t < 15.0)]))
    late = np.max(np.abs(e2[t >= 40.0]))
    return early, late


@pytest.mark.parametrize("estimator", ["hold", "extrapolate"])
def test_simulation_converges_at_0_9_and_diverges_at_1_1_times_the_margin(margins, estimator):
    tau = margins[estimator].tau_sampled
    for factor, converges in ((0.9, True), (1.1, False)):
        delay = factor * tau
        res = syncpath.simulate(_scenario(delay, estimator))
        early, late = _envelopes(res)
        ratio = late / early
        if converges:
            assert ratio < 0.2, (estimator, factor, ratio)
            sigma = dm.growth_rate(LOOP, estimator, T, math.ceil(delay / T - 1e-9))
            assert sigma < 0
            assert 1 / 3 < ratio / math.exp(35.0 * sigma) < 3, (estimator, ratio, sigma)
        else:
            assert ratio > 3.0, (estimator, factor, ratio)
        # the paths are not disturbed by what the messages do
        for name, a in res.summary["agents"].items():
            assert a["dist_final"] < 1e-8, name
            assert a["fallback_time"] <= delay + T + 1e-9, name


@pytest.mark.parametrize("estimator", ["hold", "extrapolate"])
def test_the_margin_is_sharp_to_one_period(margins, estimator):
    # half a period inside and outside the sampled margin (ages d* and d* + 1): the growth
    # rate of |e2|'s envelope, ln(max over [70, 80] / max over [10, 20)) / 60 s, against the
    # slowest mode of the analysis. Tolerance 3e-3/s: a factor e^0.18 in the envelopes over
    # the 60 s, what the maxima of an oscillation at ~2.6 rad/s with the faster modes nearly
    # gone leave (measured: 2e-4/s for hold, 1e-3/s for extrapolate). Outside, extrapolate's
    # oscillation reaches the cylinder's wrap within the horizon and stops growing
    # exponentially: only its sign is asserted there.
    d = margins[estimator].d_sampled
    for age, inside in ((d, True), (d + 1, False)):
        delay = (age - 0.5) * T
        res = syncpath.simulate(_scenario(delay, estimator, t_final=80.0))
        t = res.t
        e2 = np.abs(res.signals["sync.arm-pacer.e2"])
        measured = math.log(e2[t >= 70.0].max() / e2[(t >= 10.0) & (t < 20.0)].max()) / 60.0
        sigma = dm.growth_rate(LOOP, estimator, T, age)
        assert (sigma < 0) == inside and (measured < 0) == inside, (estimator, age, measured)
        if inside or estimator == "hold":
            assert abs(measured - sigma) < 3e-3, (estimator, age, measured, sigma)
