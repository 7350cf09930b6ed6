"""The one agent interface: ``reset()`` at the start of an episode, ``act(obs, info)`` every step;
and its batch form, N controllers stepped by one call (:class:`BatchAgent`), which an agent offers
through a ``batched(num_envs)`` method (:func:`batch_agent`)."""

from __future__ import annotations

import copy
import functools
from typing import Any, Protocol, runtime_checkable

import numpy as np

from crane_env import LoadParams
from crane_env.envs.contract import OBSERVATION

__all__ = [
    "Agent",
    "BatchAgent",
    "BatchedCopies",
    "active_rows",
    "batch_agent",
    "batched_copies",
    "check_action",
    "check_actions",
    "observed_load",
    "observed_rope_length",
]

_LOAD = OBSERVATION.slice("load")
_ROPE = OBSERVATION.index("winch")


@functools.lru_cache(maxsize=256)
def _load_params(values: tuple[float, ...]) -> LoadParams:
    mass, length, width, height, attach, cd = values
    return LoadParams(
        mass=mass, length=length, width=width, height=height, attach_height=attach, drag_coefficient=cd
    )


def observed_load(obs: np.ndarray) -> LoadParams:
    """The load's nominal parameters as the observation states them (entries ``load_*``)."""
    return _load_params(tuple(float(x) for x in np.asarray(obs, dtype=np.float64)[_LOAD]))


def observed_rope_length(obs: np.ndarray) -> float:
    """The rope length ρ (m) as the observation states it (entry ``winch``)."""
    return float(obs[_ROPE])


@runtime_checkable
class Agent(Protocol):
    """A controller for CraneWind-v0.

    ``act`` is deterministic and returns the four normalised velocity commands (slew, telescope,
    luff, winch) as a float32 array of shape (4,) in [−1, 1]. A controller acts on the observation
    alone, read by name (:data:`crane_env.envs.contract.OBSERVATION`); ``info`` (the environment's
    info of the previous step or of ``reset``) holds the true state and is for metrics and logging
    only: on the noisy track a controller that read it would see straight through the sensors.
    """

    name: str

    def reset(self) -> None:
        """Forget the last episode."""

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The action for this step."""


def check_action(action: np.ndarray, size: int = 4) -> np.ndarray:
    """The action as float32 (size,) clipped to [−1, 1]; raises ValueError if it is not finite. The
    env's action has 4 entries; a policy above a reference may have more (a clocked residual: 5)."""
    a = np.asarray(action, dtype=np.float32).reshape(size)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action: must be finite, got {a.tolist()}")
    return np.clip(a, -1.0, 1.0)


def check_actions(actions: np.ndarray) -> np.ndarray:
    """:func:`check_action` over the rows of a batch (N, A): float32, clipped to [−1, 1]; ValueError
    if one is not finite."""
    a = np.asarray(actions, dtype=np.float32)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action: must be finite, got {a.tolist()}")
    return np.clip(a, -1.0, 1.0)


# --- the batch form ----------------------------------------------------------------------------------
class BatchAgent(Protocol):
    """N controllers stepped together, one per sub-environment of a native vector env (the interface
    of :class:`~agents.classical.lqr_kernel.BatchedLQR`)."""

    num_envs: int

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Forget the episodes of the controllers in ``mask`` (bool (N,); None: all)."""

    def act(self, obs: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        """The actions (float32 (N, A)) for ``obs`` (N, D); rows not ``active`` are not read, their
        controllers keep their state and their actions are 0."""


def active_rows(num_envs: int, mask: np.ndarray | None) -> np.ndarray:
    """``mask`` as a bool array (N,); None: every row."""
    return np.ones(num_envs, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)


def batch_agent(agent: Agent, num_envs: int) -> BatchAgent | None:
    """``num_envs`` copies of ``agent`` as one :class:`BatchAgent`, or None if it has no batch form.

    An agent class offers one by defining ``batched(self, num_envs) -> BatchAgent`` in its own body,
    the same controller as ``act`` on every row. Only the class's own definition counts: a subclass
    that does not define ``batched`` again may act otherwise, so it runs one episode at a time.
    """
    make = type(agent).__dict__.get("batched")
    return None if make is None else make(agent, num_envs)


class BatchedCopies:
    """N copies of a per-episode agent, each stepped on its own row: the same code as one episode at a
    time, so the same actions bitwise (the batch form of the open-loop agents, whose formulas exist
    once, in their classes)."""

    def __init__(self, agent: Agent, num_envs: int) -> None:
        self.num_envs = num_envs
        self.agents = [copy.deepcopy(agent) for _ in range(num_envs)]
        for a in self.agents:
            a.reset()

    def reset(self, mask: np.ndarray | None = None) -> None:
        for i in np.flatnonzero(active_rows(self.num_envs, mask)):
            self.agents[i].reset()

    def act(self, obs: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        out = np.zeros((self.num_envs, 4), dtype=np.float32)
        for i in np.flatnonzero(active_rows(self.num_envs, active)):
            out[i] = self.agents[i].act(obs[i], {})  # acts on the observation alone
        return out


def batched_copies(agent: Agent, num_envs: int) -> BatchedCopies:
    """The batch form of an agent that acts on the observation alone, as its class's ``batched``
    (``batched = batched_copies`` in the class body): :class:`BatchedCopies`."""
    return BatchedCopies(agent, num_envs)
