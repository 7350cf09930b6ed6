"""The benchmark's batched path: N episodes of one agent stepped together on the native vector env.

:func:`batch_agent` turns a loaded agent into a *batch agent*: N copies of it, one per
sub-environment, stepped by one call on an ``(N, obs)`` array (``act(obs, active)``; ``reset(mask)``
forgets the episodes of ``mask``). Each is the same controller as the agent it comes from:

* the open-loop agents (``replay``, ``zv``, ``zvd``, ``direct_zv``, ``direct_zvd``) as numpy over the
  batch, the same floating-point operations in the same order: bitwise the same actions;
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

import math
from collections.abc import Mapping, Sequence
from types import SimpleNamespace
from typing import Any, Protocol

import numpy as np

from crane_env.envs.contract import OBSERVATION

from ..base import Agent
from ..classical.direct import _TRIM_TIME, OBS_JOINT_ERROR, DirectShapedAgent
from ..classical.lqr import LQRAgent
from ..classical.lqr_kernel import BatchedLQR
from ..classical.replay import ReplayAgent
from ..classical.shaping import SHAPER_PLANE, ShapedReplayAgent, shaper_impulses
from ..rollout import EpisodeRecord, EpisodeSamples, episode_record

__all__ = ["BatchAgent", "batch_agent", "run_batched"]

_LOAD = OBSERVATION.slice("load")  # mass, length, width, height, attach_height, drag coefficient
_ROPE = OBSERVATION.index("winch")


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
def _pendulum_periods(rope: np.ndarray, obs: np.ndarray, gravity: float) -> np.ndarray:
    """:func:`agents.classical.shaping.pendulum_period` (radial plane) of each row's observed load at
    its rope length ``rope`` (m, (n,)), with the same operations in the same order (s, (n,))."""
    assert SHAPER_PLANE == "radial"
    load = obs[:, _LOAD].astype(np.float64)
    m, a, c, h = load[:, 0], load[:, 1], load[:, 3], load[:, 4]
    if not (np.all(np.isfinite(rope)) and np.all(rope > 0)):
        raise ValueError(f"rope_length: must be a finite number > 0 (m), got {rope.tolist()}")
    j = m / 12.0 * (a * a + c * c)  # LoadParams.inertia's Jyy
    L, g = rope, float(gravity)
    m11, m12, m22 = m * L * L, m * L * h, m * h * h + j
    k11, k22 = m * g * L, m * g * h
    aa = m11 * m22 - m12 * m12
    b = k11 * m22 + k22 * m11
    cc = k11 * k22
    root = np.sqrt(np.maximum(b * b - 4.0 * aa * cc, 0.0))
    lams = (2.0 * cc / (b + root), (b + root) / (2.0 * aa))
    effective = []
    for lam in lams:
        x1, x2 = k22 - lam * m22, lam * m12
        gen_mass = m11 * x1 * x1 + 2.0 * m12 * x1 * x2 + m22 * x2 * x2
        # Python's ** 2 is libm's pow, which can differ from x * x in the last bit
        square = np.array([v**2 for v in (m * L * x1 + m * h * x2).tolist()])
        effective.append(square / gen_mass)
    with np.errstate(invalid="ignore", divide="ignore"):
        period = np.where(
            effective[1] > effective[0], 2.0 * math.pi / np.sqrt(lams[1]), 2.0 * math.pi / np.sqrt(lams[0])
        )
    return np.where(h == 0.0, 2.0 * math.pi * np.sqrt(L / g), period)


class _Shaper:
    """:class:`agents.classical.shaping.OnlineShaper` over a batch: each row's command history and the
    shaped command for each row's period."""

    def __init__(self, kind: str, control_period: float, damping: float, num: int) -> None:
        self.kind, self.dt = kind, float(control_period)
        _, self.amplitudes = shaper_impulses(kind, 1.0, damping)  # independent of the period
        self.root = math.sqrt(1.0 - damping * damping)
        self.history = np.zeros((num, 1024, 4))
        self.count = np.zeros(num, dtype=np.int64)

    def reset(self, rows: np.ndarray) -> None:
        self.count[rows] = 0

    def delays(self, period: np.ndarray) -> np.ndarray:
        """(n, impulses) whole control periods, as OnlineShaper.delays_and_amplitudes."""
        if not (np.all(np.isfinite(period)) and np.all(period > 0)):
            raise ValueError(f"period: must be a finite number > 0 (s), got {period.tolist()}")
        half = 0.5 * period / self.root
        times = [np.zeros_like(half), half] + ([2.0 * half] if self.kind == "zvd" else [])
        return np.stack([np.floor(t / self.dt + 0.5).astype(np.int64) for t in times], axis=1)

    def step(self, rows: np.ndarray, command: np.ndarray, period: np.ndarray) -> np.ndarray:
        """Append ``command`` (n, 4) to the histories of ``rows`` and return their shaped commands."""
        k = self.count[rows]
        if k.max(initial=0) >= self.history.shape[1]:
            grown = np.zeros((self.history.shape[0], 2 * self.history.shape[1], 4))
            grown[:, : self.history.shape[1]] = self.history
            self.history = grown
        self.history[rows, k] = command
        self.count[rows] = k + 1
        delays = self.delays(period)
        out = np.zeros((len(rows), 4))
        for i, amp in enumerate(self.amplitudes):
            back = k - delays[:, i]
            ok = back >= 0
            out[ok] += amp * self.history[rows[ok], back[ok]]
        return out


class BatchedReplay:
    """:class:`~agents.classical.replay.ReplayAgent` over N episodes."""

    def __init__(self, agent: ReplayAgent, num_envs: int) -> None:
        self.num_envs, self.commands = num_envs, np.asarray(agent.commands, dtype=np.float32)
        self.steps = np.zeros(num_envs, dtype=np.int64)

    def reset(self, mask: np.ndarray | None = None) -> None:
        self.steps[_mask(self.num_envs, mask)] = 0

    def commands_at(self, rows: np.ndarray) -> np.ndarray:
        """The replay's commands (float32 (n, 4)) of ``rows`` this step, their clocks advanced."""
        k = self.steps[rows]
        out = np.zeros((len(rows), 4), dtype=np.float32)
        playing = k < len(self.commands)
        out[playing] = np.clip(self.commands[k[playing]], -1.0, 1.0)
        self.steps[rows] = k + 1
        return out

    def act(self, obs: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        out = np.zeros((self.num_envs, 4), dtype=np.float32)
        rows = np.flatnonzero(_mask(self.num_envs, active))
        out[rows] = self.commands_at(rows)
        return out


class BatchedShapedReplay:
    """:class:`~agents.classical.shaping.ShapedReplayAgent` over N episodes."""

    def __init__(self, agent: ShapedReplayAgent, num_envs: int) -> None:
        self.num_envs, self.gravity = num_envs, float(agent.crane.gravity)
        self.source = BatchedReplay(agent._source, num_envs)
        shaper = agent._shaper
        self.shaper = _Shaper(shaper.kind, shaper.control_period, shaper.damping, num_envs)

    def reset(self, mask: np.ndarray | None = None) -> None:
        m = _mask(self.num_envs, mask)
        self.source.reset(m)
        self.shaper.reset(m)

    def act(self, obs: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        out = np.zeros((self.num_envs, 4), dtype=np.float32)
        rows = np.flatnonzero(_mask(self.num_envs, active))
        if len(rows):
            o = np.asarray(obs)[rows]
            unshaped = self.source.commands_at(rows).astype(np.float64)
            period = _pendulum_periods(o[:, _ROPE].astype(np.float64), o, self.gravity)
            out[rows] = _check(self.shaper.step(rows, unshaped, period))
        return out


class BatchedDirect:
    """:class:`~agents.classical.direct.DirectShapedAgent` over N episodes (each episode's plan made by
    the agent's own ``_plan`` on its first observation)."""

    def __init__(self, agent: DirectShapedAgent, num_envs: int) -> None:
        self.agent, self.num_envs = agent, num_envs
        self.gravity = float(agent.crane.gravity)
        self.speeds = np.asarray(agent.crane.max_speeds)
        shaper = agent.shaper
        self.shaper = _Shaper(shaper.kind, shaper.control_period, shaper.damping, num_envs)
        self.plans: list[np.ndarray | None] = [None] * num_envs
        self.steps = np.zeros(num_envs, dtype=np.int64)

    def reset(self, mask: np.ndarray | None = None) -> None:
        m = _mask(self.num_envs, mask)
        self.shaper.reset(m)
        self.steps[m] = 0
        for i in np.flatnonzero(m):
            self.plans[i] = None

    def act(self, obs: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        out = np.zeros((self.num_envs, 4), dtype=np.float32)
        rows = np.flatnonzero(_mask(self.num_envs, active))
        if not len(rows):
            return out
        o = np.asarray(obs, dtype=np.float64)[rows]
        error = o[:, OBS_JOINT_ERROR]
        k = self.steps[rows]
        command = np.zeros((len(rows), 4))
        lengths = np.zeros(len(rows), dtype=np.int64)
        for j, i in enumerate(rows):
            plan = self.plans[i]
            if plan is None:
                plan = self.plans[i] = self.agent._plan(error[j])
            lengths[j] = len(plan)
            if k[j] < len(plan):
                command[j] = plan[k[j]]
        self.steps[rows] = k + 1
        period = _pendulum_periods(o[:, _ROPE], o, self.gravity)
        shaped = self.shaper.step(rows, command, period)
        trim = k >= lengths + self.shaper.delays(period).max(axis=1)
        shaped[trim] = -error[trim] / (_TRIM_TIME * self.speeds)
        out[rows] = _check(shaped)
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
        from ..learning.residual import N_JOINTS, clock_rate_of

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
        from ..learning.clock_schedule import schedule_rate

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
        config = agent.config  # type: ignore[attr-defined]
        return None if config.rocking is None else BatchedLQR(config, num_envs)
    if kind is ReplayAgent:
        return BatchedReplay(agent, num_envs)  # type: ignore[arg-type]
    if kind is ShapedReplayAgent:
        return BatchedShapedReplay(agent, num_envs)  # type: ignore[arg-type]
    if kind is DirectShapedAgent:
        return BatchedDirect(agent, num_envs)  # type: ignore[arg-type]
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
    import gymnasium as gym

    from crane_env.envs.crane_wind_vector import CraneWindVectorEnv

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
