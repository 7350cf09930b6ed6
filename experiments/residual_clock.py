"""What a clocked residual does with the clock: the reference's mean clock rate over the first seconds
of each episode, per track.

A clocked residual (``agents/learning/residual.py``) sets its reference's clock at every step,
``base + clock · a₅``; at a₅ = 0 it runs at the reference's own rate (``lqr_fast``: 1.1). Prints, per
track, the mean rate over the first ``--seconds`` of the episodes and the mean a₅ it stands for.
Selection seeds only (1000–1999): a diagnostic, it never looks at evaluation seeds.

    python experiments/residual_clock.py ppo_residual runs/sel_ppo_res_s41 [--episodes 20] [--seconds 10]
"""

from __future__ import annotations

import sys

import gymnasium as gym
import numpy as np

import crane_env  # noqa: F401  (registers the tracks)
from agents.benchmark import resolve_tracks
from agents.benchmark.cli import selection_parser, selection_seeds
from agents.cli_errors import load_agents, positive_finite
from agents.learning.residual import ResidualAgent


def mean_rates(agent: ResidualAgent, track_id: str, seeds: range, steps: int) -> np.ndarray:
    """The reference's mean clock rate over the first ``steps`` control steps of each episode (-)."""
    env = gym.make(track_id)
    rates = []
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        agent.reset()
        total, n = 0.0, 0
        for _ in range(steps):
            obs, _, term, trunc, info = env.step(agent.act(obs, info))
            total += float(agent.reference.clock_rate)  # type: ignore[attr-defined]
            n += 1
            if term or trunc:
                break
        rates.append(total / n)
    env.close()
    return np.array(rates)


def main(argv: list[str] | None = None) -> int:
    parser = selection_parser(__doc__.split("\n\n")[0], episodes=20)
    parser.add_argument(
        "agents", nargs="+", help="clocked residuals: names (ppo_residual, sac_residual) or run folders"
    )
    parser.add_argument(
        "--seconds", type=positive_finite, default=10.0, help="from the start of each episode (s)"
    )
    args = parser.parse_args(argv)
    seeds = selection_seeds(parser, args)
    steps = max(1, round(args.seconds / 0.1))  # control steps of 0.1 s
    loaded = load_agents(parser, args.agents, "agents")  # every usage error before the table starts
    for name, agent in zip(args.agents, loaded):
        if not (isinstance(agent, ResidualAgent) and agent.clock > 0):
            parser.error(f"{name}: not a clocked residual ({type(agent).__name__})")
    print(f"Mean clock rate over the first {args.seconds:g} s, seeds {seeds[0]}-{seeds[-1]}\n")
    print("| agent | track | mean rate | mean a5 |")
    print("| --- | --- | --- | --- |")
    for name, agent in zip(args.agents, loaded):
        for t in resolve_tracks("all"):
            r = float(mean_rates(agent, t.id, seeds, steps).mean())
            print(f"| {name} | {t.name} | {r:.3f} | {(r - agent.base_rate) / agent.clock:+.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
