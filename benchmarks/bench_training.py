"""End-to-end training throughput of a shipped plain config: env-steps per second of wall time,
updates included, split into rollout (stepping the native batch + the policy's forward passes) and
update (PPO's epochs, or SAC's gradient steps), for each torch thread count asked.

The training is train.py's: the block's environments (:func:`agents.learning.training.make_vec_env`:
the native batch, its kernel on one thread), VecNormalize, the block's training-only aids (shaping,
log-std schedule) and the algorithm's keyword arguments; only evaluation and checkpoints are left
out (they are train.py's options, not the config's). Before the runs, the same batch is stepped
with random actions alone (``env only``): the ceiling the training rate is a fraction of, measured in
the same process, since timings on a shared machine are noisy. A residual block (the shipped
``ppo.yml``'s ``CraneWindMixture-v0``) has the compiled LQR in the loop, in ``env only`` too. Targets
(issue 23): PPO ≥ 15 000 env-steps/s end to end on the plain config, ≥ 8 000 with the compiled LQR
in the loop.

    python benchmarks/bench_training.py --config ppo.yml --env CraneWindMixture-v0 --threads 1   # the residual
    python benchmarks/bench_training.py [--config ppo_plain.yml] [--env CraneWind-v0]
        [--algo ppo] [--steps 300000] [--threads 1,2] [--figure benchmarks/figures/bench_training.png]
        [--json out.json]
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # run from a checkout without installing
    sys.path.insert(0, str(ROOT))

from agents.learning import training

#: End-to-end targets (env-steps/s): the plain config, and a residual with the compiled LQR in the loop.
TARGET_PLAIN, TARGET_RESIDUAL = 15_000, 8_000


def _batch(cfg: dict[str, Any], n_envs: int) -> Any:
    """The config's training batch as train.py builds it (the residual, the training-only rewards)."""
    venv = training.make_vec_env(
        n_envs, 10_000, dict(cfg.get("env_kwargs") or {}), training.residual_of(cfg), cfg["env_id"]
    )
    shaping, settle = training.shaping_of(cfg), training.settle_of(cfg)
    if shaping:
        from agents.learning.progress_shaping import ProgressShapingVecEnv

        venv = ProgressShapingVecEnv(venv, **shaping)
    if settle:
        from agents.learning.settle_reward import SettleTimeRewardVecEnv

        venv = SettleTimeRewardVecEnv(venv, **settle)
    return venv


def env_only_rate(cfg: dict[str, Any], n_envs: int, seconds: float) -> float:
    """Env-steps/s of the config's training batch stepped with random actions (no policy, no update)."""
    venv = _batch(cfg, n_envs)
    venv.reset()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, size=(64, n_envs, venv.action_space.shape[0])).astype(np.float32)
    for a in actions[:8]:  # warm-up (the numba cache, the first resets)
        venv.step(a)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for a in actions:
            venv.step(a)
        steps += len(actions) * n_envs
    rate = steps / (time.perf_counter() - start)
    venv.close()
    return rate


def train_rate(cfg: dict[str, Any], algo: str, n_envs: int, steps: int, threads: int) -> dict[str, float]:
    """One training run of ``steps`` env-steps: wall time, rollout time and update time (s) and the
    end-to-end rate (env-steps/s)."""
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(threads)
    algo_cls = PPO if algo == "ppo" else SAC
    hp = copy.deepcopy(cfg)
    venv = _batch(hp, n_envs)
    if hp.get("normalize"):
        venv = VecNormalize(venv, **hp["normalize"])
    kwargs = training.resolve_schedules({k: v for k, v in hp.items() if k not in training.SCRIPT_KEYS})
    model = algo_cls(hp.get("policy", "MlpPolicy"), venv, seed=10_000, device="cpu", verbose=0, **kwargs)

    class Timer(BaseCallback):
        """Time spent inside collect_rollouts (PPO); SAC's rollouts are its env steps between updates."""

        rollout = 0.0
        _t = 0.0

        def _on_rollout_start(self) -> None:
            self._t = time.perf_counter()

        def _on_rollout_end(self) -> None:
            self.rollout += time.perf_counter() - self._t

        def _on_step(self) -> bool:
            return True

    timer = Timer()
    callbacks = [timer, *training.make_callbacks(training.callbacks_of(hp))]
    start = time.perf_counter()
    model.learn(steps, callback=callbacks)
    wall = time.perf_counter() - start
    done = model.num_timesteps
    return {
        "threads": threads,
        "steps": done,
        "wall_s": wall,
        "rollout_s": timer.rollout,
        "update_s": wall - timer.rollout,
        "steps_per_s": done / wall,
        "rollout_steps_per_s": done / timer.rollout if timer.rollout else float("nan"),
    }


def figure(
    path: Path, title: str, env_rate: float, rows: list[dict[str, float]], target: float = TARGET_PLAIN
) -> None:
    """A small bar chart: end-to-end env-steps/s per torch thread count, split into the shares of
    rollout and update time, beside the env-only rate."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(7.0, 2.8), dpi=90)
    labels = [f"torch {int(r['threads'])}" for r in rows]
    ax.bar(labels, [r["steps_per_s"] / 1e3 for r in rows], color="tab:blue")
    ax.axhline(target / 1e3, color="k", ls="--", lw=1, label=f"target {target / 1e3:.0f} k")
    ax.set_ylabel("k env-steps / s (end to end)")
    ax.set_title(f"env only: {env_rate / 1e3:.0f} k/s", fontsize=9)
    ax.legend(fontsize=8)
    roll = [r["rollout_s"] / r["wall_s"] for r in rows]
    bx.bar(labels, roll, color="tab:green", label="rollout")
    bx.bar(labels, [1 - x for x in roll], bottom=roll, color="tab:orange", label="update")
    bx.set_ylabel("share of wall time")
    bx.legend(fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default="ppo_plain.yml")
    p.add_argument("--env", default=None, help="the config's block (default: as train.py picks it)")
    p.add_argument("--algo", choices=("ppo", "sac"), default="ppo")
    p.add_argument("--steps", type=int, default=300_000, help="env-steps of each training run")
    p.add_argument("--n-envs", type=int, default=None, help="default: the block's n_envs")
    p.add_argument("--threads", default="1,2", help="torch thread counts, comma-separated")
    p.add_argument("--env-seconds", type=float, default=2.0)
    p.add_argument("--figure", type=Path, default=ROOT / "benchmarks" / "figures" / "bench_training.png")
    p.add_argument("--json", type=Path, default=None)
    args = p.parse_args(argv)
    config = training.resolve_config(args.config)
    cfg = training.load_hyperparams(config, args.env)
    n_envs = args.n_envs or int(cfg.get("n_envs", 8))
    threads = [int(t) for t in args.threads.split(",")]
    print(
        f"{config.name} [{cfg['env_id']}] {args.algo}: n_envs {n_envs}, {args.steps} steps a run; "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}, "
        f"NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS', '-')}"
    )
    env_rate = env_only_rate(cfg, n_envs, args.env_seconds)
    lqr = " and the compiled LQR" if training.residual_of(cfg) else ""
    print(f"  env only (random actions, kernel{lqr} on 1 thread): {env_rate:10.0f} env-steps/s")
    rows = []
    for t in threads:
        r = train_rate(cfg, args.algo, n_envs, args.steps, t)
        rows.append(r)
        print(
            f"  torch {t} thread(s): {r['steps_per_s']:8.0f} env-steps/s end to end "
            f"({r['steps_per_s'] / env_rate:.1%} of env only); {r['steps']} steps in {r['wall_s']:.1f} s = "
            f"rollout {r['rollout_s']:.1f} s ({r['rollout_s'] / r['wall_s']:.0%}) + update {r['update_s']:.1f} s"
        )
    print(f"  load average after: {os.getloadavg()[0]:.1f} (a shared machine: compare the ratios)")
    title = f"{args.algo.upper()} {config.name} [{cfg['env_id']}], N={n_envs}"
    target = TARGET_RESIDUAL if training.residual_of(cfg) else TARGET_PLAIN
    figure(args.figure, title, env_rate, rows, target)
    print(f"  figure: {args.figure}")
    if args.json:
        args.json.write_text(
            json.dumps({"config": str(config), "env_only": env_rate, "runs": rows}, indent=2)
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
