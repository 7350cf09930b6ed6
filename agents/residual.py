"""Residual policies: an RL policy that corrects a classical reference motion.

The action sent to the crane is ``clip(reference(obs) + scale · policy(obs), −1, 1)``. The reference
(e.g. ``direct_zv``) does the transport; the policy learns what it cannot: damping the sway the wind
excites, holding the load against the wind's push. Tables must say when a controller is residual.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from .base import Agent, check_action

__all__ = ["ResidualAgent", "ResidualVecEnv"]


class ResidualVecEnv(VecEnvWrapper):
    """SB3 VecEnv wrapper that adds each sub-environment's reference action to the policy's.

    Place it directly on the raw environments (below VecNormalize): the references read raw
    observations.

    Args:
        venv: the environments.
        reference: name of the reference agent for :func:`agents.load_agent` (one per sub-environment).
        scale: weight of the policy's action (-).
    """

    def __init__(self, venv: VecEnv, reference: str, scale: float) -> None:
        from . import load_agent

        super().__init__(venv)
        if not (np.isfinite(scale) and scale > 0):
            raise ValueError(f"scale: must be > 0, got {scale!r}")
        self.reference, self.scale = reference, float(scale)
        self.references = [load_agent(reference) for _ in range(venv.num_envs)]
        self._obs: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        self._obs = self.venv.reset()
        for ref in self.references:
            ref.reset()
        return self._obs

    def step_async(self, actions: np.ndarray) -> None:
        assert self._obs is not None, "reset() first"
        ref = np.stack([r.act(o, {}) for r, o in zip(self.references, self._obs)])
        self.venv.step_async(np.clip(ref + self.scale * np.asarray(actions), -1.0, 1.0))

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        for i in np.flatnonzero(dones):  # that sub-environment already started a new episode
            self.references[i].reset()
        self._obs = obs
        return obs, rewards, dones, infos


class ResidualAgent:
    """A reference agent plus a scaled policy correction (both deterministic).

    Args:
        reference: the reference agent; policy: the trained correction; scale: its weight.
        name: the agent's name in tables.
    """

    def __init__(self, reference: Agent, policy: Agent, scale: float, name: str) -> None:
        self.reference, self.policy, self.scale, self.name = reference, policy, float(scale), name

    def reset(self) -> None:
        self.reference.reset()
        self.policy.reset()

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return check_action(self.reference.act(obs, info) + self.scale * self.policy.act(obs, info))
