"""Stable-Baselines3 on the native batch: :class:`CraneWindSB3VecEnv` is an SB3 ``VecEnv`` over
:class:`~crane_env.envs.crane_wind_vector.CraneWindVectorEnv`, so SB3 steps all environments in one
numba call instead of N Python ``step()`` calls. Needs the ``train`` extra (stable-baselines3).

>>> from stable_baselines3 import PPO
>>> from crane_env.envs.sb3 import CraneWindSB3VecEnv
>>> venv = CraneWindSB3VecEnv(num_envs=16, wind_speed=(0.0, 20.0))
>>> model = PPO("MlpPolicy", venv).learn(10_000)  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from .contract import unbatch_info
from .crane_wind_vector import CraneWindVectorEnv

__all__ = ["CraneWindSB3VecEnv"]


class CraneWindSB3VecEnv(VecEnv):
    """SB3 ``VecEnv`` over the native vector environment (SB3 semantics: auto-reset in the same step,
    ``info["terminal_observation"]`` and ``info["TimeLimit.truncated"]`` on episode end).

    Every sub-environment's info is the single environment's dict (on an episode end, the last step's;
    the new episode's first info is in ``reset_infos``), so a wrapper or reference controller sees the
    same info here as on a plain Gymnasium loop.

    Args:
        num_envs: number of environments.
        **env_kwargs: the keyword arguments of :class:`~crane_env.envs.CraneWindEnv`.
    """

    def __init__(self, num_envs: int = 1, **env_kwargs: Any) -> None:
        self.venv = CraneWindVectorEnv(num_envs, autoreset_mode=AutoresetMode.SAME_STEP, **env_kwargs)
        super().__init__(num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self.render_mode = self.venv.render_mode
        self._actions = np.zeros((num_envs, 4))

    def reset(self) -> VecEnvObs:
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = None if all(not o for o in self._options) else list(self._options)
        obs, infos = self.venv.reset(seed=seeds, options=options)
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [unbatch_info(infos, i) for i in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, 4):  # never reshaped: a flat (8,) is not two actions
            raise ValueError(f"actions: expected shape ({self.num_envs}, 4), got {a.shape}")
        self._actions = a

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        out = [unbatch_info(infos, i) for i in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            self.reset_infos[i] = out[i]  # SAME_STEP: the top-level info is the new episode's first
            out[i] = unbatch_info(infos["final_info"], int(i))
            out[i]["terminal_observation"] = infos["final_obs"][i]
            out[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        frames = self.venv.render()
        return list(frames) if frames is not None else [None] * self.num_envs

    def _targets(self, indices: VecEnvIndices) -> Iterable[int]:
        return self._get_indices(indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.venv, attr_name)
        return [value for _ in self._targets(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise AttributeError(
            "CraneWindSB3VecEnv: the sub-environments share their attributes; set them on .venv"
        )

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        method = getattr(self.venv, method_name)
        return [method(*method_args, **method_kwargs) for _ in self._targets(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._targets(indices)]
