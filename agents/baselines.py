"""Baselines that are not controllers: what a leaderboard row means when nothing controls the crane."""

from __future__ import annotations

from typing import Any

import numpy as np

from .base import batched_copies

__all__ = ["ZeroAgent"]


class ZeroAgent:
    """All four commands 0 at every step: the crane stays where it starts (the floor every other
    agent must beat; on the paper track it never reaches the target)."""

    name = "zero"
    kind = "baseline"

    batched = batched_copies  # the batch form: N copies, one per row (agents.base)

    def reset(self) -> None:
        """Stateless: nothing to forget."""

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Zero velocity commands (slew, telescope, luff, winch), float32 (4,)."""
        return np.zeros(4, dtype=np.float32)
