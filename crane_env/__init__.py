"""crane-wind: a rotary crane carrying a box load in wind, as a validated model and an RL environment.

The physics core lives in :mod:`crane_env.physics`; :func:`simulate` runs it open loop.
"""

from .physics.params import JOINT_NAMES, CraneParams, LoadParams
from .scenarios import PAPER_CYCLE_DURATION, PAPER_PENDULUMS, PendulumCase, paper_cycle
from .simulation import SimulationResult, initial_state, simulate

__version__ = "0.1.0"

__all__ = [
    "CraneParams",
    "LoadParams",
    "JOINT_NAMES",
    "paper_cycle",
    "PAPER_CYCLE_DURATION",
    "PAPER_PENDULUMS",
    "PendulumCase",
    "simulate",
    "SimulationResult",
    "initial_state",
]
