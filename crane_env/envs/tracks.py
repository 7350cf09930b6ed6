"""The benchmark's tracks (MODEL.md §9): named tasks with the same action and observation spaces,
each a registered Gymnasium id (registered on ``import crane_env``).

Every controller is trained and judged on all of them; none is tuned per episode. A track is only a
set of :class:`~.episode.EnvOptions` keyword arguments, so ``gymnasium.make(track.id, **overrides)``
and ``CraneWindEnv(**track.kwargs)`` are the same environment.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = ["TRACKS", "Track", "track"]


@dataclass(frozen=True)
class Track:
    """One track.

    Args:
        name: short name (tables, ``--tracks``).
        id: the Gymnasium id.
        task, load, wind: what it is, for the tables.
        kwargs: the environment options that make it.
    """

    name: str
    id: str
    task: str
    load: str
    wind: str
    kwargs: Mapping[str, Any] = field(default_factory=dict)


_RANDOM_TASK = {"scenario": "pick_and_place", "randomize_load": True}

#: The four tracks, in table order.
TRACKS: tuple[Track, ...] = (
    Track(
        "paper",
        "CraneWind-v0",
        "the paper move: §7 start pose → the target below the cycle's end pose",
        "default (7 t, 3.5 × 1.5 × 2 m)",
        "stochastic, U ∈ [0, 20] m/s, I = 0.14, gusts",
    ),
    Track(
        "pick_and_place",
        "CraneWindPickPlace-v0",
        "random start and target poses, T* ≤ 45 s; the ground is an obstacle",
        "random (2–12 t, 2–5 × 1–2 × 1–2 m, C_D 0.8–1.3)",
        "as paper",
        _RANDOM_TASK,
    ),
    Track(
        "noisy",
        "CraneWindNoisy-v0",
        "pick_and_place, observed through realistic sensors (crane_env.envs.sensors)",
        "random",
        "as paper",
        {**_RANDOM_TASK, "sensors": "realistic"},
    ),
    Track(
        "storm",
        "CraneWindStorm-v0",
        "pick_and_place in a storm, beyond most mobile cranes' operating limit",
        "random",
        "U ∈ [20, 25] m/s, I = 0.14, gusts",
        {**_RANDOM_TASK, "wind_speed": (20.0, 25.0)},
    ),
)


def track(name: str) -> Track:
    """The track of that name (or Gymnasium id); ValueError naming the known ones."""
    for t in TRACKS:
        if name in (t.name, t.id):
            return t
    raise ValueError(f"track: unknown {name!r}; tracks are {[t.name for t in TRACKS]}")
