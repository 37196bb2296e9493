"""Column layout of the compiled tables that describe a synchronization graph and messages.

:class:`~syncpath.sync.graph.SyncGraph` fills these tables and the compiled laws of
:mod:`.laws` read them; both use only the names below. All tables are C-contiguous and
reach the kernels by address in the *graph record*
``G = (n_agents, n_edges, agents_int, agents_float, edges_int, edges_float, incident,
order, n_order)``.
"""

from __future__ import annotations

__all__ = [
    "AF_LENGTH",
    "AF_PACER_COUPLING",
    "AF_PACER_GAIN",
    "AF_PACER_SPEED",
    "AF_PHASE_RATE",
    "A_INC_COUNT",
    "A_INC_START",
    "A_PARENT",
    "A_PARENT_EDGE",
    "A_PHASE_ADDR",
    "A_ROLE",
    "A_SIDE",
    "COMM_FULL",
    "COMM_INPUT",
    "COMM_NONE",
    "EF_ALPHA",
    "EF_GAIN_FROM",
    "EF_GAIN_TO",
    "EF_K1",
    "EF_K2",
    "EF_L_FROM",
    "EF_L_TO",
    "EF_OFFSET",
    "E_COMM",
    "E_CONSTRAINT_ADDR",
    "E_FROM",
    "E_KIND",
    "E_LAW",
    "E_TO",
    "KIND_PHASE",
    "KIND_POSITION",
    "KIND_VELOCITY",
    "M_ETA",
    "M_ETA_DOT",
    "M_SEQ",
    "M_STAMP",
    "M_V",
    "N_AF",
    "N_AI",
    "N_EF",
    "N_EI",
    "N_M",
    "ROLE_CONSENSUS",
    "ROLE_FOLLOWER",
    "ROLE_FREE",
    "ROLE_PHASE",
    "ROLE_ROOT",
    "SIDE_FROM",
    "SIDE_TO",
]

# ---- roles of the agents
ROLE_FREE = 0  # in no edge: regulates its own speed continuously
ROLE_ROOT = 1  # root of a leader tree: regulates its speed (the pacer)
ROLE_FOLLOWER = 2  # enforces the edge to its parent
ROLE_PHASE = 3  # leaderless position: phase coupling with its neighbours
ROLE_CONSENSUS = 4  # leaderless velocity: speed consensus with its neighbours

# ---- agents, int64 columns
A_ROLE = 0
A_PARENT = 1  # agent index of the parent (-1: none)
A_PARENT_EDGE = 2  # edge index to the parent (-1: none)
A_SIDE = 3  # which end of the parent edge the agent is (SIDE_FROM or SIDE_TO)
A_INC_START = 4  # first entry in the incident-edge list
A_INC_COUNT = 5  # number of incident edges
A_PHASE_ADDR = 6  # address of the phase map's callback (CONSTRAINT_SIG), 0 if none
N_AI = 7
SIDE_FROM = 0
SIDE_TO = 1

# ---- agents, float64 columns
AF_LENGTH = 0  # length of the agent's curve (m)
AF_PACER_SPEED = 1  # speed of the root's regulation and of every fallback (m/s)
AF_PACER_GAIN = 2  # gain of that regulation (1/s)
AF_PACER_COUPLING = 3  # k_c of the root's coupling to its edges' e1
AF_PHASE_RATE = 4  # common phase rate (cycles/s), NaN: consensus of the rates
N_AF = 5

# ---- edges, int64 columns
E_FROM = 0
E_TO = 1
E_KIND = 2
E_LAW = 3  # 0 linear (5.12), 1 finite-time (5.13)
E_COMM = 4
E_CONSTRAINT_ADDR = 5  # f(s) callback (CONSTRAINT_SIG) of a position edge, 0 if none
N_EI = 6
KIND_POSITION = 0  # eta_to = f(eta_from), enforced by the follower
KIND_VELOCITY = 1  # eta_from' = eta_to'
KIND_PHASE = 2  # phase_to - phase_from = offset
COMM_FULL = 0
COMM_INPUT = 1
COMM_NONE = 2

# ---- edges, float64 columns
EF_K1 = 0  # k_e1 (position), phase coupling gain (phase)
EF_K2 = 1  # k_e2, phase-rate coupling gain
EF_ALPHA = 2
EF_OFFSET = 3  # cycles (phase edges)
EF_L_FROM = 4
EF_L_TO = 5
EF_GAIN_FROM = 6  # velocity gain of `from`
EF_GAIN_TO = 7  # velocity gain of `to`
N_EF = 8

# ---- messages: what an agent knows of another (one row per agent)
M_SEQ = 0  # index of the sampling instant at which it was sent
M_STAMP = 1  # send time (s)
M_ETA = 2  # arc length (m), unwrapped
M_ETA_DOT = 3  # m/s
M_V = 4  # the sender's tangential input from that instant on (m/s^2)
N_M = 5
