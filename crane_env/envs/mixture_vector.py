"""The native vector twin of CraneWindMixture-v0: N environments, each on a track drawn at every
reset, stepped by one numba call (``gymnasium.make_vec("CraneWindMixture-v0", num_envs=N)``).

Sub-environment ``i`` behaves bitwise like a :class:`~crane_env.envs.mixture.TrackMixtureEnv` reset
with seed ``seed + i`` (or ``seeds[i]``) and reset without a seed whenever its episode ends: both draw
the track from the sub-environment's generator with the mixture's probabilities, then a seed for the
episode from the same generator, and draw the episode on that track from a generator with that seed.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode

from . import contract
from .crane_wind import observation_space_for
from .crane_wind_vector import CraneWindVectorEnv
from .episode import EnvOptions, draw_episode
from .mixture import ALL_TRACKS, chosen_tracks

__all__ = ["TrackMixtureVectorEnv"]


class TrackMixtureVectorEnv(CraneWindVectorEnv):
    """``num_envs`` CraneWindMixture-v0 environments in flat arrays: at every reset, each
    sub-environment draws its own track (with ``weights``) and then an episode on it.

    The spaces, ``observation_names`` and the reward are the tracks' (the same for all of them);
    ``infos["track"]`` names each sub-environment's track (an object array, with its ``_track``
    mask), as ``info["track"]`` does on the single mixture, and :attr:`tracks` holds them too.
    :attr:`options` is the first track's; :attr:`track_options` holds every track's.

    Args:
        num_envs: number of sub-environments.
        tracks: track names or ids (default: all four).
        weights: relative probability of each track (default: equal).
        autoreset_mode, render_mode, num_threads: as
            :class:`~crane_env.envs.crane_wind_vector.CraneWindVectorEnv`.
        **kwargs: options of :class:`~crane_env.envs.CraneWindEnv` applied to every track.

    ``reset(options=...)`` applies the single env's reset options to whichever track is drawn; options
    refused on any track are refused before anything changes (generators included).

    Raises:
        ValueError: as :class:`~crane_env.envs.mixture.TrackMixtureEnv` (tracks, weights, tracks that
            observe differently, invalid options) and as the vector env (``num_envs``,
            ``num_threads``, ...).
    """

    def __init__(
        self,
        num_envs: int = 1,
        *,
        tracks: Sequence[str] = ALL_TRACKS,
        weights: Sequence[float] | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        num_threads: int | None = None,
        **kwargs: Any,
    ) -> None:
        chosen, probabilities = chosen_tracks(tracks, weights)
        track_options = [EnvOptions.create(**{**t.kwargs, **kwargs}) for t in chosen]
        first = track_options[0]
        space = observation_space_for(first)
        for t, o in zip(chosen, track_options):
            if o.observation_names != first.observation_names or observation_space_for(o) != space:
                raise ValueError(f"tracks: {t.name!r} observes differently from {chosen[0].name!r}")
            if o.max_episode_steps != first.max_episode_steps:  # not set by any track: cannot happen
                raise ValueError(f"tracks: {t.name!r} has another max_episode_steps")
        super().__init__(
            num_envs,
            autoreset_mode=autoreset_mode,
            render_mode=render_mode,
            num_threads=num_threads,
            **{**chosen[0].kwargs, **kwargs},
        )
        #: The mixture's track names, and the probability of each.
        self.track_names: tuple[str, ...] = tuple(t.name for t in chosen)
        self.probabilities: np.ndarray = probabilities
        #: Each track's :class:`~crane_env.envs.episode.EnvOptions`, in the order of ``track_names``.
        self.track_options: tuple[EnvOptions, ...] = tuple(track_options)
        self._labels = np.array(self.track_names, dtype=object)
        # one config row per track: the kernel steps sub-environment i on row self._track_of[i]
        self._config = np.stack([o.config_array() for o in track_options])

    @property
    def tracks(self) -> tuple[str, ...]:
        """The track of each sub-environment's current episode."""
        return tuple(self._labels[self._track_of])

    def _episode_options(self, per_env: list[dict[str, Any] | None]) -> list[Any]:
        # every track's options for every sub-environment: validated on all tracks before any draw
        return [tuple(o.with_reset_options(opts) for o in self.track_options) for opts in per_env]

    def _reset_many(self, indices: np.ndarray, options: Sequence[Any] | None = None) -> None:
        # at an autoreset (no options) the hook, if set, is called once the track is drawn (so it may
        # read :attr:`tracks`); its EnvOptions, or None for the drawn track's own, draw the episode
        hook = self.autoreset_options if options is None else None
        for j, i in enumerate(indices):
            rng = self._rngs[i]
            if rng is None:
                rng, _ = seeding.np_random(None)
                self._rngs[i] = rng
            # the single mixture's draws, in its order: the track, the episode's seed, the episode
            k = int(rng.choice(len(self.track_options), p=self.probabilities))
            episode_seed = int(rng.integers(2**63))
            episode_rng, _ = seeding.np_random(episode_seed)
            self._track_of[i] = k
            episode_options = (self.track_options if options is None else options[j])[k]
            if hook is not None:
                episode_options = hook(int(i)) or episode_options
            self._start_episode(i, draw_episode(episode_rng, episode_options))
        self._start(indices)

    def _batch_info(self, mask: np.ndarray, copy: bool = False) -> dict[str, Any]:
        infos = contract.info_dict(self._infos, mask, copy=copy)
        infos["track"], infos["_track"] = self._labels[self._track_of], mask
        return infos
