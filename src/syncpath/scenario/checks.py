"""Checks shared by the agent builders: keyed errors, curves, the tube around a curve.

Errors raised by the layers below (geometry, plants, control) become
:class:`~syncpath.scenario.schema.ScenarioError` naming the scenario key they concern
(:func:`keyed`). :func:`agent_curve` builds and checks an agent's curve, and
:func:`check_start` requires the start to lie in the tubular neighbourhood where the normal
form exists; :func:`predicted_exit` tells whether the normal form's own transversal
dynamics carry the start out of that tube before the horizon.
"""

import math
import warnings as _warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from ..errors import SpecError
from .schema import (
    ScenarioError,
    curve_dict,
)

__all__ = ["AgentInfo", "agent_curve", "catch_warnings", "check_start", "fmt_point", "grid_runs",
           "keyed", "predicted_exit", "tube", "warn_if_leaving_tube"]


T = TypeVar("T")


@dataclass
class AgentInfo:
    """What the checks found about one agent.

    Attributes
    ----------
    name, model : str
    curve_length : float
        L (m).
    tube_radius : float
        Radius of the tube the start must lie in (m): the reach, or 1 / max curvature for
        a self-intersecting curve.
    tube_reason : str
        Where the radius comes from.
    start_distance : float
        Distance of the initial output to the curve (m).
    start_output : ndarray
        The initial output (m).
    self_intersecting : bool
    singular_start : bool
        A unicycle started in the singular chart (|x4| <= singular_band).
    """

    name: str
    model: str
    curve_length: float
    tube_radius: float
    tube_reason: str
    start_distance: float
    start_output: np.ndarray
    self_intersecting: bool = False
    singular_start: bool = False



def _body(exc: SpecError) -> str:
    msg = str(exc)
    if exc.key and msg.startswith(f"{exc.key}: "):
        return msg[len(exc.key) + 2:]
    return msg


@contextmanager
def keyed(key: str, *, rekey: bool = False) -> Iterator[None]:
    """Turn errors from the layers below into ScenarioErrors naming ``key``.

    SpecErrors that already name a key below ``key`` are kept, unless ``rekey``: the
    geometry's curve cache may hand back a curve built for another key, whose checks then
    name that key.
    """
    from ..plants.arm4_actuator import ActuatorMapError
    from ..plants.arm4_reach import ReachabilityError

    try:
        yield
    except ScenarioError:
        raise
    except SpecError as exc:
        if not rekey and exc.key and exc.key.startswith(key):
            raise ScenarioError(_shorten(_body(exc)), exc.key) from None
        raise ScenarioError(_shorten(_body(exc)), key) from None
    except (ReachabilityError, ActuatorMapError) as exc:
        raise ScenarioError(str(exc), key) from None
    except ArithmeticError as exc:  # compiled user expressions: division by zero, overflow
        raise ScenarioError(f"cannot be evaluated: {type(exc).__name__}: {exc} (division by "
                            "zero, or log of 0?)", key) from None


def _shorten(text: str, keep: int = 2) -> str:
    """Keep the first ``keep`` of many repeated check failures ("...; Frenet ...; ...")."""
    sep = "; Frenet condition fails: "
    parts = text.split(sep)
    if len(parts) <= keep:
        return text
    return sep.join(parts[:keep]) + f"; and at {len(parts) - keep} more points"


def fmt_point(y: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.4g}" for v in np.asarray(y, dtype=float)) + ")"


def grid_runs(values: np.ndarray, step: float) -> list[tuple[float, float]]:
    """Maximal runs of consecutive grid values (spacing ``step``)."""
    out: list[tuple[float, float]] = []
    for v in np.sort(values):
        if out and v - out[-1][1] <= 1.5 * step:
            out[-1] = (out[-1][0], float(v))
        else:
            out.append((float(v), float(v)))
    return out


def agent_curve(name: str, spec: Any, dim: int, model: str,
                warns: list[str]) -> tuple[Any, Any]:
    """Build and check an agent's curve; returns (curve, report).

    Inside :func:`~syncpath.scenario.reuse.reuse` the curve of an earlier build with the
    same specification is reused (a sweep's runs share it).
    """
    from .reuse import memoized

    return memoized(("curve", name, spec.curve.model_dump_json(), dim, model),
                    lambda w: _agent_curve(name, spec, dim, model, w), warns)


def _agent_curve(name: str, spec: Any, dim: int, model: str,
                 warns: list[str]) -> tuple[Any, Any]:
    from ..geometry import curve as make_curve

    key = f"agents.{name}.curve"
    with keyed(key):
        c = make_curve(curve_dict(spec.curve), where=key)
    if c.p != dim:
        what = "planar curves (2 components)" if dim == 2 else "curves in R^3 (3 components)"
        article = "an" if model.startswith(("arm", "a")) else "a"  # a unicycle, a urdf, an arm4
        raise ScenarioError(f"{article} {model} agent follows "
                            f"{what}, got a curve in R^{c.p}", key)
    with keyed(key, rekey=True):
        lam = np.linspace(0.0, c.period, 1024, endpoint=False)
        D = c.derivatives(lam, 2)
        bad = ~np.all(np.isfinite(D), axis=(0, 2))
        if bad.any():
            raise ScenarioError(f"the curve or its first two derivatives are not finite at t = "
                                f"{lam[bad][0]:.6g} (division by zero, log or sqrt of a "
                                "negative number?)", key)
        report = c.check(allow_self_intersection=True, require_frenet=dim >= 3)
    for msg in report.messages:
        if msg.startswith("warning: "):
            text = msg[len("warning: "):]
            if text.startswith("self-intersecting"):
                text += ("; accepted because the projection is tracked (it follows the branch "
                         "the agent is on), but the start must lie within 1/max curvature of "
                         "the curve and the agent must not start near the crossing")
            warns.append(f"{key}: {text}")
    return c, report


def tube(c: Any, report: Any) -> tuple[float, str]:
    if report.simple:
        return float(report.reach), f"the reach of the curve ({report.reach_reason})"
    k = float(report.max_curvature)
    return (1.0 / k if k > 0 else math.inf), (
        "1/max curvature (the curve crosses itself, so its reach is 0)")


#: A start where the closest-point map is this ill-conditioned (``m / |sigma'|^2``, 1 on
#: the curve, 0 at a centre of curvature) gets a warning.
NEAR_SINGULAR = 0.05


def check_start(name: str, key: str, c: Any, report: Any, y0: np.ndarray,
                what: str, warns: list[str] | None = None) -> tuple[float, float, str]:
    """The start's distance to the curve, which must be below the tube's radius.

    A start near a centre of curvature of its closest point is accepted with a warning in
    ``warns``: there ``m = |sigma'|^2 - <sigma'', y - sigma>``, the derivative of the
    closest-point map's equation, tends to 0, and the normal form's inputs grow as
    ``1 / m``; below :data:`NEAR_SINGULAR` of ``|sigma'|^2`` a run may fail at once.
    """
    radius, reason = tube(c, report)
    y0 = np.asarray(y0, dtype=float)
    with keyed(key):
        lam, dist = c.closest_parameter(y0)
    dist = float(dist)
    if not dist < radius:
        raise ScenarioError(
            f"{what} {fmt_point(y0)} is {dist:.4g} m from the curve, outside its tubular "
            f"neighbourhood of radius {radius:.4g} m ({reason}); start closer than "
            f"{radius:.4g} m to the curve", key)
    if warns is not None:
        D = c.derivatives(float(lam), 2)[:, 0]
        speed2 = float(D[1] @ D[1])
        q = (speed2 - float(D[2] @ (y0 - D[0]))) / speed2
        if q < NEAR_SINGULAR:
            warns.append(f"{key}: {what} {fmt_point(y0)} lies near a centre of curvature of "
                         f"its closest point (1 - kappa d = {q:.3g}): the normal form's inputs "
                         f"grow as 1/{q:.3g} there; start closer to the curve if the run "
                         "fails at once")
    return dist, radius, reason



#: Samples of the predicted transversal motion per slowest time constant, and at least
#: this many per period of the fastest oscillation (a peak between samples moves the
#: sampled exit by well under a sample; it is then located by bisection).
_EXIT_SAMPLES_PER_TAU = 200
#: The prediction looks no further than this many slowest time constants (the distance has
#: then decayed by e^-40 from its transient) nor past the horizon.
_EXIT_HORIZON_TAU = 40.0
#: At most this many samples: with poles decades apart over a long horizon the window is
#: cut short instead of sampled too coarsely to see the fast oscillation.
_EXIT_MAX_SAMPLES = 200_000


def predicted_exit(agent: Any, radius: float, t_final: float) -> tuple[float, float] | None:
    """When the normal form's transversal dynamics take the agent out of its tube.

    In the tube, every transversal coordinate of the closed loop follows the linear
    normal form ``xi_k'' = K2_k xi_k' + K1_k xi_k`` exactly (thesis 5.1; the correctness
    tests check it to integration accuracy), and the distance to the curve is
    ``|xi|`` (the ``xi_k`` are the offsets along the normal frame). So from the start's
    ``(xi, xi')`` the distance is known in closed form until it first reaches the tube's
    radius, where a run stops.

    Parameters
    ----------
    agent : Agent
        A built agent (its start ``x0``, curve and transversal gains).
    radius : float
        The tube's radius (m).
    t_final : float
        The run's horizon (s).

    Returns
    -------
    (float, float) or None
        The first time (s) at which ``|xi(t)| = radius``, and ``|xi|`` at the start (m);
        None when the distance stays below the radius up to ``t_final`` (or, with poles
        decades apart, within the window of 200,000 samples at 200 per fastest time
        constant that is examined), or when the
        prediction does not apply: a curve with a user implicit function (``xi_1`` is then
        that function, not a distance) or a unicycle that starts in its singular chart.
    """
    from ..control.transversal import linear_response

    if agent.curve.spec.get("implicit") is not None:
        return None
    if agent.has_chart and agent._start_chart(agent.x0) != 0:
        return None
    co = agent.coordinates(agent.x0, agent.initial_par(agent.x0))
    gains = agent.transversal.gains
    xi0 = [co[f"xi{k + 1}"] for k in range(agent.n_channels)]
    xid0 = [co[f"xi{k + 1}_dot"] for k in range(agent.n_channels)]
    if not np.all(np.isfinite([*xi0, *xid0])):
        return None  # the law is singular at the start: the run says so at t = 0

    def dist(t: np.ndarray) -> np.ndarray:
        xi = [linear_response(gains[k, 0], gains[k, 1], xi0[k], xid0[k], t)
              for k in range(agent.n_channels)]
        return np.sqrt(np.sum(np.square(xi), axis=0))

    poles = agent.transversal.poles()
    slow = float(np.min(-poles.real))
    fast = float(np.max(np.abs(poles)))
    # a pole that rounds to 0 (K1 = -1e-24) decays on no time scale float64 resolves
    end = float(t_final) if not slow > 0.0 else min(float(t_final), _EXIT_HORIZON_TAU / slow)
    rate = max(slow, fast) * _EXIT_SAMPLES_PER_TAU  # samples per second
    covered = end if end * rate <= _EXIT_MAX_SAMPLES else _EXIT_MAX_SAMPLES / rate
    n = int(max(2.0, covered * rate)) + 1
    end = covered
    t = np.linspace(0.0, end, n)
    out = np.flatnonzero(~(dist(t) < radius))
    if out.size == 0:
        return None  # (beyond a capped window nothing is claimed either way)
    hi = float(t[out[0]])
    if out[0] == 0:
        return 0.0, float(dist(np.zeros(1))[0])
    lo = float(t[out[0] - 1])
    for _ in range(60):  # bisection on the closed form: to float64 resolution
        mid = 0.5 * (lo + hi)
        if not mid > lo or not mid < hi:
            break
        if dist(np.array([mid]))[0] < radius:
            lo = mid
        else:
            hi = mid
    return hi, float(dist(np.zeros(1))[0])


def warn_if_leaving_tube(agent: Any, radius: float, t_final: float, key: str,
                         warns: list[str], *, sampled: bool = False) -> None:
    """Warn, under ``key``, when :func:`predicted_exit` finds the start leaving its tube
    before ``t_final``: the run will stop there (a valid scenario, so not an error).

    ``sampled``: the law is held between samples (``control_rate``) or the plant is an
    external engine, so the closed loop only approximates the continuous normal form; the
    warning then says that the exit is predicted, and about when.
    """
    found = predicted_exit(agent, radius, t_final)
    if found is None:
        return
    t_exit, d0 = found
    gains = ", ".join(f"({k1:g}, {k2:g})" for k1, k2 in agent.transversal.gains)
    chart = " (unless it leaves the regular chart first)" if agent.has_chart else ""
    if sampled:
        when = (f"at about t = {t_exit:.4g} s under continuous control: a run with a held "
                f"(sampled) law or an external plant is likely to stop near then{chart}")
    else:
        when = f"at t = {t_exit:.4g} s: the run will stop there{chart}"
    warns.append(f"{key}: from its start {d0:.4g} m from the curve, the transversal dynamics "
                 f"of the normal form (gains {gains}) reach the tube's radius "
                 f"{radius:.4g} m {when}; start closer to the curve or moving along it")


def catch_warnings(fn: Callable[[], T], warns: list[str]) -> T:
    with _warnings.catch_warnings(record=True) as caught:
        _warnings.simplefilter("always")
        out = fn()
    for w in caught:
        if issubclass(w.category, UserWarning) and not issubclass(w.category, DeprecationWarning):
            msg = " ".join(str(w.message).split())
            if msg not in warns:
                warns.append(msg)
    return out


