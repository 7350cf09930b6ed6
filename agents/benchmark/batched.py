"""The benchmark's batched path: N episodes of one agent stepped together on the native vector env.

An agent with a batch form (:func:`agents.base.batch_agent`: its class's ``batched(num_envs)``) is N
copies of it, one per sub-environment, stepped by one call on an ``(N, obs)`` array. Each is the same
controller as the agent it comes from:

* the open-loop agents (``zero``, ``replay``, ``zv``, ``zvd``, ``direct_zv``, ``direct_zvd``) as N
  copies of the agent, one per row (:class:`agents.base.BatchedCopies`): bitwise the same actions;
* a trained policy (:class:`~agents.learning.sb3_agent.BatchedPolicy`): its normalisation and its
  compiled policy on the batch: bitwise the same;
* the LQR: :class:`~agents.classical.lqr_kernel.BatchedLQR`, the kernel the agent itself runs;
* a residual (:class:`~agents.learning.residual.BatchedResidual`) and a clock schedule
  (:class:`~agents.learning.clock_schedule.BatchedSchedule`): the batch forms of their reference and
  of their policy, combined by the same rule functions as one episode.

:func:`run_batched` then runs the episodes of ``seeds`` on one
:class:`~crane_env.envs.crane_wind_vector.CraneWindVectorEnv` (sub-environment ``i`` reset with
``seeds[i]``, which is bitwise the episode ``gymnasium.make(track.id).reset(seed=seeds[i])`` runs),
each until it ends, with the records :func:`agents.rollout.run_episode` gives.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import SimpleNamespace
from typing import Any

import gymnasium as gym
import numpy as np

from crane_env.envs.crane_wind_vector import CraneWindVectorEnv

from ..base import BatchAgent
from ..rollout import EpisodeRecord, EpisodeSamples, episode_record

__all__ = ["run_batched"]


# --- the episodes ------------------------------------------------------------------------------------
def run_batched(
    env_id: str,
    agent: BatchAgent,
    seeds: Sequence[int],
    *,
    track: str,
    agent_name: str,
    env_kwargs: Mapping[str, Any] | None = None,
) -> list[EpisodeRecord]:
    """:func:`agents.rollout.run_episode` of ``agent`` (a batch of ``len(seeds)``) on
    ``gymnasium.make(env_id, **env_kwargs)`` for every seed at once, on the native vector env (one
    numba thread: the benchmark's processes already use the cores). The records are in the order of
    ``seeds``; a sub-environment whose episode has ended idles (its rows inactive) until all have."""
    n = len(seeds)
    if agent.num_envs != n:
        raise ValueError(f"agent: a batch of {agent.num_envs} for {n} seeds")
    spec = gym.spec(env_id)
    if spec.vector_entry_point != _VECTOR_ENV:
        raise ValueError(f"env_id: {env_id!r} is not a CraneWind track (its vector env is not {_VECTOR_ENV})")
    kwargs = {**dict(spec.kwargs), **dict(env_kwargs or {})}
    if spec.max_episode_steps is not None:
        kwargs.setdefault("max_episode_steps", spec.max_episode_steps)
    venv = CraneWindVectorEnv(n, num_threads=1, **kwargs)
    try:
        obs, infos = venv.reset(seed=[int(s) for s in seeds])
        agent.reset()
        steps_max = venv.options.max_episode_steps
        times = np.zeros((steps_max + 1, n))
        coms = np.zeros((steps_max + 1, n, 3))
        sways = np.zeros((steps_max + 1, n))
        times[0], coms[0], sways[0] = infos["time"], infos["load_com"], infos["sway_angle"]
        samples = [EpisodeSamples({k: _row(infos[k], i) for k in _SAMPLED}) for i in range(n)]
        totals, steps = np.zeros(n), np.zeros(n, dtype=np.int64)
        active = np.ones(n, dtype=bool)
        episodes: list[Any] = [None] * n
        while active.any():
            actions = agent.act(obs, active)
            obs, rewards, terminated, truncated, infos = venv.step(actions)
            k = steps[active] + 1
            steps[active] = k
            totals[active] += rewards[active]
            times[k, active] = infos["time"][active]
            coms[k, active] = infos["load_com"][active]
            sways[k, active] = infos["sway_angle"][active]
            for e in np.flatnonzero(active):
                samples[e].failure = samples[e].failure or infos["failure"][e]
            ended = active & (terminated | truncated)
            for e in np.flatnonzero(ended):  # before the next step's auto-reset draws a new one
                episodes[e] = venv.episode(int(e))
            active &= ~ended
        records = []
        for i, seed in enumerate(seeds):
            s, m = samples[i], int(steps[i]) + 1
            s.times, s.coms, s.sways = list(times[:m, i]), list(coms[:m, i]), list(sways[:m, i])
            env = SimpleNamespace(unwrapped=SimpleNamespace(episode=episodes[i], options=venv.options))
            records.append(
                episode_record(env, s, track, agent_name, int(seed), int(steps[i]), float(totals[i]))
            )
        return records
    finally:
        venv.close()


_VECTOR_ENV = "crane_env.envs.crane_wind_vector:CraneWindVectorEnv"
_SAMPLED = ("time", "load_com", "sway_angle", "target", "time_bound", "failure")


def _row(value: Any, i: int) -> Any:
    v = value[i]
    return float(v) if isinstance(v, np.floating) else v
