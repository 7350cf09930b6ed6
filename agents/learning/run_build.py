"""A training run's pieces, built from its :class:`~agents.learning.run_config.RunConfig`: the
environments (training and evaluation batches, with the block's layers), the model (new, or the
newest checkpoint that loads with ``--resume``) and the callbacks (checkpoints, the evaluation on
selection seeds that keeps the best model, the block's own, the wall clock). A value the model, its
normalisation or a callback cannot be built with is a usage error naming the key, before any file is
written.
"""

from __future__ import annotations

import os
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecMonitor, VecNormalize

from crane_env.envs.mixture import TrackMixtureEnv
from crane_env.envs.sb3 import CraneWindSB3VecEnv
from crane_env.envs.tracks import track

from .clock_schedule import ClockScheduleEnv
from .progress_shaping import ProgressShapingVecEnv
from .residual import ResidualVecEnv, compiled_reference
from .run_blocks import TRAINING_WRAPPERS, import_name, make_callbacks
from .run_config import ENV_ID, RunConfig, portable_config
from .run_folder import (
    TMP_SUFFIX,
    atomic_save,
    checkpoint_run_id,
    checkpoints,
    load_checkpoint,
    pickle_to,
    read_evaluations,
    run_id_of,
    save_checkpoint,
)
from .settle_reward import SettleTimeRewardVecEnv

__all__ = [
    "ENV_THREADS",
    "bind_callbacks",
    "build_callbacks",
    "build_envs",
    "build_model",
    "build_model_checked",
    "continue_evaluations",
    "make_vec_env",
    "own_checkpoints",
    "remove_stray_files",
    "resume",
    "run_metadata",
]


#: Threads of the vector env's numba kernel during training: one, chosen on purpose (the other core
#: runs the update; under load the measured default falls back to one anyway,
#: ``benchmarks/bench_training.py``). A block's ``env_kwargs: {num_threads: k}`` overrides it.
ENV_THREADS = 1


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
    venv: VecEnv
    env_kwargs = {"num_threads": ENV_THREADS, **env_kwargs}
    native_residual = not residual or compiled_reference(residual["reference"])
    if env_id == "CraneWindMixture-v0" and not schedule and native_residual:
        venv = CraneWindSB3VecEnv(num_envs=n_envs, env_id=env_id, **env_kwargs)
    elif env_id == "CraneWindMixture-v0":
        env_kwargs.pop("num_threads")  # one Python env per sub-environment: no batch to thread

        envs: list[Any] = [
            TrackMixtureEnv(**env_kwargs) for _ in range(n_envs)
        ]  # errors here, not in a thunk
        if schedule:
            envs = [ClockScheduleEnv(e, **schedule) for e in envs]
        venv = DummyVecEnv([lambda e=e: e for e in envs])  # type: ignore[misc]
    else:
        if schedule:
            raise ValueError(f"env_wrapper: a clock schedule trains on CraneWindMixture-v0, not {env_id!r}")
        venv = CraneWindSB3VecEnv(num_envs=n_envs, **{**track(env_id).kwargs, **env_kwargs})
    venv.seed(seed)
    if residual:
        venv = ResidualVecEnv(venv, residual["reference"], residual["scale"], residual.get("clock", 0.0))
    return VecMonitor(venv)


def build_envs(cfg: RunConfig) -> tuple[Any, Any]:
    """Step 2, the environments: (training batch, evaluation batch on selection seeds, normalised by
    fixed statistics when the run normalises; the training batch is normalised in :func:`build_model`).
    An unknown or invalid environment option, or a bad reference, is a usage error."""
    hp, env_id = cfg.hp, cfg.hp["env_id"]
    try:
        env_kwargs = dict(hp.get("env_kwargs") or {})
        train_env = make_vec_env(cfg.n_envs, cfg.train_seed, env_kwargs, cfg.residual, env_id, cfg.schedule)
        if cfg.shaping:  # training only: the evaluation (and the best model) sees the env's own reward
            train_env = ProgressShapingVecEnv(train_env, **cfg.shaping)
        if cfg.settle:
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
            train_env = import_name(name)(train_env, **kwargs)
            eval_env = import_name(name)(eval_env, **{**kwargs, **TRAINING_WRAPPERS[name]})
    except (TypeError, ValueError) as err:  # an unknown or invalid environment option, a bad reference
        cfg.parser.error(f"{cfg.config_path} (env_kwargs, eval_env_kwargs or residual): {err}")
    if cfg.normalize:
        eval_env = VecNormalize(
            eval_env, training=False, norm_reward=False, norm_obs=cfg.normalize.get("norm_obs", True)
        )
    return train_env, eval_env


def remove_stray_files(cfg: RunConfig) -> None:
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
            model, train_env = load_checkpoint(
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
                atomic_save(out / "best_model_vecnormalize.pkl", pickle_to(train_env))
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


def continue_evaluations(cfg: RunConfig, evaluation: Any, model: Any) -> None:
    """On ``--resume``: the evaluation history of ``evaluations.npz`` up to the resumed checkpoint
    continues, and ``best_model.zip`` is replaced only by a model that beats every earlier
    evaluation (the file was checked by :func:`check_evaluations` before any work)."""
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
