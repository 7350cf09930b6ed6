"""What a plain SAC's batch step costs on the paper track's native batch: SB3's SAC (torch) against
SBX's (JAX), same batch, same networks, one thread each.

    python benchmarks/bench_sac_update.py --arch 64,64 --arch 256,256 --steps 200

Each measurement trains a fresh SAC on ``CraneWindSB3VecEnv`` (``--n-envs`` sub-environments of
CraneWind-v0, wind 0–20 m/s, VecNormalize), past its warm-up (``learning_starts`` 2000 and JAX's
compile), then times ``--steps`` batch steps of ``--n-envs`` env-steps and ``--gradient-steps``
gradient steps each, and prints one row per backend and network: milliseconds per batch step and
env-steps per second end to end. SBX is the ``sbx-rl`` package (``pip install -e ".[sbx]"``); without
it only SB3's rows are printed. Timings on a shared machine are noisy: compare rows of one run.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence

# one thread each, set before torch and JAX load their thread pools
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")


def measure(backend: str, arch: list[int], n_envs: int, gradient_steps: int, steps: int) -> float:
    """Seconds per batch step (``n_envs`` env-steps and ``gradient_steps`` gradient steps of batch 256)."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from crane_env.envs.sb3 import CraneWindSB3VecEnv

    if backend == "sb3":
        import torch
        from stable_baselines3 import SAC

        torch.set_num_threads(1)
    else:
        from sbx import SAC
    venv = CraneWindSB3VecEnv(num_envs=n_envs, num_threads=1, wind_speed=(0.0, 20.0))
    env = VecNormalize(VecMonitor(venv), gamma=0.995)
    model = SAC(
        "MlpPolicy",
        env,
        learning_starts=2000,
        gradient_steps=gradient_steps,
        train_freq=1,
        batch_size=256,
        buffer_size=200_000,
        policy_kwargs={"net_arch": arch},
        seed=1,
        verbose=0,
    )
    model.learn(2000 + 5 * n_envs)  # past learning_starts, and JAX's compile of the update
    start = time.perf_counter()
    model.learn(steps * n_envs, reset_num_timesteps=False)
    return (time.perf_counter() - start) / steps


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--arch", action="append", default=None, help="hidden sizes, e.g. 64,64 (repeatable)")
    p.add_argument("--n-envs", type=int, default=32)
    p.add_argument("--gradient-steps", type=int, default=4)
    p.add_argument("--steps", type=int, default=200, help="batch steps timed per row")
    args = p.parse_args(argv)
    if args.n_envs < 1 or args.gradient_steps < 1 or args.steps < 1:
        p.error("--n-envs, --gradient-steps and --steps must be >= 1")
    archs = [[int(x) for x in a.split(",")] for a in (args.arch or ["64,64", "256,256"])]
    backends = ["sb3"]
    try:
        import sbx  # noqa: F401

        backends.append("sbx")
    except ImportError:
        print("sbx-rl is not installed: SB3's rows only", file=sys.stderr)
    print(
        f"| backend | net | ms per batch step ({args.n_envs} env-steps, {args.gradient_steps} gradient steps) | env-steps/s |"
    )
    print("| --- | --- | ---: | ---: |")
    for arch in archs:
        for backend in backends:
            dt = measure(backend, arch, args.n_envs, args.gradient_steps, args.steps)
            print(f"| {backend} | {arch} | {1000 * dt:.1f} | {args.n_envs / dt:,.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
