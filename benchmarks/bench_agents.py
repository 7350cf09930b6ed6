"""What a controller costs per control step, as a ratio to the environment's own step (measured in
the same run, so a busy machine scales both).

    python benchmarks/bench_agents.py [--agents lqr,ppo,direct_zv] [--steps 300] [--seed 1000]

For each agent and track: one episode of ``--steps`` steps (selection seeds), the mean wall time of
``agent.act`` and of ``env.step`` per step (ms), and their ratio.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym

import agents
import crane_env  # noqa: F401  (registers the tracks)
from crane_env.envs.tracks import TRACKS


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--agents", default="lqr,ppo,sac,ppo_plain,direct_zv", help="comma-separated names")
    parser.add_argument("--steps", type=int, default=300, help="steps per episode (default 300)")
    parser.add_argument("--seed", type=int, default=1000, help="reset seed (default 1000, a selection seed)")
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error(f"--steps: expected an integer >= 1, got {args.steps}")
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
