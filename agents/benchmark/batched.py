"""The benchmark's batched path: N episodes of one agent stepped together on the native vector env.

:func:`batch_agent` turns a loaded agent into a *batch agent*: N copies of it, one per
sub-environment, stepped by one call on an ``(N, obs)`` array (``act(obs, active)``; ``reset(mask)``
forgets the episodes of ``mask``). Each is the same controller as the agent it comes from:

* the open-loop agents (``replay``, ``zv``, ``zvd``, ``direct_zv``, ``direct_zvd``) as N copies of
  the agent, one per row (:class:`BatchedCopies`): bitwise the same actions;
* a trained policy (:class:`~agents.learning.sb3_agent.SB3Agent`): its normalisation and its compiled
  policy on the batch (:meth:`~agents.learning.sb3_agent.SB3Agent.act_batch`): bitwise the same;
* the LQR: :class:`~agents.classical.lqr_kernel.BatchedLQR`, the same commands to about 1e-13
  before their float32 cast;
* a residual (:class:`~agents.learning.residual.ResidualAgent`, its clock read through
  :func:`~agents.learning.residual.clock_rate_of`) and a clock schedule
  (:class:`~agents.learning.clock_schedule.ScheduledAgent`): the batch of their reference and of
  their policy, combined as they combine them.

:func:`run_batched` then runs the episodes of ``seeds`` on one
:class:`~crane_env.envs.crane_wind_vector.CraneWindVectorEnv` (sub-environment ``i`` reset with
``seeds[i]``, which is bitwise the episode ``gymnasium.make(track.id).reset(seed=seeds[i])`` runs),
each until it ends, with the records :func:`agents.rollout.run_episode` gives.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from types import SimpleNamespace
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from crane_env.envs.crane_wind_vector import CraneWindVectorEnv

from ..base import Agent
from ..baselines import ZeroAgent
from ..classical.direct import DirectShapedAgent
from ..classical.lqr import LQRAgent
from ..classical.lqr_kernel import BatchedLQR
from ..classical.replay import ReplayAgent
from ..classical.shaping import ShapedReplayAgent
from ..learning.clock_schedule import schedule_rate
from ..learning.residual import N_JOINTS, clock_rate_of
from ..rollout import EpisodeRecord, EpisodeSamples, episode_record

__all__ = ["BatchAgent", "batch_agent", "run_batched"]


class BatchAgent(Protocol):
    """N controllers stepped together (the interface of :class:`~agents.classical.lqr_kernel.BatchedLQR`)."""

    num_envs: int

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Forget the episodes of the controllers in ``mask`` (bool (N,); None: all)."""

    def act(self, obs: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        """The actions (float32 (N, A)) for ``obs`` (N, D); rows not ``active`` are not read, their
        controllers keep their state and their actions are 0."""


def _mask(num: int, mask: np.ndarray | None) -> np.ndarray:
    return np.ones(num, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)


# --- the open-loop agents ---------------------------------------------------------------------------
class BatchedCopies:
    """N copies of a per-episode agent that acts on the observation alone (the open-loop agents), each
    stepped on its own row: the same code as one episode at a time, so the same actions bitwise. Their
    formulas (the pendulum period, the shapers, the direct transport's trim) exist once, in
    :mod:`agents.classical`; the episodes are still stepped as one batch."""

    def __init__(self, agent: Agent, num_envs: int) -> None:
        self.num_envs = num_envs
        self.agents = [copy.deepcopy(agent) for _ in range(num_envs)]
        for a in self.agents:
            a.reset()

    def reset(self, mask: np.ndarray | None = None) -> None:
        for i in np.flatnonzero(_mask(self.num_envs, mask)):
            self.agents[i].reset()

    def act(self, obs: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        out = np.zeros((self.num_envs, 4), dtype=np.float32)
        for i in np.flatnonzero(_mask(self.num_envs, active)):
            out[i] = self.agents[i].act(obs[i], {})  # acts on the observation alone
        return out


def _check(actions: np.ndarray) -> np.ndarray:
    """:func:`agents.base.check_action` over rows: float32, clipped; ValueError if one is not finite."""
    a = np.asarray(actions, dtype=np.float32)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action: must be finite, got {a.tolist()}")
    return np.clip(a, -1.0, 1.0)


# --- trained policies, residuals, schedules ------------------------------------------------------
class BatchedPolicy:
    """:class:`~agents.learning.sb3_agent.SB3Agent` over N episodes (stateless): its
    :meth:`~agents.learning.sb3_agent.SB3Agent.act_batch` on the active rows, clipped to [−1, 1]."""

    def __init__(self, policy: Any, num_envs: int) -> None:
        self.policy, self.num_envs = policy, num_envs
        self.size = int(np.prod(policy.model.action_space.shape))

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Stateless: nothing to forget."""

    def act(self, obs: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        out = np.zeros((self.num_envs, self.size), dtype=np.float32)
        rows = np.flatnonzero(_mask(self.num_envs, active))
        if len(rows):
            out[rows] = np.clip(self.policy.act_batch(np.asarray(obs)[rows]), -1.0, 1.0)
        return out


class BatchedResidual:
    """:class:`~agents.learning.residual.ResidualAgent` over N episodes: the batched reference plus the
    scaled batched policy; with ``clock > 0`` the policy's fifth entry sets each reference's clock
    rate before it acts (:func:`~agents.learning.residual.clock_rate_of`)."""

    def __init__(
        self, reference: BatchAgent, policy: BatchAgent, scale: float, clock: float, base: float = 1.0
    ) -> None:
        if clock > 0 and not isinstance(reference, BatchedLQR):
            raise ValueError("clock: a clocked residual needs the compiled LQR as its reference")
        self.reference, self.policy, self.scale, self.clock = reference, policy, float(scale), float(clock)
        self.base = float(base)  # the reference's own clock rate, about which the policy sets it
        self.num_envs = reference.num_envs

    def reset(self, mask: np.ndarray | None = None) -> None:
        self.reference.reset(mask)
        self.policy.reset(mask)

    def act(self, obs: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        run = _mask(self.num_envs, active)
        correction = self.policy.act(obs, run)
        if self.clock > 0:
            assert isinstance(self.reference, BatchedLQR)
            rates = self.reference.clock_rate
            rates[run] = clock_rate_of(correction[run], self.clock, self.base)
            self.reference.set_clock_rate(rates)
        ref = self.reference.act(obs, run)
        out = _check(ref + self.scale * correction[:, :N_JOINTS])
        out[~run] = 0.0
        return out


class BatchedSchedule:
    """:class:`~agents.learning.clock_schedule.ScheduledAgent` over N episodes: at each episode's first
    step (and every ``period`` steps) the batched policy sets that row's reference clock rate."""

    def __init__(
        self, reference: BatchedLQR, policy: BatchAgent, base: float, clock: float, period: int
    ) -> None:
        self.reference, self.policy = reference, policy
        self.base, self.clock, self.period = float(base), float(clock), int(period)
        self.num_envs = reference.num_envs
        self.steps = np.zeros(self.num_envs, dtype=np.int64)

    def reset(self, mask: np.ndarray | None = None) -> None:
        m = _mask(self.num_envs, mask)
        self.reference.reset(m)
        self.policy.reset(m)
        self.steps[m] = 0

    def act(self, obs: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        run = _mask(self.num_envs, active)
        decide = run & (self.steps == 0)
        if self.period > 0:
            decide |= run & (self.steps % self.period == 0)
        if decide.any():
            a = self.policy.act(obs, decide)
            rates = self.reference.clock_rate
            for i in np.flatnonzero(decide):
                rates[i] = schedule_rate(a[i], self.base, self.clock)
            self.reference.set_clock_rate(rates)
        self.steps[run] += 1
        return self.reference.act(obs, run)


def batch_agent(agent: Agent, num_envs: int) -> BatchAgent | None:
    """``num_envs`` copies of ``agent`` as one batch agent (module docstring), or None for an agent the
    batched path does not know (it then runs one episode at a time). Exact types only: a subclass may
    act otherwise."""
    kind = type(agent)
    if kind is LQRAgent:
        return BatchedLQR(agent.config, num_envs)  # type: ignore[attr-defined]
    if kind in (ZeroAgent, ReplayAgent, ShapedReplayAgent, DirectShapedAgent):
        return BatchedCopies(agent, num_envs)
    module = kind.__module__
    if module == "agents.learning.sb3_agent" and kind.__name__ == "SB3Agent":
        return BatchedPolicy(agent, num_envs)
    if module == "agents.learning.residual" and kind.__name__ == "ResidualAgent":
        reference = batch_agent(agent.reference, num_envs)  # type: ignore[attr-defined]
        policy = batch_agent(agent.policy, num_envs)  # type: ignore[attr-defined]
        clock = float(agent.clock)  # type: ignore[attr-defined]
        if reference is None or policy is None or (clock > 0 and not isinstance(reference, BatchedLQR)):
            return None
        base = float(getattr(agent, "base_rate", 1.0))
        return BatchedResidual(reference, policy, agent.scale, clock, base)  # type: ignore[attr-defined]
    if module == "agents.learning.clock_schedule" and kind.__name__ == "ScheduledAgent":
        reference = batch_agent(agent.reference, num_envs)  # type: ignore[attr-defined]
        policy = batch_agent(agent.policy, num_envs)  # type: ignore[attr-defined]
        if not isinstance(reference, BatchedLQR) or policy is None:
            return None
        s = agent  # type: Any
        return BatchedSchedule(reference, policy, s.base_rate, s.clock, s.period)
    return None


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
