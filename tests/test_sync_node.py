"""The per-robot synchronization node under limited communication (what the runtime runs).

The node keeps and estimates its neighbours' messages by the same compiled functions as the
simulated network's receivers; these tests check it against the estimators' formulas,
written out here independently, and its staleness and fallback behaviour. The formulas are
evaluated in the same order of operations, so the comparisons are to 1e-15 (rounding).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from syncpath.sync.graph import SyncGraph
from syncpath.sync.messages import TangentialMessage
from syncpath.sync.node import SyncNode
from syncpath.sync.topology import EdgeSpec, GraphSpec

RATE = 100.0
T = 1.0 / RATE


def _graph():
    spec = GraphSpec("position", "leader", (EdgeSpec("vehicle", "arm", key="sync"),),
                     leader="vehicle", rate=RATE)
    return SyncGraph(spec, ["vehicle", "arm"], {"vehicle": 2.0, "arm": 1.5})


def _parent(k, acc=0.3):
    """The parent at instant k: a constant acceleration acc (m/s^2) from 0.1 m/s."""
    t = k * T
    return TangentialMessage("vehicle", k, t, 0.1 * t + 0.5 * acc * t * t, 0.1 + acc * t, acc)


def test_hold_uses_the_message_as_it_is_until_stale():
    node = SyncNode(_graph(), "arm", timeout=0.2, estimator="hold")
    msg = _parent(10)
    assert node.receive(msg)
    ref = SyncNode(_graph(), "arm")  # ideal: the message is of the current instant
    ref.receive(msg)
    # hold at age 0.15 s gives the law exactly what the ideal node computes with that message
    assert node.step(0.05, 0.12, t=msg.stamp + 0.15) == ref.step(0.05, 0.12)
    assert node.msg_age == pytest.approx(0.15, abs=1e-15) and not node.fallback
    # beyond the timeout: stale, own speed regulation
    node.step(0.05, 0.12, t=msg.stamp + 0.2 + 1e-9)
    assert node.fallback


def test_extrapolate_advances_the_double_integrator():
    node = SyncNode(_graph(), "arm", timeout=1.0, estimator="extrapolate")
    ideal = SyncNode(_graph(), "arm")
    acc = 0.3
    for k in range(0, 31):  # 0.3 s of messages: the base is 10 periods old or more
        node.receive(_parent(k, acc))
    newest = _parent(30, acc)
    # within one period the advance is exact: eta + a eta' + a^2 v / 2
    a = 0.004
    t = newest.stamp + a
    exact = TangentialMessage("vehicle", 31, t, newest.eta + a * newest.eta_dot
                              + 0.5 * a * a * newest.v, newest.eta_dot + a * newest.v, acc)
    ideal.receive(exact)
    assert node.step(0.05, 0.12, t=t) == pytest.approx(ideal.step(0.05, 0.12), abs=1e-15)
    # beyond it, with the mean acceleration since the base (exactly acc here)
    a = 0.07
    t = newest.stamp + a
    r = a - T
    eta1 = newest.eta + T * newest.eta_dot + 0.5 * T * T * newest.v
    etad1 = newest.eta_dot + T * newest.v
    ideal2 = SyncNode(_graph(), "arm")
    ideal2.receive(TangentialMessage("vehicle", 31, t, eta1 + r * etad1 + 0.5 * r * r * acc,
                                     etad1 + r * acc, acc))
    assert node.step(0.05, 0.12, t=t) == pytest.approx(ideal2.step(0.05, 0.12), abs=1e-13)


def test_chatter_is_averaged_over_the_baseline():
    # a parent whose input flips sign every sample (the finite-time law near its set):
    # its speed ripples by +-dv; over one period the mean acceleration would be dv / T
    node = SyncNode(_graph(), "arm", timeout=1.0, estimator="extrapolate")
    dv = 1e-6
    for k in range(60):
        t = k * T
        node.receive(TangentialMessage("vehicle", k, t, 0.1 * t, 0.1 + dv * (k % 2),
                                       (1 - 2 * (k % 2)) * dv / T))
    flags = node._flags[0]
    base, newest = node._base[0], node._newest[0]
    assert flags[1] == 1
    span = newest[1] - base[1]
    assert 10 * T - 1e-12 <= span < 20 * T + T  # between one and two baselines
    vbar = (newest[3] - base[3]) / span
    assert abs(vbar) <= dv / (10 * T) * (1 + 1e-9)  # at most dv / (10 T), not dv / T


def test_late_and_duplicate_messages_are_ignored_and_inputs_complete_their_instant():
    node = SyncNode(_graph(), "arm", timeout=1.0)
    assert node.receive(_parent(5))
    assert not node.receive(_parent(4))  # older
    assert not node.receive(_parent(5))  # duplicate
    state_only = TangentialMessage("vehicle", 6, 6 * T, 0.0, 0.1, math.nan)
    assert node.receive(state_only)
    assert node.receive(TangentialMessage("vehicle", 6, 6 * T, 0.0, 0.1, 0.25))
    assert node._newest[0][4] == 0.25
    # a non-neighbour or itself is not taken
    assert not node.receive(TangentialMessage("arm", 7, 7 * T, 0.0, 0.1, 0.0))
    assert not node.receive(TangentialMessage("nobody", 7, 7 * T, 0.0, 0.1, 0.0))


def test_never_heard_is_fallback_and_resynchronizes_when_messages_return():
    node = SyncNode(_graph(), "arm", timeout=0.2, estimator="extrapolate")
    v = node.step(0.0, 0.05, t=0.0)
    assert node.fallback and math.isnan(node.msg_age)
    # own speed regulation at the default pacer speed 0.1 m/s with gain 1: v = -(0.05 - 0.1)
    assert v == pytest.approx(0.05, abs=1e-15)
    node.receive(_parent(1))
    node.step(0.0, 0.05, t=0.02)
    assert not node.fallback


@pytest.mark.parametrize(("kwargs", "words"), [({"estimator": "kalman"}, "estimator"),
                                                ({"timeout": 0.0}, "timeout"),
                                                ({"timeout": -1.0}, "timeout")])
def test_bad_node_settings(kwargs, words):
    with pytest.raises(ValueError, match=words):
        SyncNode(_graph(), "arm", **kwargs)


def test_node_estimates_equal_the_simulated_network_receivers():
    # the compiled receivers (network.deliver / view_of) and the node share take/estimate:
    # deliver the same messages in the same order to both and compare the views
    from syncpath.sync.network import NetworkSpec, NetworkTables, deliver, send, view_of

    graph = _graph()
    spec = NetworkSpec(delay=0.03, jitter=0.0, estimator="extrapolate", timeout=0.5)
    net = NetworkTables(spec, graph, T)
    node = SyncNode(graph, "arm", timeout=0.5, estimator="extrapolate", period=T,
                    baseline=max(10 * T, 0.03))
    rng = np.random.default_rng(3)
    view = np.zeros((2, 5))
    fresh = np.zeros(2, dtype=np.int64)
    sent = []
    compared = 0
    for k in range(80):
        t = k * T
        acc = float(rng.normal(0.0, 0.5))
        row = np.array([k, t, 0.1 * t + 0.01 * np.sin(7 * t), 0.1 + 0.07 * np.cos(7 * t), acc])
        send(net.record, 0, row, t)
        sent.append(row)
        deliver(net.record, 1, t)
        # the node receives what is due by t with the constant delay
        # (the same floating-point sum as the link's arrival time; duplicates are ignored)
        for m in sent:
            if m[1] + 0.03 + 0.0 <= t + 1e-9 * T:
                node.receive(TangentialMessage("vehicle", int(m[0]), m[1], m[2], m[3], m[4]))
        age = view_of(net.record, 1, t, view, fresh)
        node.step(0.0, 0.1, t=t)
        if fresh[0]:
            assert np.array_equal(node._view[0], view[0]), k
            assert node.msg_age == age
            compared += 1
    assert compared == 77  # from the first arrival at k = 3 on
