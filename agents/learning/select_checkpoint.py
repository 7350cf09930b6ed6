"""Pick a train.py run's best checkpoint by benchmark evaluation and ship it as an agent.

    python -m agents.learning.select_checkpoint runs/ppo_residual --out agents/models/ppo_residual --episodes 20

An rl-zoo3 log folder (``logs/ppo/CraneWind-v0_1``) is read as a run: its checkpoints
``rl_model_<steps>_steps.zip`` (with their ``rl_model_vecnormalize_<steps>_steps.pkl`` when rl-zoo3
saved them) and its final ``<env id>.zip`` with ``<env id>/vecnormalize.pkl``, its ``config.yml`` and
``args.yml`` standing for ``run.json`` (written into ``--out`` as one). Its ``best_model.zip`` is not
a candidate: rl-zoo3 keeps no statistics of its own for it.

Every checkpoint (and the run's final model) is scored on the same episodes of every track (``--tracks``,
default all four) with the strict metrics; the winner has the highest success rate over all of them,
then the lowest settle excess t_s − T* as the mean over tracks of each track's median (the targets
are per track; a median pooled over tracks mixes their different distributions and can rank a
checkpoint that is slower on every track first), then the lowest median final error. Selection uses
selection seeds only (1000–1999, docs/model.md §9): a seed in the evaluation range is refused, so that no
choice between models ever looks at the episodes the benchmark reports. The winner's model, its VecNormalize statistics and the run's
``run.json`` are copied to ``--out`` with a ``selection.json`` that lists every score, each file
atomically (a temporary file renamed over the old one), so an interrupted copy leaves whole files,
never a truncated one.

A damaged run is refused with one line and exit status 2 (as argparse does), before any episode: a
missing ``run.json`` or one that is not a JSON object, no candidate, an ``--out`` that cannot be
written, an ``--against`` agent that does not load. A checkpoint that does not load (e.g. a truncated
zip) or whose name is not ``rl_model_<steps>_steps.zip`` is skipped with a note on stderr (and, if it
does not load, under ``skipped`` in ``selection.json``); the others are still scored.

``--against lqr_fast,ppo_residual`` also scores those agents (:func:`agents.load_agent` names or folders) on the
same episodes, for comparison only: they are printed and listed under ``against`` in
``selection.json``, and never shipped. That is how a new run is weighed against the shipped model
and the classical controller, on selection seeds.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import statistics
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from crane_env.envs.tracks import SELECTION_SEEDS

from ..base import Agent
from ..benchmark import EpisodeRecord, resolve_tracks
from ..benchmark import run as run_benchmark
from ..cli_errors import CliParser, at_least, output_folder_problem
from ..registry import load_agent, with_reference
from .run_folder import atomic_save
from .sb3_agent import SB3Agent, read_run_json, zoo_meta, zoo_params_of

__all__ = ["candidates", "main", "run_meta", "score"]


#: A checkpoint's model zip, as train.py names it.
_CHECKPOINT = re.compile(r"rl_model_(\d+)_steps\.zip")


def run_meta(run: Path) -> dict[str, Any]:
    """The ``run.json`` of a train.py run folder; ValueError naming it if it is missing, unreadable or
    not a JSON object."""
    path = run / "run.json"
    if not path.is_file() and zoo_params_of(run) is not None:  # an rl-zoo3 log folder
        return zoo_meta(run)
    if not path.is_file():
        raise ValueError(f"{path}: missing ({run} is not a train.py run folder, or its run.json was removed)")
    return read_run_json(path)


def candidates(run: Path) -> list[tuple[int, Path, Path | None]]:
    """(steps, model zip, VecNormalize file) of every checkpoint and of the final model (its steps from
    ``run.json``'s ``final_timesteps``). A zip in checkpoints/ not named ``rl_model_<steps>_steps.zip``
    is skipped with a note on stderr. ValueError (see :func:`run_meta`) if there is a final model but
    no readable ``run.json``."""
    out = []
    # rl-zoo3 keeps its checkpoints beside the final <env id>.zip, whose statistics are in <env id>/
    zoo = zoo_params_of(run)
    folder = run if zoo is not None else run / "checkpoints"
    for model in sorted(folder.glob("rl_model_*_steps.zip")):
        match = _CHECKPOINT.fullmatch(model.name)
        if match is None:
            print(
                f"select_checkpoint: skipping {model}: not a checkpoint's name (rl_model_<steps>_steps.zip)",
                file=sys.stderr,
            )
            continue
        steps = int(match.group(1))
        stats = folder / f"rl_model_vecnormalize_{steps}_steps.pkl"
        out.append((steps, model, stats if stats.exists() else None))
    final = run / (f"{zoo.name}.zip" if zoo is not None else "final_model.zip")
    if final.exists():
        meta = run_meta(run)
        steps = meta.get("final_timesteps", 0)
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise ValueError(f"{run / 'run.json'}: final_timesteps: expected an integer >= 0, got {steps!r}")
        stats = (zoo or run) / "vecnormalize.pkl"
        out.append((steps, final, stats if stats.exists() else None))
    return sorted(out)


def score(records: Sequence[EpisodeRecord]) -> dict[str, float]:
    """Success rate, median settle excess t_s − T* (s; inf if none succeeded) pooled over all the
    records and ``track_settle_excess``, the mean over tracks of each track's median (s; inf if a track
    has no success), median final error and median residual oscillation (m), over all the records
    (every track)."""
    excess = [r.metrics.settle_excess for r in records if r.metrics.success]
    per_track = []
    for track in dict.fromkeys(r.track for r in records):
        ok = [r.metrics.settle_excess for r in records if r.track == track and r.metrics.success]
        per_track.append(statistics.median(ok) if ok else math.inf)
    return {
        "success_rate": sum(r.metrics.success for r in records) / len(records),
        "median_settle_excess": statistics.median(excess) if excess else math.inf,
        "track_settle_excess": sum(per_track) / len(per_track),
        "median_final_error": statistics.median(r.metrics.final_error for r in records),
        "median_residual_amplitude": statistics.median(r.metrics.residual_amplitude for r in records),
    }


def _load_candidate(spec: str) -> Agent:
    """The agent of a candidate, ``"<run>|<model zip>|<VecNormalize file or ''>"`` (a string, so that
    the benchmark's worker processes can load it), or of a comparison (``--against``): a name for
    :func:`agents.load_agent`."""
    if "|" not in spec:
        return load_agent(spec)
    run, model, stats = spec.split("|")
    return _agent(Path(run), Path(model), Path(stats) if stats else None)


def _agent(run: Path, model: Path, stats: Path | None) -> Agent:
    policy = SB3Agent(model, stats=stats)
    meta = run_meta(run)
    agent = with_reference(policy, meta, model.stem)
    if agent is not policy:
        agent.name = model.stem  # the candidate's name in the selection table
    return agent


def _copy(src: Path, dst: Path) -> None:
    atomic_save(dst, lambda tmp: shutil.copyfile(src, tmp))


def _parser() -> CliParser:
    parser = CliParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path, help="run folder of train.py, or an rl-zoo3 log folder")
    parser.add_argument(
        "--out", type=Path, required=True, help="where to ship the winner (e.g. agents/models/ppo_residual)"
    )
    parser.add_argument("--episodes", type=int, default=20, help="episodes per track (default 20)")
    parser.add_argument("--seed", type=int, default=SELECTION_SEEDS.start, help="first seed, 1000-1999")
    parser.add_argument("--tracks", default="all", help="comma-separated tracks (default all four)")
    parser.add_argument("--workers", type=at_least(1), default=None, help="processes (default: one per core)")
    parser.add_argument("--last", type=at_least(0), default=0, help="only the last N candidates (0: all)")
    parser.add_argument(
        "--stride",
        type=int,
        default=1,
        help="every N-th checkpoint from the first (the final model always), to bound the cost",
    )
    parser.add_argument(
        "--against",
        default="",
        help="comma-separated agents scored on the same episodes for comparison, never shipped",
    )
    return parser


def _checked(args: Any, parser: CliParser) -> tuple[list[str], list[int], list[Any], list[Any]]:
    """Every usage error before any episode (one line, exit status 2): (the agents to compare with,
    the seeds, the tracks, the run's candidates within ``--last`` and ``--stride``)."""
    # a name given twice is scored once, as the benchmark does
    against = list(dict.fromkeys(a.strip() for a in args.against.split(",") if a.strip()))
    if any("|" in a for a in against):
        parser.error(f"--against: agent names cannot contain '|', got {against}")
    if args.episodes < 1:
        parser.error(f"--episodes: expected an integer >= 1, got {args.episodes}")
    seeds = list(range(args.seed, args.seed + args.episodes))
    if not all(s in SELECTION_SEEDS for s in seeds):
        parser.error(
            f"--seed: selection uses seeds {SELECTION_SEEDS.start}-{SELECTION_SEEDS.stop - 1} only, got "
            f"{seeds[0]}-{seeds[-1]}"
        )
    try:
        tracks = resolve_tracks(args.tracks)
    except ValueError as exc:
        parser.error(str(exc))
    if args.stride < 1:
        parser.error(f"--stride: expected an integer >= 1, got {args.stride}")
    if not args.run.is_dir():
        parser.error(f"{args.run}: no such folder")
    # the run's own files, then where the winner goes
    try:
        run_meta(args.run)
        found = candidates(args.run)
    except ValueError as exc:
        parser.error(str(exc))
    if not found:
        parser.error(f"{args.run}: no checkpoints or final model")
    if problem := output_folder_problem(args.out):
        parser.error(f"--out: cannot write to {args.out}: {problem}")
    for name in against:
        try:
            _load_candidate(name)
        except Exception as exc:  # noqa: BLE001 - any loader error becomes one line naming the agent
            parser.error(f"--against: cannot load {name!r}: {exc}")
    if args.last:
        found = found[-args.last :]
    if args.stride > 1:  # the final model (last, as the most steps) is kept whatever the stride
        found = [c for i, c in enumerate(found) if i % args.stride == 0 or i == len(found) - 1]
    return against, seeds, tracks, found


def _loadable(run: Path, found: list[Any]) -> tuple[list[Any], list[dict[str, Any]]]:
    """The candidates that load (tried now, not in a worker that would abort the whole selection),
    and the others with why."""
    loadable, skipped = [], []
    for candidate in found:
        try:
            _agent(run, candidate[1], candidate[2])
        except Exception as exc:  # noqa: BLE001 - a damaged file of any kind: skip that one
            print(f"select_checkpoint: skipping {candidate[1].name}: {exc}", file=sys.stderr)
            skipped.append({"steps": candidate[0], "model": str(candidate[1]), "error": str(exc)})
            continue
        loadable.append(candidate)
    return loadable, skipped


def _line(s: dict[str, Any]) -> str:
    return (
        f"success {s['success_rate']:.0%}, settle excess {s['track_settle_excess']:.2f} s "
        f"(track medians' mean; pooled {s['median_settle_excess']:.1f} s), "
        f"final error {s['median_final_error']:.3f} m, residual {s['median_residual_amplitude']:.3f} m"
    )


def _ship(run: Path, out: Path, best: dict[str, Any], found: list[Any], selection: str) -> None:
    """Copy the winner (its model, its statistics, the run's run.json) and ``selection`` into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    stats = next(st for steps, m, st in found if str(m) == best["model"])
    if stats is not None:
        _copy(stats, out / "best_model_vecnormalize.pkl")
    elif (out / "best_model_vecnormalize.pkl").exists():  # an older selection's: not this model's
        (out / "best_model_vecnormalize.pkl").unlink()
    _copy(Path(best["model"]), out / "best_model.zip")
    if (run / "run.json").is_file():
        _copy(run / "run.json", out / "run.json")
    else:  # an rl-zoo3 run: its config as run.json, so the shipped folder loads as a train.py run
        meta = json.dumps(run_meta(run), indent=2, default=str)
        atomic_save(out / "run.json", lambda tmp: Path(tmp).write_text(meta))
    atomic_save(out / "selection.json", lambda tmp: Path(tmp).write_text(selection))


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    against, seeds, tracks, found = _checked(args, parser)
    found, skipped = _loadable(args.run, found)
    if not found:
        parser.error(f"{args.run}: none of the {len(found) + len(skipped)} candidates loads (see above)")
    specs = [f"{args.run}|{model}|{stats or ''}" for _, model, stats in found]
    records = run_benchmark(specs + against, tracks, seeds, workers=args.workers, loader=_load_candidate)
    compared = [{"agent": name, **score([r for r in records if r.agent == name])} for name in against]
    for s in compared:
        print(f"{s['agent']:>16}: {_line(s)}")
    scores: list[dict[str, Any]] = []
    for (steps, model, _), spec in zip(found, specs):
        scores.append({"steps": steps, "model": str(model), **score([r for r in records if r.agent == spec])})
        print(f"{steps:>10,d} steps: {_line(scores[-1])}")
    best = min(scores, key=lambda s: (-s["success_rate"], s["track_settle_excess"], s["median_final_error"]))
    selection = {
        "episodes": args.episodes,
        "seed": args.seed,
        "tracks": [t.name for t in tracks],
        "best": best,
        "scores": scores,
        "against": compared,
        "skipped": skipped,  # the candidates that did not load, and why
    }
    _ship(args.run, args.out, best, found, json.dumps(selection, indent=2, default=str))
    print(f"best: {best['steps']:,d} steps -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
