"""A clock schedule: an RL policy that chooses how fast a classical controller's reference plan runs.

The classical controller (a reference with a ``clock_rate``, the LQR) does all of the anti-sway
control; the policy only sets its clock, ``clock_rate = base + clock · a`` with ``a`` in [−1, 1] and
``base`` the reference's own rate (``lqr_fast``: 1.1). It decides once per episode from the first
observation (``period`` 0), or every ``period`` control steps, and the rate holds in between.

Why this design: the per-step clocked residual (:mod:`agents.learning.residual`) learned nothing
the constant ``lqr_fast`` does not do, and the env's reward does not rank the rates as the strict
metrics do (``experiments/lqr_variants.py`` prints both: the mean return keeps rising with the rate
where the median settle excess does not). A first trial rewarded by the time C spent outside the
settle radius was dropped (not kept): that counts an arrival that overshoots and comes back nearly
as good as one that stays. So the schedule is trained on
the benchmark's own quantity: the reward of an episode is minus its settle time t_s (s,
:func:`schedule_reward`, from :func:`crane_env.metrics.episode_metrics`), given at the episode's end.

With ``paired`` the reward is the schedule's advantage over the reference on the same episode:
its −t_s less the reference's own −t_s at its base rate on a twin of the episode (a deep copy of
the environment just after the reset: the same task, load, wind and sensor noise). Why: most of an
episode's settle time comes from its draw (the move's length, the gusts), which the policy cannot
change and, for the gusts, not even see; the rate changes it by about a second. Subtracting the
reference on the same draw (common random numbers) leaves the rate's own effect, at the price of a
second episode per decision. 0 is the reference; the units stay seconds. Measured (README,
Generalist RL): the paired schedules learned other rates and tied the unpaired ones on selection
seeds.

The reward is computed from ``info`` (the true state), as any reward is; the policy and the reference
act on the observation alone.

* :class:`ClockScheduleEnv`: the training wrapper (one environment, rl-zoo3's ``env_wrapper``);
* :class:`ScheduledAgent`: the same at evaluation, behind the :class:`~agents.base.Agent` interface.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from crane_env.metrics import EpisodeMetrics

from .. import classical
from ..base import Agent, BatchAgent, active_rows, batch_agent, check_action
from ..classical.lqr_kernel import BatchedLQR
from ..rollout import EpisodeSamples

__all__ = [
    "SCHEDULE_WRAPPER",
    "BatchedSchedule",
    "ClockScheduleEnv",
    "ScheduledAgent",
    "check_schedule",
    "schedule_decides",
    "schedule_rate",
    "schedule_reward",
]

#: rl-zoo3's ``env_wrapper`` entry for the schedule (``agents.learning.training.schedule_of``).
SCHEDULE_WRAPPER = "agents.learning.clock_schedule.ClockScheduleEnv"


def schedule_rate(action: np.ndarray, base: float, clock: float) -> float:
    """The reference's clock rate for the policy's action (one entry, clipped to [−1, 1]):
    ``base + clock · a`` (reference steps per control step, -)."""
    a = np.asarray(action, dtype=np.float64).reshape(-1)
    if a.size != 1 or not np.isfinite(a[0]):
        raise ValueError(f"action: expected one finite number (the clock), got {a.tolist()}")
    return base + clock * float(np.clip(a[0], -1.0, 1.0))


def schedule_decides(steps: Any, period: int) -> Any:
    """Whether the policy sets the clock at a step, from the control steps already taken in the
    episode (an int or an array): at the first step, and every ``period`` steps with ``period`` > 0."""
    return steps == 0 if period == 0 else steps % period == 0


def schedule_reward(metrics: EpisodeMetrics) -> float:
    """The schedule's reward for a whole episode (s, < 0), from its strict metrics: minus the settle
    time t_s if it settled, else minus the scheduled end T_end (at least :data:`~crane_env.metrics.HOLD`
    worse than any settled episode, whose t_s ≤ T_end − hold)."""
    return -float(metrics.settle_time) if metrics.settled else -float(metrics.episode_end)


def check_schedule(reference: Any, clock: float, period: int) -> tuple[float, float, int]:
    """(base rate, clock, period), validated: the reference must have a ``base_clock_rate``; ``clock`` in
    (0, 1) and ``period`` ≥ 0 (control steps; 0 = once per episode), and every rate the policy can set,
    base ± clock, must be one the reference accepts (> 0). ValueError naming the field otherwise."""
    if not hasattr(reference, "base_clock_rate"):
        raise ValueError(
            f"reference: {getattr(reference, 'name', reference)!r} has no clock_rate to schedule"
        )
    if not (isinstance(clock, (int, float)) and math.isfinite(clock) and 0.0 < clock < 1.0):
        raise ValueError(f"clock: expected a number in (0, 1), got {clock!r}")
    if isinstance(period, bool) or not isinstance(period, (int, np.integer)) or period < 0:
        raise ValueError(
            f"period: expected an integer >= 0 (control steps; 0 = once per episode), got {period!r}"
        )
    base = float(reference.base_clock_rate)
    if base - clock <= 0:
        raise ValueError(f"clock: {clock} would stop or reverse the reference's clock (base rate {base})")
    try:  # the reference refuses a rate it cannot run
        reference.clock_rate = base + clock
    except ValueError as err:
        raise ValueError(f"clock: {clock} would take the reference past the rates it runs ({err})") from None
    reference.clock_rate = base
    return base, float(clock), int(period)


class ClockScheduleEnv(gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """The environment seen by a clock schedule: one step sets the reference's clock rate, then the
    reference drives ``period`` control steps (or to the episode's end).

    Observation: the wrapped environment's, at the decision. Action: one entry in [−1, 1], the clock
    (module docstring). Reward (s): 0, except at the step that ends the episode, where it is
    :func:`schedule_reward` of the episode's strict metrics (minus t_s, or minus T_end if it did not
    settle; < 0), less, with ``paired``, the reference's own on a twin of the episode (> 0: the
    schedule settled sooner). ``info`` is the last control step's, plus ``control_steps`` (how many
    this step took) and, with ``paired``, ``reference_reward``. :attr:`control_steps_total` counts every
    control step since construction, the twins' included (the env-steps of a training run). A step
    after the episode ended does what the wrapped environment does: it warns and returns the last
    observation with reward 0 and ``control_steps`` 0, changing nothing (a NaN clock is still refused).

    Args:
        env: a CraneWind environment or ``CraneWindMixture-v0`` (anything with ``options`` and the
            CraneWind ``info``).
        reference: name of the classical reference for :func:`agents.classical.make` (e.g.
            ``"lqr_fast"``).
        clock: the policy's authority over the rate (-, in (0, 1)).
        period: control steps per decision (0: one decision per episode, at the reset).
        paired: reward the advantage over the reference at its base rate on a twin of each episode
            (module docstring).

    Raises:
        ValueError: naming ``reference``, ``clock``, ``period`` (see :func:`check_schedule`) or
            ``paired`` (not a bool).
    """

    def __init__(
        self, env: gym.Env, reference: str, clock: float, period: int = 0, paired: bool = False
    ) -> None:
        super().__init__(env)
        if not isinstance(paired, bool):
            raise ValueError(f"paired: expected True or False, got {paired!r}")
        self.reference_name = reference
        self.reference = classical.make(reference, field="reference")
        self.base_rate, self.clock, self.period = check_schedule(self.reference, clock, period)
        self.paired = paired
        self._reference_reward = 0.0
        self.action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        self.control_steps_total = 0
        self._obs: np.ndarray | None = None
        self._info: dict[str, Any] = {}
        self._samples: EpisodeSamples | None = None
        self._ended: tuple[bool, bool] | None = None  # (terminated, truncated) once the episode ended

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        if self.paired:
            self._reference_reward = self._reference_on_twin(obs, info)
        self.reference.reset()
        self._obs, self._info = obs, info
        self._samples = EpisodeSamples(info)
        self._ended = None
        return obs, info

    def _reference_on_twin(self, obs: np.ndarray, info: dict[str, Any]) -> float:
        """The reference's :func:`schedule_reward` at its base rate on a deep copy of the environment
        as it is now, just reset: the same episode (the copy carries the random streams)."""
        twin = copy.deepcopy(self.env)
        self.reference.reset()
        self.reference.clock_rate = self.base_rate  # type: ignore[attr-defined]
        samples = EpisodeSamples(info)
        self._drive(twin, obs, info, samples, 0)
        reward = schedule_reward(samples.metrics(twin.unwrapped.options))  # type: ignore[attr-defined]
        twin.close()
        return reward

    def _drive(
        self, env: gym.Env, obs: np.ndarray, info: dict[str, Any], samples: EpisodeSamples, limit: int
    ) -> tuple[np.ndarray, dict[str, Any], bool, bool, int]:
        """The reference drives ``env`` from (obs, info) for ``limit`` control steps (0: to the
        episode's end), each step's ``info`` added to ``samples``: (obs, info, terminated, truncated,
        steps)."""
        terminated = truncated = False
        steps = 0
        while not (terminated or truncated) and (limit == 0 or steps < limit):
            obs, _, terminated, truncated, info = env.step(self.reference.act(obs, info))
            steps += 1
            samples.add(info)
        self.control_steps_total += steps
        return obs, info, terminated, truncated, steps

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        samples = self._samples
        if self._obs is None or samples is None:
            raise RuntimeError("ClockScheduleEnv: reset() before step()")
        rate = schedule_rate(action, self.base_rate, self.clock)  # a bad action is refused first
        if self._ended is not None:
            # as the wrapped env does: warn, reward 0, and leave the ended episode (its samples, the
            # reference, the step count) as it is
            gym.logger.warn(
                "step() called after the episode ended (terminated or truncated); call reset(). "
                "The state is left unchanged and the reward is 0."
            )
            terminated, truncated = self._ended
            late: dict[str, Any] = {**copy.deepcopy(self._info), "control_steps": 0}
            if self.paired:
                late["reference_reward"] = self._reference_reward
            return self._obs.copy(), 0.0, terminated, truncated, late
        self.reference.clock_rate = rate  # type: ignore[attr-defined]
        reward = 0.0
        obs, info, terminated, truncated, steps = self._drive(
            self.env, self._obs, self._info, samples, self.period
        )
        if terminated or truncated:  # the episode's reward, all at its end
            reward = schedule_reward(samples.metrics(self.env.unwrapped.options))  # type: ignore[attr-defined]
            reward -= self._reference_reward  # 0 unless paired
            self._ended = (terminated, truncated)
        self._obs, self._info = obs, info
        extra: dict[str, Any] = {"control_steps": steps}
        if self.paired:
            extra["reference_reward"] = self._reference_reward
        return obs, reward, terminated, truncated, {**info, **extra}


class ScheduledAgent:
    """A reference agent whose clock a trained policy sets (the evaluation twin of
    :class:`ClockScheduleEnv`): at the first step of an episode and every ``period`` steps after it,
    ``policy.act(obs)`` gives the clock; the reference's command is the action.

    Args:
        reference: the reference agent (with a ``clock_rate``); policy: the trained schedule (one action
        entry); clock, period: as :class:`ClockScheduleEnv`; name: the agent's name in tables.
    """

    def __init__(self, reference: Agent, policy: Agent, clock: float, period: int, name: str) -> None:
        self.reference, self.policy, self.name = reference, policy, name
        self.base_rate, self.clock, self.period = check_schedule(reference, clock, period)
        self._steps = 0

    def reset(self) -> None:
        self.reference.reset()
        self.policy.reset()
        self._steps = 0

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        if schedule_decides(self._steps, self.period):
            rate = schedule_rate(self.policy.act(obs, info), self.base_rate, self.clock)
            self.reference.clock_rate = rate  # type: ignore[attr-defined]
        self._steps += 1
        return check_action(self.reference.act(obs, info))

    def batched(self, num_envs: int) -> BatchedSchedule | None:
        """The batch form (:func:`agents.base.batch_agent`): :class:`BatchedSchedule`; None unless the
        reference's batch form is the compiled LQR and the policy has one."""
        reference = batch_agent(self.reference, num_envs)
        policy = batch_agent(self.policy, num_envs)
        if not isinstance(reference, BatchedLQR) or policy is None:
            return None
        return BatchedSchedule(reference, policy, self.base_rate, self.clock, self.period)


class BatchedSchedule:
    """:class:`ScheduledAgent` over N episodes: where :func:`schedule_decides`, the batched policy sets
    that row's reference clock rate (:func:`schedule_rate`)."""

    def __init__(
        self, reference: BatchedLQR, policy: BatchAgent, base: float, clock: float, period: int
    ) -> None:
        self.reference, self.policy = reference, policy
        self.base, self.clock, self.period = float(base), float(clock), int(period)
        self.num_envs = reference.num_envs
        self.steps = np.zeros(self.num_envs, dtype=np.int64)

    def reset(self, mask: np.ndarray | None = None) -> None:
        m = active_rows(self.num_envs, mask)
        self.reference.reset(m)
        self.policy.reset(m)
        self.steps[m] = 0

    def act(self, obs: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        run = active_rows(self.num_envs, active)
        decide = run & schedule_decides(self.steps, self.period)
        if decide.any():
            a = self.policy.act(obs, decide)
            rates = self.reference.clock_rate
            for i in np.flatnonzero(decide):
                rates[i] = schedule_rate(a[i], self.base, self.clock)
            self.reference.set_clock_rate(rates)
        self.steps[run] += 1
        return self.reference.act(obs, run)
