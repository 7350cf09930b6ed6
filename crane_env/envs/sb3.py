"""Stable-Baselines3 on the native batch: :class:`CraneWindSB3VecEnv` is an SB3 ``VecEnv`` over
:class:`~crane_env.envs.crane_wind_vector.CraneWindVectorEnv`, so SB3 steps all environments in one
numba call instead of N Python ``step()`` calls (``env_id="CraneWindMixture-v0"``: over the native
mixture of tracks). Needs the ``train`` extra (stable-baselines3).

>>> from stable_baselines3 import PPO
>>> from crane_env.envs.sb3 import CraneWindSB3VecEnv
>>> venv = CraneWindSB3VecEnv(num_envs=16, wind_speed=(0.0, 20.0))
>>> model = PPO("MlpPolicy", venv).learn(10_000)  # doctest: +SKIP
>>> mixture = CraneWindSB3VecEnv(num_envs=256, env_id="CraneWindMixture-v0")  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Iterator, MutableMapping, Sequence
from itertools import repeat
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from .contract import unbatch_info
from .crane_wind_vector import CraneWindVectorEnv
from .episode import check_seed
from .mixture_vector import TrackMixtureVectorEnv
from .tracks import track

__all__ = ["CraneWindSB3VecEnv", "LazyInfo"]

#: Keys of the native vector env's SAME_STEP info that belong to the finished episodes, not to a
#: sub-environment's own info.
_FINAL_KEYS = ("final_obs", "_final_obs", "final_info", "_final_info")


class LazyInfo(MutableMapping[str, Any]):
    """Sub-environment ``index``'s info from a batched info dict, built on first use.

    The same keys and values as :func:`~.contract.unbatch_info` gives (the single environment's
    dict), but building ~25 entries for each of N sub-environments every step costs more than the
    step itself, and SB3 reads a step's info only where an episode ends. So nothing is built until a
    key of the environment's is read: ``get`` and ``in`` for keys the environment never sets (SB3's
    ``"episode"``, ``"is_success"``, ``"TimeLimit.truncated"``) answer at once. The batch's arrays
    are the step's own (fresh every step), so a LazyInfo read steps later still holds its step's
    values. A mutable mapping, not a ``dict``: ``dict(info)`` or ``info.copy()`` gives a plain one,
    and so does pickling.
    """

    __slots__ = ("_batch", "_data", "_index")

    def __init__(self, batch: dict[str, Any], index: int) -> None:
        # N of these are made every step: _data is set only when built
        self._batch: dict[str, Any] | None = batch
        self._index = index

    def _built(self) -> dict[str, Any]:
        if self._batch is not None:
            batch, self._batch = self._batch, None
            self._data: dict[str, Any] = unbatch_info(batch, self._index)
        return self._data

    def _absent(self, key: object) -> bool:
        """True if ``key`` is certainly not in the info, without building it."""
        batch = self._batch
        return batch is not None and (type(key) is not str or key not in batch or key.startswith("_"))

    def __getitem__(self, key: str) -> Any:
        if self._absent(key):
            raise KeyError(key)
        return self._built()[key]

    # get and `in` are what SB3 calls on every info of every step: _absent inlined
    def get(self, key: str, default: Any = None) -> Any:
        batch = self._batch
        if batch is not None and (type(key) is not str or key not in batch or key.startswith("_")):
            return default
        return self._built().get(key, default)

    def __contains__(self, key: object) -> bool:
        batch = self._batch
        if batch is not None and (type(key) is not str or key not in batch or key.startswith("_")):
            return False
        return key in self._built()

    def __setitem__(self, key: str, value: Any) -> None:
        self._built()[key] = value

    def __delitem__(self, key: str) -> None:
        del self._built()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._built())

    def __len__(self) -> int:
        return len(self._built())

    def copy(self) -> dict[str, Any]:
        """A plain dict with the same entries (shallow, as ``dict.copy``)."""
        return dict(self._built())

    def __repr__(self) -> str:
        return f"LazyInfo({self._built()!r})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (dict, (self._built(),))


class CraneWindSB3VecEnv(VecEnv):
    """SB3 ``VecEnv`` over the native vector environment (SB3 semantics: auto-reset in the same step,
    ``info["terminal_observation"]`` and ``info["TimeLimit.truncated"]`` on episode end).

    Every sub-environment's info holds the single environment's entries (on an episode end, the last
    step's, as a plain dict with SB3's two keys added; the new episode's first info is in
    ``reset_infos``), so a wrapper or reference controller sees the same info here as on a plain
    Gymnasium loop. Where no episode ends the info is a :class:`LazyInfo`, built only if read: that
    keeps the adapter near the native batch's speed (``benchmarks/bench_sb3_adapter.py``).

    Args:
        num_envs: number of environments.
        env_id: None (the default): :class:`~crane_env.envs.crane_wind_vector.CraneWindVectorEnv` with
            ``env_kwargs`` alone; a track's id or name: that track's options under ``env_kwargs``;
            ``"CraneWindMixture-v0"``: the native mixture,
            :class:`~crane_env.envs.mixture_vector.TrackMixtureVectorEnv` (``env_kwargs`` may then
            hold ``tracks`` and ``weights``; each info also names its ``track``).
        **env_kwargs: the keyword arguments of the vector env (those of
            :class:`~crane_env.envs.CraneWindEnv`, and ``num_threads``).
    """

    def __init__(self, num_envs: int = 1, *, env_id: str | None = None, **env_kwargs: Any) -> None:
        venv_class: type[CraneWindVectorEnv] = CraneWindVectorEnv
        if env_id == "CraneWindMixture-v0":
            venv_class = TrackMixtureVectorEnv
        elif env_id is not None:
            try:
                env_kwargs = {**track(env_id).kwargs, **env_kwargs}
            except ValueError as e:
                raise ValueError(f"env_id: {e}") from None
        self.venv = venv_class(num_envs, autoreset_mode=AutoresetMode.SAME_STEP, **env_kwargs)
        #: Attributes set on single sub-environments (:meth:`set_attr`), one dict per sub-environment.
        self._set_attrs: list[dict[str, Any]] = [{} for _ in range(num_envs)]
        super().__init__(num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self.render_mode = self.venv.render_mode
        self._actions = np.zeros((num_envs, 4))
        #: The last reset's or step's info as the batch's arrays (keys of the single env's info, each
        #: (N,) or (N, k)), for wrappers that read one entry of every sub-environment each step without
        #: building N dicts. Where an episode ended in that step, its row is the new episode's first
        #: (SB3's same-step reset); the ended episode's last values are in that step's ``infos[i]``.
        self.batch_info: dict[str, Any] = {}

    def reset(self) -> VecEnvObs:
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = None if all(not o for o in self._options) else list(self._options)
        obs, infos = self.venv.reset(seed=seeds, options=options)
        self._reset_seeds()
        self._reset_options()
        self.batch_info = infos
        lazy: list[Any] = list(map(LazyInfo, repeat(infos, self.num_envs), range(self.num_envs)))
        self.reset_infos = lazy
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, 4):  # never reshaped: a flat (8,) is not two actions
            raise ValueError(f"actions: expected shape ({self.num_envs}, 4), got {a.shape}")
        self._actions = a

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        ended = np.flatnonzero(dones)
        if ended.size:
            final_obs, final_info = infos["final_obs"], infos["final_info"]
            infos = {k: v for k, v in infos.items() if k not in _FINAL_KEYS}
        self.batch_info = infos
        out: list[Any] = list(map(LazyInfo, repeat(infos, self.num_envs), range(self.num_envs)))
        for i in ended.tolist():
            self.reset_infos[i] = out[i]  # SAME_STEP: the top-level info is the new episode's first
            info = unbatch_info(final_info, i)
            info["terminal_observation"] = final_obs[i]
            info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            out[i] = info
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        frames = self.venv.render()
        return list(frames) if frames is not None else [None] * self.num_envs

    # --- SB3's per-sub-environment calls: the calls of DummyVecEnv over the single env ----------
    # The sub-environments share one batch: what differs between them (the episode, its generator, the
    # track of a mixture) is read per index; what they share (spaces, names, options of a track) is the
    # batch's. A reset or render of one sub-environment touches that one only.

    def _targets(self, indices: VecEnvIndices) -> list[int]:
        targets = [int(i) for i in self._get_indices(indices)]
        for i in targets:
            if not 0 <= i < self.num_envs:
                raise IndexError(f"indices: {i} is not a sub-environment of {self.num_envs}")
        return targets

    def _sub_attr(self, attr_name: str, i: int) -> Any:
        """Sub-environment ``i``'s ``attr_name``, as the single env (CraneWindEnv or the mixture) has it."""
        venv = self.venv
        if attr_name in self._set_attrs[i]:
            return self._set_attrs[i][attr_name]
        if attr_name == "observation_space":
            return venv.single_observation_space
        if attr_name == "action_space":
            return venv.single_action_space
        if attr_name == "np_random":
            return venv._rngs[i]
        if attr_name == "episode":
            return venv._episodes[i]
        if isinstance(venv, TrackMixtureVectorEnv):  # the current episode's track and its options
            if attr_name == "track":
                return venv.tracks[i]
            if attr_name == "options":
                return venv.track_options[venv.track_names.index(venv.tracks[i])]
        return getattr(venv, attr_name)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [self._sub_attr(attr_name, i) for i in self._targets(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of the named sub-environments. One the batch itself holds (its options,
        spaces, render mode, ...) cannot differ between sub-environments: AttributeError; set it on
        ``.venv`` for all of them."""
        if hasattr(self.venv, attr_name) or attr_name in ("np_random", "episode", "track"):
            raise AttributeError(
                f"CraneWindSB3VecEnv: the sub-environments share {attr_name!r}; set it on .venv for all of them"
            )
        for i in self._targets(indices):
            self._set_attrs[i][attr_name] = value

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        """Call ``method_name`` of each named sub-environment: ``reset`` (the single env's ``seed`` and
        ``options``: that sub-environment alone starts a new episode; returns its (obs, info)),
        ``render`` (its frame), or a callable attribute set with :meth:`set_attr`."""
        targets = self._targets(indices)
        if method_name == "reset":
            return [self._reset_sub(i, *method_args, **method_kwargs) for i in targets]
        if method_name == "render":
            frames = self.get_images()
            return [frames[i] for i in targets]
        results = []
        for i in targets:
            method = self._set_attrs[i].get(method_name)
            if not callable(method):
                raise AttributeError(
                    f"CraneWindSB3VecEnv: {method_name!r} cannot be called on one sub-environment of the "
                    "batch (reset and render can); call it on .venv for all of them"
                )
            results.append(method(*method_args, **method_kwargs))
        return results

    def _reset_sub(
        self, i: int, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset sub-environment ``i`` alone, as the single env's ``reset(seed=, options=)``; validated
        (ValueError) before anything changes."""
        venv = self.venv
        checked = check_seed(seed)
        episode_options = venv._episode_options([options])
        if checked is not None or venv._rngs[i] is None:
            venv._rngs[i] = seeding.np_random(checked)[0]
        # the arrays the last reset or step returned are the caller's: write the new episode into copies
        venv._obs, venv._infos = venv._obs.copy(), venv._infos.copy()
        index = np.array([i])
        venv._reset_many(index, episode_options)
        venv._needs_reset[i] = False
        mask = np.zeros(self.num_envs, dtype=bool)
        mask[i] = True
        info = unbatch_info(venv._batch_info(mask, copy=True), i)
        return venv._obs[i].copy(), info

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._targets(indices)]
