"""Controllers for CraneWind-v0 behind one interface (:class:`agents.base.Agent`).

>>> import agents
>>> agent = agents.load_agent("zvd")  # or "lqr_fast", "ppo_residual", a run folder, "my_module:MyAgent"
>>> agent.reset(); action = agent.act(obs, info)  # doctest: +SKIP

The subpackages, one per concern: :mod:`agents.classical` (replay, input shaping, direct transport, the
LQR), :mod:`agents.learning` (SB3 agents, residual policies, clock schedules, training, checkpoint
selection, learning curves), :mod:`agents.benchmark` (the tracks' strict benchmark) and
:mod:`agents.scale` (Ray Tune sweeps, RLlib). :mod:`agents.registry` knows the agents by name;
:mod:`agents.rollout` runs one episode.
"""

from __future__ import annotations

from .base import Agent, check_action
from .registry import (
    AGENT_NAMES,
    FAST_CLOCK,
    MODELS_DIR,
    REGISTRY,
    TRAINED_NAMES,
    kind_of,
    load_agent,
    with_reference,
)

__all__ = [
    "AGENT_NAMES",
    "FAST_CLOCK",
    "MODELS_DIR",
    "REGISTRY",
    "TRAINED_NAMES",
    "Agent",
    "check_action",
    "kind_of",
    "load_agent",
    "with_reference",
]
