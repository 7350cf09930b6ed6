"""A trained SB3 policy's deterministic action as a compiled function of a batch of observations.

Why not ``model.predict``: torch evaluates a batch of N rows with other matrix kernels than one row
(gemm blockings), so row ``i`` of a batched call differs from the same observation's own call in the
last bits of float32 (measured: up to 4e-7 on the shipped models), and a benchmark's results would
depend on how its episodes were batched. :func:`mlp_forward` computes every row alone, in float64,
each sum over the inputs in order: the same bits for an observation whatever the batch around it.
It differs from torch's float32 by float32 rounding (about 1e-7; ``tests/test_batched_runner.py``).

Supported: SB3's ``MlpPolicy`` of PPO (``ActorCriticPolicy``: the policy MLP and ``action_net``; the
deterministic action is the Gaussian's mean, clipped to the action space) and of SAC (the actor's
``latent_pi`` and ``mu``; the action is ``tanh(mu)``, rescaled to the action space), with Linear
layers and Tanh or ReLU activations. :func:`compile_policy` returns None for anything else.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

__all__ = ["CompiledPolicy", "compile_policy", "mlp_forward"]

_IDENTITY, _TANH, _RELU = 0, 1, 2


@njit(cache=True)
def _activate(acc: np.ndarray, b: np.ndarray, activation: int, out: np.ndarray) -> None:
    for j in range(out.shape[0]):
        v = acc[j] + b[j]
        if activation == _TANH:
            v = math.tanh(v)
        elif activation == _RELU:
            v = max(v, 0.0)
        out[j] = v


@njit(cache=True)
def _layer(x: np.ndarray, w: np.ndarray, b: np.ndarray, activation: int, out: np.ndarray) -> None:
    """out[i, j] ← act(b[j] + Σ_k x[i, k] w[k, j]) in float64, each sum over k in order from 0: the
    same bits for a row whatever the other rows (``w`` is (in, out)). Four rows at a time share each
    weight row's loads (1.7x faster on a 256-wide layer); the rest one at a time."""
    n, m, rows = w.shape[0], w.shape[1], x.shape[0]
    a0, a1, a2, a3 = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    for i in range(0, rows - rows % 4, 4):
        a0[:], a1[:], a2[:], a3[:] = 0.0, 0.0, 0.0, 0.0
        for k in range(n):
            f0, f1, f2, f3 = x[i, k], x[i + 1, k], x[i + 2, k], x[i + 3, k]
            wk = w[k]
            for j in range(m):
                wj = wk[j]
                a0[j] += f0 * wj
                a1[j] += f1 * wj
                a2[j] += f2 * wj
                a3[j] += f3 * wj
        _activate(a0, b, activation, out[i])
        _activate(a1, b, activation, out[i + 1])
        _activate(a2, b, activation, out[i + 2])
        _activate(a3, b, activation, out[i + 3])
    for i in range(rows - rows % 4, rows):
        a0[:] = 0.0
        for k in range(n):
            f = x[i, k]
            wk = w[k]
            for j in range(m):
                a0[j] += f * wk[j]
        _activate(a0, b, activation, out[i])


@njit(cache=True)
def mlp_forward(
    obs: np.ndarray,
    weights: tuple[np.ndarray, ...],
    biases: tuple[np.ndarray, ...],
    activations: np.ndarray,
    out: np.ndarray,
) -> None:
    """``out`` (N, A) float64 ← the MLP of ``weights`` (float64 (in, out) each), ``biases`` and
    ``activations`` (0 identity, 1 tanh, 2 ReLU per layer) on each row of ``obs`` (N, D) float64
    (module docstring: the same bits for a row whatever N)."""
    x = obs
    for layer in range(len(weights)):
        y = np.empty((obs.shape[0], weights[layer].shape[1]))
        _layer(x, weights[layer], biases[layer], activations[layer], y)
        x = y
    out[:, :] = x


@dataclass(frozen=True)
class CompiledPolicy:
    """A deterministic SB3 policy's layers and post-processing (:func:`compile_policy`)."""

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    activations: np.ndarray
    squash: bool  # SAC: tanh, then the action space's rescaling; PPO: a clip to the action space
    policy: Any  # the SB3 policy (its action space and unscale_action)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic actions (float32 (N, A)) for normalised observations ``obs`` (N, D)."""
        x = np.ascontiguousarray(obs, dtype=np.float32).astype(np.float64)
        out = np.empty((x.shape[0], self.weights[-1].shape[1]))
        mlp_forward(x, self.weights, self.biases, self.activations, out)
        space = self.policy.action_space
        if self.squash:
            a = np.tanh(out).astype(np.float32)
            return np.asarray(self.policy.unscale_action(a), dtype=np.float32)
        return np.clip(out.astype(np.float32), space.low, space.high)


def _sequential(module: Any) -> list[tuple[Any, int]] | None:
    """[(Linear, activation after it)] of an nn.Sequential of Linear / Tanh / ReLU, else None."""
    from torch import nn

    layers: list[tuple[Any, int]] = []
    for m in module:
        if isinstance(m, nn.Linear):
            layers.append((m, _IDENTITY))
        elif isinstance(m, (nn.Tanh, nn.ReLU)) and layers and layers[-1][1] == _IDENTITY:
            layers[-1] = (layers[-1][0], _TANH if isinstance(m, nn.Tanh) else _RELU)
        else:
            return None
    return layers


def compile_policy(model: Any) -> CompiledPolicy | None:
    """The :class:`CompiledPolicy` of an SB3 PPO or SAC model's MlpPolicy (module docstring), or None
    for a policy it does not reproduce (other layers, image inputs, gSDE, a non-Box action)."""
    from gymnasium import spaces
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.torch_layers import FlattenExtractor
    from torch import nn

    policy = model.policy
    if not isinstance(policy.action_space, spaces.Box) or getattr(policy, "use_sde", False):
        return None
    if isinstance(policy, ActorCriticPolicy):
        extractor, trunk, head, squash = (
            policy.pi_features_extractor,
            policy.mlp_extractor.policy_net,
            policy.action_net,
            False,
        )
        if policy.squash_output:
            return None
    elif hasattr(policy, "actor") and hasattr(policy.actor, "latent_pi"):
        actor = policy.actor
        if getattr(actor, "use_sde", False):
            return None
        extractor, trunk, head, squash = actor.features_extractor, actor.latent_pi, actor.mu, True
    else:
        return None
    if not isinstance(extractor, FlattenExtractor) or not isinstance(head, nn.Linear):
        return None
    if not isinstance(trunk, nn.Sequential):
        return None
    layers = _sequential(trunk)
    if layers is None:
        return None
    layers.append((head, _IDENTITY))
    weights = tuple(
        np.ascontiguousarray(lin.weight.detach().cpu().numpy().T, dtype=np.float64) for lin, _ in layers
    )
    biases = tuple(
        lin.bias.detach().cpu().numpy().astype(np.float64)
        if lin.bias is not None
        else np.zeros(lin.out_features)
        for lin, _ in layers
    )
    activations = np.array([act for _, act in layers], dtype=np.int64)
    return CompiledPolicy(weights, biases, activations, squash, policy)
