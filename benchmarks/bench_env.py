"""Environment speed, as ratios against Gymnasium's Pendulum-v1 measured in the same run.

Measures steps per second of

* ``Pendulum-v1`` through ``gymnasium.make`` (the baseline: a toy env with the usual wrappers);
* ``CraneWind-v0`` through ``gymnasium.make``, stochastic wind on (turbulence and gusts, 0–20 m/s);
* the native vector env ``gymnasium.make_vec("CraneWind-v0", num_envs=N)`` for several N, counting
  env-steps (N per call);

each with constant random actions drawn up front, resetting when an episode ends, best of
``--repeats`` after a warm-up (numba compile time excluded). Targets (issue #3): the single env at least
1.0× Pendulum-v1, the vector env at N = 1024 at least 10× Pendulum-v1's single-env rate.

    python benchmarks/bench_env.py [--steps 20000] [--repeats 3] [--sizes 1,64,256,1024] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np

try:
    import crane_env  # noqa: F401  (registers CraneWind-v0)
except ImportError:  # run from a checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    import crane_env  # noqa: F401


def single_env_rate(env_id: str, steps: int, repeats: int, **kwargs: object) -> float:
    """Best steps/s of ``gymnasium.make(env_id)`` over ``repeats`` runs of ``steps`` steps."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(1024)]
    for a in actions[:50]:  # warm-up (compiles, fills caches)
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    best = 0.0
    for _ in range(repeats):
        env.reset(seed=1)
        t0 = time.perf_counter()
        for k in range(steps):
            _, _, term, trunc, _ = env.step(actions[k % 1024])
            if term or trunc:
                env.reset()
        best = max(best, steps / (time.perf_counter() - t0))
    env.close()
    return best


def vector_env_rate(num_envs: int, steps: int, repeats: int) -> float:
    """Best env-steps/s of the native vector env (``num_envs`` env-steps per call)."""
    venv = gym.make_vec("CraneWind-v0", num_envs=num_envs, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (16, num_envs, 4)).astype(np.float32)
    for k in range(5):
        venv.step(actions[k % 16])
    calls = max(20, steps // num_envs)
    best = 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(calls):
            venv.step(actions[k % 16])
        best = max(best, calls * num_envs / (time.perf_counter() - t0))
    venv.close()
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=20_000, help="steps per timed run")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--sizes", default="1,64,256,1024", help="vector env sizes")
    parser.add_argument("--json", type=Path, default=None, help="write the numbers here")
    args = parser.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",")]

    print(f"python {platform.python_version()}, gymnasium {gym.__version__}, numba {numba.__version__}, "
          f"numpy {np.__version__}; {os.cpu_count()} CPUs, numba threads {numba.get_num_threads()}")
    pendulum = single_env_rate("Pendulum-v1", args.steps, args.repeats)
    crane = single_env_rate("CraneWind-v0", args.steps, args.repeats)
    rows = [("Pendulum-v1 (gymnasium.make)", pendulum, 1.0), ("CraneWind-v0 (gymnasium.make)", crane, crane / pendulum)]
    for n in sizes:
        rate = vector_env_rate(n, args.steps * 4, args.repeats)
        rows.append((f"CraneWind-v0 make_vec N={n}", rate, rate / pendulum))
    print(f"\n{'environment':34s} {'steps/s':>12s} {'× Pendulum-v1':>14s}")
    for name, rate, ratio in rows:
        print(f"{name:34s} {rate:12,.0f} {ratio:14.2f}")
    vec_1024 = next((r for name, _, r in rows if name.endswith("N=1024")), None)
    print()
    print(f"[{'PASS' if crane / pendulum >= 1.0 else 'FAIL'}] single env >= 1.0x Pendulum-v1: {crane / pendulum:.2f}x")
    if vec_1024 is not None:
        print(f"[{'PASS' if vec_1024 >= 10 else 'FAIL'}] vector env N=1024 >= 10x Pendulum-v1: {vec_1024:.1f}x")
    if args.json:
        args.json.write_text(json.dumps({"rows": [{"env": n, "steps_per_s": r, "ratio": q} for n, r, q in rows]}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
