"""What one training run is, decided before any work: the hyperparameter file (rl-zoo3's layout) and
its block, ``--override``, the checks of every key, and :class:`RunConfig` (:func:`configure`).

The hyperparameter files ship inside the package (``agents/learning/hyperparams/``, :data:`HYPERPARAMS`),
so ``--config`` takes a path or the name of a shipped file from any directory and installation.
"""

from __future__ import annotations

import argparse
import copy
import inspect
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.utils import LinearSchedule

from crane_env.envs.tracks import SELECTION_SEEDS, TRACKS, training_seed

from .run_blocks import (
    callbacks_of,
    make_callbacks,
    residual_of,
    schedule_of,
    settle_of,
    shaping_of,
    training_wrappers_of,
)
from .run_folder import TMP_SUFFIX, check_evaluations, check_out, check_run_folder

__all__ = [
    "ENV_ID",
    "ENV_IDS",
    "HYPERPARAMS",
    "MAX_SEED",
    "SCRIPT_KEYS",
    "RunConfig",
    "apply_override",
    "check_hyperparam_types",
    "check_hyperparams",
    "configure",
    "load_hyperparams",
    "portable_config",
    "read_yaml",
    "resolve_config",
    "resolve_schedules",
]


#: The shipped hyperparameter files (rl-zoo3 layout), found through the package, not the repository.
HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams"


#: How the shipped files are spelled from the repository's root (``agents/learning/hyperparams/<name>``),
#: and how runs before the package's subfolders recorded them (``agents/hyperparams/<name>``).
SHIPPED_PARTS, LEGACY_PARTS = ("agents", "learning", "hyperparams"), ("agents", "hyperparams")


ENV_ID = "CraneWind-v0"


#: The environment ids a YAML block may be keyed by: the four tracks (the native batch) and the mixture
#: of all of them (``CraneWindMixture-v0``, one track drawn per episode).
ENV_IDS = (*(t.id for t in TRACKS), "CraneWindMixture-v0")


#: Keys of the YAML block that configure this script rather than the algorithm.
SCRIPT_KEYS = (
    "policy",
    "n_envs",
    "n_timesteps",
    "normalize",
    "env_kwargs",
    "eval_env_kwargs",
    "residual",
    "vec_env_wrapper",
    "env_wrapper",
    "env_id",
    "callback",
)


#: Seed offset of the evaluation environments, so they never draw the training episodes' wind.
#: Seeds must be below this (numpy's limit 2**32, less the offsets of the sub-environments).
MAX_SEED = 2**31


def resolve_config(path: str | Path) -> Path:
    """The YAML file ``path`` names: the path itself if it exists (relative to the working directory),
    else the shipped file of that name in :data:`HYPERPARAMS` when ``path`` is a bare file name or
    spelled ``agents/learning/hyperparams/<name>`` (as in the sweep files; ``agents/hyperparams/<name>``
    in older runs' run.json). Otherwise ``path`` unchanged, for the caller to report as missing."""
    path = Path(path)
    if path.exists():
        return path
    if (
        path.parent == Path()
        or path.parent.parts[-3:] == SHIPPED_PARTS
        or path.parent.parts[-2:] == LEGACY_PARTS
    ):
        shipped = HYPERPARAMS / path.name
        if shipped.exists():
            return shipped
    return path


def portable_config(path: Path) -> str:
    """How run.json records the config file: a shipped file as ``agents/learning/hyperparams/<name>`` (which
    :func:`resolve_config` finds from any folder and installation), any other file as given."""
    try:
        if Path(path).resolve().parent == HYPERPARAMS.resolve():
            return f"{'/'.join(SHIPPED_PARTS)}/{Path(path).name}"
    except OSError:
        pass
    return str(path)


def read_yaml(path: Path) -> Any:
    """The plain data of a YAML file (no code is evaluated). A file that cannot be read or parsed raises
    ValueError with one line naming the file and, for bad YAML, the line and the problem."""
    try:
        with open(path) as f:
            return yaml.safe_load(f)
    except OSError as err:
        raise ValueError(f"{path}: cannot read it: {err.strerror or err}") from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise ValueError(f"{path}: malformed YAML{where}: {problem}") from None


def load_hyperparams(path: Path, env: str | None = None) -> dict[str, Any]:
    """The block of an rl-zoo3-style YAML file (plain data: no code is evaluated) for one environment
    id: ``env`` (ValueError if the file has no such block), else ``CraneWind-v0`` if the file has it,
    else the file's only block. The id is returned under the key ``env_id`` (see :func:`make_vec_env`)."""
    blocks = read_yaml(path)
    if not isinstance(blocks, dict) or not blocks:
        raise ValueError(f"config: {path} has no environment block (e.g. {ENV_ID!r})")
    if env is not None:
        if env not in blocks:
            raise ValueError(f"--env: {path} has no {env!r} block (its blocks: {list(blocks)})")
        env_id = env
    elif ENV_ID in blocks:
        env_id = ENV_ID
    elif len(blocks) == 1:
        env_id = next(iter(blocks))
    else:
        raise ValueError(f"config: {path} has no {ENV_ID!r} block and several others: {list(blocks)}")
    if env_id not in ENV_IDS:
        raise ValueError(f"config: {path}: {env_id!r} is not one of this package's environments {ENV_IDS}")
    if not isinstance(blocks[env_id], dict):
        raise ValueError(f"config: {path}: the {env_id!r} block is not a mapping")
    return {**blocks[env_id], "env_id": env_id}


def check_hyperparams(
    hp: dict[str, Any], algo_cls: type, override: dict[str, Any] | None, config: Path
) -> None:
    """ValueError naming the key (and where it came from: ``--override`` or the config file) for a key
    that is neither one of :data:`SCRIPT_KEYS` nor a keyword of the algorithm's constructor."""
    known = set(inspect.signature(algo_cls).parameters) - {"policy", "env"}
    known |= set(SCRIPT_KEYS)
    for key in hp:
        if key not in known:
            source = "--override" if override and key in override else f"config {config}"
            raise ValueError(
                f"{source}: {key!r} is not a hyperparameter of {algo_cls.__name__} nor a key of this script "
                f"({', '.join(SCRIPT_KEYS)})"
            )
    for key in ("env_kwargs", "eval_env_kwargs", "normalize"):
        if hp.get(key) is not None and not isinstance(hp[key], dict):
            raise ValueError(f"{key}: expected a mapping, got {hp[key]!r}")


#: Hyperparameters whose value may be a schedule (rl-zoo3's ``lin_<value>``, see :func:`resolve_schedules`).
SCHEDULE_KEYS = ("learning_rate", "clip_range")


#: Hyperparameters whose numeric default also takes another form (SAC's ``train_freq: [1, episode]``).
NOT_ONLY_NUMBERS = ("train_freq",)


def check_hyperparam_types(algo_kwargs: dict[str, Any], algo_cls: type) -> None:
    """ValueError naming the key for a value of the wrong kind, which the algorithm's constructor would
    take and learning would fail on (``gamma: "high"``): where the constructor's default is a number
    the value must be a finite number (an integer where the default is one; a schedule for
    :data:`SCHEDULE_KEYS`), where it is a boolean a boolean."""
    params = inspect.signature(algo_cls).parameters
    for key, value in algo_kwargs.items():
        default = params[key].default if key in params else None
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise ValueError(f"{key}: expected true or false, got {value!r}")
        elif isinstance(default, (int, float)) and key not in NOT_ONLY_NUMBERS:
            if key in SCHEDULE_KEYS and callable(value):
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{key}: expected a finite number, got {value!r}")
            if isinstance(default, int) and not float(value).is_integer():
                raise ValueError(f"{key}: expected an integer, got {value!r}")


def apply_override(hp: dict[str, Any], override: dict[str, Any] | None) -> dict[str, Any]:
    """The YAML block updated by ``--override`` (plain JSON data); the env keyword dicts are merged."""
    if override is None:
        return hp
    if not isinstance(override, dict):
        raise ValueError(f"override: expected a JSON object, got {override!r}")
    out = dict(hp)
    for key, value in override.items():
        if key in ("env_kwargs", "eval_env_kwargs") and isinstance(value, dict):
            out[key] = {**dict(out.get(key) or {}), **value}
        else:
            out[key] = value
    return out


def resolve_schedules(algo_kwargs: dict[str, Any]) -> dict[str, Any]:
    """rl-zoo3's ``lin_<value>`` strings for ``learning_rate`` (-) and ``clip_range`` (-): decay linearly
    from <value> to 0 over the run (SB3's LinearSchedule, which pickles by reference into saved models)."""
    out = dict(algo_kwargs)
    for key in ("learning_rate", "clip_range"):
        value = out.get(key)
        if isinstance(value, str):
            if not value.startswith("lin_"):
                raise ValueError(f"{key}: expected a number or 'lin_<number>', got {value!r}")
            try:
                start = float(value[4:])
            except ValueError:
                raise ValueError(f"{key}: expected a number or 'lin_<number>', got {value!r}") from None
            out[key] = LinearSchedule(start, 0.0, 1.0)
    return out


@dataclass
class RunConfig:
    """What one run is, decided before any work (:func:`configure`).

    Attributes:
        args: the options; parser: their parser (usage errors go through it, exit status 2).
        algo_cls: PPO or SAC; out: the run folder; config_path: the YAML file read.
        hp: the YAML block with ``--override`` applied, its env id under ``env_id``.
        n_envs, total: sub-environments and env steps of the run.
        algo_kwargs: the algorithm's keyword arguments (``lin_<value>`` schedules resolved).
        residual, schedule: the residual's or the clock schedule's set-up, or None.
        shaping: the training batch's progress shaping (keyword arguments) or None; settle: its
        settle-time reward (keyword arguments) or None; callbacks: the block's training-only
        callbacks (class name, keyword arguments).
        train_seed: the first training environment's seed (the training range);
        eval_seed: the first evaluation environment's seed (selection seeds).
        run_id: the run's identity (run.json's ``run_id``, and every checkpoint's identity file).
    """

    args: argparse.Namespace
    parser: argparse.ArgumentParser
    algo_cls: Any
    out: Path
    config_path: Path
    hp: dict[str, Any]
    n_envs: int
    total: int
    algo_kwargs: dict[str, Any]
    residual: dict[str, Any] | None
    schedule: dict[str, Any] | None
    train_seed: int
    eval_seed: int
    shaping: dict[str, Any] | None = None
    settle: dict[str, Any] | None = None
    callbacks: tuple[tuple[str, dict[str, Any]], ...] = ()
    wrappers: tuple[tuple[str, dict[str, Any]], ...] = ()
    run_id: str = ""

    @property
    def ckpt_dir(self) -> Path:
        return self.out / "checkpoints"

    @property
    def normalize(self) -> dict[str, Any]:
        """VecNormalize's keyword arguments ({} for none)."""
        return self.hp.get("normalize") or {}

    @property
    def evaluations(self) -> Path:
        return self.out / "evaluations.npz"

    @property
    def evaluations_tmp(self) -> Path:
        return self.out / f"evaluations{TMP_SUFFIX}.npz"  # np.savez insists on the .npz suffix


def configure(args: argparse.Namespace, parser: argparse.ArgumentParser) -> RunConfig:
    """Step 1, the hyperparameters and the run folder: the config file and its block, ``--override``,
    the step counts, the seeds of the protocol, a writable ``--out``. Every usage error stops here,
    before any work, with one line and exit status 2."""
    algo_cls = PPO if args.algo == "ppo" else SAC
    out = args.out or Path("runs") / f"{args.algo}_seed{args.seed}"
    config_path = resolve_config(args.config or f"{args.algo}.yml")
    if not config_path.exists():
        parser.error(f"--config: {config_path} does not exist (nor in {HYPERPARAMS})")
    try:
        hp = apply_override(load_hyperparams(config_path, args.env), args.override)
        check_hyperparams(hp, algo_cls, args.override, config_path)
        n_envs = args.n_envs or int(hp.get("n_envs", 8))
        total = args.timesteps or int(hp.get("n_timesteps", 100_000))
        if n_envs < 1 or total < 1:
            raise ValueError(f"n_envs and n_timesteps must be >= 1, got {n_envs} and {total}")
        # a deep copy: SB3's SAC adds keys to policy_kwargs in place, which run.json must not record
        algo_kwargs = resolve_schedules(copy.deepcopy({k: v for k, v in hp.items() if k not in SCRIPT_KEYS}))
        residual = residual_of(hp)
        schedule = schedule_of(hp)
        shaping = shaping_of(hp)
        settle = settle_of(hp)
        callbacks = tuple(callbacks_of(hp))
        make_callbacks(callbacks)  # a bad argument is a usage error now, not after the envs are built
        wrappers = tuple(training_wrappers_of(hp))
        check_hyperparam_types(algo_kwargs, algo_cls)
        check_out(out)
        run_id = check_run_folder(args, out)
        if args.resume:
            check_evaluations(out / "evaluations.npz", args.eval_episodes)
    except (TypeError, ValueError) as err:
        parser.error(str(err))
    # the seed protocol (docs/model.md §9): training envs from their own range, the evaluation that keeps
    # the best model (a choice between models) on selection seeds, never on evaluation seeds
    return RunConfig(
        args=args,
        parser=parser,
        algo_cls=algo_cls,
        out=out,
        config_path=config_path,
        hp=hp,
        n_envs=n_envs,
        total=total,
        algo_kwargs=algo_kwargs,
        residual=residual,
        schedule=schedule,
        train_seed=training_seed(args.seed),
        eval_seed=SELECTION_SEEDS.start,
        shaping=shaping,
        settle=settle,
        callbacks=callbacks,
        wrappers=wrappers,
        run_id=run_id,
    )
