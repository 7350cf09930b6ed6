"""Train an anti-sway controller on CraneWind-v0 with Stable-Baselines3 (PPO or SAC).

    python -m agents.learning.training --algo ppo --timesteps 300000 --n-envs 16 --seed 0 --out runs/ppo0
    python -m agents.learning.training --algo sac --config sac.yml --out runs/sac0 --resume
    python train.py ...                      # the same, from a checkout of the repository
    python train.py --algo ppo --env CraneWindMixture-v0 --out runs/ppo_schedule   # the shipped ppo's config

Read top to bottom: options -> hyperparameters (YAML, rl-zoo3 layout; ``--env`` picks the block, whose
env id is the environment) -> environments (a track's native vector env through its SB3 adapter, or one
``CraneWindMixture-v0`` per sub-environment for the generalists; observations normalised by
VecNormalize) -> model (new, or the last checkpoint with --resume) -> callbacks (checkpoints,
evaluation on the paper scenario keeping the best model, TensorBoard) -> learn (Ctrl-C saves a
checkpoint) -> save. Without arguments it runs a short PPO training (``ppo.yml``'s ``CraneWind-v0``
block: 300 000 steps on the paper track, a few minutes on 2 cores) and prints its report
(:func:`agents.learning.run_report.run_report`: the run against ``lqr_fast`` and ``zero`` on selection
seeds, then the next commands).

The hyperparameter files ship inside the package (``agents/learning/hyperparams/``, :data:`HYPERPARAMS`), so
this works from any directory and from an installed wheel: ``--config`` takes a path, or the name of a
shipped file (``ppo_plain.yml``, also spelled ``agents/learning/hyperparams/ppo_plain.yml``). They hold
what is shipped: ``ppo.yml`` and ``sac.yml`` (a ``CraneWind-v0`` block, the paper track; a
``CraneWindMixture-v0`` block, the shipped clock schedules) and ``ppo_plain.yml``; the configurations
tried and not shipped are in the repository's ``experiments/hyperparams/``. Every key of a block is one
rl-zoo3 knows, so ``python -m rl_zoo3.train --conf-file`` reads the same files. The training-only
aids of a plain per-step policy are rl-zoo3 keys too: ``callback`` names
:class:`~agents.learning.log_std_schedule.LogStdSchedule` (an exploration schedule) or
:class:`~agents.learning.start_curriculum.StartCurriculum` (a curriculum over the paper move's
distance: episodes start nearer the target early in the run), and
``vec_env_wrapper`` names :class:`~agents.learning.progress_shaping.ProgressShapingVecEnv`
(potential-based shaping of the training batch's reward; the evaluation keeps the env's own).

Threads: the env's numba kernel runs on one thread (:data:`ENV_THREADS`), torch on ``--num-threads``
(default 1); on 2 shared cores more threads cost more than they give
(``benchmarks/bench_training.py`` measures both).

A run folder holds: best_model.zip + best_model_vecnormalize.pkl (chosen by evaluation),
final_model.zip + vecnormalize.pkl, checkpoints/, evaluations.npz, tb/ (TensorBoard), run.json.

Every file of a run is written all or nothing (a temporary file renamed over the old one), so a crash or
Ctrl-C mid-save leaves the previous file, never a truncated one. ``--resume`` continues from the newest
checkpoint whose model, VecNormalize statistics and (SAC) replay buffer all load, saying which newer ones
it skipped and why, and it keeps the evaluation history and the best mean reward, so ``evaluations.npz``
grows and ``best_model.zip`` is replaced only by a better model. A run folder has an identity
(``run.json``'s ``run_id``, repeated beside every checkpoint): a fresh run refuses an ``--out`` holding
another run's files, and ``--resume`` continues only its own run's checkpoints. Usage errors (a missing
or malformed config, an unknown hyperparameter, a value the model, its normalisation or its callbacks
cannot be built with, a damaged evaluation history on ``--resume``, an --out that cannot be written)
stop before any file is written, with one line and exit status 2.

Steps are environment steps of one sub-environment (0.1 s of simulated time each); every count
below (``--timesteps``, ``--eval-freq``, ``--checkpoint-freq``) is summed over the sub-environments.
"""

from __future__ import annotations

import argparse
import copy
import importlib
import inspect
import json
import os
import shlex
import sys
import time
import uuid
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from crane_env.envs.tracks import SELECTION_SEEDS, TRACKS, training_seed

from ..cli_errors import CliParser
from .run_report import run_report

#: The shipped hyperparameter files (rl-zoo3 layout), found through the package, not the repository.
HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams"
#: How the shipped files are spelled from the repository's root (``agents/learning/hyperparams/<name>``),
#: and how runs before the package's subfolders recorded them (``agents/hyperparams/<name>``).
SHIPPED_PARTS, LEGACY_PARTS = ("agents", "learning", "hyperparams"), ("agents", "hyperparams")
ENV_ID = "CraneWind-v0"
#: The environment ids a YAML block may be keyed by: the four tracks (the native batch) and the mixture
#: of all of them (``CraneWindMixture-v0``, one track drawn per episode).
ENV_IDS = (*(t.id for t in TRACKS), "CraneWindMixture-v0")
#: rl-zoo3's name for the residual wrapper (``vec_env_wrapper``), see :func:`residual_of`.
RESIDUAL_WRAPPER = "agents.learning.residual.ResidualVecEnv"
#: rl-zoo3's name for the training-only reward wrapper (``vec_env_wrapper``), see :func:`shaping_of`.
SHAPING_WRAPPER = "agents.learning.progress_shaping.ProgressShapingVecEnv"
#: rl-zoo3's name for the training-only settle-time reward (``vec_env_wrapper``), see :func:`settle_of`.
SETTLE_WRAPPER = "agents.learning.settle_reward.SettleTimeRewardVecEnv"
#: Further ``vec_env_wrapper`` entries, each built as ``cls(batch, **kwargs)`` on the training batch and
#: on the evaluation batch with the overrides given here (the same layers, which SB3's evaluation walks
#: to copy the normalisation): a training-only reward bonus (0 in the evaluation) and the plain
#: policies' observation transform (the same in both; the agent applies it too, from run.json).
TRAINING_WRAPPERS: dict[str, dict[str, Any]] = {
    "agents.learning.circle_bonus.CircleBonusVecEnv": {"bonus": 0.0},
    "agents.learning.observation_features.ErrorFeatureVecEnv": {},
}
#: The training-only callbacks a block's ``callback`` key (rl-zoo3's) may name, with their keyword
#: arguments; they see the model, not the evaluation.
CALLBACKS = (
    "agents.learning.log_std_schedule.LogStdSchedule",
    "agents.learning.start_curriculum.StartCurriculum",
)
#: Threads of the vector env's numba kernel during training: one, chosen on purpose (the other core
#: runs the update; under load the measured default falls back to one anyway,
#: ``benchmarks/bench_training.py``). A block's ``env_kwargs: {num_threads: k}`` overrides it.
ENV_THREADS = 1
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
#: What a partly written file is called while it is written (see :func:`atomic_save`).
TMP_SUFFIX = ".tmp"

__all__ = [
    "HYPERPARAMS",
    "RunConfig",
    "apply_override",
    "atomic_save",
    "build_callbacks",
    "build_envs",
    "build_model",
    "build_parser",
    "check_hyperparams",
    "checkpoints",
    "configure",
    "latest_checkpoint",
    "learn",
    "load_hyperparams",
    "main",
    "make_vec_env",
    "read_yaml",
    "resolve_config",
    "resolve_schedules",
    "save_checkpoint",
    "save_run",
]


# --- options ---------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    """The command line (see the module docstring for the units of the step counts)."""
    p = CliParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", choices=("ppo", "sac"), default="ppo")
    p.add_argument(
        "--timesteps", type=int, default=None, help="total env steps (default: the YAML's n_timesteps)"
    )
    p.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: the YAML's n_envs)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=None, help="run folder (default: runs/<algo>_seed<seed>)")
    p.add_argument(
        "--config",
        type=Path,
        default=None,
        help="YAML hyperparameters: a path, or the name of a file shipped in agents/learning/hyperparams/ "
        "(default: <algo>.yml)",
    )
    p.add_argument(
        "--env",
        default=None,
        choices=ENV_IDS,
        help=f"the config's block (an env id, as rl-zoo3's --env; default: {ENV_ID} if the file has it, "
        "else its only block)",
    )
    p.add_argument("--resume", action="store_true", help="continue from the last checkpoint in --out")
    p.add_argument(
        "--override",
        type=_json_object,
        default=None,
        metavar="JSON",
        help='update the YAML block, e.g. \'{"learning_rate": 1e-4, "env_kwargs": {"wind_speed": [0, 10]}}\' '
        "(env_kwargs and eval_env_kwargs are merged key by key)",
    )
    p.add_argument("--eval-freq", type=int, default=20_000, help="env steps between evaluations")
    p.add_argument("--eval-episodes", type=int, default=10)
    p.add_argument("--checkpoint-freq", type=int, default=50_000, help="env steps between checkpoints")
    p.add_argument(
        "--benchmark-episodes",
        type=int,
        default=0,
        help="after training, benchmark this many stochastic episodes against the replay",
    )
    p.add_argument(
        "--max-minutes",
        type=float,
        default=None,
        help="stop learning after this many minutes of wall time (this invocation), then save as at the end",
    )
    p.add_argument(
        "--num-threads",
        type=int,
        default=1,
        help="torch threads of the update (as rl-zoo3's --num-threads; default 1: the env's kernel "
        "runs on one thread, see benchmarks/bench_training.py)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _json_object(text: str) -> dict[str, Any]:
    """``--override``'s value: a JSON object (argparse reports the error as a usage error)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as err:
        raise argparse.ArgumentTypeError(f"not valid JSON ({err}): {text!r}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object {{...}}, got {text!r}")
    return value


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """The options of ``argv`` (``sys.argv[1:]`` if None); exits with status 2 on a bad one."""
    p = build_parser()
    args = p.parse_args(None if argv is None else list(argv))
    for name in ("timesteps", "n_envs", "eval_freq", "eval_episodes", "checkpoint_freq", "num_threads"):
        value = getattr(args, name)
        if value is not None and value < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1, got {value}")
    if args.max_minutes is not None and not (args.max_minutes > 0 and args.max_minutes < float("inf")):
        p.error(f"--max-minutes must be a positive number, got {args.max_minutes}")
    if not 0 <= args.seed < MAX_SEED:
        p.error(f"--seed must be >= 0 and < 2**31, got {args.seed}")
    return args


# --- hyperparameters ---------------------------------------------------------------------------------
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


def _wrapper_entries(hp: dict[str, Any], key: str) -> list[Any]:
    """rl-zoo3's ``env_wrapper`` / ``vec_env_wrapper`` value as a list (it may be one entry or none)."""
    value = hp.get(key)
    return value if isinstance(value, list) else [value] if value else []


def residual_of(hp: dict[str, Any]) -> dict[str, Any] | None:
    """The residual set-up of a YAML block, ``{reference, scale[, clock]}`` (agent name, weight (-), clock (-)) or None: this
    script's ``residual`` key, or rl-zoo3's ``vec_env_wrapper`` naming :class:`agents.learning.residual.ResidualVecEnv`
    with its keyword arguments (the spelling ``python -m rl_zoo3.train --conf-file`` understands)."""
    if hp.get("residual"):
        residual = dict(hp["residual"])
    else:
        wrappers = _wrapper_entries(hp, "vec_env_wrapper")
        found = [w for w in wrappers if isinstance(w, dict) and RESIDUAL_WRAPPER in w]
        other = [
            w
            for w in wrappers
            if not (isinstance(w, dict) and RESIDUAL_WRAPPER in w)
            and _wrapper_name(w) not in (SHAPING_WRAPPER, SETTLE_WRAPPER, *TRAINING_WRAPPERS)
        ]
        if other:
            raise ValueError(
                f"vec_env_wrapper: only {', '.join((RESIDUAL_WRAPPER, SHAPING_WRAPPER, SETTLE_WRAPPER, *TRAINING_WRAPPERS))}"
                f" with their arguments are known, got {other}"
            )
        if not found:
            return None
        residual = dict(found[0][RESIDUAL_WRAPPER] or {})
    if not {"reference", "scale"} <= set(residual) <= {"reference", "scale", "clock"}:
        raise ValueError(
            f"residual: expected the keys reference, scale and optionally clock, got {residual!r}"
        )
    return residual


def _wrapper_name(entry: Any) -> str | None:
    """The class named by one entry of rl-zoo3's wrapper lists (a string, or a one-key mapping)."""
    if isinstance(entry, str):
        return entry
    if isinstance(entry, dict) and len(entry) == 1:
        return str(next(iter(entry)))
    return None


def shaping_of(hp: dict[str, Any]) -> dict[str, Any] | None:
    """The progress shaping of a YAML block (the keyword arguments of
    :class:`agents.learning.progress_shaping.ProgressShapingVecEnv`, named in rl-zoo3's
    ``vec_env_wrapper``), or None. Its ``gamma`` defaults to the block's (the invariance needs it);
    another gamma than the block's is refused."""
    found = [w for w in _wrapper_entries(hp, "vec_env_wrapper") if _wrapper_name(w) == SHAPING_WRAPPER]
    if not found:
        return None
    if len(found) > 1:
        raise ValueError(f"vec_env_wrapper: {SHAPING_WRAPPER} given {len(found)} times")
    entry = found[0]
    kwargs = dict((entry.get(SHAPING_WRAPPER) or {}) if isinstance(entry, dict) else {})
    if not set(kwargs) <= {"gamma", "weight", "scale"}:
        raise ValueError(f"vec_env_wrapper: {SHAPING_WRAPPER} takes gamma, weight and scale, got {kwargs!r}")
    gamma = float(hp.get("gamma", 0.99))
    if "gamma" in kwargs and float(kwargs["gamma"]) != gamma:
        raise ValueError(
            f"vec_env_wrapper: the shaping's gamma {kwargs['gamma']} differs from the algorithm's {gamma}; "
            "potential-based shaping keeps the optimal policy only with the same discount"
        )
    return {**kwargs, "gamma": gamma}


def settle_of(hp: dict[str, Any]) -> dict[str, Any] | None:
    """The settle-time reward of a YAML block (the keyword arguments of
    :class:`agents.learning.settle_reward.SettleTimeRewardVecEnv`, named in rl-zoo3's
    ``vec_env_wrapper``), or None. It replaces the training batch's reward, so it cannot be combined
    with the progress shaping of the env's reward."""
    found = [w for w in _wrapper_entries(hp, "vec_env_wrapper") if _wrapper_name(w) == SETTLE_WRAPPER]
    if not found:
        return None
    if len(found) > 1:
        raise ValueError(f"vec_env_wrapper: {SETTLE_WRAPPER} given {len(found)} times")
    if shaping_of(hp) is not None:
        raise ValueError(f"vec_env_wrapper: {SETTLE_WRAPPER} and {SHAPING_WRAPPER} cannot be combined")
    entry = found[0]
    kwargs = dict((entry.get(SETTLE_WRAPPER) or {}) if isinstance(entry, dict) else {})
    known = {"radius", "failure_penalty", "env_weight", "weight"}
    if not set(kwargs) <= known:
        raise ValueError(f"vec_env_wrapper: {SETTLE_WRAPPER} takes {sorted(known)}, got {kwargs!r}")
    return kwargs


def training_wrappers_of(hp: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """(class name, keyword arguments) of the block's :data:`TRAINING_WRAPPERS` entries of
    ``vec_env_wrapper``, in their order (each at most once); ValueError for arguments that are not a mapping."""
    out: list[tuple[str, dict[str, Any]]] = []
    for entry in _wrapper_entries(hp, "vec_env_wrapper"):
        name = _wrapper_name(entry)
        if name not in TRAINING_WRAPPERS:
            continue
        if any(n == name for n, _ in out):
            raise ValueError(f"vec_env_wrapper: {name} given twice")
        kwargs = entry.get(name) if isinstance(entry, dict) else None
        if kwargs is not None and not isinstance(kwargs, dict):
            raise ValueError(f"vec_env_wrapper: {name}'s arguments must be a mapping, got {kwargs!r}")
        out.append((name, dict(kwargs or {})))
    return out


def _import(name: str) -> Any:
    module, _, cls = name.rpartition(".")
    return getattr(importlib.import_module(module), cls)


def callbacks_of(hp: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """(class name, keyword arguments) of each entry of rl-zoo3's ``callback`` key of a YAML block
    (one entry or a list; an entry is a name or a one-key mapping to its keyword arguments). Only the
    names of :data:`CALLBACKS` are known: ValueError for another."""
    out = []
    for entry in _wrapper_entries(hp, "callback"):
        name = _wrapper_name(entry)
        if name not in CALLBACKS:
            raise ValueError(f"callback: only {', '.join(CALLBACKS)} are known, got {entry!r}")
        kwargs = entry.get(name) if isinstance(entry, dict) else None
        if kwargs is not None and not isinstance(kwargs, dict):
            raise ValueError(f"callback: {name}'s arguments must be a mapping, got {kwargs!r}")
        out.append((name, dict(kwargs or {})))
    return out


def make_callbacks(entries: Sequence[tuple[str, dict[str, Any]]]) -> list[Any]:
    """The callbacks :func:`callbacks_of` named, built (a bad argument raises ValueError or TypeError)."""
    return [_import(name)(**kwargs) for name, kwargs in entries]


def schedule_of(hp: dict[str, Any]) -> dict[str, Any] | None:
    """The clock schedule of a YAML block, ``{reference, clock[, period][, paired]}`` (agent name,
    authority (-), control steps per decision, the reward paired with the reference's) or None:
    rl-zoo3's ``env_wrapper`` naming :class:`agents.learning.clock_schedule.ClockScheduleEnv` with its keyword
    arguments. A block cannot have both
    a schedule and a residual."""
    from .clock_schedule import SCHEDULE_WRAPPER

    wrappers = _wrapper_entries(hp, "env_wrapper")
    found = [w for w in wrappers if isinstance(w, dict) and SCHEDULE_WRAPPER in w]
    if len(found) != len(wrappers):
        raise ValueError(f"env_wrapper: only {SCHEDULE_WRAPPER} with its arguments is known, got {wrappers}")
    if not found:
        return None
    schedule = dict(found[0][SCHEDULE_WRAPPER] or {})
    if not {"reference", "clock"} <= set(schedule) <= {"reference", "clock", "period", "paired"}:
        raise ValueError(
            f"env_wrapper: expected the keys reference, clock and optionally period and paired, got {schedule!r}"
        )
    if residual_of(hp):
        raise ValueError("env_wrapper: a clock schedule and a residual (vec_env_wrapper) cannot be combined")
    if hp.get("env_id", "CraneWindMixture-v0") != "CraneWindMixture-v0":
        raise ValueError(f"env_wrapper: a clock schedule trains on CraneWindMixture-v0, not {hp['env_id']!r}")
    return {"period": 0, **schedule}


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
    import math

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
    from stable_baselines3.common.utils import LinearSchedule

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


# --- environments and checkpoints ----------------------------------------------------------------------
def make_vec_env(
    n_envs: int,
    seed: int,
    env_kwargs: dict[str, Any],
    residual: dict[str, Any] | None,
    env_id: str = ENV_ID,
    schedule: dict[str, Any] | None = None,
) -> Any:
    """``n_envs`` environments of ``env_id`` as an SB3 VecEnv, with episode statistics: a track's id is
    the native batch (one numba call a step) with the track's options under ``env_kwargs``; the mixture
    (``CraneWindMixture-v0``) the native mixture batch too, or, under a clock schedule or a residual on
    a reference that is not compiled, one Python env per sub-environment. The batch's kernel runs on :data:`ENV_THREADS` thread(s) unless
    ``env_kwargs`` sets ``num_threads``. With ``residual`` ({reference: agent
    name, scale: weight (-)}) the policy's actions correct a reference agent's; with ``schedule``
    ({reference, clock, period}, mixture only) each sub-environment is a
    :class:`~agents.learning.clock_schedule.ClockScheduleEnv` whose steps are the policy's decisions.
    Sub-environment ``i`` is seeded ``seed + i``."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecMonitor

    from crane_env.envs.sb3 import CraneWindSB3VecEnv
    from crane_env.envs.tracks import track

    from .residual import compiled_reference

    venv: VecEnv
    env_kwargs = {"num_threads": ENV_THREADS, **env_kwargs}
    native_residual = not residual or compiled_reference(residual["reference"])
    if env_id == "CraneWindMixture-v0" and not schedule and native_residual:
        venv = CraneWindSB3VecEnv(num_envs=n_envs, env_id=env_id, **env_kwargs)
    elif env_id == "CraneWindMixture-v0":
        from crane_env.envs.mixture import TrackMixtureEnv

        env_kwargs.pop("num_threads")  # one Python env per sub-environment: no batch to thread

        envs: list[Any] = [
            TrackMixtureEnv(**env_kwargs) for _ in range(n_envs)
        ]  # errors here, not in a thunk
        if schedule:
            from .clock_schedule import ClockScheduleEnv

            envs = [ClockScheduleEnv(e, **schedule) for e in envs]
        venv = DummyVecEnv([lambda e=e: e for e in envs])  # type: ignore[misc]
    else:
        if schedule:
            raise ValueError(f"env_wrapper: a clock schedule trains on CraneWindMixture-v0, not {env_id!r}")
        venv = CraneWindSB3VecEnv(num_envs=n_envs, **{**track(env_id).kwargs, **env_kwargs})
    venv.seed(seed)
    if residual:
        from .residual import ResidualVecEnv

        venv = ResidualVecEnv(venv, residual["reference"], residual["scale"], residual.get("clock", 0.0))
    return VecMonitor(venv)


def atomic_save(path: Path, save: Callable[[str], object]) -> None:
    """Write ``path`` all or nothing: ``save(tmp)`` writes a temporary file beside it (``<name>.tmp``),
    which is flushed to disk and renamed over ``path`` (os.replace: atomic on POSIX). A crash, SIGKILL or
    Ctrl-C mid-save leaves the previous ``path`` (or none) and at most a stray ``.tmp``, never a
    truncated ``path``."""
    path = Path(path)
    tmp = path.with_name(path.name + TMP_SUFFIX)
    try:
        save(str(tmp))
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    try:  # make the rename itself durable
        fd = os.open(path.parent, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _write_text(path: Path, text: str) -> None:
    atomic_save(path, lambda tmp: Path(tmp).write_text(text))


def _pickle_to(obj: object) -> Callable[[str], None]:
    """A ``save`` for :func:`atomic_save` that pickles ``obj`` (what VecNormalize.save does)."""
    import pickle

    def save(tmp: str) -> None:
        with open(tmp, "wb") as f:
            pickle.dump(obj, f)

    return save


def save_checkpoint(model: Any, folder: Path, run_id: str | None = None) -> Path:
    """Save the checkpoint of ``model`` at its step count into ``folder``, each file atomically: the
    run's id (``run_id``, if given: ``--resume`` continues only its own run's checkpoints), the replay
    buffer (SAC) and the VecNormalize statistics first, the model zip last, so a model zip stands for a
    complete checkpoint. Returns the model zip's path."""
    steps = model.num_timesteps
    if run_id is not None:
        _write_text(folder / f"rl_model_{steps}_steps{RUN_ID_SUFFIX}", run_id)
    if getattr(model, "replay_buffer", None) is not None:
        atomic_save(folder / f"rl_model_replay_buffer_{steps}_steps.pkl", model.save_replay_buffer)
    vecnorm = model.get_vec_normalize_env()
    if vecnorm is not None:
        atomic_save(folder / f"rl_model_vecnormalize_{steps}_steps.pkl", _pickle_to(vecnorm))
    path = folder / f"rl_model_{steps}_steps.zip"
    atomic_save(path, model.save)
    return path


def checkpoints(folder: Path) -> list[tuple[Path, Path | None, Path | None]]:
    """(model, vecnormalize, replay buffer) of every checkpoint in ``folder``, newest first; a file that
    does not exist is None."""
    found = []
    for model in folder.glob("rl_model_*_steps.zip"):
        try:
            steps = int(model.stem.split("_")[-2])
        except ValueError:
            continue
        stats = folder / f"rl_model_vecnormalize_{steps}_steps.pkl"
        buffer = folder / f"rl_model_replay_buffer_{steps}_steps.pkl"
        found.append((steps, model, stats if stats.exists() else None, buffer if buffer.exists() else None))
    return [(m, st, b) for _, m, st, b in sorted(found, key=lambda c: c[0], reverse=True)]


def latest_checkpoint(folder: Path) -> tuple[Path, Path | None, Path | None] | None:
    """(model, vecnormalize, replay buffer) of the newest checkpoint in ``folder``, or None (whether it
    loads or not: ``--resume`` falls back to older ones, see :func:`checkpoints`)."""
    found = checkpoints(folder)
    return found[0] if found else None


def _load_checkpoint(
    ckpt: tuple[Path, Path | None, Path | None],
    algo_cls: Any,
    env: Any,
    norm: bool,
    tb: Path,
) -> tuple[Any, Any]:
    """(model, training env) of one checkpoint: its VecNormalize statistics on ``env`` when the run
    normalises, its model, and (SAC) its replay buffer. ValueError saying which file does not load."""
    from stable_baselines3 import SAC
    from stable_baselines3.common.vec_env import VecNormalize

    model_path, stats, buffer = ckpt
    steps = model_path.stem.split("_")[-2]
    if norm:
        if stats is None:
            raise ValueError(f"its VecNormalize file rl_model_vecnormalize_{steps}_steps.pkl is missing")
        try:
            env = VecNormalize.load(str(stats), env)
        except Exception as err:
            raise ValueError(f"{stats.name} does not load ({type(err).__name__}: {err})") from err
    try:
        model = algo_cls.load(model_path, env=env, device="cpu", tensorboard_log=str(tb))
    except Exception as err:
        raise ValueError(f"{model_path.name} does not load ({type(err).__name__}: {err})") from err
    if isinstance(model, SAC):
        if buffer is None:
            raise ValueError(f"its replay buffer rl_model_replay_buffer_{steps}_steps.pkl is missing")
        try:
            model.load_replay_buffer(buffer)
        except Exception as err:
            raise ValueError(f"{buffer.name} does not load ({type(err).__name__}: {err})") from err
    return model, env


def read_evaluations(path: Path) -> dict[str, Any] | None:
    """The arrays of an earlier ``evaluations.npz`` (timesteps, results, ep_lengths, maybe successes),
    or None if there is none. ValueError saying what is wrong with one that does not load (truncated,
    not a zip, arrays missing) or whose arrays do not fit together (:func:`_evaluations_problem`)."""
    import numpy as np

    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            history = {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as err:
        raise ValueError(f"{path} does not load ({type(err).__name__}: {err})") from None
    if not {"timesteps", "results", "ep_lengths"} <= set(history):
        raise ValueError(f"{path} lacks timesteps, results or ep_lengths")
    if problem := _evaluations_problem(history):
        raise ValueError(f"{path} is damaged: {problem}")
    return history


def _evaluations_problem(history: dict[str, Any]) -> str | None:
    """None if an earlier ``evaluations.npz``'s arrays fit together (``timesteps`` (n,), ``results``,
    ``ep_lengths`` and, if present, ``successes`` (n, episodes), numbers), else what does not: SB3
    writes them so, and a file that disagrees was damaged or written by something else."""
    import numpy as np

    arrays = {k: np.asarray(v) for k, v in history.items()}
    for key in ("timesteps", "results", "ep_lengths"):
        if not np.issubdtype(arrays[key].dtype, np.number):
            return f"{key} holds {arrays[key].dtype} values, not numbers"
    steps = arrays["timesteps"]
    if steps.ndim != 1:
        return f"timesteps has shape {steps.shape}, expected one entry per evaluation"
    n = len(steps)
    rows = [k for k in ("results", "ep_lengths", "successes") if k in arrays]
    if n == 0 and all(arrays[k].size == 0 for k in rows):
        return None  # no evaluation yet
    for key in rows:
        a = arrays[key]
        if a.ndim != 2:
            return f"{key} has shape {a.shape}, expected ({n}, episodes): one row per evaluation"
        if len(a) != n:
            return f"{n} timesteps but {key} has {len(a)} rows"
        if a.shape != arrays["results"].shape:
            return f"{key} has shape {a.shape} but results {arrays['results'].shape}"
    return None


def _earlier_wall_time(path: Path, key: str = "wall_time_s") -> float:
    """The ``wall_time_s`` (s) an earlier invocation wrote to ``run.json`` (or another count, ``key``), 0
    if none is readable."""
    try:
        value = json.loads(path.read_text()).get(key, 0.0)
    except (OSError, ValueError, AttributeError):
        return 0.0
    return float(value) if isinstance(value, (int, float)) else 0.0


def _check_out(out: Path) -> None:
    """ValueError unless the run folder ``out`` is (or can be made) a folder this process can write.
    Nothing is created here (a refused run leaves no trace): :func:`_make_out` does, once every check
    has passed."""
    for folder in (out, out / "checkpoints"):
        if folder.exists() and not folder.is_dir():
            raise ValueError(f"--out: {folder} exists and is not a folder")
    parent = next(p for p in (out, *out.parents) if p.exists())  # the nearest existing folder
    if not parent.is_dir():
        raise ValueError(f"--out: cannot write to {out}: {parent} is not a folder")
    for folder in (parent, out / "checkpoints"):
        if folder.exists() and not os.access(folder, os.W_OK | os.X_OK):
            raise ValueError(f"--out: cannot write to {out}: {folder} is not writable")


def _make_out(out: Path) -> None:
    """Create the run folder and its checkpoints/ (after every check: see :func:`_check_out`)."""
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)


#: The files that make a folder a run's: a fresh run refuses an ``--out`` that holds any of them.
RUN_FILES = (
    "run.json",
    "evaluations.npz",
    "best_model.zip",
    "best_model_vecnormalize.pkl",
    "final_model.zip",
    "vecnormalize.pkl",
)
#: The suffix of a checkpoint's identity file, beside its model zip: the id of the run that saved it.
RUN_ID_SUFFIX = ".run_id"


def run_files(out: Path) -> list[str]:
    """The files of an earlier run in the folder ``out`` (names relative to it; [] for a new or empty
    folder): :data:`RUN_FILES`, checkpoints and TensorBoard logs."""
    if not out.is_dir():
        return []
    found = [name for name in RUN_FILES if (out / name).exists()]
    if (out / "checkpoints").is_dir():
        found += [f"checkpoints/{p.name}" for p in sorted((out / "checkpoints").glob("rl_model_*"))]
    if (out / "tb").is_dir() and any((out / "tb").iterdir()):
        found.append("tb/")
    return found


def run_id_of(out: Path) -> str | None:
    """The id of the run in ``out`` (``run.json``'s ``run_id``), or None: no readable run.json, or one
    written before runs had ids."""
    try:
        value = json.loads((out / "run.json").read_text()).get("run_id")
    except (OSError, ValueError, AttributeError):
        return None
    return value if isinstance(value, str) and value else None


def checkpoint_run_id(model_path: Path) -> str | None:
    """The id of the run that saved the checkpoint ``model_path`` (its identity file), or None."""
    try:
        return model_path.with_suffix(RUN_ID_SUFFIX).read_text().strip() or None
    except OSError:
        return None


def _check_run_folder(args: argparse.Namespace, out: Path) -> str:
    """The id of the run ``out`` holds: on ``--resume`` its own (a new one for a run from before ids),
    for a fresh run a new one. ValueError for a fresh run into a folder holding another run's files
    (its checkpoints would later be resumed as this run's)."""
    if args.resume:
        return run_id_of(out) or uuid.uuid4().hex
    found = run_files(out)
    if found:
        shown = ", ".join(found[:3]) + (f" and {len(found) - 3} more" if len(found) > 3 else "")
        raise ValueError(
            f"--out: {out} holds another run's files ({shown}); continue that run with --resume, or give "
            "another --out"
        )
    return uuid.uuid4().hex


# --- the run, step by step ------------------------------------------------------------------------------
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
    from stable_baselines3 import PPO, SAC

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
        _check_out(out)
        run_id = _check_run_folder(args, out)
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


def build_envs(cfg: RunConfig) -> tuple[Any, Any]:
    """Step 2, the environments: (training batch, evaluation batch on selection seeds, normalised by
    fixed statistics when the run normalises; the training batch is normalised in :func:`build_model`).
    An unknown or invalid environment option, or a bad reference, is a usage error."""
    from stable_baselines3.common.vec_env import VecNormalize

    hp, env_id = cfg.hp, cfg.hp["env_id"]
    try:
        env_kwargs = dict(hp.get("env_kwargs") or {})
        train_env = make_vec_env(cfg.n_envs, cfg.train_seed, env_kwargs, cfg.residual, env_id, cfg.schedule)
        if cfg.shaping:  # training only: the evaluation (and the best model) sees the env's own reward
            from .progress_shaping import ProgressShapingVecEnv

            train_env = ProgressShapingVecEnv(train_env, **cfg.shaping)
        if cfg.settle:
            from .settle_reward import SettleTimeRewardVecEnv

            train_env = SettleTimeRewardVecEnv(train_env, **cfg.settle)
        eval_kwargs = dict(hp["eval_env_kwargs"]) if hp.get("eval_env_kwargs") is not None else env_kwargs
        eval_env = make_vec_env(
            min(cfg.args.eval_episodes, 8), cfg.eval_seed, eval_kwargs, cfg.residual, env_id, cfg.schedule
        )
        if cfg.shaping:  # weight 0 adds exactly 0: the same wrapper layers as the training batch, which
            # SB3's EvalCallback walks to copy the normalisation statistics
            eval_env = ProgressShapingVecEnv(eval_env, **{**cfg.shaping, "weight": 0.0})
        if cfg.settle:  # the same layers again, passing the env's own reward through
            eval_env = SettleTimeRewardVecEnv(eval_env, **{**cfg.settle, "weight": 0.0, "env_weight": 1.0})
        for name, kwargs in cfg.wrappers:
            train_env = _import(name)(train_env, **kwargs)
            eval_env = _import(name)(eval_env, **{**kwargs, **TRAINING_WRAPPERS[name]})
    except (TypeError, ValueError) as err:  # an unknown or invalid environment option, a bad reference
        cfg.parser.error(f"{cfg.config_path} (env_kwargs, eval_env_kwargs or residual): {err}")
    if cfg.normalize:
        eval_env = VecNormalize(
            eval_env, training=False, norm_reward=False, norm_obs=cfg.normalize.get("norm_obs", True)
        )
    return train_env, eval_env


def _remove_stray_files(cfg: RunConfig) -> None:
    """The temporary files an interrupted save left (``--resume``), said on stderr."""
    ckpt_dir, out = cfg.ckpt_dir, cfg.out
    for stray in sorted([*ckpt_dir.glob(f"*{TMP_SUFFIX}"), *out.glob(f"*{TMP_SUFFIX}"), cfg.evaluations_tmp]):
        if not stray.exists():
            continue
        print(f"train.py: removing {stray.name}, left by an interrupted save", file=sys.stderr)
        stray.unlink(missing_ok=True)


def own_checkpoints(cfg: RunConfig) -> list[tuple[Path, Path | None, Path | None]]:
    """The checkpoints of the run being resumed, newest first (:func:`checkpoints`): those whose
    identity file names ``run.json``'s ``run_id``; the others (another run's, left in the folder) are
    skipped, said on stderr. A run from before ids (no ``run_id`` in run.json) keeps all of them."""
    found = checkpoints(cfg.ckpt_dir)
    own_id = run_id_of(cfg.out)
    if own_id is None:
        return found
    own = [c for c in found if checkpoint_run_id(c[0]) == own_id]
    foreign = [c[0].name for c in found if checkpoint_run_id(c[0]) != own_id]
    if foreign:
        print(
            f"train.py: skipping {', '.join(foreign)}: not saved by the run in {cfg.out} (run.json's run_id "
            f"{own_id})",
            file=sys.stderr,
        )
    return own


def resume(cfg: RunConfig, train_env: Any) -> tuple[Any, Any, Path | None]:
    """``--resume``: (model, training env, checkpoint) of the newest checkpoint that loads, skipping
    (and saying) the newer ones that do not; (None, env, None) when there is no checkpoint (a fresh
    start); a usage error (exit status 2) when there are checkpoints and none loads. Only the run's own checkpoints are
    candidates (:func:`own_checkpoints`)."""
    found = own_checkpoints(cfg)
    if not found:
        print(f"train.py: no checkpoint in {cfg.ckpt_dir}; starting afresh", file=sys.stderr)
        return None, train_env, None
    skipped = []
    for ckpt in found:
        try:
            model, train_env = _load_checkpoint(
                ckpt, cfg.algo_cls, train_env, bool(cfg.normalize), cfg.out / "tb"
            )
        except ValueError as err:
            skipped.append(ckpt[0].name)
            print(f"train.py: skipping checkpoint {ckpt[0].name}: {err}", file=sys.stderr)
            continue
        why = f" (skipped the newer {', '.join(skipped)}: they do not load)" if skipped else ""
        print(f"train.py: resuming from {ckpt[0].name} at {model.num_timesteps} steps{why}")
        return model, train_env, ckpt[0]
    cfg.parser.error(
        f"--resume: none of the {len(found)} checkpoints in {cfg.ckpt_dir} loads (see above); remove "
        "them to start afresh"
    )


def build_model(cfg: RunConfig, train_env: Any) -> tuple[Any, Any, Path | None]:
    """Step 3, the model: (model, training env, the checkpoint resumed from or None). With ``--resume``
    the newest checkpoint that loads (:func:`resume`), else a new model on the (normalised) training
    env. A usage error when ``--resume`` finds checkpoints of which none loads."""
    from stable_baselines3.common.vec_env import VecNormalize

    model, resumed = None, None
    if cfg.args.resume:
        model, train_env, resumed = resume(cfg, train_env)
    if model is None:
        if cfg.normalize:
            train_env = VecNormalize(train_env, **cfg.normalize)
        model = cfg.algo_cls(
            cfg.hp.get("policy", "MlpPolicy"),
            train_env,
            seed=cfg.args.seed,
            device="cpu",
            tensorboard_log=str(cfg.out / "tb"),
            verbose=0,
            **cfg.algo_kwargs,
        )
    return model, train_env, resumed


def _failing_key(cfg: RunConfig, train_env: Any) -> str | None:
    """The key of the YAML block that alone makes the model (or its normalisation) fail to build: each
    of ``normalize``, ``policy`` and the algorithm's keywords tried on its own over the defaults, or
    None if none fails alone (then it is their combination)."""
    from stable_baselines3.common.vec_env import VecNormalize

    if cfg.normalize:
        try:
            VecNormalize(train_env, **cfg.normalize)
        except Exception:  # noqa: BLE001 - whatever the constructor raises, this key is the culprit
            return "normalize"
    trials = [("policy", {}), *((key, {key: value}) for key, value in cfg.algo_kwargs.items())]
    for key, kwargs in trials:
        policy = cfg.hp.get("policy", "MlpPolicy") if key == "policy" else "MlpPolicy"
        try:
            cfg.algo_cls(policy, train_env, device="cpu", verbose=0, **kwargs)
        except Exception:  # noqa: BLE001
            return key
    return None


def build_model_checked(cfg: RunConfig, train_env: Any) -> tuple[Any, Any, Path | None]:
    """:func:`build_model`, where a model the block's hyperparameters cannot build (``batch_size: 0``,
    an unknown policy or policy keyword, a bad ``normalize`` keyword) is a usage error naming the key,
    before anything is written."""
    try:
        return build_model(cfg, train_env)
    except Exception as err:  # noqa: BLE001 - any constructor error is one line naming the key
        key = _failing_key(cfg, train_env)
        where = f"{key!r}" if key is not None else "the combination of its hyperparameters"
        cfg.parser.error(
            f"config {cfg.config_path}: {where}: {cfg.algo_cls.__name__} cannot be built "
            f"({type(err).__name__}: {err})"
        )


def bind_callbacks(cfg: RunConfig, model: Any, callbacks: Sequence[Any]) -> None:
    """Bind the block's callbacks that hook into the training batch (their ``bind``, e.g.
    :class:`~agents.learning.start_curriculum.StartCurriculum`'s autoreset hook) now, as learning would
    at its start: a batch a callback cannot work on is a usage error before anything is written."""
    venv = model.get_env().unwrapped
    native = getattr(venv, "venv", venv)
    for callback in callbacks:
        if hasattr(callback, "bind"):
            try:
                callback.bind(native)
            except (TypeError, ValueError) as err:
                cfg.parser.error(f"callback: {err}")


def build_callbacks(cfg: RunConfig, train_env: Any, eval_env: Any) -> tuple[Any, ...]:
    """Step 4, the callbacks: (checkpoints every ``--checkpoint-freq`` steps; the evaluation on
    selection seeds every ``--eval-freq`` steps, which keeps the best model and its normalisation; the
    block's ``callback`` entries (e.g. an exploration schedule); last, the wall clock of
    ``--max-minutes``, whose ``start`` (s, ``time.time()``) :func:`learn` sets)."""
    from stable_baselines3.common.callbacks import BaseCallback, EvalCallback
    from stable_baselines3.common.vec_env import VecNormalize

    args, out, ckpt_dir, eval_seed = cfg.args, cfg.out, cfg.ckpt_dir, cfg.eval_seed
    evaluations, evaluations_tmp = cfg.evaluations, cfg.evaluations_tmp

    class Checkpoint(BaseCallback):
        """A complete checkpoint (see :func:`save_checkpoint`) every ``save_freq`` calls."""

        def __init__(self, save_freq: int) -> None:
            super().__init__()
            self.save_freq = save_freq

        def _on_step(self) -> bool:
            if self.n_calls % self.save_freq == 0:
                save_checkpoint(self.model, ckpt_dir, cfg.run_id)
            return True

    class SaveBest(BaseCallback):
        """Save each new best model and the training normalisation statistics beside it, atomically."""

        def _on_step(self) -> bool:
            if isinstance(train_env, VecNormalize):
                atomic_save(out / "best_model_vecnormalize.pkl", _pickle_to(train_env))
            atomic_save(out / "best_model.zip", self.model.save)
            return True

    class FixedSeedEval(EvalCallback):
        """Evaluate on the same wind draws every time, so evaluations compare policies, not weather;
        ``evaluations.npz`` is written atomically too."""

        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(eval_seed)
            go_on = super()._on_step()
            if evaluations_tmp.exists():
                atomic_save(evaluations, lambda tmp: os.replace(evaluations_tmp, tmp))
            return go_on

    class WallClock(BaseCallback):
        """Stop learning once ``--max-minutes`` of wall time have passed since ``start`` (checked every
        batch step)."""

        start = 0.0

        def _on_step(self) -> bool:
            return args.max_minutes is None or time.time() - self.start < 60.0 * args.max_minutes

    checkpoint = Checkpoint(max(1, args.checkpoint_freq // cfg.n_envs))  # callback calls: one per batch step
    evaluation = FixedSeedEval(
        eval_env,
        n_eval_episodes=args.eval_episodes,
        eval_freq=max(1, args.eval_freq // cfg.n_envs),
        best_model_save_path=None,  # SaveBest writes it, atomically
        log_path=str(out),
        deterministic=True,
        verbose=0,
        callback_on_new_best=SaveBest(),
    )
    evaluation.log_path = str(evaluations_tmp)  # renamed to evaluations.npz after each write
    # the block's own (training-only) callbacks before the wall clock, which must stay last
    return (checkpoint, evaluation, *make_callbacks(cfg.callbacks), WallClock())


def check_evaluations(path: Path, eval_episodes: int) -> None:
    """``--resume``'s check of the evaluation history, before any work: ValueError for an
    ``evaluations.npz`` that does not load or is damaged (continuing without it would let the next
    evaluation replace ``best_model.zip`` whatever the earlier best scored), or whose evaluations ran
    another number of episodes than ``--eval-episodes``."""
    try:
        history = read_evaluations(path)
    except ValueError as err:
        raise ValueError(
            f"--resume: {err}; repair or remove it (the evaluation history then starts afresh)"
        ) from None
    if history is None or not len(history["timesteps"]):
        return
    episodes = history["results"].shape[1]
    if episodes != eval_episodes:
        raise ValueError(
            f"--eval-episodes {eval_episodes} differs from the {episodes} episodes of each evaluation in "
            f"{path}; resume with --eval-episodes {episodes}"
        )


def continue_evaluations(cfg: RunConfig, evaluation: Any, model: Any) -> None:
    """On ``--resume``: the evaluation history of ``evaluations.npz`` up to the resumed checkpoint
    continues, and ``best_model.zip`` is replaced only by a model that beats every earlier
    evaluation (the file was checked by :func:`check_evaluations` before any work)."""
    import numpy as np

    history = read_evaluations(cfg.evaluations)
    if history is None or not len(history["timesteps"]):
        return
    results = np.asarray(history["results"], dtype=float)
    keep = np.asarray(history["timesteps"]) <= model.num_timesteps  # not the skipped checkpoints'
    evaluation.evaluations_timesteps = [int(t) for t in history["timesteps"][keep]]
    evaluation.evaluations_results = [list(map(float, r)) for r in results[keep]]
    evaluation.evaluations_length = [list(map(int, n)) for n in history["ep_lengths"][keep]]
    if "successes" in history:
        evaluation.evaluations_successes = [list(map(bool, s)) for s in history["successes"][keep]]
    if (cfg.out / "best_model.zip").exists():  # best_model.zip holds the best of all, kept or not
        evaluation.best_mean_reward = float(results.mean(axis=1).max())
    print(
        f"train.py: continuing {int(keep.sum())} earlier evaluations; best_model.zip is replaced "
        f"only by a mean reward above {evaluation.best_mean_reward:.1f}"
    )


def _observation_features(env: Any) -> dict[str, Any] | None:
    """The scales of the batch's error features ({"scales": [...]}), or None: the wrapper chain of
    ``env`` walked down to the first :class:`~agents.learning.observation_features.ErrorFeatureVecEnv`."""
    while env is not None:
        if hasattr(env, "feature_names") and hasattr(env, "scales"):
            return {"scales": list(env.scales)}
        env = getattr(env, "venv", None)
    return None


def run_metadata(cfg: RunConfig, train_env: Any, argv: Sequence[str] | None) -> dict[str, Any]:
    """What ``run.json`` records before learning: the options, the configuration, the observation's
    names, the seed ranges and the command line."""
    return {
        "run_id": cfg.run_id,
        "algo": cfg.args.algo,
        "seed": cfg.args.seed,
        "n_envs": cfg.n_envs,
        "timesteps": cfg.total,
        "config": portable_config(cfg.config_path),
        "hyperparams": cfg.hp,
        "residual": cfg.residual,
        "schedule": cfg.schedule,
        # the observation the policy was trained on, by name: a later observation feeds it these entries
        "observation_names": list(train_env.get_attr("observation_names")[0]),
        # the transform the agent applies to them before its VecNormalize (observation_features.py)
        "observation_features": _observation_features(train_env),
        "training_seeds": [cfg.train_seed, cfg.train_seed + cfg.n_envs - 1],
        "selection_seeds": [cfg.eval_seed, cfg.eval_seed + cfg.args.eval_episodes - 1],
        # the options this run parsed, also when called as main(argv) (e.g. by a sweep's trial)
        "command": shlex.join(["train.py", *(sys.argv[1:] if argv is None else argv)]),
    }


def _write_meta(cfg: RunConfig, meta: dict[str, Any]) -> None:
    _write_text(cfg.out / "run.json", json.dumps(meta, indent=2, default=str))


def learn(
    cfg: RunConfig,
    model: Any,
    train_env: Any,
    callbacks: Sequence[Any],
    resumed: Path | None,
    meta: dict[str, Any],
    earlier: tuple[float, int],
) -> float | None:
    """Step 5, learn to the run's step count (or ``--max-minutes``): the wall time (s) of this
    invocation, or None when interrupted (Ctrl-C), after saving a checkpoint that ``--resume``
    continues from and ``meta`` to run.json with the wall time and control steps so far (``earlier``:
    the earlier invocations' wall time, s, and control steps)."""
    from stable_baselines3.common.callbacks import CallbackList

    remaining = max(0, cfg.total - model.num_timesteps)
    start = time.time()
    callbacks[-1].start = start  # the wall clock
    if cfg.args.max_minutes is not None:  # schedules (e.g. LogStdSchedule) follow the clock if it ends first
        budget = 60.0 * cfg.args.max_minutes
        for callback in callbacks:
            if hasattr(callback, "clock"):
                callback.clock = lambda: (time.time() - start) / budget
    try:
        model.learn(
            remaining,
            callback=CallbackList(list(callbacks)),
            progress_bar=not cfg.args.no_progress,
            reset_num_timesteps=resumed is None,
            tb_log_name=cfg.args.algo,
        )
    except KeyboardInterrupt:
        save_checkpoint(model, cfg.ckpt_dir, cfg.run_id)
        # the wall time so far, so that a --resume adds it to its own
        meta.update(wall_time_s=time.time() - start + earlier[0], interrupted_at=model.num_timesteps)
        if cfg.schedule:
            meta["control_steps"] = earlier[1] + int(sum(train_env.get_attr("control_steps_total")))
        _write_meta(cfg, meta)
        print(
            f"\ntrain.py: interrupted at {model.num_timesteps} steps; checkpoint saved, continue with --resume"
        )
        return None
    return time.time() - start


def save_run(
    cfg: RunConfig, model: Any, train_env: Any, meta: dict[str, Any], wall: float, steps: int
) -> None:
    """Step 6, save: the final model and its normalisation statistics, and run.json with the wall
    time (s, every invocation's) and, for a clock schedule, the control steps (``steps``: the earlier
    invocations'), whose decisions are its training steps."""
    from stable_baselines3.common.vec_env import VecNormalize

    atomic_save(cfg.out / "final_model.zip", model.save)
    if isinstance(train_env, VecNormalize):
        atomic_save(cfg.out / "vecnormalize.pkl", _pickle_to(train_env))
    meta.pop("interrupted_at", None)
    meta.update(wall_time_s=wall, final_timesteps=model.num_timesteps)
    if cfg.schedule:  # a step was a decision: the control steps are the env-steps
        meta["control_steps"] = steps + int(sum(train_env.get_attr("control_steps_total")))
    _write_meta(cfg, meta)
    print(f"train.py: {model.num_timesteps} steps in {wall:.0f} s; saved to {cfg.out}")


def benchmark_run(out: Path, episodes: int) -> None:
    """Step 7 (``--benchmark-episodes``): the run against the paper's replay on the paper track, a
    report on evaluation seeds from which nothing is chosen."""
    from ..benchmark.cli import main as benchmark

    benchmark(
        [
            "--agents",
            f"replay,{out}",
            "--episodes",
            str(episodes),
            "--seed",
            "0",  # a report on evaluation seeds; nothing is chosen from it
            "--out",
            str(out / "benchmark"),
            "--tracks",
            "paper",
            "--no-plots",
        ]
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Train, save and (with ``--benchmark-episodes``) benchmark one run; ``argv`` defaults to
    ``sys.argv[1:]``. Returns the exit status: 0 when done, 130 when interrupted (Ctrl-C) after saving a
    checkpoint that ``--resume`` continues from. Usage errors (a damaged run folder too, such as one
    whose checkpoints none loads) exit 2 with one line before any work starts.

    The steps, in order: options (:func:`parse_args`) -> :func:`configure` -> :func:`build_envs` ->
    :func:`build_model` -> :func:`build_callbacks` (and :func:`continue_evaluations` on a resume) ->
    run.json (:func:`run_metadata`) -> :func:`learn` -> :func:`save_run` -> :func:`benchmark_run`."""
    default_run = argv is None and len(sys.argv) == 1
    parser = build_parser()
    args = parse_args(argv)
    if default_run:  # the README's main job: a short PPO run on the paper track, then its report
        args.timesteps = 300_000
        args.config, args.out = Path("ppo.yml"), Path("runs") / "ppo_quick"
    cfg = configure(args, parser)

    import torch
    from stable_baselines3.common.utils import set_random_seed

    set_random_seed(args.seed)
    torch.set_num_threads(args.num_threads)
    train_env, eval_env = build_envs(cfg)
    model, train_env, resumed = build_model_checked(cfg, train_env)
    callbacks = build_callbacks(cfg, train_env, eval_env)
    bind_callbacks(cfg, model, callbacks)
    # every check has passed: from here on the run folder is written
    _make_out(cfg.out)
    if args.resume:
        _remove_stray_files(cfg)
    if resumed is not None and checkpoint_run_id(resumed) != cfg.run_id:  # a run from before ids
        _write_text(resumed.with_suffix(RUN_ID_SUFFIX), cfg.run_id)
    if resumed is not None:  # continue the evaluation history, and keep the best model unless beaten
        continue_evaluations(cfg, callbacks[1], model)
    meta = run_metadata(cfg, train_env, argv)
    # the run's wall time counts the earlier invocations' too (read before run.json is rewritten)
    run_json = cfg.out / "run.json"
    earlier = (
        (_earlier_wall_time(run_json), int(_earlier_wall_time(run_json, "control_steps")))
        if resumed is not None
        else (0.0, 0)
    )
    _write_meta(cfg, meta)
    wall = learn(cfg, model, train_env, callbacks, resumed, meta, earlier)
    if wall is None:
        return 130
    save_run(cfg, model, train_env, meta, wall + earlier[0], earlier[1])
    if args.benchmark_episodes:
        benchmark_run(cfg.out, args.benchmark_episodes)
    if default_run:  # what it trained, on selection seeds, against lqr_fast and zero; the next commands
        print(run_report(cfg.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
