"""A direct, input-shaped transport to the target pose: the classical reference motion.

Unlike the paper's cycle (one joint after the other, 80 s), all four joints move at once, each at top
speed for just the time its distance needs, so the transport takes about as long as the joint limits
allow (20 s for the paper scenario). Every command is input-shaped online for the current sway period
(:class:`~agents.classical.shaping.OnlineShaper`), and once the shaped move has run out a slow proportional trim
on the joint errors removes what the rate-limited drives and the rope-length tracking left over.

It reads only the observation (joints, joint errors to the target pose), so it also serves as the
reference motion under a residual RL policy.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from crane_env import CraneParams, LoadParams
from crane_env.envs.contract import OBSERVATION

from ..base import batched_copies, check_action, observed_load, observed_rope_length
from .shaping import OnlineShaper, pendulum_period

__all__ = ["OBS_JOINTS", "OBS_JOINT_ERROR", "DirectShapedAgent"]

# by name, from the observation's table: φ (wrapped), r, θ, ρ, and the joint pose minus the target pose
OBS_JOINTS = OBSERVATION.slice("joints")
OBS_JOINT_ERROR = OBSERVATION.slice("joint_errors")
_TRIM_TIME = 2.0  # s: time constant of the final joint trim (slow, so it excites little sway)


class DirectShapedAgent:
    """Move every joint straight to the target pose at once, ZV- or ZVD-shaped, then trim.

    Args:
        kind: shaper, ``"zv"`` or ``"zvd"``.
        load, crane: the parameters the sway period and the drive limits come from.
    """

    def __init__(
        self, kind: str = "zv", load: LoadParams | None = None, crane: CraneParams | None = None
    ) -> None:
        self.crane = crane or CraneParams()
        self.load = load or LoadParams()
        self.shaper = OnlineShaper(kind, self.crane.control_period)
        self.name = f"direct_{kind}"
        self._schedule: np.ndarray | None = None
        self._step = 0

    batched = batched_copies  # the batch form: N copies, one per row (agents.base)

    def reset(self) -> None:
        self.shaper.reset()
        self._schedule = None
        self._step = 0

    def _plan(self, joint_error: np.ndarray) -> np.ndarray:
        """Unshaped commands, (n, 4): full speed for whole periods, then one fractional period, so that
        each joint's commanded displacement equals its distance to the target pose."""
        dt = self.crane.control_period
        per_period = np.asarray(self.crane.max_speeds) * dt  # displacement of one full-speed period
        distance = -joint_error  # φ error is already the short way round
        steps = np.abs(distance) / per_period
        n = math.ceil(steps.max()) + 1
        schedule = np.zeros((n, 4))
        for i in range(4):
            full = math.floor(steps[i])
            schedule[:full, i] = np.sign(distance[i])
            schedule[full, i] = np.sign(distance[i]) * (steps[i] - full)
        return schedule

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        error = obs[OBS_JOINT_ERROR]
        if self._schedule is None:
            self._schedule = self._plan(error)
        k = self._step
        self._step += 1
        command = self._schedule[k] if k < len(self._schedule) else np.zeros(4)
        self.load = observed_load(obs)
        period = pendulum_period(observed_rope_length(obs), self.load, self.crane.gravity)
        shaped = self.shaper.step(command, period)
        delays, _ = self.shaper.delays_and_amplitudes(period)
        if k >= len(self._schedule) + int(delays.max()):
            # the shaped move is over: trim the remaining joint error slowly
            shaped = -error / (_TRIM_TIME * np.asarray(self.crane.max_speeds))
        return check_action(shaped)
