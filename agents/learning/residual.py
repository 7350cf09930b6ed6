"""Residual policies: an RL policy that corrects a classical reference motion.

The action sent to the crane is ``clip(reference(obs) + scale · policy(obs), −1, 1)``. The reference
(e.g. ``direct_zv``) does the transport; the policy learns what it cannot: damping the sway the wind
excites, holding the load against the wind's push. Tables must say when a controller is residual.

A *clocked* residual (``clock > 0``, on a reference with a ``clock_rate``, the LQR) gives the policy
a fifth action entry ``a₅`` that sets how fast the reference's plan runs this step,
``clock_rate = base + clock · a₅`` (``base`` the reference's own rate: 1.1 for ``lqr_fast``, so the
untrained policy's ``a₅ = 0`` is the reference itself): the timing of the move, which a correction of the joint commands
cannot change (the reference's feedback pulls the load back onto its own schedule), becomes the
policy's to choose.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from .. import classical
from ..base import Agent, BatchAgent, active_rows, batch_agent, check_actions
from ..classical.lqr import LQR_PRESETS
from ..classical.lqr_kernel import BATCHED_PRESETS, BatchedLQR

__all__ = [
    "BatchedResidual",
    "ResidualAgent",
    "ResidualVecEnv",
    "base_rate_of",
    "clock_rate_of",
    "compiled_reference",
    "residual_command",
]

#: The env's action entries (slew, telescope, luff, winch); a clocked policy has one more.
N_JOINTS = 4


def clock_rate_of(action: np.ndarray, clock: float, base: float) -> Any:
    """The reference's clock rate (reference seconds per second) for a clocked policy's action (its
    fifth entry, clipped to [−1, 1]; the last axis of ``action``, so a batch (N, 5) gives (N,)):
    ``base + clock · a₅``, ``base`` the reference's own rate."""
    return base + clock * np.clip(np.asarray(action, dtype=np.float64)[..., N_JOINTS], -1.0, 1.0)


def residual_command(reference: np.ndarray, correction: np.ndarray, scale: float) -> np.ndarray:
    """The residual's command: ``clip(reference + scale · correction[:4], −1, 1)``, float32, over the
    last axis (one action (4,) or a batch (N, 4); a clocked policy's fifth entry is its clock, not a
    command). ValueError if it is not finite."""
    correction = np.asarray(correction)
    return check_actions(np.asarray(reference) + scale * correction[..., :N_JOINTS])


def base_rate_of(reference: Any) -> float:
    """The reference's own clock rate (-): an LQR agent's ``base_clock_rate``, a compiled batch's
    ``config.clock_rate``."""
    if hasattr(reference, "base_clock_rate"):
        return float(reference.base_clock_rate)
    return float(reference.config.clock_rate)


def compiled_reference(reference: str) -> bool:
    """True if :class:`ResidualVecEnv` runs the reference ``reference`` (a name) as one compiled batch,
    which reads observations only (so the environments need not build per-env infos)."""
    return reference in BATCHED_PRESETS


def _check_clock(clock: float, reference: Any) -> float:
    """``clock`` as a float in [0, 1); a clock > 0 needs a reference with a ``clock_rate``."""
    if not (math.isfinite(clock) and 0.0 <= clock < 1.0):
        raise ValueError(f"clock: expected a number in [0, 1), got {clock!r}")
    if clock > 0 and not hasattr(reference, "clock_rate"):
        raise ValueError(f"clock: the reference {getattr(reference, 'name', reference)!r} has no clock_rate")
    if clock > 0 and base_rate_of(reference) - clock <= 0.0:
        raise ValueError(
            f"clock: {clock} would stop or reverse the reference's clock ({base_rate_of(reference)})"
        )
    return float(clock)


class ResidualVecEnv(VecEnvWrapper):
    """SB3 VecEnv wrapper that adds each sub-environment's reference action to the policy's.

    Place it directly on the raw environments (below VecNormalize): the references read raw
    observations. Each reference is called ``act(obs, info)`` with its sub-environment's latest
    observation and info, as in an evaluation loop (:func:`agents.benchmark.run_episode`): the info of
    ``reset`` (SB3's ``venv.reset_infos``, also after an automatic reset at an episode's end), else
    that of the last step, without the keys SB3 adds to it (:data:`SB3_INFO_KEYS`). The infos are
    those ``venv`` provides: a VecEnv that reports ``{}`` gives the references ``{}``.

    Args:
        venv: the environments.
        reference: name of the classical reference for :func:`agents.classical.make` (one per
            sub-environment; the LQR presets of :data:`agents.classical.lqr_kernel.BATCHED_PRESETS` as one
            compiled batch, :class:`agents.classical.lqr_kernel.BatchedLQR`, the same commands to rounding).
        scale: weight of the policy's action (-).
        clock: 0, or the policy's authority over the reference's clock (-, in [0, 1)): the policy's
            action then has a fifth entry, and the reference runs at ``base + clock · a₅`` (module
            docstring).
        compiled: run an LQR preset as the compiled batch (False: one Python agent per
            sub-environment, as any other reference).
    """

    def __init__(
        self, venv: VecEnv, reference: str, scale: float, clock: float = 0.0, compiled: bool = True
    ) -> None:
        if not (np.isfinite(scale) and scale > 0):
            raise ValueError(f"scale: must be > 0, got {scale!r}")
        self.batch: BatchedLQR | None = None
        references: list[Agent] = []
        if compiled and compiled_reference(reference):
            self.batch = BatchedLQR(LQR_PRESETS[BATCHED_PRESETS[reference]], venv.num_envs)
        else:
            references = [classical.make(reference, field="reference") for _ in range(venv.num_envs)]
        self.clock = _check_clock(clock, self.batch if self.batch is not None else references[0])
        self.base_rate = (
            base_rate_of(self.batch if self.batch is not None else references[0]) if self.clock else 1.0
        )
        action_space = None
        if self.clock > 0:
            action_space = spaces.Box(-1.0, 1.0, (N_JOINTS + 1,), dtype=np.float32)
        super().__init__(venv, action_space=action_space)
        self.reference, self.scale = reference, float(scale)
        self.references = references
        self._obs: np.ndarray | None = None
        self._infos: list[dict[str, Any]] = [{} for _ in range(venv.num_envs)]

    def reset(self) -> np.ndarray:
        self._obs = _array(self.venv.reset())
        self.reset_infos = list(self.venv.reset_infos)  # for the wrappers above
        if self.batch is None:  # the compiled batch reads observations only: no infos to build
            self._infos = [_env_info(info) for info in self.reset_infos]
        for ref in self.references:
            ref.reset()
        if self.batch is not None:
            self.batch.reset()
        return self._obs

    @property
    def clock_rates(self) -> np.ndarray:
        """Each sub-environment's reference clock rate (-, (N,)); NaN for a reference without one."""
        if self.batch is not None:
            return self.batch.clock_rate
        return np.array([float(getattr(r, "clock_rate", math.nan)) for r in self.references])

    def step_async(self, actions: np.ndarray) -> None:
        assert self._obs is not None, "reset() first"
        actions = np.asarray(actions)
        if self.batch is not None:
            if self.clock > 0:  # before it acts
                self.batch.set_clock_rate(clock_rate_of(actions, self.clock, self.base_rate))
            ref = self.batch.act(self._obs)
        else:
            if self.clock > 0:
                for r, a in zip(self.references, actions):
                    r.clock_rate = float(clock_rate_of(a, self.clock, self.base_rate))  # type: ignore[attr-defined]  # before it acts
            ref = np.stack([r.act(o, i) for r, o, i in zip(self.references, self._obs, self._infos)])
        self.venv.step_async(residual_command(ref, actions, self.scale))

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        obs = _array(obs)
        self.reset_infos = list(self.venv.reset_infos)
        if self.batch is None:
            self._infos = [_env_info(info) for info in infos]
            for i in np.flatnonzero(dones):  # that sub-environment already started a new episode
                self._infos[i] = _env_info(self.reset_infos[i])
                self.references[i].reset()
        if self.batch is not None and np.any(dones):
            self.batch.reset(np.asarray(dones, dtype=bool))
        self._obs = obs
        return obs, rewards, dones, infos


#: Keys SB3's VecEnvs add to an environment's step info (not the environment's own).
SB3_INFO_KEYS = ("TimeLimit.truncated", "terminal_observation")


def _array(obs: Any) -> np.ndarray:
    """A batch of Box observations (the references act on one array per sub-environment)."""
    if not isinstance(obs, np.ndarray):
        raise TypeError(f"ResidualVecEnv: expected array observations, got {type(obs).__name__}")
    return obs


def _env_info(info: dict[str, Any]) -> dict[str, Any]:
    """The environment's own info from an SB3 VecEnv's info dict."""
    return {k: v for k, v in info.items() if k not in SB3_INFO_KEYS}


class ResidualAgent:
    """A reference agent plus a scaled policy correction (both deterministic).

    Args:
        reference: the reference agent; policy: the trained correction; scale: its weight.
        name: the agent's name in tables.
        clock: 0, or the policy's authority over the reference's clock (:class:`ResidualVecEnv`).
    """

    def __init__(self, reference: Agent, policy: Agent, scale: float, name: str, clock: float = 0.0) -> None:
        self.reference, self.policy, self.scale, self.name = reference, policy, float(scale), name
        self.clock = _check_clock(clock, reference)
        self.base_rate = base_rate_of(reference) if self.clock else 1.0

    def reset(self) -> None:
        self.reference.reset()
        self.policy.reset()

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        correction = self.policy.act(obs, info)
        if self.clock > 0:
            self.reference.clock_rate = float(clock_rate_of(correction, self.clock, self.base_rate))  # type: ignore[attr-defined]
        return residual_command(self.reference.act(obs, info), correction, self.scale)

    def batched(self, num_envs: int) -> BatchedResidual | None:
        """The batch form (:func:`agents.base.batch_agent`): :class:`BatchedResidual` of the batch forms
        of the reference and the policy; None if either has none, or if the clock's reference is
        not the compiled LQR."""
        reference = batch_agent(self.reference, num_envs)
        policy = batch_agent(self.policy, num_envs)
        if reference is None or policy is None or (self.clock > 0 and not isinstance(reference, BatchedLQR)):
            return None
        return BatchedResidual(reference, policy, self.scale, self.clock, self.base_rate)


class BatchedResidual:
    """:class:`ResidualAgent` over N episodes: the batched reference plus the scaled batched policy
    (:func:`residual_command`); with ``clock > 0`` the policy's fifth entry sets each reference's clock
    rate before it acts (:func:`clock_rate_of`)."""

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
        run = active_rows(self.num_envs, active)
        correction = self.policy.act(obs, run)
        if self.clock > 0:
            assert isinstance(self.reference, BatchedLQR)
            rates = self.reference.clock_rate
            rates[run] = clock_rate_of(correction[run], self.clock, self.base)
            self.reference.set_clock_rate(rates)
        out = residual_command(self.reference.act(obs, run), correction, self.scale)
        out[~run] = 0.0
        return out
