"""Zero commands: the crane does nothing. The baseline every controller must beat, above all at the
hold, where the load already rests at the target and only the wind moves it."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["ZeroAgent"]


class ZeroAgent:
    """Commands 0 on every joint at every step (the drives brake to rest and stay there)."""

    name = "zero"

    def reset(self) -> None:
        pass

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return np.zeros(4, dtype=np.float32)
