"""Which tracks a benchmark run covers: :func:`resolve_tracks`. The tracks and the seed protocol
themselves (docs/model.md §9) are :mod:`crane_env.envs.tracks`."""

from __future__ import annotations

from collections.abc import Iterable

from crane_env.envs.tracks import TRACKS, Track, track

__all__ = ["resolve_tracks"]


def resolve_tracks(spec: str | Iterable[str] | None) -> list[Track]:
    """Tracks from a comma-separated string or names (None or ``"all"``: all four, in table order)."""
    if spec is None or spec == "all":
        return list(TRACKS)
    names = [s.strip() for s in spec.split(",")] if isinstance(spec, str) else [str(s).strip() for s in spec]
    names = [n for n in names if n]
    if not names:
        raise ValueError("tracks: none given")
    out: list[Track] = []
    for n in names:
        t = track(n)
        if t not in out:
            out.append(t)
    return out
