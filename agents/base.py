"""The one agent interface: ``reset()`` at the start of an episode, ``act(obs, info)`` every step."""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["Agent", "check_action"]


@runtime_checkable
class Agent(Protocol):
    """A controller for CraneWind-v0.

    ``act`` is deterministic and returns the four normalised velocity commands (slew, telescope,
    luff, winch) as a float32 array of shape (4,) in [−1, 1]. ``info`` is the environment's info
    dict of the previous step (or of ``reset``); open-loop agents may ignore both arguments.
    """

    name: str

    def reset(self) -> None:
        """Forget the last episode."""

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The action for this step."""


def check_action(action: np.ndarray) -> np.ndarray:
    """The action as float32 (4,) clipped to [−1, 1]; raises ValueError if it is not finite."""
    a = np.asarray(action, dtype=np.float32).reshape(4)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action: must be finite, got {a.tolist()}")
    return np.clip(a, -1.0, 1.0)
