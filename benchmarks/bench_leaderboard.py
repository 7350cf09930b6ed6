"""What one leaderboard episode costs per agent and track: the benchmark's batched path
(:mod:`agents.benchmark.batched`, the default) against one episode at a time (the baseline), both
measured in this run, in one process, so that a busy machine scales both.

    python benchmarks/bench_leaderboard.py [--agents replay,zv,lqr,ppo_residual,ppo_plain] [--episodes 50]
        [--baseline-episodes 3] [--seed 1000]

For each agent and track: the CPU seconds per episode batched (``--episodes`` seeds as one batch, as
a chunk of the leaderboard runs them) and one at a time (``--baseline-episodes`` seeds), their ratio,
and the projected CPU time of the README's leaderboard (100 episodes per agent and track) with each.
The load average is printed first: the machine's other work inflates wall and CPU times alike.
"""

from __future__ import annotations

import argparse
import os
import time

import agents
import crane_env  # noqa: F401  (registers the tracks)
from agents.benchmark.runner import _run_chunk
from crane_env.envs.tracks import TRACKS

README_AGENTS = "zero,replay,zv,zvd,direct_zv,direct_zvd,lqr,lqr_fast,ppo_residual,sac_residual,ppo_plain"


def _cpu(agent: str, track: object, seeds: list[int], batched: bool) -> float:
    """CPU seconds per episode of ``agent`` on ``track`` (the runner's own chunk function)."""
    start = time.process_time()
    _run_chunk(agent, track, seeds, agents.load_agent, {}, batched)  # type: ignore[arg-type]
    return (time.process_time() - start) / len(seeds)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--agents", default=README_AGENTS, help="comma-separated names")
    parser.add_argument("--episodes", type=int, default=50, help="seeds of the batched run (default 50)")
    parser.add_argument(
        "--baseline-episodes", type=int, default=3, help="seeds run one at a time (default 3)"
    )
    parser.add_argument("--seed", type=int, default=1000, help="first seed (default 1000, selection seeds)")
    args = parser.parse_args(argv)
    if args.episodes < 1 or args.baseline_episodes < 1:
        parser.error("--episodes and --baseline-episodes: expected >= 1")
    print(f"load average: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(
        "| agent | track | batched (CPU s/episode) | one at a time (CPU s/episode) | one at a time / batched |"
    )
    print("| --- | --- | ---: | ---: | ---: |")
    totals = [0.0, 0.0]
    for name in args.agents.split(","):
        for t in TRACKS:
            # warm-up: compiles and loads the agent in this process (cached after the first run)
            _run_chunk(name, t, [args.seed], agents.load_agent, {}, True)
            batched = _cpu(name, t, list(range(args.seed, args.seed + args.episodes)), True)
            seeds = list(range(args.seed, args.seed + args.baseline_episodes))
            alone = _cpu(name, t, seeds, False)  # the LQR presets: the Python agent
            totals[0] += 100 * batched
            totals[1] += 100 * alone
            print(f"| {name} | {t.name} | {batched:.3f} | {alone:.3f} | {alone / batched:.1f} |")
    print(
        f"\nprojected CPU time of 100 episodes per agent and track: batched {totals[0]:.0f} s, "
        f"one at a time {totals[1]:.0f} s ({totals[1] / totals[0]:.1f}x)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
