"""How far can a plain policy bring the load? The paper move from starts a fraction α of the way from
the target pose to the paper's start (the same target), scored with the strict metrics.

    python experiments/plain_start_distance.py runs/ppo_curriculum_a --alphas 0,0.25,0.5,1 [--episodes 20] [--seed 1000]

α = 1 is the paper move itself (the benchmark's); α = 0 starts the load at rest at the target, so the
episode is the hold alone, against the wind. The start poses are those of
:class:`agents.learning.start_curriculum.StartCurriculum` (the env's ``start_fraction``); the agent is any
:func:`agents.load_agent` name or train.py run folder or checkpoint zip. Prints one row per α:
strict success, median final error, median fine precision (the share of the last 10 s within
0.05 m) and the failures. Seeds are selection seeds (1000–1999): a design tool, it never looks at
evaluation seeds. It runs in one process (the shared parser's ``--workers`` is accepted and unused).
"""

from __future__ import annotations

import statistics
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from agents import load_agent
from agents.benchmark.cli import selection_parser, selection_seeds
from agents.learning.sb3_agent import SB3Agent
from crane_env.envs.crane_wind_vector import CraneWindVectorEnv
from crane_env.envs.tracks import track
from crane_env.metrics import episode_metrics


def run_alpha(agent_spec: str, alpha: float, seeds: Sequence[int]) -> dict[str, object]:
    """The strict metrics of ``agent_spec`` on the paper track's episodes ``seeds`` started at ``alpha``."""
    env = CraneWindVectorEnv(len(seeds), num_threads=1, **track("CraneWind-v0").kwargs)
    if alpha < 1.0:
        env.options = replace(env.options, start_fraction=alpha)
    agents = [SB3Agent(agent_spec) if Path(agent_spec).exists() else load_agent(agent_spec) for _ in seeds]
    obs, info = env.reset(seed=list(seeds))
    for a in agents:
        a.reset()
    n = len(seeds)
    times, coms, sways = [[] for _ in range(n)], [[] for _ in range(n)], [[] for _ in range(n)]
    failures: list[str | None] = [None] * n
    alive = np.ones(n, dtype=bool)
    bound = np.asarray(info["time_bound"], dtype=float).copy()
    target = np.asarray(info["target"], dtype=float).copy()
    for i in range(n):
        times[i].append(float(info["time"][i]))
        coms[i].append(np.array(info["load_com"][i]))
        sways[i].append(float(info["sway_angle"][i]))
    while alive.any():
        actions = np.zeros((n, 4))
        for i in np.flatnonzero(alive):
            actions[i] = agents[i].act(obs[i], {})
        obs, _, terminated, truncated, info = env.step(actions)
        for i in np.flatnonzero(alive):
            times[i].append(float(info["time"][i]))
            coms[i].append(np.array(info["load_com"][i]))
            sways[i].append(float(info["sway_angle"][i]))
            if terminated[i] or truncated[i]:
                alive[i] = False
                failures[i] = info["failure"][i] or None
    end = env.options.max_episode_steps * env.options.crane_params.control_period
    metrics = [
        episode_metrics(
            np.array(times[i]), np.array(coms[i]), np.array(sways[i]), target[i], failures[i], bound[i], end
        )
        for i in range(n)
    ]
    return {
        "alpha": alpha,
        "success": sum(m.success for m in metrics),
        "episodes": n,
        "final_error": statistics.median(m.final_error for m in metrics),
        "fine_precision": statistics.median(m.fine_precision for m in metrics),
        "failures": sum(f is not None for f in failures),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = selection_parser(__doc__.split("\n\n")[0])
    parser.add_argument("agent", help="an agents.load_agent name, a train.py run folder or a model zip")
    parser.add_argument("--alphas", default="0,0.25,0.5,1", help="start fractions, comma-separated (0-1)")
    args = parser.parse_args(argv)
    seeds = selection_seeds(parser, args)
    try:
        alphas = [float(a) for a in args.alphas.split(",")]
    except ValueError:
        parser.error(f"--alphas: expected numbers, got {args.alphas!r}")
    if not all(0.0 <= a <= 1.0 for a in alphas):
        parser.error(f"--alphas: expected fractions in [0, 1], got {args.alphas!r}")
    try:  # the agent as run_alpha loads it, before the table's header
        SB3Agent(args.agent) if Path(args.agent).exists() else load_agent(args.agent)
    except Exception as exc:  # noqa: BLE001 - any loader error is one line naming the agent
        parser.error(f"agent: cannot load {args.agent!r}: {exc}")
    print(f"{args.agent}, paper track, seeds {seeds[0]}-{seeds[-1]}")
    print("| α | strict success | median final error | median fine precision | failures |")
    print("| ---: | ---: | ---: | ---: | ---: |")
    for alpha in alphas:
        r = run_alpha(args.agent, alpha, seeds)
        print(
            f"| {alpha:g} | {r['success']}/{r['episodes']} | {r['final_error']:.3f} m | "
            f"{r['fine_precision']:.2f} | {r['failures']} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
