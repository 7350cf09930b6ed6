"""What a controller costs per control step, as a ratio to the environment's own step (measured in
the same run, so a busy machine scales both).

    python benchmarks/bench_agents.py [--agents lqr,ppo_residual,direct_zv] [--steps 300] [--seed 1000]
    python benchmarks/bench_agents.py --agents lqr,lqr_fast --batched 256 [--vec-steps 1000]

For each agent and track: one episode of ``--steps`` steps (selection seeds), the mean wall time of
``agent.act`` and of ``env.step`` per step (ms), and their ratio.

With ``--batched N``, each LQR preset among ``--agents`` (``lqr``, ``lqr_fast``) is also run as the
compiled kernel (:class:`agents.classical.lqr_kernel.BatchedLQR`) on the native vector env
``gymnasium.make_vec(id, num_envs=N)`` for ``--vec-steps`` vector steps (auto-reset; at least one full
episode of 900 steps, so the per-episode plans count), after a compile warm-up: its cost per
env-step (µs; targets ≤ 20 on the true-state tracks, ≤ 100 on the noisy one) in wall time and in
this process's CPU time (which a busy machine inflates less), the vector env's, and the Python
agent's cost per step measured above in the same run over the kernel's.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import agents
import crane_env  # noqa: F401  (registers the tracks)
from crane_env.envs.tracks import TRACKS


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--agents", default="lqr,ppo_residual,sac_residual,ppo_plain,direct_zv", help="comma-separated names"
    )
    parser.add_argument("--steps", type=int, default=300, help="steps per episode (default 300)")
    parser.add_argument("--seed", type=int, default=1000, help="reset seed (default 1000, a selection seed)")
    parser.add_argument("--batched", type=int, default=0, help="N of the batched LQR kernel (0: not run)")
    parser.add_argument("--vec-steps", type=int, default=1000, help="vector steps of the batched run")
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error(f"--steps: expected an integer >= 1, got {args.steps}")
    if args.batched < 0 or args.vec_steps < 1:
        parser.error("--batched: expected N >= 0; --vec-steps: expected >= 1")
    python_ms: dict[tuple[str, str], float] = {}
    print("| agent | track | act (ms/step) | env.step (ms/step) | act / env.step |")
    print("| --- | --- | ---: | ---: | ---: |")
    for name in args.agents.split(","):
        agent = agents.load_agent(name)
        for t in TRACKS:
            env = gym.make(t.id)
            obs, info = env.reset(seed=args.seed)
            agent.reset()
            t_act = t_env = 0.0
            n = 0
            for _ in range(args.steps):
                t0 = time.perf_counter()
                action = agent.act(obs, info)
                t1 = time.perf_counter()
                obs, _, terminated, truncated, info = env.step(action)
                t2 = time.perf_counter()
                t_act, t_env, n = t_act + t1 - t0, t_env + t2 - t1, n + 1
                if terminated or truncated:
                    break
            act_ms, env_ms = 1e3 * t_act / n, 1e3 * t_env / n
            print(f"| {name} | {t.name} | {act_ms:.2f} | {env_ms:.3f} | {act_ms / env_ms:.0f} |")
            python_ms[name, t.name] = act_ms
    presets = [name for name in args.agents.split(",") if name in ("lqr", "lqr_fast")]
    if args.batched and presets:
        _batched(presets, args.batched, args.vec_steps, args.seed, python_ms)
    return 0


def _batched(
    presets: list[str], num: int, steps: int, seed: int, python_ms: dict[tuple[str, str], float]
) -> None:
    """The compiled kernel at N = ``num`` on the native vector env of every track."""
    from agents.classical.lqr import LQR_PRESETS
    from agents.classical.lqr_kernel import BatchedLQR

    print()
    print(
        "| agent | track | N | kernel (µs/env-step) | kernel CPU (µs/env-step) | vector env (µs/env-step) "
        "| Python agent / kernel | Riccati solves / env-step |"
    )
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name in presets:
        for t in TRACKS:
            venv = gym.make_vec(t.id, num_envs=num)
            batch = BatchedLQR(LQR_PRESETS[name], num)
            obs, _ = venv.reset(seed=seed)
            for _ in range(3):  # compile (cached on disk after the first run)
                obs, *_ = venv.step(batch.act(obs))
            obs, _ = venv.reset(seed=seed + 1)
            batch.reset()
            batch.solves[:] = 0.0  # the warm-up's do not count
            pending = np.zeros(num, dtype=bool)
            t_act = t_env = cpu_act = 0.0
            for _ in range(steps):
                c0, t0 = time.process_time(), time.perf_counter()
                action = batch.act(obs)
                t1, c1 = time.perf_counter(), time.process_time()
                cpu_act += c1 - c0
                obs, _, terminated, truncated, _ = venv.step(action)
                t2 = time.perf_counter()
                if pending.any():  # the step after an episode's end reset it (NEXT_STEP auto-reset)
                    batch.reset(pending)
                pending = terminated | truncated
                t_act, t_env = t_act + t1 - t0, t_env + t2 - t1
            venv.close()
            batch.reset()  # counts the solves of the episodes under way
            solves = batch.solves[0] / (steps * num)
            act_us, env_us = 1e6 * t_act / (steps * num), 1e6 * t_env / (steps * num)
            cpu_us = 1e6 * cpu_act / (steps * num)
            ratio = 1e3 * python_ms[name, t.name] / act_us if (name, t.name) in python_ms else float("nan")
            print(
                f"| {name} (kernel) | {t.name} | {num} | {act_us:.2f} | {cpu_us:.2f} | {env_us:.2f} | {ratio:.0f} "
                f"| {solves:.2f} |"
            )


if __name__ == "__main__":
    raise SystemExit(main())
