"""Trained SB3 controllers as agents: a model saved by ``train.py`` plus its VecNormalize statistics.

Loading a model file is loading code (SB3 zips and VecNormalize pickles are unpickled): load only
files you trust — the ones shipped in this repository or produced by your own ``train.py`` runs.
"""

from __future__ import annotations

import json
import pickle
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from crane_env.envs.contract import OBSERVATION, OBSERVATION_NO_WIND

from .base import check_action

__all__ = ["LEGACY_OBSERVATION_NAMES", "SB3Agent", "observation_adapter", "resolve_model"]

ALGOS = ("ppo", "sac")

#: The observation of CraneWind-v0 before the tracks (34 entries; 32 without the anemometer). Models
#: trained on it are fed these entries, by name, from today's observation.
LEGACY_OBSERVATION_NAMES: tuple[str, ...] = tuple(
    n for n in OBSERVATION.entry_names if not n.startswith(("load_", "previous_"))
)


def observation_adapter(model_names: Sequence[str], env_names: Sequence[str]) -> np.ndarray | None:
    """Indices that pick a model's observation entries, by name, out of an environment's observation
    (None when they are the same). ValueError naming the entries the environment does not have."""
    if tuple(model_names) == tuple(env_names):
        return None
    index = {n: i for i, n in enumerate(env_names)}
    missing = [n for n in model_names if n not in index]
    if missing:
        hint = " (the env has observe_wind=False)" if any(n.startswith("anemometer") for n in missing) else ""
        raise ValueError(
            f"observation: the model needs {missing}, which the environment does not observe{hint}"
        )
    return np.array([index[n] for n in model_names], dtype=np.intp)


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
        # the entries the model was trained on, by name: recorded in run.json by newer runs, else the
        # legacy observation of the model's size
        n = int(self.model.observation_space.shape[0])  # type: ignore[index]
        meta = _run_meta(model_path)
        if "observation_names" in meta:
            self.observation_names: tuple[str, ...] = tuple(meta["observation_names"])
        elif n in (OBSERVATION.size, OBSERVATION_NO_WIND.size):
            self.observation_names = OBSERVATION.entry_names[:n]
        elif n == len(LEGACY_OBSERVATION_NAMES):
            self.observation_names = LEGACY_OBSERVATION_NAMES
        elif n == len(LEGACY_OBSERVATION_NAMES) - 2:
            self.observation_names = LEGACY_OBSERVATION_NAMES[:-2]
        else:
            raise ValueError(f"{model_path}: a {n}-entry observation matches no CraneWind observation")
        self._adapters: dict[int, np.ndarray | None] = {}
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
        """The policy's action for the observation (``info`` is not used)."""
        x = np.asarray(obs, dtype=np.float32)
        if x.shape[0] not in self._adapters:  # by the observation's size: with or without the anemometer
            env_names = (
                OBSERVATION.entry_names if x.shape[0] == OBSERVATION.size else OBSERVATION_NO_WIND.entry_names
            )
            if x.shape[0] not in (OBSERVATION.size, OBSERVATION_NO_WIND.size):
                raise ValueError(
                    f"observation: expected {OBSERVATION.size} or {OBSERVATION_NO_WIND.size} entries, got {x.shape[0]}"
                )
            self._adapters[x.shape[0]] = observation_adapter(self.observation_names, env_names)
        pick = self._adapters[x.shape[0]]
        if pick is not None:
            x = x[pick]
        action, _ = self.model.predict(self._normalize(x), deterministic=True)
        return check_action(action)


def _run_meta(model_path: Path) -> dict[str, Any]:
    """The run.json of a model (its folder's, or the run's for a checkpoint), or {}."""
    for folder in (model_path.parent, model_path.parent.parent):
        meta = folder / "run.json"
        if meta.exists():
            return dict(json.loads(meta.read_text()))
    return {}
