"""A training-only reward wrapper whose return is minus the benchmark's settle time.

The strict benchmark (docs/model.md §8) ranks controllers by whether and when the load settles: the
settle time ``t_s`` is the earliest time from which the load's centre C stays within 0.10 m of the
target to the end of the episode. The env's own reward (a weighted sum of distance, sway and effort)
ranks controllers near the LQR differently (``docs/studies/clock-rates.md``), so a policy that
refines the LQR is trained on ``t_s`` itself, but at every step rather than once per episode:

* a step that ends with C outside the radius costs ``dt`` (s);
* a step that leaves the radius also pays back the time C had just spent inside it (s): that stay
  did not count towards settling;
* a step that ends the episode with a failure costs ``failure_penalty`` (s).

So the undiscounted return of an episode is exactly ``−t_s`` (to one control step; ``−T_end`` for an
episode that ends outside the radius), and ``−failure_penalty`` more for a failure. Rewarding the
time spent outside, without the payback, was tried for the clock schedules and dropped: it scores an
arrival that overshoots and comes back nearly as well as one that stays. Each term is known at the
step it is paid, so the credit is dense: an overshoot is charged when it happens.

The distance is the true one (``info["position_error"]``): a training reward may read the state, as
the env's reward does; the policy acts on the observation alone. ``env_weight`` > 0 adds that much
of the env's own reward. The env's reward and the benchmark's metrics are unchanged: this wraps the
training batch only. rl-zoo3's ``vec_env_wrapper`` key of a YAML block names it::

    vec_env_wrapper:
      - agents.learning.settle_reward.SettleTimeRewardVecEnv: {radius: 0.1, failure_penalty: 100.0}
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from crane_env.metrics import TOLERANCE

__all__ = ["SETTLE_WRAPPER", "SettleTimeRewardVecEnv", "settle_rewards"]

#: The name rl-zoo3's ``vec_env_wrapper`` key gives this wrapper.
SETTLE_WRAPPER = "agents.learning.settle_reward.SettleTimeRewardVecEnv"


def settle_rewards(
    distance: np.ndarray,
    inside_time: np.ndarray,
    failed: np.ndarray,
    dt: float,
    radius: float,
    failure_penalty: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One step's settle-time rewards (s, (N,)) and the updated time inside the radius (s, (N,)).

    Args:
        distance: |C − target| after the step (m, (N,)).
        inside_time: how long C had been inside the radius without a break before the step (s, (N,)).
        failed: the step ended the episode with a failure (bool, (N,)).
        dt: the control period (s); radius: the settle radius (m); failure_penalty: s.
    """
    outside = distance > radius
    rewards = np.where(outside, -dt - inside_time, 0.0)
    rewards = np.where(failed, -failure_penalty, rewards)
    inside_time = np.where(outside | failed, 0.0, inside_time + dt)
    return rewards, inside_time


class SettleTimeRewardVecEnv(VecEnvWrapper):
    """Replaces each sub-environment's reward by the settle-time reward of the module docstring.

    Put it outside VecMonitor (the episode returns logged stay the env's own) and inside
    VecNormalize. A sub-environment whose episode ends starts the next with no time inside. Reads
    the distances from the native batch's arrays (``batch_info`` of
    :class:`~crane_env.envs.sb3.CraneWindSB3VecEnv`), else from each info.

    Args:
        venv: the training batch.
        radius: the settle radius (m, > 0; the benchmark's, :data:`crane_env.metrics.TOLERANCE`).
        failure_penalty: the cost of a failure (s, ≥ 0; an episode lasts 90 s).
        env_weight: the weight of the env's own reward added (≥ 0; 0: the settle time alone).
        weight: the settle-time reward's weight (≥ 0; 1; an evaluation batch that must keep the
            training batch's wrapper layers and the env's own reward takes 0 with ``env_weight`` 1).
        dt: the control period (s, > 0; None: the env's ``crane.control_period``).
    """

    def __init__(
        self,
        venv: VecEnv,
        radius: float = TOLERANCE,
        failure_penalty: float = 100.0,
        env_weight: float = 0.0,
        weight: float = 1.0,
        dt: float | None = None,
    ) -> None:
        if dt is None:
            dt = _control_period(venv)
        for name, value, ok in (
            ("radius", radius, radius > 0.0),
            ("failure_penalty", failure_penalty, failure_penalty >= 0.0),
            ("env_weight", env_weight, env_weight >= 0.0),
            ("weight", weight, weight >= 0.0),
            ("dt", dt, dt > 0.0),
        ):
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
                or not ok
            ):
                raise ValueError(
                    f"{name}: got {value!r} (radius > 0, failure_penalty, env_weight, weight >= 0, dt > 0)"
                )
        super().__init__(venv)
        self.radius, self.failure_penalty = float(radius), float(failure_penalty)
        self.env_weight, self.weight, self.dt = float(env_weight), float(weight), float(dt)
        self.inside_time = np.zeros(venv.num_envs)

    def reset(self) -> Any:
        obs = self.venv.reset()
        self.inside_time = np.zeros(self.num_envs)
        return obs

    def _distances(self, infos: list[Any], ended: np.ndarray) -> np.ndarray:
        batch = getattr(self.venv, "batch_info", None)
        if batch and "position_error" in batch:
            d = np.array(batch["position_error"], dtype=np.float64).reshape(self.num_envs)
            for i in ended.tolist():  # the batch's row is the new episode's: the last step's is the info's
                d[i] = float(infos[i]["position_error"])
            return d
        return np.array([float(info["position_error"]) for info in infos])

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        ended = np.flatnonzero(dones)
        failed = np.zeros(self.num_envs, dtype=bool)
        for i in ended.tolist():
            failed[i] = not infos[i].get("TimeLimit.truncated", False)
        settle, self.inside_time = settle_rewards(
            self._distances(infos, ended),
            self.inside_time,
            failed,
            self.dt,
            self.radius,
            self.failure_penalty,
        )
        self.inside_time[ended] = 0.0  # those sub-environments started a new episode
        total = self.weight * settle + self.env_weight * np.asarray(rewards, dtype=np.float64)
        return obs, total.astype(np.float32), dones, infos


def _control_period(venv: VecEnv) -> float:
    """The env's control period (s): ``options.crane.control_period`` of the (native) batch."""
    try:
        options = venv.get_attr("options")[0]
        return float(options.crane.control_period)
    except (AttributeError, IndexError):
        return float(venv.get_attr("unwrapped")[0].options.crane.control_period)
