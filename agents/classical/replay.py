"""The paper's work cycle replayed as actions, open loop (docs/model.md §7)."""

from __future__ import annotations

from typing import Any

import numpy as np

from crane_env import CraneParams, paper_cycle

from ..base import batched_copies, check_action

__all__ = ["ReplayAgent"]


class ReplayAgent:
    """Plays :func:`crane_env.paper_cycle` one row per control step, then holds still.

    Args:
        crane: the crane (its control period sets the schedule); default parameters otherwise.
        duration: length of the schedule (s); after it the agent commands zero.
    """

    name = "replay"

    def __init__(self, crane: CraneParams | None = None, duration: float = 90.0) -> None:
        crane = crane or CraneParams()
        self.commands = paper_cycle(duration, crane.control_period).astype(np.float32)
        self._step = 0

    batched = batched_copies  # the batch form: N copies, one per row (agents.base)

    def reset(self) -> None:
        self._step = 0

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        k = self._step
        self._step += 1
        if k >= len(self.commands):
            return np.zeros(4, dtype=np.float32)
        return check_action(self.commands[k])
