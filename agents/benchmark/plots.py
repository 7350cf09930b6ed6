"""Figures of a benchmark run, one per track: success and settle excess per agent, the sway over time
and C's path in plan view (both for the track's first seed, every agent on the same episode)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .runner import EpisodeRecord

__all__ = ["make_plots", "plot_track"]


def plot_track(records: Sequence[EpisodeRecord], summary: dict[str, Any], track: str, path: Path) -> None:
    """The track's figure: (a) strict success rate and median settle excess t_s − T* by agent, (b) the
    sway angle over time and (c) C's horizontal path with the target, for the first seed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rs = [r for r in records if r.track == track]
    agents = list(summary["tracks"][track])
    first_seed = min(r.seed for r in rs)
    shown = {r.agent: r for r in rs if r.seed == first_seed}
    colors = {a: plt.get_cmap("tab10")(i % 10) for i, a in enumerate(agents)}

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4), layout="constrained")
    ax = axes[0]
    x = np.arange(len(agents))
    rates = [summary["tracks"][track][a]["success_rate"] for a in agents]
    excess = [summary["tracks"][track][a]["median_settle_excess"] for a in agents]
    ax.bar(x - 0.2, rates, 0.4, color=[colors[a] for a in agents], label="success (strict)")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate")
    ax.set_xticks(x, agents, rotation=30, ha="right")
    twin = ax.twinx()
    twin.bar(x + 0.2, np.nan_to_num(excess, nan=0.0), 0.4, color="0.6", label="median t_s − T*")
    twin.set_ylabel("median settle excess t_s − T* (s)")
    ax.set_title(f"(a) {track}: success and settle excess")
    ax.legend(loc="upper left", fontsize=8)
    twin.legend(loc="upper right", fontsize=8)

    ax = axes[1]
    for a, r in shown.items():
        ax.plot(r.time, np.degrees(r.sway), color=colors[a], lw=1.2, label=a)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("sway (deg)")
    ax.set_title(f"(b) sway, seed {first_seed}")
    ax.legend(fontsize=8)

    ax = axes[2]
    for a, r in shown.items():
        ax.plot(r.com[:, 0], r.com[:, 1], color=colors[a], lw=1.2, label=a)
        ax.plot(r.com[-1, 0], r.com[-1, 1], "o", color=colors[a], ms=4)
    if shown:
        target = next(iter(shown.values())).target
        ax.plot(target[0], target[1], "k+", ms=14, mew=2, label="target")
        ax.add_patch(plt.Circle((target[0], target[1]), 0.1, fill=False, color="k", lw=0.8))
    ax.plot(0, 0, "ks", ms=6, label="slewing axis")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"(c) C in plan view, seed {first_seed} (circle: 0.10 m)")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def make_plots(records: Sequence[EpisodeRecord], summary: dict[str, Any], out: Path) -> list[Path]:
    """One PNG per track in ``out`` (``<track>.png``); returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for track in summary["tracks"]:
        path = out / f"{track}.png"
        plot_track(records, summary, track, path)
        paths.append(path)
    return paths
