"""The one agent interface: ``reset()`` at the start of an episode, ``act(obs, info)`` every step."""

from __future__ import annotations

import functools
from typing import Any, Protocol, runtime_checkable

import numpy as np

from crane_env import LoadParams
from crane_env.envs.contract import OBSERVATION

__all__ = ["Agent", "check_action", "observed_load", "observed_rope_length"]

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
