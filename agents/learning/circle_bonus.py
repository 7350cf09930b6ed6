"""A training-only reward bonus for being inside the settle circle.

The strict success (docs/model.md §8) asks that the load stays within 0.10 m of the target for the
last 10 s. Near the target the env's reward is almost flat after VecNormalize's scaling (the
precision well is a few decimetres wide), so a policy that rests 0.2 m off while the wind pushes it
about earns nearly what one that holds within 0.05 m does. This adds

    bonus · [d(s') < radius]

to each step's reward (d the distance of the load to the target, from the observation's
``com_error_*`` entries; s' the step's outcome, SB3's ``terminal_observation`` where an episode
ends): a reason to reject the wind rather than drift with it. It is not potential-based: it changes
the optimum towards the strict metric. The env's reward and the benchmark are unchanged (training
batch only; train.py's evaluation batch gets the same layer with bonus 0). rl-zoo3's
``vec_env_wrapper`` key names it::

    vec_env_wrapper:
      - agents.learning.circle_bonus.CircleBonusVecEnv: {bonus: 0.5, radius: 0.1}
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from crane_env.metrics import TOLERANCE

from .progress_shaping import ERROR_NAMES, distance

__all__ = ["BONUS_WRAPPER", "CircleBonusVecEnv", "circle_bonus"]

#: The name rl-zoo3's ``vec_env_wrapper`` key gives the wrapper.
BONUS_WRAPPER = "agents.learning.circle_bonus.CircleBonusVecEnv"


def circle_bonus(obs: np.ndarray, index: np.ndarray, bonus: float, radius: float) -> np.ndarray:
    """``bonus`` for each row of ``obs`` (N, D) whose error entries ``index`` (m) are within ``radius``, else 0."""
    return np.where(distance(obs, index) < radius, bonus, 0.0)


class CircleBonusVecEnv(VecEnvWrapper):
    """Adds :func:`circle_bonus` of each step's outcome to the reward (see the module).

    Args:
        venv: the training batch (raw observations with ``observation_names``; inside VecNormalize).
        bonus: the reward (env units) of one step inside the circle (>= 0; 0 passes the reward through).
        radius: the circle's radius (m, > 0), the strict settle radius by default.
    """

    def __init__(self, venv: VecEnv, bonus: float = 0.5, radius: float = TOLERANCE) -> None:
        for name, value, ok in (("bonus", bonus, bonus >= 0.0), ("radius", radius, radius > 0.0)):
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
                or not ok
            ):
                raise ValueError(f"{name}: got {value!r} (bonus >= 0, radius > 0)")
        super().__init__(venv)
        names = list(venv.get_attr("observation_names")[0])
        missing = [n for n in ERROR_NAMES if n not in names]
        if missing:
            raise ValueError(f"CircleBonusVecEnv: the observation has no {missing}")
        self.index = np.array([names.index(n) for n in ERROR_NAMES])
        self.bonus, self.radius = float(bonus), float(radius)

    def reset(self) -> Any:
        return self.venv.reset()

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        if self.bonus == 0.0:
            return obs, rewards, dones, infos
        outcome = np.asarray(obs, dtype=np.float64).copy()
        for i in np.flatnonzero(dones).tolist():
            terminal = infos[i].get("terminal_observation")
            if terminal is not None:
                outcome[i] = terminal
        extra = circle_bonus(outcome, self.index, self.bonus, self.radius)
        return obs, (rewards.astype(np.float64) + extra).astype(np.float32), dones, infos
