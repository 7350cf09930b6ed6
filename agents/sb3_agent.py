"""Trained SB3 controllers as agents: a model saved by ``train.py`` plus its VecNormalize statistics.

Loading a model file is loading code (SB3 zips and VecNormalize pickles are unpickled): load only
files you trust — the ones shipped in this repository or produced by your own ``train.py`` runs.
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from typing import Any

import numpy as np

from .base import check_action

__all__ = ["SB3Agent", "resolve_model"]

ALGOS = ("ppo", "sac")


def resolve_model(path: str | Path) -> tuple[Path, str, Path | None]:
    """The model zip, its algorithm and its VecNormalize file for a run folder or a model zip.

    A run folder written by ``train.py`` holds ``best_model.zip`` (chosen by evaluation; else
    ``final_model.zip``), ``vecnormalize.pkl`` beside it and ``run.json`` naming the algorithm.
    """
    p = Path(path)
    if p.is_dir():
        for name in ("best_model.zip", "final_model.zip"):
            if (p / name).exists():
                p = p / name
                break
        else:
            raise FileNotFoundError(f"no best_model.zip or final_model.zip in {p}")
    if not p.exists():
        raise FileNotFoundError(f"model not found: {p}")
    meta = p.parent / "run.json"
    if not meta.exists() and (p.parent.parent / "run.json").exists():  # a checkpoint in checkpoints/
        meta = p.parent.parent / "run.json"
    algo = json.loads(meta.read_text())["algo"] if meta.exists() else None
    if algo not in ALGOS:
        raise ValueError(f"algo: cannot tell the algorithm of {p} (expected run.json with one of {ALGOS})")
    stats = p.with_name(p.stem + "_vecnormalize.pkl")
    if not stats.exists():
        stats = p.parent / "vecnormalize.pkl"
    return p, algo, stats if stats.exists() else None


class SB3Agent:
    """A deterministic SB3 policy (PPO or SAC) acting on raw observations.

    Args:
        path: a run folder of ``train.py`` or a model zip (trusted files only: see the module docstring).
        name: the agent's name in tables (default: the folder's name).
        stats: the VecNormalize file to use instead of the one found beside the model.
    """

    def __init__(self, path: str | Path, name: str | None = None, stats: str | Path | None = None) -> None:
        from stable_baselines3 import PPO, SAC

        model_path, algo, stats_path = resolve_model(path)
        stats_path = Path(stats) if stats is not None else stats_path  # e.g. a checkpoint's own statistics
        self.algo = algo
        cls: type[PPO | SAC] = PPO if algo == "ppo" else SAC
        self.model = cls.load(model_path, device="cpu")
        self.name = name or model_path.parent.name
        self._obs_rms = None
        if stats_path is not None:
            with open(stats_path, "rb") as f:
                vecnorm = pickle.load(f)
            self._obs_rms = (vecnorm.obs_rms, vecnorm.clip_obs, vecnorm.epsilon) if vecnorm.norm_obs else None

    def reset(self) -> None:
        """Stateless (MLP policies): nothing to forget."""

    def _normalize(self, obs: np.ndarray) -> np.ndarray:
        if self._obs_rms is None:
            return obs
        rms, clip, eps = self._obs_rms
        return np.clip((obs - rms.mean) / np.sqrt(rms.var + eps), -clip, clip).astype(np.float32)

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        action, _ = self.model.predict(self._normalize(np.asarray(obs, dtype=np.float32)), deterministic=True)
        return check_action(action)
