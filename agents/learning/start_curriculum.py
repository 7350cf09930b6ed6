"""A training-only curriculum over the task distance: episodes start on the line from the target pose
to the track's own start pose, near the target at first, then further out.

The paper move starts 15 m from its target, and a plain policy that has never held the load at the
target must find it by exploring from 15 m away. Here each training episode's start pose is

    q0(α) = q* + α · (q_start − q*)

(joint space: slew, telescope, luff, winch; q* the episode's target pose, q_start the start pose the
track draws), the env's ``start_fraction`` option (:func:`crane_env.envs.episode.moved_start`), the
load hanging at rest below the boom tip as at every start. α is drawn per episode, per
sub-environment: with probability ``task_share`` α = 1 (the track's task itself, so the real task is
always in the batch), else uniform on [(1 − spread)·α_max, α_max], where α_max grows linearly from ``start`` at
``begin`` to 1 at ``finish`` (fractions of the run: its steps, or the wall-time budget of
``--max-minutes`` if that is further along, as :class:`~agents.learning.log_std_schedule.LogStdSchedule`).
α is rounded to a grid of ``levels`` steps, so each level's options are built (and validated) once.
``spread`` 1 (the default) draws the whole segment from the target, so the mean start stays near
α_max / 2; ``spread`` 0 puts every non-task episode at the frontier α_max, so once α_max reaches 1
the batch is the task itself.

Training only: it sets the training batch's
:attr:`~crane_env.envs.crane_wind_vector.CraneWindVectorEnv.autoreset_options` hook, which draws the
sub-environments' next episodes at their autoresets. The target, the wind, the reward and the
episode length are the env's own; the evaluation env (train.py's best-model selection) and the
benchmark run the track's task unchanged. The staged curriculum of the plain policies (every episode
at the target until 15 % of the run, the track's start reached at 70 %, 10 % of the episodes the task
throughout) is ``{start: 0.0, begin: 0.15, finish: 0.7, task_share: 0.1}``. rl-zoo3's ``callback`` key of a YAML block names it::

    callback:
      - agents.learning.start_curriculum.StartCurriculum: {start: 0.1, begin: 0.0, finish: 0.6, task_share: 0.25}
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from crane_env.envs.crane_wind import CraneWindEnv
from crane_env.envs.crane_wind_vector import CraneWindVectorEnv
from crane_env.envs.mixture_vector import TrackMixtureVectorEnv

__all__ = ["StartCurriculum", "alpha_max_at"]


def alpha_max_at(progress: float, start: float, begin: float, finish: float) -> float:
    """The largest start fraction α_max (-) at ``progress`` (fraction of the run done, 0–1): ``start``
    until ``begin``, linear to 1 at ``finish``, 1 after."""
    if progress <= begin:
        return start
    if progress >= finish:
        return 1.0
    return start + (1.0 - start) * (progress - begin) / (finish - begin)


def _fraction(value: Any, name: str, low: float = 0.0, high: float = 1.0) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name}: expected a finite number, got {value!r}")
    if not low <= value <= high:
        raise ValueError(f"{name}: expected a number in [{low}, {high}], got {value!r}")
    return float(value)


class StartCurriculum(BaseCallback):
    """Draw each training episode's start pose nearer the target early in the run (module docstring).

    Args:
        start: α_max at the beginning (0–1; 0 starts every non-task episode at the target).
        begin, finish: where α_max starts growing and where it reaches 1, as fractions of the run
            (0 <= begin < finish <= 1).
        task_share: the probability (0–1) that an episode is the track's task itself (α = 1).
        levels: the grid of α (an integer >= 1: α in {0, 1/levels, ..., 1}).
        spread: the width (0–1) of the non-task draw below α_max, as a fraction of α_max: α uniform
            on [(1 − spread)·α_max, α_max] (1: from the target; 0: α_max itself).
        seed: the seed of the curriculum's own draws (so a run's sequence of start poses repeats).

    ValueError naming the argument for an invalid one; at the start of training, ValueError if the
    training batch is not a native paper-track batch (the hook lives there), or if a start pose on the
    line would not hang the load clear of the ground.
    """

    def __init__(
        self,
        start: float = 0.1,
        begin: float = 0.0,
        finish: float = 0.6,
        task_share: float = 0.25,
        levels: int = 20,
        spread: float = 1.0,
        seed: int = 0,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        self.start = _fraction(start, "start")
        self.begin = _fraction(begin, "begin")
        self.finish = _fraction(finish, "finish")
        if not self.begin < self.finish:
            raise ValueError(f"begin, finish: expected 0 <= begin < finish <= 1, got {begin} and {finish}")
        self.task_share = _fraction(task_share, "task_share")
        if isinstance(levels, bool) or not isinstance(levels, int) or levels < 1:
            raise ValueError(f"levels: expected an integer >= 1, got {levels!r}")
        self.levels = levels
        self.spread = _fraction(spread, "spread")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"seed: expected an integer >= 0, got {seed!r}")
        self.rng = np.random.default_rng(seed)
        #: α_max now (-)
        self.alpha_max = self.start
        #: the fraction (0-1) of the run's wall-time budget spent, or None (steps alone); train.py sets it
        self.clock: Callable[[], float] | None = None
        self._options: list[Any] = []
        self._singles: list[Any] = []  # the single envs of a DummyVecEnv batch (rl-zoo3's), else empty
        self.drawn = np.zeros(levels + 1, dtype=np.int64)  # episodes started per level, for the log

    # --- the episode draw --------------------------------------------------------------------------
    def bind(self, native: Any) -> None:
        """Build one EnvOptions per level for the batch ``native`` and hook it: a track's native batch
        (:class:`~crane_env.envs.crane_wind_vector.CraneWindVectorEnv`) draws each autoreset's
        options from :meth:`draw`; a ``DummyVecEnv`` of single track envs (rl-zoo3's batch) gets
        each sub-environment's next options set when its episode ends (:meth:`_on_step`)."""
        singles = [getattr(e, "unwrapped", e) for e in getattr(native, "envs", ())]
        if isinstance(native, CraneWindVectorEnv) and not isinstance(native, TrackMixtureVectorEnv):
            base = native.options
        elif singles and all(type(e) is CraneWindEnv for e in singles):
            base = singles[0].options
        else:
            raise ValueError(
                "StartCurriculum: needs a track's batch (CraneWindSB3VecEnv over CraneWindVectorEnv, or a "
                f"DummyVecEnv of CraneWindEnv), got {type(native).__name__}"
            )
        if base.start_pose is not None:
            raise ValueError(f"StartCurriculum: the batch already starts at start_pose={base.start_pose}")
        # α = 1 is the track's own task (the options themselves, so its episodes are the env's bits)
        self._options = [replace(base, start_fraction=k / self.levels) for k in range(self.levels)] + [base]
        if isinstance(native, CraneWindVectorEnv):
            native.autoreset_options = self.draw
            self._singles = []
        else:
            self._singles = singles

    def draw(self, index: int) -> Any:
        """The EnvOptions of sub-environment ``index``'s next episode (the autoreset hook)."""
        if self.rng.random() < self.task_share:
            k = self.levels
        else:
            k = round((1.0 - self.spread + self.spread * self.rng.random()) * self.alpha_max * self.levels)
        self.drawn[k] += 1
        return self._options[k]

    # --- the schedule ------------------------------------------------------------------------------
    def _progress(self) -> float:
        total = max(1, int(getattr(self.model, "_total_timesteps", 0) or 1))
        progress = self.model.num_timesteps / total
        if self.clock is not None:
            progress = max(progress, self.clock())
        return progress

    def _init_callback(self) -> None:
        venv = self.training_env.unwrapped
        self.bind(getattr(venv, "venv", venv))

    def _on_training_start(self) -> None:
        self.alpha_max = alpha_max_at(self._progress(), self.start, self.begin, self.finish)

    def _on_step(self) -> bool:
        self.alpha_max = alpha_max_at(self._progress(), self.start, self.begin, self.finish)
        if self._singles:  # the episodes that just ended autoreset already: set the next ones'
            for i in np.flatnonzero(self.locals.get("dones", ())).tolist():
                self._singles[i].options = self.draw(i)
        return True

    def _on_rollout_end(self) -> None:
        self.logger.record("train/curriculum_alpha_max", self.alpha_max)
        total = max(1, int(self.drawn.sum()))
        self.logger.record(
            "train/curriculum_mean_alpha", float(self.drawn @ np.linspace(0, 1, self.levels + 1)) / total
        )
