"""How a run ended: status codes shared by the compiled loops and the driver."""

from __future__ import annotations

__all__ = ["MESSAGES", "OK", "Status"]

OK = 0
#: The step size fell below what float64 resolves at t (an accurate step is impossible).
STEP_UNDERFLOW = 1
#: The closed loop gave a non-finite derivative at every trial step.
NON_FINITE = 2
#: More integrator steps than ``[simulation] max_steps``.
MAX_STEPS = 3
#: An output left the tube around its curve, where the normal form holds.
LEFT_TUBE = 4
#: The run took longer than ``[simulation] max_wall_time``.
WALL_TIME = 5
#: Interrupted by the user (SIGINT).
INTERRUPTED = 6
#: A node of a launch stopped (it failed, was killed, or waited for a peer in vain).
NODE_STOPPED = 7

#: What each status means, for the message of a failed run.
MESSAGES = {
    STEP_UNDERFLOW: "the integrator's step size underflowed (the closed loop is too stiff for "
                    "the tolerances, or it is about to break down)",
    NON_FINITE: "the closed loop became non-finite (a singular feedback: e.g. an arm at a "
                "kinematic singularity, or a unicycle stopping outside its singular band)",
    MAX_STEPS: "the number of integrator steps reached simulation.max_steps",
    LEFT_TUBE: "an output left the tube around its curve, where the normal form is valid",
    WALL_TIME: "the run reached simulation.max_wall_time",
    INTERRUPTED: "interrupted",
    NODE_STOPPED: "a node of the launch stopped",
}


class Status(int):
    """A status code (an int) with its meaning."""

    @property
    def ok(self) -> bool:
        return int(self) == OK

    @property
    def message(self) -> str:
        return MESSAGES.get(int(self), "ok")
