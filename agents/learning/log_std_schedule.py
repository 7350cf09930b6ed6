"""An exploration schedule for PPO's Gaussian policy: the log standard deviation of the actions,
annealed linearly over the run instead of learned.

With ``ent_coef`` 0, PPO hardly lowers its log-std from the initial −1 (σ ≈ 0.37 of the action
range), and at that noise even the LQR holds the load within 0.10 m of the target for only a few
per cent of the time. Setting it on a schedule, e.g. from −1 down to −3 (σ ≈ 0.05), lets
the policy explore early and hold the load late. Training only: a deterministic policy (the
benchmark's) never reads it.

rl-zoo3's ``callback`` key of a YAML block names it (``train.py`` reads the same key)::

    callback:
      - agents.learning.log_std_schedule.LogStdSchedule: {start: -1.0, end: -3.0, begin: 0.0, finish: 0.8}
"""

from __future__ import annotations

import math
from collections.abc import Callable

from stable_baselines3.common.callbacks import BaseCallback

__all__ = ["LogStdSchedule", "log_std_at"]


def log_std_at(progress: float, start: float, end: float, begin: float, finish: float) -> float:
    """The log-std (ln of the std of the normalised action, -) at ``progress`` (fraction of the run's
    steps done, 0–1): ``start`` until ``begin``, linear to ``end`` at ``finish``, ``end`` after."""
    if progress <= begin:
        return start
    if progress >= finish:
        return end
    return start + (end - start) * (progress - begin) / (finish - begin)


class LogStdSchedule(BaseCallback):
    """Set the policy's ``log_std`` (every action entry alike) before every rollout, to
    :func:`log_std_at` of the run's progress: ``num_timesteps`` over the run's total steps, or, when
    ``clock`` is set (train.py sets it under ``--max-minutes``), the fraction of the wall-time budget
    spent if that is further along, so a run stopped by the clock still ends its annealing.

    Args:
        start, end: log-std at the beginning and the end of the annealing (-, ln of the std of the
            normalised action; −1 is σ 0.37, −3 is σ 0.05).
        begin, finish: where the annealing begins and ends, as fractions of the run's steps
            (0 <= begin < finish <= 1).
    """

    def __init__(
        self,
        start: float = -1.0,
        end: float = -3.0,
        begin: float = 0.0,
        finish: float = 1.0,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        for name, value in (("start", start), ("end", end), ("begin", begin), ("finish", finish)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{name}: expected a finite number, got {value!r}")
        if not 0.0 <= begin < finish <= 1.0:
            raise ValueError(f"begin, finish: expected 0 <= begin < finish <= 1, got {begin} and {finish}")
        self.start, self.end, self.begin, self.finish = float(start), float(end), float(begin), float(finish)
        self.value = self.start
        #: the fraction (0-1) of the run's wall-time budget spent, or None (steps alone)
        self.clock: Callable[[], float] | None = None

    def _init_callback(self) -> None:
        if not hasattr(self.model.policy, "log_std"):
            raise ValueError(
                f"LogStdSchedule: {type(self.model.policy).__name__} has no state-independent log_std "
                "(PPO's Gaussian MlpPolicy without use_sde has)"
            )
        # the schedule, not the gradient, sets it: Adam skips a parameter without a gradient
        self.model.policy.log_std.requires_grad_(False)  # type: ignore[operator]

    def _on_rollout_start(self) -> None:
        import torch

        total = max(1, int(getattr(self.model, "_total_timesteps", 0) or 1))
        progress = self.model.num_timesteps / total
        if self.clock is not None:
            progress = max(progress, self.clock())
        self.value = log_std_at(progress, self.start, self.end, self.begin, self.finish)
        log_std: torch.Tensor = self.model.policy.log_std  # type: ignore[assignment]
        with torch.no_grad():
            log_std.fill_(self.value)
        self.logger.record("train/log_std_schedule", self.value)

    def _on_step(self) -> bool:
        return True

    def _on_training_start(self) -> None:
        self._on_rollout_start()
