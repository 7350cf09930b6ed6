"""Train an anti-sway controller on CraneWind-v0 with Stable-Baselines3 (PPO or SAC).

    python -m agents.training --algo ppo --timesteps 300000 --n-envs 16 --seed 0 --out runs/ppo0
    python -m agents.training --algo sac --config sac.yml --out runs/sac0 --resume
    python train.py ...                      # the same, from a checkout of the repository

Read top to bottom: options -> hyperparameters (YAML, rl-zoo3 layout) -> environments (the native
vector env through its SB3 adapter, observations normalised by VecNormalize) -> model (new, or the
last checkpoint with --resume) -> callbacks (checkpoints, evaluation on the paper scenario keeping the
best model, TensorBoard) -> learn (Ctrl-C saves a checkpoint) -> save. Without arguments it runs a short
PPO training (300 000 steps of the residual policy on direct_zv, a few minutes on 2 cores) and prints
the benchmark table against the paper's replay.

The hyperparameter files ship inside the package (``agents/hyperparams/``, :data:`HYPERPARAMS`), so
this works from any directory and from an installed wheel: ``--config`` takes a path, or the name of a
shipped file (``ppo_residual.yml``, also spelled ``agents/hyperparams/ppo_residual.yml``).

A run folder holds: best_model.zip + best_model_vecnormalize.pkl (chosen by evaluation),
final_model.zip + vecnormalize.pkl, checkpoints/, evaluations.npz, tb/ (TensorBoard), run.json.

Steps are environment steps of one sub-environment (0.1 s of simulated time each); every count
below (``--timesteps``, ``--eval-freq``, ``--checkpoint-freq``) is summed over the sub-environments.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

#: The shipped hyperparameter files (rl-zoo3 layout), found through the package, not the repository.
HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams"
ENV_ID = "CraneWind-v0"
#: Keys of the YAML block that configure this script rather than the algorithm.
SCRIPT_KEYS = ("policy", "n_envs", "n_timesteps", "normalize", "env_kwargs", "eval_env_kwargs", "residual")
#: Seed offset of the evaluation environments, so they never draw the training episodes' wind.
EVAL_SEED_OFFSET = 10_000

__all__ = [
    "HYPERPARAMS",
    "apply_override",
    "build_parser",
    "latest_checkpoint",
    "load_hyperparams",
    "main",
    "make_vec_env",
    "resolve_config",
    "resolve_schedules",
]


# --- options ---------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    """The command line (see the module docstring for the units of the step counts)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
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
        help="YAML hyperparameters: a path, or the name of a file shipped in agents/hyperparams/ "
        "(default: <algo>.yml)",
    )
    p.add_argument("--resume", action="store_true", help="continue from the last checkpoint in --out")
    p.add_argument(
        "--override",
        type=json.loads,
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
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """The options of ``argv`` (``sys.argv[1:]`` if None); exits with status 2 on a bad one."""
    p = build_parser()
    args = p.parse_args(None if argv is None else list(argv))
    for name in ("timesteps", "n_envs", "eval_freq", "eval_episodes", "checkpoint_freq"):
        value = getattr(args, name)
        if value is not None and value < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    return args


# --- hyperparameters ---------------------------------------------------------------------------------
def resolve_config(path: str | Path) -> Path:
    """The YAML file ``path`` names: the path itself if it exists (relative to the working directory),
    else the shipped file of that name in :data:`HYPERPARAMS` when ``path`` is a bare file name or
    spelled ``agents/hyperparams/<name>`` (as in the README and the sweep files). Otherwise ``path``
    unchanged, for the caller to report as missing."""
    path = Path(path)
    if path.exists():
        return path
    if path.parent == Path() or path.parent.parts[-2:] == ("agents", "hyperparams"):
        shipped = HYPERPARAMS / path.name
        if shipped.exists():
            return shipped
    return path


def load_hyperparams(path: Path) -> dict[str, Any]:
    """The CraneWind-v0 block of an rl-zoo3-style YAML file (plain data: no code is evaluated)."""
    with open(path) as f:
        blocks = yaml.safe_load(f)
    if not isinstance(blocks, dict) or ENV_ID not in blocks:
        raise ValueError(f"config: {path} has no {ENV_ID!r} block")
    return dict(blocks[ENV_ID])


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
def make_vec_env(n_envs: int, seed: int, env_kwargs: dict[str, Any], residual: dict[str, Any] | None) -> Any:
    """The native batch of ``n_envs`` environments as an SB3 VecEnv, with episode statistics; with
    ``residual`` ({reference: agent name, scale: weight (-)}) the policy's actions correct a reference
    agent's. Sub-environment ``i`` is seeded ``seed + i``."""
    from stable_baselines3.common.vec_env import VecEnv, VecMonitor

    from crane_env.envs.sb3 import CraneWindSB3VecEnv

    venv: VecEnv = CraneWindSB3VecEnv(num_envs=n_envs, **env_kwargs)
    venv.seed(seed)
    if residual:
        from .residual import ResidualVecEnv

        venv = ResidualVecEnv(venv, residual["reference"], residual["scale"])
    return VecMonitor(venv)


def latest_checkpoint(folder: Path) -> tuple[Path, Path | None, Path | None] | None:
    """(model, vecnormalize, replay buffer) of the newest checkpoint in ``folder``, or None."""
    models = sorted(folder.glob("rl_model_*_steps.zip"), key=lambda p: int(p.stem.split("_")[-2]))
    if not models:
        return None
    steps = models[-1].stem.split("_")[-2]
    stats = folder / f"rl_model_vecnormalize_{steps}_steps.pkl"
    buffer = folder / f"rl_model_replay_buffer_{steps}_steps.pkl"
    return models[-1], stats if stats.exists() else None, buffer if buffer.exists() else None


# --- the run ------------------------------------------------------------------------------------------
def main(argv: Sequence[str] | None = None) -> int:
    """Train, save and (with ``--benchmark-episodes``) benchmark one run; ``argv`` defaults to
    ``sys.argv[1:]``. Returns the exit status: 0 when done, 130 when interrupted (Ctrl-C) after saving
    a checkpoint that ``--resume`` continues from."""
    default_run = argv is None and len(sys.argv) == 1
    args = parse_args(argv)
    if default_run:  # the README's main job: a short residual PPO run, then the benchmark table
        args.timesteps, args.benchmark_episodes = 300_000, 5
        args.config, args.out = Path("ppo_residual.yml"), Path("runs") / "ppo_residual_quick"

    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import (
        BaseCallback,
        CallbackList,
        CheckpointCallback,
        EvalCallback,
    )
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    # --- hyperparameters -------------------------------------------------------------------------
    config_path = resolve_config(args.config or f"{args.algo}.yml")
    if not config_path.exists():
        build_parser().error(f"--config: {config_path} does not exist (nor in {HYPERPARAMS})")
    hp = apply_override(load_hyperparams(config_path), args.override)
    n_envs = args.n_envs or int(hp.get("n_envs", 8))
    total = args.timesteps or int(hp.get("n_timesteps", 100_000))
    algo_kwargs = resolve_schedules({k: v for k, v in hp.items() if k not in SCRIPT_KEYS})
    out = args.out or Path("runs") / f"{args.algo}_seed{args.seed}"
    ckpt_dir = out / "checkpoints"
    ckpt_dir.mkdir(parents=True, exist_ok=True)
    set_random_seed(args.seed)
    torch.set_num_threads(1)  # the envs use the other core; small MLPs gain nothing from more

    # --- environments: training batch and a separate evaluation batch on the paper scenario -------
    residual = hp.get("residual")  # {reference: agent name, scale: weight of the policy's correction}
    train_env = make_vec_env(n_envs, args.seed, dict(hp.get("env_kwargs", {})), residual)
    eval_seed = args.seed + EVAL_SEED_OFFSET
    eval_env = make_vec_env(
        min(args.eval_episodes, 8), eval_seed, dict(hp.get("eval_env_kwargs", {})), residual
    )
    norm = hp.get("normalize") or {}
    resume = latest_checkpoint(ckpt_dir) if args.resume else None
    if args.resume and resume is None:
        print(f"train.py: no checkpoint in {ckpt_dir}; starting afresh", file=sys.stderr)
    if norm:
        if resume and resume[1]:
            train_env = VecNormalize.load(str(resume[1]), train_env)
        else:
            train_env = VecNormalize(train_env, **norm)
        eval_env = VecNormalize(
            eval_env, training=False, norm_reward=False, norm_obs=norm.get("norm_obs", True)
        )

    # --- model ------------------------------------------------------------------------------------
    algo_cls: type[PPO | SAC] = PPO if args.algo == "ppo" else SAC
    model: PPO | SAC
    if resume:
        model = algo_cls.load(resume[0], env=train_env, device="cpu", tensorboard_log=str(out / "tb"))
        if resume[2] is not None and isinstance(model, SAC):
            model.load_replay_buffer(resume[2])
        print(f"train.py: resuming from {resume[0].name} at {model.num_timesteps} steps")
    else:
        model = algo_cls(
            hp.get("policy", "MlpPolicy"),
            train_env,
            seed=args.seed,
            device="cpu",
            tensorboard_log=str(out / "tb"),
            verbose=0,
            **algo_kwargs,
        )

    # --- callbacks: checkpoints, evaluation (keeps the best model and its normalisation) ------------
    class SaveNormalizationWithBest(BaseCallback):
        """Save the training normalisation statistics beside each new best model."""

        def _on_step(self) -> bool:
            if isinstance(train_env, VecNormalize):
                train_env.save(str(out / "best_model_vecnormalize.pkl"))
            return True

    class FixedSeedEval(EvalCallback):
        """Evaluate on the same wind draws every time, so evaluations compare policies, not weather."""

        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(eval_seed)
            return super()._on_step()

    checkpoint = CheckpointCallback(
        save_freq=max(1, args.checkpoint_freq // n_envs),  # callback calls: one per batch step
        save_path=str(ckpt_dir),
        save_replay_buffer=args.algo == "sac",
        save_vecnormalize=bool(norm),
    )
    evaluation = FixedSeedEval(
        eval_env,
        n_eval_episodes=args.eval_episodes,
        eval_freq=max(1, args.eval_freq // n_envs),
        best_model_save_path=str(out),
        log_path=str(out),
        deterministic=True,
        verbose=0,
        callback_on_new_best=SaveNormalizationWithBest(),
    )
    meta: dict[str, Any] = {
        "algo": args.algo,
        "seed": args.seed,
        "n_envs": n_envs,
        "timesteps": total,
        "config": str(config_path),
        "hyperparams": hp,
        "residual": residual,
        # the options this run parsed, also when called as main(argv) (e.g. by a sweep's trial)
        "command": shlex.join(["train.py", *(sys.argv[1:] if argv is None else argv)]),
    }
    (out / "run.json").write_text(json.dumps(meta, indent=2, default=str))

    # --- learn: Ctrl-C saves a checkpoint that --resume picks up ------------------------------------
    remaining = max(0, total - model.num_timesteps)
    start = time.time()
    try:
        model.learn(
            remaining,
            callback=CallbackList([checkpoint, evaluation]),
            progress_bar=not args.no_progress,
            reset_num_timesteps=resume is None,
            tb_log_name=args.algo,
        )
    except KeyboardInterrupt:
        stem = ckpt_dir / f"rl_model_{model.num_timesteps}_steps"
        model.save(str(stem))
        if isinstance(train_env, VecNormalize):
            train_env.save(str(ckpt_dir / f"rl_model_vecnormalize_{model.num_timesteps}_steps.pkl"))
        if isinstance(model, SAC):
            model.save_replay_buffer(
                str(ckpt_dir / f"rl_model_replay_buffer_{model.num_timesteps}_steps.pkl")
            )
        print(
            f"\ntrain.py: interrupted at {model.num_timesteps} steps; checkpoint saved, continue with --resume"
        )
        return 130
    wall = time.time() - start  # s

    # --- save ---------------------------------------------------------------------------------------
    model.save(str(out / "final_model"))
    if isinstance(train_env, VecNormalize):
        train_env.save(str(out / "vecnormalize.pkl"))
    meta.update(wall_time_s=wall, final_timesteps=model.num_timesteps)
    (out / "run.json").write_text(json.dumps(meta, indent=2, default=str))
    print(f"train.py: {model.num_timesteps} steps in {wall:.0f} s; saved to {out}")

    if args.benchmark_episodes:
        from .benchmark import main as benchmark

        benchmark(
            [
                "--agents",
                f"replay,{out}",
                "--episodes",
                str(args.benchmark_episodes),
                "--seed",
                str(args.seed),
                "--out",
                str(out / "benchmark"),
                "--conditions",
                "stochastic",
                "--no-plots",
            ]
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
