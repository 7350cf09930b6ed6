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
    observations. Each reference is called ``act(obs, info)`` with its sub-environment's latest
    observation and info, as in an evaluation loop (:func:`agents.benchmark.run_episode`): the info of
    ``reset`` (SB3's ``venv.reset_infos``, also after an automatic reset at an episode's end), else
    that of the last step, without the keys SB3 adds to it (:data:`SB3_INFO_KEYS`). The infos are
    those ``venv`` provides: a VecEnv that reports ``{}`` gives the references ``{}``.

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
        self._infos: list[dict[str, Any]] = [{} for _ in range(venv.num_envs)]

    def reset(self) -> np.ndarray:
        self._obs = _array(self.venv.reset())
        self.reset_infos = list(self.venv.reset_infos)  # for the wrappers above
        self._infos = [_env_info(info) for info in self.reset_infos]
        for ref in self.references:
            ref.reset()
        return self._obs

    def step_async(self, actions: np.ndarray) -> None:
        assert self._obs is not None, "reset() first"
        ref = np.stack([r.act(o, i) for r, o, i in zip(self.references, self._obs, self._infos)])
        self.venv.step_async(np.clip(ref + self.scale * np.asarray(actions), -1.0, 1.0))

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        obs = _array(obs)
        self.reset_infos = list(self.venv.reset_infos)
        self._infos = [_env_info(info) for info in infos]
        for i in np.flatnonzero(dones):  # that sub-environment already started a new episode
            self._infos[i] = _env_info(self.reset_infos[i])
            self.references[i].reset()
        self._obs = obs
        return obs, rewards, dones, infos


#: Keys SB3's VecEnvs add to an environment's step info (not the environment's own).
SB3_INFO_KEYS = ("TimeLimit.truncated", "terminal_observation")


def _array(obs: Any) -> np.ndarray:
    """A batch of Box observations (the references act on one array per sub-environment)."""
    if not isinstance(obs, np.ndarray):
        raise TypeError(f"ResidualVecEnv: expected array observations, got {type(obs).__name__}")
    return obs


def _env_info(info: dict[str, Any]) -> dict[str, Any]:
    """The environment's own info from an SB3 VecEnv's info dict."""
    return {k: v for k, v in info.items() if k not in SB3_INFO_KEYS}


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
