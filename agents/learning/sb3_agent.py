"""Trained SB3 controllers as agents: a model saved by ``train.py`` plus its VecNormalize statistics.

Loading a model file is loading code (SB3 zips and VecNormalize pickles are unpickled): load only
files you trust — the ones shipped in this repository or produced by your own ``train.py`` runs.

A run that cannot act as trained is refused, with an error naming the file and what is wrong with it:
a missing VecNormalize file when ``run.json`` records observation normalisation, a model of the other
algorithm than ``run.json`` names, a ``run.json`` that is not JSON, a truncated zip or pickle.
"""

from __future__ import annotations

import json
import pickle
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from crane_env.envs.contract import OBSERVATION, OBSERVATION_NO_WIND
from crane_env.envs.task import ACTION_CURVES, CURVE_LINEAR, curve_commands

from ..base import active_rows, check_action
from .compiled_policy import compile_policy
from .observation_features import check_scales, error_features

__all__ = [
    "LEGACY_OBSERVATION_NAMES",
    "BatchedPolicy",
    "SB3Agent",
    "observation_adapter",
    "read_run_json",
    "resolve_model",
    "run_json_of",
    "run_meta",
    "zoo_meta",
    "zoo_params_of",
]

ALGOS = ("ppo", "sac")

#: The wrappers of an rl-zoo3 config that make a run a residual or a clock schedule (the names its
#: ``vec_env_wrapper`` / ``env_wrapper`` keys hold, as in the shipped hyperparameter files).
ZOO_RESIDUAL_WRAPPER = "agents.learning.residual.ResidualVecEnv"
ZOO_SCHEDULE_WRAPPER = "agents.learning.clock_schedule.ClockScheduleEnv"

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


def read_run_json(path: Path) -> dict[str, Any]:
    """The ``run.json`` of a train.py run as a dict; ValueError naming the file if it is not one."""
    try:
        meta = json.loads(Path(path).read_text())
    except json.JSONDecodeError as err:
        raise ValueError(
            f"{path}: not valid JSON (line {err.lineno}, column {err.colno}: {err.msg}); "
            "expected the run.json train.py writes"
        ) from None
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: cannot read it ({err})") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(meta).__name__}")
    return meta


def run_json_of(model: Path) -> Path | None:
    """The ``run.json`` of a model zip: beside it, or one folder up for a checkpoint in checkpoints/."""
    for folder in (model.parent, model.parent.parent):
        if (folder / "run.json").exists():
            return folder / "run.json"
    return None


def resolve_model(path: str | Path) -> tuple[Path, str, Path | None]:
    """The model zip, its algorithm and its VecNormalize file for a run folder or a model zip.

    A run folder written by ``train.py`` holds ``best_model.zip`` (chosen by evaluation; else
    ``final_model.zip``), ``vecnormalize.pkl`` beside it and ``run.json`` naming the algorithm; a
    checkpoint ``checkpoints/rl_model_<N>_steps.zip`` has ``rl_model_vecnormalize_<N>_steps.pkl``.

    An rl-zoo3 log folder (``logs/<algo>/<env id>_<n>``) holds ``<env id>.zip``, the model at the end
    of training, and ``<env id>/`` with ``config.yml``, ``args.yml`` and ``vecnormalize.pkl``, the
    statistics at the end of training (what ``rl_zoo3.enjoy`` loads by default; its ``best_model.zip``
    is taken only when asked for by path, with the same statistics, as ``enjoy --load-best`` does).
    """
    p = Path(path)
    if p.is_dir():
        zoo = zoo_params_of(p)
        candidates = [f"{zoo.name}.zip"] if zoo is not None else ["best_model.zip", "final_model.zip"]
        for name in candidates:
            if (p / name).exists():
                p = p / name
                break
        else:
            raise FileNotFoundError(f"no {' or '.join(candidates)} in {p}")
    if not p.exists():
        raise FileNotFoundError(f"model not found: {p}")
    meta = run_json_of(p)
    zoo = zoo_params_of(p.parent)
    if meta is not None:
        algo = read_run_json(meta).get("algo")
        where = f"{meta} names algo {algo!r}"
    elif zoo is not None:
        algo = _zoo_yaml(zoo / "args.yml").get("algo")
        where = f"{zoo / 'args.yml'} names algo {algo!r}"
    else:
        algo, where = None, "no run.json beside it, nor an rl-zoo3 config"
    if algo not in ALGOS:
        raise ValueError(f"algo: cannot tell the algorithm of {p} ({where}; expected one of {ALGOS})")
    if zoo is not None and meta is None and not p.stem.startswith("rl_model_"):
        # the final model's statistics (enjoy takes them for best_model.zip too); rl-zoo3 saves none
        # for its checkpoints, whose own statistics are looked for below as train.py's are
        stats = zoo / "vecnormalize.pkl"
        return p, algo, stats if stats.exists() else None
    for stats in _stats_candidates(p):
        if stats.exists():
            return p, algo, stats
    return p, algo, None


def zoo_params_of(folder: Path) -> Path | None:
    """The parameter folder ``<env id>/`` of an rl-zoo3 log folder (the one subfolder holding
    ``config.yml`` and ``args.yml``), or None if ``folder`` is not one."""
    if not folder.is_dir():
        return None
    found = [d for d in folder.iterdir() if (d / "config.yml").is_file() and (d / "args.yml").is_file()]
    return found[0] if len(found) == 1 else None


def _zoo_yaml(path: Path) -> dict[str, Any]:
    """An rl-zoo3 ``config.yml`` / ``args.yml`` as a dict; ValueError naming the file otherwise."""
    import yaml  # the train extra's (rl-zoo3 runs need it anyway)

    class ZooLoader(yaml.SafeLoader):
        """YAML as rl-zoo3 writes it: its config.yml is an OrderedDict, dumped as a list of pairs."""

    def ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict[str, Any]:
        (pairs,) = loader.construct_sequence(node, deep=True)  # type: ignore[arg-type]
        return {str(k): v for k, v in pairs}

    ZooLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", ordered_dict)
    try:
        data = yaml.load(path.read_text(), Loader=ZooLoader)
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise ValueError(f"{path}: not a readable rl-zoo3 YAML file: {type(err).__name__}: {err}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping, got {type(data).__name__}")
    return data


def _zoo_wrapper(hp: dict[str, Any], key: str, name: str) -> dict[str, Any] | None:
    """The keyword arguments of wrapper ``name`` in rl-zoo3's ``key`` (one entry or a list), or None."""
    value = hp.get(key)
    for entry in value if isinstance(value, list) else [value]:
        if isinstance(entry, dict) and name in entry:
            return dict(entry[name] or {})
        if entry == name:
            return {}
    return None


def run_meta(model: Path) -> dict[str, Any]:
    """What a trained model's run recorded, in ``run.json``'s keys: its ``run.json`` (``train.py``), or
    :func:`zoo_meta` of its rl-zoo3 log folder; {} for neither."""
    meta_path = run_json_of(model)
    if meta_path is not None:
        return read_run_json(meta_path)
    return zoo_meta(model.parent) if zoo_params_of(model.parent) is not None else {}


def zoo_meta(folder: Path) -> dict[str, Any]:
    """An rl-zoo3 log folder's run in ``run.json``'s keys, read from its ``config.yml`` and ``args.yml``:
    ``algo``, ``hyperparams`` (with ``env_id``), ``residual`` / ``schedule`` (the keyword arguments of
    the wrappers its config names, None without) and ``final_timesteps`` (``-n``, else the config's
    ``n_timesteps``). ValueError naming the file if it is not one."""
    zoo = zoo_params_of(folder)
    if zoo is None:
        raise ValueError(f"{folder}: not an rl-zoo3 log folder (no <env id>/config.yml and args.yml)")
    hp = _zoo_yaml(zoo / "config.yml")
    args = _zoo_yaml(zoo / "args.yml")
    schedule = _zoo_wrapper(hp, "env_wrapper", ZOO_SCHEDULE_WRAPPER)
    steps = args.get("n_timesteps")
    return {
        "algo": args.get("algo"),
        "source": "rl-zoo3",
        "hyperparams": {**hp, "env_id": zoo.name},
        "residual": _zoo_wrapper(hp, "vec_env_wrapper", ZOO_RESIDUAL_WRAPPER),
        "schedule": {"period": 0, **schedule} if schedule is not None else None,
        "final_timesteps": int(steps if isinstance(steps, int) and steps > 0 else hp.get("n_timesteps", 0)),
    }


def _stats_candidates(model: Path) -> list[Path]:
    """Where a model's VecNormalize file may be, in order of preference."""
    out = [model.with_name(model.stem + "_vecnormalize.pkl")]
    parts = model.stem.split("_")
    if model.stem.startswith("rl_model_") and parts[-1] == "steps":  # a checkpoint
        out.append(model.with_name(f"rl_model_vecnormalize_{parts[-2]}_steps.pkl"))
    out.append(model.parent / "vecnormalize.pkl")
    return out


def _zip_algo(model: Path) -> str | None:
    """The algorithm a SB3 model zip holds, read from its ``data`` member (None if unclear);
    ValueError naming the file if it is not a readable SB3 zip."""
    try:
        with zipfile.ZipFile(model) as archive:
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, OSError, ValueError, EOFError) as err:
        raise ValueError(
            f"{model}: not a readable SB3 model zip (truncated, or another file?): {type(err).__name__}: {err}"
        ) from None
    if "buffer_size" in data or "tau" in data:
        return "sac"
    if "n_epochs" in data:
        return "ppo"
    return None


def _observation_normalised(meta: dict[str, Any]) -> bool:
    """Whether a run's ``run.json`` records that its policy acts on normalised observations."""
    norm = (meta.get("hyperparams") or {}).get("normalize") or {}
    return isinstance(norm, dict) and bool(norm) and bool(norm.get("norm_obs", True))


def _load_stats(path: Path) -> Any:
    """The VecNormalize object pickled in ``path``; ValueError naming the file if it is not one."""
    try:
        with open(path, "rb") as f:
            vecnorm = pickle.load(f)
    except (pickle.UnpicklingError, EOFError, AttributeError, ImportError, IndexError, ValueError) as err:
        raise ValueError(
            f"{path}: not a readable VecNormalize file (truncated or corrupt?): {type(err).__name__}: {err}"
        ) from None
    if not all(hasattr(vecnorm, a) for a in ("obs_rms", "norm_obs", "clip_obs", "epsilon")):
        raise ValueError(f"{path}: holds a {type(vecnorm).__name__}, not VecNormalize statistics")
    return vecnorm


class SB3Agent:
    """A deterministic SB3 policy (PPO or SAC) acting on raw observations.

    Args:
        path: a run folder of ``train.py`` or a model zip (trusted files only: see the module docstring).
        name: the agent's name in tables (default: the folder's name).
        stats: the VecNormalize file to use instead of the one found beside the model.

    Raises:
        FileNotFoundError: no model, or no VecNormalize file although ``run.json`` records
            observation normalisation (the policy would act on raw observations and perform far worse).
        ValueError: a broken ``run.json``, a model zip of the other algorithm or not readable, a
            VecNormalize file that does not unpickle; the message names the file.
    """

    def __init__(self, path: str | Path, name: str | None = None, stats: str | Path | None = None) -> None:
        from stable_baselines3 import PPO, SAC

        model_path, algo, stats_path = resolve_model(path)
        stats_path = Path(stats) if stats is not None else stats_path  # e.g. a checkpoint's own statistics
        meta_path = run_json_of(model_path) or zoo_params_of(model_path.parent)
        meta = run_meta(model_path)
        held = _zip_algo(model_path)
        if held is not None and held != algo:
            raise ValueError(
                f"{model_path}: holds a {held.upper()} model, but {meta_path} says algo {algo!r}"
            )
        if stats_path is None and _observation_normalised(meta):
            looked = ", ".join(p.name for p in _stats_candidates(model_path))
            raise FileNotFoundError(
                f"{model_path}: its VecNormalize file is missing (looked for {looked} in "
                f"{model_path.parent}); {meta_path} records observation normalisation, and without "
                "its statistics the policy acts on raw observations and performs far worse"
            )
        vecnorm = _load_stats(stats_path) if stats_path is not None else None
        self.algo = algo
        cls: type[PPO | SAC] = PPO if algo == "ppo" else SAC
        try:
            self.model = cls.load(model_path, device="cpu")
        except Exception as err:
            raise ValueError(
                f"{model_path}: does not load as {algo.upper()}: {type(err).__name__}: {err}"
            ) from err
        self.name = name or model_path.parent.name
        # the entries the model was trained on, by name: recorded in run.json by newer runs, else the
        # legacy observation of the model's size
        n = int(self.model.observation_space.shape[0])  # type: ignore[index]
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
        # what the policy was trained with that the agent now does itself, so that it acts on the
        # tracks' default env: the error features appended to its observation, the action's curve
        features = meta.get("observation_features") or {}
        #: the scales of the appended error features (:mod:`.observation_features`), or None
        self.feature_scales = check_scales(features["scales"]) if features else None
        curve = ((meta.get("hyperparams") or {}).get("env_kwargs") or {}).get("action_curve", "linear")
        if curve not in ACTION_CURVES:
            raise ValueError(f"{meta_path}: action_curve {curve!r} is not one of {ACTION_CURVES}")
        #: the curve the policy's actions go through (trained on ``action_curve``), its name
        self.action_curve = curve
        self._curve = ACTION_CURVES.index(curve)
        self._adapters: dict[int, np.ndarray | None] = {}
        self._obs_rms = None
        if vecnorm is not None and vecnorm.norm_obs:
            self._obs_rms = (vecnorm.obs_rms, vecnorm.clip_obs, vecnorm.epsilon)
        #: the policy compiled row by row (the same action for an observation in any batch), or None
        #: for an architecture it does not cover: then torch's predict, one row at a time
        self.compiled = compile_policy(self.model)

    def reset(self) -> None:
        """Stateless (MLP policies): nothing to forget."""

    def _normalize(self, obs: np.ndarray) -> np.ndarray:
        if self._obs_rms is None:
            return obs
        rms, clip, eps = self._obs_rms
        return np.clip((obs - rms.mean) / np.sqrt(rms.var + eps), -clip, clip).astype(np.float32)

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The policy's action for the observation (``info`` is not used): :meth:`act_batch`'s row."""
        x = np.asarray(obs, dtype=np.float32)
        if x.ndim != 1:
            raise ValueError(f"observation: expected one observation (1-D), got shape {x.shape}")
        action = self.act_batch(x[None])[0]
        return check_action(action, int(np.size(action)))  # 4, or 5 for a clocked residual's policy

    def batched(self, num_envs: int) -> BatchedPolicy:
        """The batch form (:func:`agents.base.batch_agent`): :class:`BatchedPolicy`."""
        return BatchedPolicy(self, num_envs)

    def act_batch(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic actions (float32 (N, A) in the action space) for N observations (N, D):
        each row the same bits as that observation alone gives (:mod:`.compiled_policy`). ValueError
        for an observation of another size or a non-finite action."""
        x = np.asarray(obs, dtype=np.float32)
        if x.ndim != 2:
            raise ValueError(f"observation: expected a batch (N, D), got shape {x.shape}")
        size = x.shape[1]
        if size not in self._adapters:  # by the observation's size: with or without the anemometer
            if size not in (OBSERVATION.size, OBSERVATION_NO_WIND.size):
                raise ValueError(
                    f"observation: expected {OBSERVATION.size} or {OBSERVATION_NO_WIND.size} entries, got {size}"
                )
            env_names = (
                OBSERVATION.entry_names if size == OBSERVATION.size else OBSERVATION_NO_WIND.entry_names
            )
            self._adapters[size] = observation_adapter(self.observation_names, env_names)
        pick = self._adapters[size]
        if pick is not None:
            x = x[:, pick]
        if self.feature_scales is not None:
            x = error_features(x, self.observation_names, self.feature_scales)
        x = self._normalize(x)
        if self.compiled is not None:
            action = self.compiled(x)
        else:
            action = np.stack([self.model.predict(row, deterministic=True)[0] for row in x])
        action = np.asarray(action, dtype=np.float32).reshape(len(x), -1)
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action: must be finite, got {action.tolist()}")
        if self._curve != CURVE_LINEAR:  # the commands the curved env would have given the drives
            commands = np.empty(action.shape)
            curve_commands(action.astype(np.float64), self._curve, commands)
            action = commands.astype(np.float32)
        return action


class BatchedPolicy:
    """:class:`SB3Agent` over N episodes (stateless): its :meth:`~SB3Agent.act_batch` on the active
    rows, clipped to [−1, 1]; each row the same bits as :meth:`SB3Agent.act`."""

    def __init__(self, policy: SB3Agent, num_envs: int) -> None:
        self.policy, self.num_envs = policy, num_envs
        self.size = int(np.prod(policy.model.action_space.shape or (1,)))

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Stateless: nothing to forget."""

    def act(self, obs: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        out = np.zeros((self.num_envs, self.size), dtype=np.float32)
        rows = np.flatnonzero(active_rows(self.num_envs, active))
        if len(rows):
            out[rows] = np.clip(self.policy.act_batch(np.asarray(obs)[rows]), -1.0, 1.0)
        return out
