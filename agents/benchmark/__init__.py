"""The benchmark (docs/model.md §8 strict metrics, §9 tracks), split by concern:

* :mod:`.tracks`: the four tracks and the seed protocol (evaluation 0–999, selection 1000–1999);
* metrics: :mod:`crane_env.metrics` (a property of the task, so it lives with the env);
* :mod:`.runner`: every agent on the same episodes of every track, on all cores (one episode:
  :mod:`agents.rollout`, re-exported);
* :mod:`.batched`: the runner's batched path, N episodes of an agent on the native vector env with
  the records of one episode at a time;
* :mod:`.report`: results.csv, summary.json / .md, the leaderboard (and the README's);
* :mod:`.plots`: one figure per track;
* :mod:`.evaluation`: :func:`evaluate`, your own agent from Python;
* :mod:`.cli`: ``python -m agents.benchmark``.
"""

from __future__ import annotations

from crane_env.metrics import EpisodeMetrics, aggregate, episode_metrics

from .evaluation import Evaluation, evaluate
from .report import format_leaderboard, format_summary, summarise, write_outputs
from .runner import EpisodeRecord, run, run_episode
from .tracks import EVALUATION_SEEDS, SELECTION_SEEDS, TRACKS, resolve_tracks

__all__ = [
    "EVALUATION_SEEDS",
    "SELECTION_SEEDS",
    "TRACKS",
    "EpisodeMetrics",
    "EpisodeRecord",
    "Evaluation",
    "aggregate",
    "episode_metrics",
    "evaluate",
    "format_leaderboard",
    "format_summary",
    "resolve_tracks",
    "run",
    "run_episode",
    "summarise",
    "write_outputs",
]
