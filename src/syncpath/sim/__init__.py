"""Closed-loop simulation: agents, compiled kernels and integrator, sampled loops, metrics."""

from .agents import Agent, EulerLagrangeAgent, UnicycleAgent
from .simulator import SimulationError, SimulationResult, System, simulate_system

__all__ = [
    "Agent",
    "EulerLagrangeAgent",
    "SimulationError",
    "SimulationResult",
    "System",
    "UnicycleAgent",
    "simulate_system",
]
