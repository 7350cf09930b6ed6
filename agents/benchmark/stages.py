"""The stages of learning the crane, from the hold to the random tracks, as one command.

A plain policy (no controller inside) learns the task in stages, each a track with options on top:

| stage | episodes | what it asks |
| --- | --- | --- |
| ``hold`` | the paper track from rest at the target (``start_fraction=0``) | hold the load against the wind |
| ``calm`` | the paper track in calm air (``wind_speed=0``) | the paper move, no wind |
| ``paper`` | the paper track | the paper move in wind |
| ``pick_and_place``, ``noisy``, ``storm`` | the random tracks | random moves, sensors, a storm |

For every agent on the same seeds it reports the strict metrics of docs/model.md §8: strict success,
the median final error, the median share of the last 10 s within the 0.10 m settle radius, and the
failures. At the hold, zero commands (``zero``) already succeed on some episodes, since the load
starts at rest on the target; a controller holds the load when it beats ``zero`` on the same seeds.

    python -m agents.benchmark.stages --agents zero,lqr_fast,ppo_plain --stages hold,calm,paper \\
        --episodes 20 --seed 1000

Its default seeds are selection seeds (1000–1999), for design; evaluation seeds (0–999) are for the
final benchmark only.
"""

from __future__ import annotations

import json
import statistics
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from crane_env.envs.tracks import EVALUATION_SEEDS, Track, track
from crane_env.metrics import TOLERANCE, episode_metrics

from ..cli_errors import CliParser, at_least, load_agents, output_file_problem
from ..rollout import EpisodeRecord
from .runner import run

__all__ = ["STAGES", "Stage", "format_stages", "main", "run_stages", "stage", "summarise_stage"]


@dataclass(frozen=True)
class Stage:
    """One stage: a track and the options on top of it.

    Args:
        name: short name (``--stages``, tables).
        track: the track's name (:data:`agents.benchmark.tracks.TRACKS`).
        kwargs: environment options on top of the track's.
        task: what it asks, for the tables.
    """

    name: str
    track: str
    task: str
    kwargs: Mapping[str, Any] = field(default_factory=dict)


#: The stages, in the order a plain policy meets them.
STAGES: tuple[Stage, ...] = (
    Stage("hold", "paper", "from rest at the target, in the paper track's wind", {"start_fraction": 0.0}),
    Stage("calm", "paper", "the paper move in calm air", {"wind_speed": 0.0}),
    Stage("paper", "paper", "the paper move in wind"),
    Stage("pick_and_place", "pick_and_place", "random start, target and load"),
    Stage("noisy", "noisy", "pick_and_place through realistic sensors"),
    Stage("storm", "storm", "pick_and_place in a storm"),
)


def stage(name: str) -> Stage:
    """The stage of that name; ValueError naming the known ones."""
    for s in STAGES:
        if s.name == name:
            return s
    raise ValueError(f"stages: unknown {name!r}; stages are {[s.name for s in STAGES]}")


def run_stages(
    agents: Sequence[str],
    stages: Sequence[Stage],
    seeds: Sequence[int],
    *,
    workers: int = 1,
    progress: bool = False,
) -> dict[str, list[EpisodeRecord]]:
    """The benchmark's records of every agent on every stage's episodes ``seeds``, by stage name."""
    out = {}
    for s in stages:
        tr: Track = track(s.track)
        out[s.name] = run(agents, [tr], seeds, workers=workers, progress=progress, env_kwargs=s.kwargs)
    return out


def _share_within(r: EpisodeRecord) -> float:
    """The share (0–1) of the last 10 s's samples within the settle radius (0.10 m)."""
    m = r.metrics
    return episode_metrics(
        r.time, r.com, r.sway, r.target, m.failure, m.time_bound, m.episode_end, fine_tolerance=TOLERANCE
    ).fine_precision


def summarise_stage(records: Sequence[EpisodeRecord]) -> list[dict[str, Any]]:
    """One row per agent (in the records' order): episodes, strict successes, median final error (m),
    median share of the last 10 s within 0.10 m, failures."""
    agents = list(dict.fromkeys(r.agent for r in records))
    rows = []
    for a in agents:
        mine = [r for r in records if r.agent == a]
        rows.append(
            {
                "agent": a,
                "episodes": len(mine),
                "success": sum(r.metrics.success for r in mine),
                "final_error": statistics.median(r.metrics.final_error for r in mine),
                "share_within": statistics.median(_share_within(r) for r in mine),
                "failures": sum(r.metrics.failure is not None for r in mine),
            }
        )
    return rows


def format_stages(summary: Mapping[str, list[dict[str, Any]]]) -> str:
    """The stages' rows as one markdown table."""
    lines = [
        "| stage | agent | strict success | median final error | median share of the last 10 s within 0.10 m | failures |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for name, rows in summary.items():
        for r in rows:
            lines.append(
                f"| {name} | {r['agent']} | {r['success']}/{r['episodes']} | {r['final_error']:.3f} m "
                f"| {r['share_within']:.2f} | {r['failures']} |"
            )
    return "\n".join(lines)


def build_parser() -> CliParser:
    p = CliParser(
        prog="python -m agents.benchmark.stages",
        description="Strict metrics of agents on the stages of learning the crane (hold, calm, paper, "
        "the random tracks), on the same seeds.",
    )
    p.add_argument("--agents", default="zero,lqr_fast", help="comma-separated agents (default zero,lqr_fast)")
    p.add_argument(
        "--stages",
        default="hold,calm,paper",
        help=f"comma-separated, of {','.join(s.name for s in STAGES)} (default hold,calm,paper)",
    )
    p.add_argument(
        "--episodes", type=at_least(1), default=20, help="episodes per agent and stage (default 20)"
    )
    p.add_argument(
        "--seed", type=at_least(0), default=1000, help="first seed (default 1000, selection seeds)"
    )
    p.add_argument("--workers", type=at_least(1), default=1, help="processes (default 1)")
    p.add_argument("--out", type=Path, default=None, help="also write the rows to this JSON file")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    agents = [a.strip() for a in args.agents.split(",") if a.strip()]
    if not agents:
        parser.error("--agents: none given")
    try:
        stages = [stage(n.strip()) for n in args.stages.split(",") if n.strip()]
    except ValueError as err:
        parser.error(str(err))
    if not stages:
        parser.error("--stages: none given")
    if args.out is not None and (problem := output_file_problem(args.out)):
        parser.error(f"--out: cannot write {args.out}: {problem}")
    load_agents(parser, agents, "--agents")  # every agent loads before any episode
    seeds = range(args.seed, args.seed + args.episodes)
    if seeds[0] < EVALUATION_SEEDS.stop:
        print(
            f"note: seeds {seeds[0]}-{seeds[-1]} include evaluation seeds (0-{EVALUATION_SEEDS.stop - 1}): "
            "for the final benchmark only, never for a choice between models",
            file=sys.stderr,
        )
    try:
        records = run_stages(agents, stages, seeds, workers=args.workers)
    except (ValueError, FileNotFoundError) as err:
        parser.error(str(err))
    summary = {name: summarise_stage(rs) for name, rs in records.items()}
    table = format_stages(summary)
    print(table)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        payload = {"seeds": [seeds[0], seeds[-1]], "stages": summary}
        args.out.write_text(json.dumps(payload, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
