"""An observation transform for plain policies: saturating features of the errors, appended.

VecNormalize scales each observation entry by its spread over training, which for the load's position
error is metres (1.2–2.1 m on the paper track): a centimetre is then a change of 0.01 in the
network's input, too small for a policy to hold the load within the 0.10 m circle. This appends, for
each error entry e (the load's position error, the joints' pose errors) and each scale s,

    tanh(e / s)

which is steep within ±s and saturates beyond it: with s = 0.05 m a centimetre moves the feature by
0.2, while the raw entries keep the large-distance information. The same function serves the
training batch (:class:`ErrorFeatureVecEnv`, rl-zoo3's ``vec_env_wrapper`` key) and a trained agent
(:class:`~agents.learning.sb3_agent.SB3Agent` reads the scales from its run's ``run.json``), so a
shipped policy acts on the env's own observation unchanged::

    vec_env_wrapper:
      - agents.learning.observation_features.ErrorFeatureVecEnv: {scales: [0.05, 0.5]}

Put it inside VecNormalize (the features are normalised as the other entries are).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

__all__ = [
    "ERROR_NAMES",
    "FEATURES_WRAPPER",
    "ErrorFeatureVecEnv",
    "check_scales",
    "error_features",
    "feature_names",
]

#: The name rl-zoo3's ``vec_env_wrapper`` key gives the wrapper.
FEATURES_WRAPPER = "agents.learning.observation_features.ErrorFeatureVecEnv"
#: The error entries the features are made of (m, and the joints' units: rad, m, rad, m).
ERROR_NAMES = (
    "com_error_x",
    "com_error_y",
    "com_error_z",
    "slew_error",
    "telescope_error",
    "luff_error",
    "winch_error",
)


def check_scales(scales: Any) -> tuple[float, ...]:
    """The scales as floats (each finite and > 0, at least one); ValueError naming ``scales``."""
    if isinstance(scales, (str, bytes)) or not isinstance(scales, Sequence) or not scales:
        raise ValueError(f"scales: expected a non-empty list of numbers > 0, got {scales!r}")
    out = []
    for s in scales:
        if isinstance(s, bool) or not isinstance(s, (int, float)) or not math.isfinite(s) or s <= 0:
            raise ValueError(f"scales: expected numbers > 0, got {scales!r}")
        out.append(float(s))
    return tuple(out)


def feature_names(scales: Sequence[float]) -> list[str]:
    """The appended entries' names, ``tanh_<entry>_<scale>``, in their order (scale-major)."""
    return [f"tanh_{n}_{s:g}" for s in scales for n in ERROR_NAMES]


def error_features(obs: np.ndarray, names: Sequence[str], scales: Sequence[float]) -> np.ndarray:
    """``obs`` (N, D), its entries named ``names``, with the features appended: (N, D + 7·len(scales)),
    float32. ValueError if an error entry is missing."""
    missing = [n for n in ERROR_NAMES if n not in names]
    if missing:
        raise ValueError(f"observation: no {missing} for the error features")
    x = np.asarray(obs, dtype=np.float32)
    errors = x[:, [list(names).index(n) for n in ERROR_NAMES]].astype(np.float64)
    feats = [np.tanh(errors / s) for s in scales]
    return np.concatenate([x, *(f.astype(np.float32) for f in feats)], axis=1)


class ErrorFeatureVecEnv(VecEnvWrapper):
    """Appends :func:`error_features` to every observation of the batch ``venv`` (also to SB3's
    ``terminal_observation``). ``observation_names`` stays the env's (the entries the features are
    appended to; a run's ``run.json`` records them and the scales), ``feature_names`` the rest.

    Args:
        venv: the batch (raw observations with ``observation_names``).
        scales: the scales s of tanh(e / s), in the errors' units (m or rad).
    """

    def __init__(self, venv: VecEnv, scales: Sequence[float] = (0.05, 0.5)) -> None:
        self.scales = check_scales(scales)
        self.base_names = tuple(venv.get_attr("observation_names")[0])
        error_features(np.zeros((1, len(self.base_names))), self.base_names, self.scales)  # names checked
        box = venv.observation_space
        assert isinstance(box, spaces.Box)
        extra = len(ERROR_NAMES) * len(self.scales)
        low = np.concatenate([box.low, -np.ones(extra, dtype=box.dtype)])
        high = np.concatenate([box.high, np.ones(extra, dtype=box.dtype)])
        super().__init__(venv, observation_space=spaces.Box(low, high, dtype=box.dtype))  # type: ignore[arg-type]
        self.feature_names = tuple(feature_names(self.scales))

    def _features(self, obs: Any) -> np.ndarray:
        return error_features(obs, self.base_names, self.scales)

    def reset(self) -> Any:
        return self._features(self.venv.reset())

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        for i in np.flatnonzero(dones).tolist():
            terminal = infos[i].get("terminal_observation")
            if terminal is not None:
                infos[i]["terminal_observation"] = self._features(np.asarray(terminal)[None])[0]
        return self._features(obs), rewards, dones, infos
