"""Running agents on tracks: every agent on the same episodes of every track, on all cores with a
progress bar. One episode is :func:`agents.rollout.run_episode` (re-exported here); the agents the
batched path knows run up to :data:`BATCH_SIZE` episodes at once on the native vector env, with the
same records (:mod:`.batched`).

An episode is ``gymnasium.make(track.id)`` reset with ``seed``; the agent acts on the observation
(``act(obs, info)``: the info is passed for logging only). The metrics (:mod:`crane_env.metrics`,
docs/model.md §8) come from the true state in ``info`` at every 0.1 s step, the reset included.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

import gymnasium as gym

import crane_env  # noqa: F401  (registers the tracks)
from crane_env.envs.tracks import Track

from ..base import Agent, batch_agent
from ..classical.lqr import LQR_PRESETS, LQRConfig
from ..classical.lqr_kernel import BATCHED_PRESETS, BatchedLQR
from ..registry import load_agent
from ..rollout import EpisodeRecord, EpisodeSamples, run_episode
from .batched import run_batched

__all__ = [
    "BATCHED_LQR",
    "BATCH_SIZE",
    "EpisodeRecord",
    "EpisodeSamples",
    "run",
    "run_episode",
    "run_episodes_batched",
]

#: The registry's names that :func:`run` steps as one compiled batch per chunk of seeds
#: (:func:`run_episodes_batched`), and their :data:`~agents.classical.lqr.LQR_PRESETS`.
BATCHED_LQR = BATCHED_PRESETS


def run_episodes_batched(
    env_id: str,
    config: LQRConfig,
    seeds: Sequence[int],
    *,
    track: str,
    agent_name: str,
    env_kwargs: Mapping[str, Any] | None = None,
) -> list[EpisodeRecord]:
    """:func:`run_episode` of the LQR ``config`` on ``gymnasium.make(env_id, **env_kwargs)`` for every
    seed at once: :func:`.batched.run_batched` of the compiled batch
    (:class:`agents.classical.lqr_kernel.BatchedLQR`, the same commands as
    :class:`agents.classical.lqr.LQRAgent`'s to about 1e-13 before their float32 cast). The records
    are in the order of ``seeds``."""
    return run_batched(
        env_id,
        BatchedLQR(config, len(seeds)),
        seeds,
        track=track,
        agent_name=agent_name,
        env_kwargs=env_kwargs,
    )


#: Episodes of one agent and track stepped together at most (the batched path's chunks): enough for
#: the per-step Python work to be small beside the batch's, few enough for both cores to get chunks.
BATCH_SIZE = 64


# --- many episodes, in parallel ------------------------------------------------------------------
_AGENTS: dict[str, Agent] = {}  # per worker process: each agent loaded once


def _worker_init() -> None:
    # one process per core: keep each process to one thread (torch, BLAS), or they fight for the cores
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # torch only comes with the train extra
        pass


def _run_chunk(
    agent_spec: str,
    track: Track,
    seeds: Sequence[int],
    loader: Callable[[str], Agent],
    env_kwargs: Mapping[str, Any],
    batched: bool = False,
    registry: bool = False,
) -> list[EpisodeRecord]:
    if batched and registry and agent_spec in BATCHED_LQR:  # the registry's preset: no Python agent needed
        config = LQR_PRESETS[BATCHED_LQR[agent_spec]]
        return run_episodes_batched(
            track.id, config, seeds, track=track.name, agent_name=agent_spec, env_kwargs=env_kwargs
        )
    key = f"{loader!r}:{agent_spec}"
    if key not in _AGENTS:
        _AGENTS[key] = loader(agent_spec)
    agent = _AGENTS[key]
    if batched and (group := batch_agent(agent, len(seeds))) is not None:
        return run_batched(
            track.id, group, seeds, track=track.name, agent_name=agent_spec, env_kwargs=env_kwargs
        )
    env = gym.make(track.id, **dict(env_kwargs))
    try:
        return [run_episode(env, agent, s, track=track.name, agent_name=agent_spec) for s in seeds]
    finally:
        env.close()


def run(
    agents: Sequence[str],
    tracks: Sequence[Track],
    seeds: Sequence[int],
    *,
    workers: int | None = None,
    progress: bool = True,
    loader: Callable[[str], Agent] | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    batched: bool = True,
) -> list[EpisodeRecord]:
    """Run every agent on every track's episodes ``seeds`` (the same episodes for every agent).

    Args:
        agents: names or run folders for :func:`agents.load_agent` (each process loads each once); a
            name given twice runs once, as a track given twice does in :func:`.resolve_tracks`.
        tracks: the tracks.
        seeds: the reset seeds, the same on every track.
        workers: processes (default: one per core; 1 runs in this process).
        progress: show a tqdm bar over episodes.
        loader: how to load an agent from its name (default :func:`agents.load_agent`; must be
            picklable when ``workers > 1``).
        env_kwargs: options on top of every track's (e.g. a sweep trial's wind level).
        batched: every agent with a batch form (:func:`agents.base.batch_agent`: the classical
            controllers, the trained policies, their residuals and clock schedules, and any agent
            whose class defines ``batched``, whatever the loader) runs each chunk of seeds (up to :data:`BATCH_SIZE`) as one batch on the native
            vector env (:func:`.batched.run_batched`), with the same records (the LQR's to the
            compiled kernel's rounding); any other agent, or all with False, one episode at a time.

    Returns:
        the records, ordered by track, agent, then seed.
    """
    if not agents or not tracks or not seeds:
        raise ValueError("run: needs at least one agent, track and seed")
    registry = loader is None  # the registry's LQR presets need no Python agent loaded
    agents = list(dict.fromkeys(agents))  # twice would run each episode twice into one row
    if loader is None:
        loader = load_agent
    kwargs = dict(env_kwargs or {})
    n_workers = max(1, workers if workers is not None else (os.cpu_count() or 1))
    # chunks small enough to balance the cores, large enough that loading an agent is rare; batched,
    # equal chunks of at most BATCH_SIZE (each job then has a whole batch's worth of episodes)
    chunk = max(1, math.ceil(len(seeds) / (4 * n_workers)))
    if batched:
        chunk = math.ceil(len(seeds) / math.ceil(len(seeds) / BATCH_SIZE))
    jobs = [
        (a, t, list(seeds[i : i + chunk]))
        for t in tracks
        for a in agents
        for i in range(0, len(seeds), chunk)
    ]
    bar = _progress(len(agents) * len(tracks) * len(seeds), progress)
    done: dict[int, list[EpisodeRecord]] = {}
    try:
        if n_workers == 1:
            for k, (a, t, s) in enumerate(jobs):
                bar.set_postfix_str(f"{a} / {t.name}", refresh=False)
                done[k] = _run_chunk(a, t, s, loader, kwargs, batched, registry)
                bar.update(len(s))
        else:
            with ProcessPoolExecutor(n_workers, initializer=_worker_init) as pool:
                futures = {
                    pool.submit(_run_chunk, a, t, s, loader, kwargs, batched, registry): k
                    for k, (a, t, s) in enumerate(jobs)
                }
                for f in as_completed(futures):
                    k = futures[f]
                    done[k] = f.result()
                    bar.set_postfix_str(f"{jobs[k][0]} / {jobs[k][1].name}", refresh=False)
                    bar.update(len(jobs[k][2]))
    finally:
        bar.close()
    return [r for k in range(len(jobs)) for r in done[k]]


class _NoBar:
    def set_postfix_str(self, *args: Any, **kwargs: Any) -> None: ...
    def update(self, n: int = 1) -> None: ...
    def close(self) -> None: ...


def _progress(total: int, enabled: bool) -> Any:
    if not enabled:
        return _NoBar()
    try:
        from tqdm.auto import tqdm
    except ImportError:  # tqdm is in the plot/test extras only
        return _NoBar()
    return tqdm(total=total, desc="episodes", unit="ep", dynamic_ncols=True)
