"""The benchmark's command line::

    python -m agents.benchmark --tracks paper,pick_and_place,noisy,storm \\
        --agents replay,lqr_fast,ppo_residual,my_agent:MyAgent --episodes 100 --seed 0 --out results/benchmark

runs every agent (a registry name, a ``train.py`` run folder, an rl-zoo3 log folder, or your own
``module:Class`` / ``path/to/file.py:Class``) on the same episodes on the same episodes (seeds ``seed .. seed + episodes − 1``) of every track on all
cores, then writes ``results.csv``, ``summary.json``, ``summary.md``, ``leaderboard.md`` and one
figure per track into ``--out``. ``--readme README.md`` also replaces the README's leaderboard.
Usage errors (a bad seed, an unknown agent or track, an output folder that cannot be written, a
``--readme`` without its leaderboard markers) stop it with one line and exit status 2, before any
episode runs.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import TypeVar

from crane_env.envs.tracks import EVALUATION_SEEDS, SELECTION_SEEDS, Track, seed_range

from ..cli_errors import CliParser, output_folder_problem
from ..registry import ALIASES, kind_of, load_agent
from .plots import make_plots
from .report import format_leaderboard, readme_problem, update_readme, write_outputs
from .runner import run
from .tracks import resolve_tracks

__all__ = ["build_parser", "main", "map_episodes", "selection_parser", "selection_seeds", "selection_tracks"]

_Job = TypeVar("_Job")
_Row = TypeVar("_Row")


def build_parser() -> argparse.ArgumentParser:
    p = CliParser(prog="python -m agents.benchmark", description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--tracks", default="all", help="comma-separated: paper,pick_and_place,noisy,storm (default all)"
    )
    p.add_argument(
        "--agents",
        required=True,
        help="comma-separated: registry names (agents.AGENT_NAMES), train.py run folders, rl-zoo3 log "
        "folders, or your own module:Class / path/to/file.py:Class",
    )
    p.add_argument("--episodes", type=int, default=100, help="episodes per agent and track (default 100)")
    p.add_argument(
        "--seed", type=int, default=0, help="first reset seed (default 0; evaluation seeds are 0-999)"
    )
    p.add_argument("--out", type=Path, default=Path("results/benchmark"), help="output folder")
    p.add_argument("--workers", type=int, default=None, help="processes (default: one per core)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--readme", type=Path, default=None, help="also replace this README's leaderboard")
    p.add_argument(
        "--figures",
        type=Path,
        default=None,
        help="also write the per-track figures, summary.md and scores.md here",
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes: expected an integer >= 1, got {args.episodes}")
    if args.seed < 0:
        parser.error(f"--seed: expected an integer >= 0, got {args.seed}")
    if args.workers is not None and args.workers < 1:
        parser.error(f"--workers: expected an integer >= 1, got {args.workers}")
    try:
        tracks = resolve_tracks(args.tracks)
    except ValueError as exc:
        parser.error(str(exc))
    # an agent given twice runs once, as a track given twice does (resolve_tracks)
    names = list(dict.fromkeys(a.strip() for a in args.agents.split(",") if a.strip()))
    if not names:
        parser.error("--agents: none given")
    problem = output_folder_problem(args.out)
    if problem:
        parser.error(f"--out: cannot write to {args.out}: {problem}")
    if args.readme is not None and not args.readme.is_file():
        parser.error(f"--readme: no such file: {args.readme}")
    if args.readme is not None and (problem := readme_problem(args.readme)):
        parser.error(f"--readme: {args.readme}: {problem}")
    if args.figures is not None and (problem := output_folder_problem(args.figures)):
        parser.error(f"--figures: cannot write to {args.figures}: {problem}")
    for old in (n for n in names if n in ALIASES):  # the old names run under their new ones
        print(
            f"note: {old!r} is now called {ALIASES[old]!r}; the old name goes in the next release",
            file=sys.stderr,
        )
    names = list(dict.fromkeys(ALIASES.get(n, n) for n in names))
    kinds = {}
    for name in names:  # fail now, not in a worker after minutes of episodes
        try:
            load_agent(name)
            kinds[name] = kind_of(name)
        except Exception as exc:  # noqa: BLE001 - any loader error becomes one line naming the agent
            parser.error(f"--agents: cannot load {name!r}: {' '.join(str(exc).split())}")
    seeds = list(range(args.seed, args.seed + args.episodes))
    ranges = sorted({seed_range(s) for s in seeds})
    if ranges != ["evaluation"]:
        print(
            f"note: seeds {seeds[0]}-{seeds[-1]} are not all evaluation seeds "
            f"({EVALUATION_SEEDS.start}-{EVALUATION_SEEDS.stop - 1}): {', '.join(ranges)}",
            file=sys.stderr,
        )

    workers = args.workers or os.cpu_count() or 1
    start = time.perf_counter()
    records = run(names, tracks, seeds, workers=workers, progress=not args.no_progress)
    wall = time.perf_counter() - start
    command = "python -m agents.benchmark " + " ".join(
        shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:])
    )
    meta = {
        "command": command,
        "tracks": [t.name for t in tracks],
        "agents": names,
        "seeds": [seeds[0], seeds[-1]],
        "workers": workers,
        "wall_time_s": wall,
    }
    summary = write_outputs(records, args.out, meta, kinds)
    if not args.no_plots:
        make_plots(records, summary, args.out)
    if args.figures is not None:  # the README's copies: the figures and the per-track tables
        make_plots(records, summary, args.figures)
        for table in ("summary.md", "scores.md"):
            (args.figures / table).write_text((args.out / table).read_text())
    board = format_leaderboard(summary)
    if args.readme is not None:
        update_readme(args.readme, board, command)
    print(board)
    print(f"\n{len(records)} episodes in {wall:.0f} s on {workers} processes; results in {args.out}")
    return 0


# --- the design scripts' command line (benchmarks/lqr_*.py): selection seeds only ---------------
def selection_parser(description: str, episodes: int = 20) -> argparse.ArgumentParser:
    """A parser with ``--episodes``, ``--seed`` (the first, default 1000) and ``--workers``."""
    parser = CliParser(description=description)
    parser.add_argument(
        "--episodes", type=int, default=episodes, help=f"episodes per variant (default {episodes})"
    )
    parser.add_argument("--seed", type=int, default=1000, help="first seed (default 1000, selection seeds)")
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    return parser


def selection_seeds(parser: argparse.ArgumentParser, args: argparse.Namespace) -> range:
    """The seeds ``args`` asks for; the parser's error (exit 2) unless they are selection seeds."""
    if args.episodes < 1:
        parser.error(f"--episodes: expected an integer >= 1, got {args.episodes}")
    seeds = range(args.seed, args.seed + args.episodes)
    if seeds[0] < SELECTION_SEEDS.start or seeds[-1] >= SELECTION_SEEDS.stop:
        parser.error(
            f"--seed: the seeds must be selection seeds {SELECTION_SEEDS.start}-{SELECTION_SEEDS.stop - 1}"
        )
    return seeds


def selection_tracks(parser: argparse.ArgumentParser, spec: str) -> list[Track]:
    """The tracks ``spec`` names (comma-separated, or ``"all"``); the parser's error (exit 2) otherwise."""
    try:
        return resolve_tracks(spec)
    except ValueError as err:
        parser.error(str(err))


def map_episodes(episode: Callable[[_Job], _Row], jobs: Sequence[_Job], workers: int) -> list[_Row]:
    """``episode`` over ``jobs`` on ``workers`` processes, results in the jobs' order, with a progress
    bar on stderr (``episode`` must be a module-level function, for the worker processes)."""
    from tqdm import tqdm  # the plot/test extras' (the design scripts need them anyway)

    with ProcessPoolExecutor(workers) as pool:
        return list(tqdm(pool.map(episode, jobs), total=len(jobs), desc="episodes", file=sys.stderr))
