"""What a training run did, and what to run next: :func:`run_report`, which ``python train.py`` with
no arguments prints at its end.

The run is scored on selection seeds (1000 on, never the evaluation seeds the benchmark reports),
on the tracks it trained on (its env id's track; all four for ``CraneWindMixture-v0``), beside
``lqr_fast`` (the reference of the shipped residuals) and ``zero`` (no control at all), with the
benchmark's strict metrics.
"""

from __future__ import annotations

import json
import shlex
from pathlib import Path

from crane_env.envs.tracks import SELECTION_SEEDS, TRACKS

from ..benchmark.evaluation import evaluate
from ..registry import MODELS_DIR
from .sb3_agent import resolve_model, run_meta

__all__ = ["run_report", "run_tracks", "shipped_commands"]

#: What a run is weighed against: the shipped residuals' reference, and no control at all.
BASELINES = ("lqr_fast", "zero")


def run_tracks(run: Path) -> list[str]:
    """The track names a run trained on: its env id's track, or all four for the mixture."""
    env_id = (run_meta(resolve_model(run)[0]).get("hyperparams") or {}).get("env_id", "CraneWind-v0")
    named = [t.name for t in TRACKS if t.id == env_id]
    return named or [t.name for t in TRACKS]


def run_report(
    run: Path, *, episodes: int = 20, seed: int = SELECTION_SEEDS.start, workers: int | None = None
) -> str:
    """The leaderboard of ``run`` against :data:`BASELINES` on ``episodes`` selection seeds from
    ``seed`` on its tracks (:func:`run_tracks`), then the next commands: benchmark it, watch it, train
    the shipped configurations.

    Raises:
        ValueError: for seeds outside the selection range 1000–1999 (naming ``seed``), or a run that
            does not load (as :func:`agents.load_agent` says).
    """
    seeds = range(seed, seed + episodes)
    if episodes < 1 or seeds[0] not in SELECTION_SEEDS or seeds[-1] not in SELECTION_SEEDS:
        raise ValueError(
            f"seed: the report uses selection seeds {SELECTION_SEEDS.start}-{SELECTION_SEEDS.stop - 1} only, "
            f"got {seed}-{seed + episodes - 1}"
        )
    tracks = run_tracks(run)
    result = evaluate(
        str(run), tracks=tracks, episodes=episodes, seed=seed, against=BASELINES, workers=workers
    )
    spec = shlex.quote(str(run))
    name = Path(run).name
    track_arg = ",".join(tracks)
    lines = [
        f"{name} on selection seeds {seeds[0]}-{seeds[-1]} ({episodes} episodes per track, strict metrics):",
        "",
        result.leaderboard,
        "",
        "Next:",
        "  benchmark it on the leaderboard's evaluation seeds (once, after every choice; minutes):",
        (
            f"    python -m agents.benchmark --agents {spec},lqr_fast,ppo_residual --tracks {track_arg} "
            f"--episodes 100 --seed 0 --out results/{name}"
        ),
        "  watch it (a GIF; .mp4 with the video extra):",
        f"    python -m agents.watch {spec} --track {tracks[0]} --out {name}.gif",
        "  train the shipped configurations (hours on 2 cores; --max-minutes stops them), then pick a",
        "  checkpoint on selection seeds:",
        "    python train.py --algo ppo --env CraneWindMixture-v0 --seed 1 --out runs/ppo_residual --max-minutes 50",
        "    python train.py --algo sac --env CraneWindMixture-v0 --seed 1 --out runs/sac_residual --max-minutes 50",
        "    python train.py --config ppo_plain.yml --seed 1 --out runs/ppo_plain --max-minutes 45",
        (
            "    python -m agents.learning.select_checkpoint runs/ppo_residual --out runs/ppo_residual/selected "
            "--against lqr_fast,ppo_residual"
        ),
    ]
    return "\n".join(lines)


def shipped_commands(models: Path = MODELS_DIR) -> str:
    """How each shipped model of ``models`` was trained: the command its ``run.json`` records (the
    models of other commands, e.g. the distilled one, say theirs too), for ``--help``."""
    lines = []
    for folder in sorted(p for p in models.iterdir() if (p / "run.json").is_file()):
        try:
            command = json.loads((folder / "run.json").read_text()).get("command")
        except (OSError, ValueError):
            continue
        if command:
            prefix = "python " if not command.startswith("python") else ""
            lines.append(f"  {folder.name}: {prefix}{command}")
    return (
        "The shipped models (agents/models/) were trained by:\n"
        + "\n".join(lines)
        + "\nthen python -m agents.learning.select_checkpoint RUN --out agents/models/NAME on selection seeds "
        "(each model's command, env-steps, wall time and curve: docs/training.md)."
    )
