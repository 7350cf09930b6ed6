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
what is shipped: ``ppo.yml`` and ``sac.yml`` (a ``CraneWind-v0`` block, the paper track's residual; a
``CraneWindMixture-v0`` block, the shipped residuals) and ``ppo_plain.yml`` (the shipped plain PPO, a
``CraneWind-v0`` block); the configurations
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

The run folder (its files, their all-or-nothing writes, its identity, ``--resume``) is
:mod:`agents.learning.run_folder`'s; what a run is, :mod:`~agents.learning.run_config`'s; its pieces,
:mod:`~agents.learning.run_build`'s. Usage errors (a missing or malformed config, an unknown hyperparameter,
a value the model, its normalisation or its callbacks cannot be built with, a damaged evaluation
history on ``--resume``, an --out that cannot be written or holds another run's files) stop before any
file is written, with one line and exit status 2.

Steps are environment steps of one sub-environment (0.1 s of simulated time each); every count
below (``--timesteps``, ``--eval-freq``, ``--checkpoint-freq``) is summed over the sub-environments.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecNormalize

from ..benchmark.cli import main as benchmark
from ..cli_errors import CliParser
from .run_blocks import (
    CALLBACKS,
    RESIDUAL_WRAPPER,
    SETTLE_WRAPPER,
    SHAPING_WRAPPER,
    TRAINING_WRAPPERS,
    callbacks_of,
    make_callbacks,
    residual_of,
    schedule_of,
    settle_of,
    shaping_of,
    training_wrappers_of,
)
from .run_build import (
    ENV_THREADS,
    bind_callbacks,
    build_callbacks,
    build_envs,
    build_model,
    build_model_checked,
    continue_evaluations,
    make_vec_env,
    remove_stray_files,
    run_metadata,
)
from .run_config import (
    ENV_ID,
    ENV_IDS,
    HYPERPARAMS,
    MAX_SEED,
    SCRIPT_KEYS,
    RunConfig,
    apply_override,
    check_hyperparams,
    configure,
    load_hyperparams,
    read_yaml,
    resolve_config,
    resolve_schedules,
)
from .run_folder import (
    RUN_ID_SUFFIX,
    atomic_save,
    checkpoint_run_id,
    checkpoints,
    earlier_wall_time,
    latest_checkpoint,
    make_out,
    pickle_to,
    read_evaluations,
    save_checkpoint,
    write_text,
)
from .run_report import run_report, shipped_commands

# the names other modules and rl-zoo3 configs reach through this module: the run's steps live in
# run_config (what a run is), run_blocks (the block's layers), run_build (its pieces) and run_folder
__all__ = [
    "CALLBACKS",
    "ENV_ID",
    "ENV_IDS",
    "ENV_THREADS",
    "HYPERPARAMS",
    "RESIDUAL_WRAPPER",
    "SCRIPT_KEYS",
    "SETTLE_WRAPPER",
    "SHAPING_WRAPPER",
    "TRAINING_WRAPPERS",
    "RunConfig",
    "apply_override",
    "atomic_save",
    "build_callbacks",
    "build_envs",
    "build_model",
    "build_parser",
    "callbacks_of",
    "check_hyperparams",
    "checkpoints",
    "configure",
    "latest_checkpoint",
    "learn",
    "load_hyperparams",
    "main",
    "make_callbacks",
    "make_vec_env",
    "parse_args",
    "read_evaluations",
    "read_yaml",
    "residual_of",
    "resolve_config",
    "resolve_schedules",
    "save_checkpoint",
    "save_run",
    "schedule_of",
    "settle_of",
    "shaping_of",
    "training_wrappers_of",
]


def build_parser() -> argparse.ArgumentParser:
    """The command line (see the module docstring for the units of the step counts)."""
    p = CliParser(
        description=__doc__.split("\n\n")[0],
        epilog=shipped_commands(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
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


def _write_meta(cfg: RunConfig, meta: dict[str, Any]) -> None:
    write_text(cfg.out / "run.json", json.dumps(meta, indent=2, default=str))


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
    atomic_save(cfg.out / "final_model.zip", model.save)
    if isinstance(train_env, VecNormalize):
        atomic_save(cfg.out / "vecnormalize.pkl", pickle_to(train_env))
    meta.pop("interrupted_at", None)
    meta.update(wall_time_s=wall, final_timesteps=model.num_timesteps)
    if cfg.schedule:  # a step was a decision: the control steps are the env-steps
        meta["control_steps"] = steps + int(sum(train_env.get_attr("control_steps_total")))
    _write_meta(cfg, meta)
    print(f"train.py: {model.num_timesteps} steps in {wall:.0f} s; saved to {cfg.out}")


def benchmark_run(out: Path, episodes: int) -> None:
    """Step 7 (``--benchmark-episodes``): the run against the paper's replay on the paper track, a
    report on evaluation seeds from which nothing is chosen."""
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

    set_random_seed(args.seed)
    torch.set_num_threads(args.num_threads)
    train_env, eval_env = build_envs(cfg)
    model, train_env, resumed = build_model_checked(cfg, train_env)
    callbacks = build_callbacks(cfg, train_env, eval_env)
    bind_callbacks(cfg, model, callbacks)
    # every check has passed: from here on the run folder is written
    make_out(cfg.out)
    if args.resume:
        remove_stray_files(cfg)
    if resumed is not None and checkpoint_run_id(resumed) != cfg.run_id:  # a run from before ids
        write_text(resumed.with_suffix(RUN_ID_SUFFIX), cfg.run_id)
    if resumed is not None:  # continue the evaluation history, and keep the best model unless beaten
        continue_evaluations(cfg, callbacks[1], model)
    meta = run_metadata(cfg, train_env, argv)
    # the run's wall time counts the earlier invocations' too (read before run.json is rewritten)
    run_json = cfg.out / "run.json"
    earlier = (
        (earlier_wall_time(run_json), int(earlier_wall_time(run_json, "control_steps")))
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
