"""Your own agent on the leaderboard, from Python: :func:`evaluate` runs it (and any registry agents
to compare with) on the benchmark's episodes and returns the records, the summary and its leaderboard
row, the same as ``python -m agents.benchmark --agents module:Class`` writes."""

from __future__ import annotations

import functools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from ..base import Agent
from ..registry import KINDS, canonical_name, kind_of, load_agent
from .report import format_leaderboard, summarise
from .runner import EpisodeRecord, run
from .tracks import Track, resolve_tracks

__all__ = ["Evaluation", "evaluate"]


@dataclass(frozen=True)
class Evaluation:
    """What :func:`evaluate` measured.

    Attributes:
        name: the agent's row name.
        kind: what it is (one of :data:`agents.registry.KINDS`).
        records: one :class:`~agents.rollout.EpisodeRecord` per episode (every agent, track and seed).
        summary: :func:`~agents.benchmark.report.summarise` of the records (per track and agent).
    """

    name: str
    kind: str
    records: list[EpisodeRecord]
    summary: dict[str, Any]

    @property
    def leaderboard(self) -> str:
        """The leaderboard (markdown) of every agent evaluated, with its legend."""
        return format_leaderboard(self.summary)

    @property
    def row(self) -> str:
        """The agent's own leaderboard row (markdown), as it would stand in the README's table."""
        prefix = f"| {self.name} |"
        return next(line for line in self.leaderboard.splitlines() if line.startswith(prefix))

    def successes(self, track: str) -> int:
        """The agent's strict successes on ``track``."""
        return int(self.summary["tracks"][track][self.name]["successes"])


def _given(agent: Agent, name: str, spec: str) -> Agent:
    """The loader of :func:`evaluate`: the given agent under its name, the registry's otherwise."""
    if spec == name:
        return agent
    return load_agent(spec)


def evaluate(
    agent: Agent | str,
    *,
    tracks: str | Iterable[str] | Sequence[Track] = "all",
    episodes: int = 100,
    seed: int = 0,
    against: Sequence[str] = (),
    name: str | None = None,
    kind: str | None = None,
    workers: int | None = None,
    progress: bool = False,
) -> Evaluation:
    """Run ``agent`` on the benchmark's episodes: ``episodes`` seeds from ``seed`` on every track.

    The leaderboard in the README is ``episodes=100, seed=0`` on all four tracks: evaluation seeds,
    for a final score once every choice is made. Tune and compare on selection seeds (1000–1999).

    Args:
        agent: an agent object (``reset()``, ``act(obs, info)``, :class:`agents.Agent`), or anything
            :func:`agents.load_agent` takes (a registry name, a run folder, ``module:Class``).
        tracks: track names, comma-separated or a list (``"all"``: the four).
        episodes: episodes per track (≥ 1).
        seed: the first reset seed (≥ 0).
        against: registry names or run folders to run on the same episodes (e.g. ``["lqr_fast"]``).
        name: the agent's row name (default: its ``name`` attribute, else its class's name).
        kind: what it is on the leaderboard (default: its ``kind`` attribute, else ``"custom"``).
        workers: processes; an agent object runs in this process unless ``workers`` > 1 (then it
            must be picklable); a name runs on every core by default.
        progress: a progress bar on stderr.

    Raises:
        ValueError: naming the argument, for an object without ``reset``/``act``, ``episodes`` < 1,
            ``seed`` < 0, an unknown track, a ``kind`` not in :data:`agents.registry.KINDS`, a name
            that is also in ``against``; for an agent name :func:`agents.load_agent` refuses.
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes: expected an integer >= 1, got {episodes!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed: expected an integer >= 0, got {seed!r}")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers: expected an integer >= 1, got {workers!r}")
    track_list = resolve_tracks(
        tracks if isinstance(tracks, str) else [t.name if isinstance(t, Track) else t for t in tracks]
    )
    others = [canonical_name(a) for a in against]
    if isinstance(agent, str):
        spec = canonical_name(agent)
        load_agent(spec)  # refused here, not in a worker
        row_name, loader, n_workers = spec, None, workers
        row_kind = kind or kind_of(spec)
    else:
        missing = [m for m in ("reset", "act") if not callable(getattr(agent, m, None))]
        if missing:
            raise ValueError(
                f"agent: {type(agent).__name__} has no {' or '.join(missing)}() (see agents.Agent)"
            )
        row_name = name or str(getattr(agent, "name", "") or type(agent).__name__)
        row_kind = kind or str(getattr(agent, "kind", "custom"))
        loader = functools.partial(_given, agent, row_name)
        n_workers = workers or 1
    if row_kind not in KINDS:
        raise ValueError(f"kind: {row_kind!r} is not one of {tuple(KINDS)}")
    if row_name in others:
        raise ValueError(f"name: {row_name!r} is also in against; give the agent another name")
    kinds = {row_name: row_kind, **{a: kind_of(a) for a in others}}
    records = run(
        [row_name, *others],
        track_list,
        list(range(seed, seed + episodes)),
        workers=n_workers,
        progress=progress,
        loader=loader,
    )
    return Evaluation(row_name, row_kind, records, summarise(records, kinds))
