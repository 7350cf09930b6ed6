"""What a clock schedule learned: the clock rate it picks at the start of each episode, per track.

A schedule (``agents/learning/clock_schedule.py``, ``period`` 0) decides once, from the first observation, so
its choice is read off the resets alone, no episode is run. Prints, per track, the 10th, 50th and
90th percentile of the rate over the episodes, and its range. Selection seeds only (1000–1999): a
diagnostic, it never looks at evaluation seeds.

    python experiments/schedule_rates.py ppo sac [--episodes 100] [--seed 1000]
"""

from __future__ import annotations

import sys

import gymnasium as gym
import numpy as np

import crane_env  # noqa: F401  (registers the tracks)
from agents.benchmark import resolve_tracks
from agents.benchmark.cli import selection_parser, selection_seeds
from agents.cli_errors import load_agents
from agents.learning.clock_schedule import ScheduledAgent


def first_rates(agent: ScheduledAgent, track_id: str, seeds: range) -> np.ndarray:
    """The rate ``agent`` sets at the first step of each episode (reference steps per control step)."""
    env = gym.make(track_id)
    rates = []
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        agent.reset()
        agent.act(obs, info)  # the decision; the episode is not run on
        rates.append(agent.reference.clock_rate)  # type: ignore[attr-defined]
    env.close()
    return np.array(rates)


def main(argv: list[str] | None = None) -> int:
    parser = selection_parser(__doc__.split("\n\n")[0], episodes=100)
    parser.add_argument("agents", nargs="+", help="scheduled agents: names (ppo, sac) or run folders")
    args = parser.parse_args(argv)
    seeds = selection_seeds(parser, args)
    loaded = load_agents(parser, args.agents, "agents")  # every usage error before the table starts
    for name, agent in zip(args.agents, loaded):
        if not isinstance(agent, ScheduledAgent):
            parser.error(f"{name}: not a clock schedule ({type(agent).__name__})")
        if agent.period != 0:
            parser.error(f"{name}: decides every {agent.period} steps; this reads the first decision only")
    print(f"Clock rate at the first step, seeds {seeds[0]}-{seeds[-1]}\n")
    print("| agent | track | 10 % | median | 90 % | range |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, agent in zip(args.agents, loaded):
        for t in resolve_tracks("all"):
            r = first_rates(agent, t.id, seeds)
            p10, p50, p90 = np.percentile(r, [10, 50, 90])
            print(f"| {name} | {t.name} | {p10:.3f} | {p50:.3f} | {p90:.3f} | {r.min():.3f}–{r.max():.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
