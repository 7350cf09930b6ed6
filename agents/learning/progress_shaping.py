"""A training-only reward wrapper: potential-based progress shaping (Ng, Harada & Russell 1999).

Each step's reward gets ``F = γ·Φ(s') − Φ(s)`` added, with the potential

    Φ(s) = −weight · ln(1 + d(s) / scale)

of the distance ``d`` (m) of the load to the target, read from the observation's ``com_error_*``
entries. A potential-based term leaves the optimal policy unchanged: over an episode its discounted
sum telescopes to ``γ^T·Φ(s_T) − Φ(s_0)``, which depends on the start and the end state only, and
with Φ = 0 at a terminal state (a failure ends the episode) it is ``−Φ(s_0)``, independent of the
actions. It matters for learning: the env's precision well is flat beyond about 0.5 m, so far from
the target a metre is worth little after normalisation, while the logarithm makes a centimetre
matter near the target (``scale`` 0.05 m: closing from 0.10 m to 0.05 m is worth as much as from
0.30 m to 0.10 m, roughly) and still pays for progress from 15 m away.

The env's reward and the benchmark's metrics are unchanged: this wraps the *training* batch only
(train.py's evaluation and the benchmark see the env's own reward). rl-zoo3's ``vec_env_wrapper``
key of a YAML block names it::

    vec_env_wrapper:
      - agents.learning.progress_shaping.ProgressShapingVecEnv: {gamma: 0.995, weight: 1.0, scale: 0.05}

``gamma`` must be the algorithm's discount for the invariance to hold.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

__all__ = ["SHAPING_WRAPPER", "ProgressShapingVecEnv", "distance", "potential"]

#: The name rl-zoo3's ``vec_env_wrapper`` key gives this wrapper.
SHAPING_WRAPPER = "agents.learning.progress_shaping.ProgressShapingVecEnv"
#: The observation entries whose norm is the distance of the load to the target (m).
ERROR_NAMES = ("com_error_x", "com_error_y", "com_error_z")


def potential(obs: np.ndarray, index: np.ndarray, weight: float, scale: float) -> np.ndarray:
    """Φ of each row of ``obs`` (n, obs_dim): −weight·ln(1 + d/scale), d (m) the norm of the entries
    ``index`` (the load's position error)."""
    return -weight * np.log1p(distance(obs, index) / scale)


def distance(obs: np.ndarray, index: np.ndarray) -> np.ndarray:
    """The load's distance to the target (m) of each row of ``obs``: the norm of its entries ``index``."""
    return np.linalg.norm(np.asarray(obs, dtype=np.float64)[..., index], axis=-1)


class ProgressShapingVecEnv(VecEnvWrapper):
    """Adds ``γ·Φ(s') − Φ(s)`` (see the module) to each sub-environment's reward.

    ``s'`` of a step that ends an episode is the episode's last observation (SB3's
    ``terminal_observation``), with Φ(s') = 0 where the episode terminated (a failure) and Φ of that
    observation where it was truncated (the time limit, where SB3 bootstraps from it); the next
    step's ``s`` is the new episode's first observation. Put it outside VecMonitor, so the episode
    returns logged are the env's own.

    Args:
        venv: the training batch (raw observations: inside VecNormalize).
        gamma: the algorithm's discount (0 < gamma <= 1).
        weight: Φ's weight (reward units per unit of ln(1 + d/scale)).
        scale: the distance (m) below which the potential is steepest (> 0).
    """

    def __init__(self, venv: VecEnv, gamma: float = 0.995, weight: float = 1.0, scale: float = 0.05) -> None:
        for name, value, ok in (
            ("gamma", gamma, 0.0 < gamma <= 1.0),
            ("weight", weight, weight >= 0.0),
            ("scale", scale, scale > 0.0),
        ):
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
                or not ok
            ):
                raise ValueError(f"{name}: got {value!r} (gamma in (0, 1], weight >= 0, scale > 0)")
        super().__init__(venv)
        names = list(venv.get_attr("observation_names")[0])
        missing = [n for n in ERROR_NAMES if n not in names]
        if missing:
            raise ValueError(f"ProgressShapingVecEnv: the observation has no {missing}")
        self.index = np.array([names.index(n) for n in ERROR_NAMES])
        self.gamma, self.weight, self.scale = float(gamma), float(weight), float(scale)
        self._phi = np.zeros(venv.num_envs)

    def _potential(self, obs: Any) -> np.ndarray:
        return potential(obs, self.index, self.weight, self.scale)

    def reset(self) -> Any:
        obs = self.venv.reset()
        self._phi = self._potential(obs)
        return obs

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        phi_next = self._potential(obs)
        phi_end = phi_next.copy()  # Φ(s') of the step: the new episode's first observation is not s'
        for i in np.flatnonzero(dones).tolist():
            info = infos[i]
            if info.get("TimeLimit.truncated", False):
                phi_end[i] = self._potential(info["terminal_observation"][None])[0]
            else:
                phi_end[i] = 0.0  # terminal: no future, so the sum telescopes to −Φ(s_0)
        shaped = rewards.astype(np.float64) + self.gamma * phi_end - self._phi
        self._phi = phi_next
        return obs, shaped.astype(np.float32), dones, infos
