"""The benchmark's written results: results.csv (one row per episode), summary.json and summary.md
(per track and agent), and the leaderboard (agents × tracks), also spliced into the README."""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from crane_env.metrics import aggregate

from .runner import EpisodeRecord

__all__ = [
    "LEADERBOARD_BEGIN",
    "LEADERBOARD_END",
    "format_leaderboard",
    "format_scores",
    "format_summary",
    "readme_problem",
    "summarise",
    "update_readme",
    "write_outputs",
    "write_results_csv",
]

LEADERBOARD_BEGIN = "<!-- leaderboard:begin (python -m agents.benchmark ... --readme README.md) -->"
LEADERBOARD_END = "<!-- leaderboard:end -->"


def write_results_csv(records: Sequence[EpisodeRecord], path: Path) -> None:
    """One row per episode: track, agent, seed, the metrics, what the episode drew."""
    rows = [r.row() for r in records]
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def summarise(records: Sequence[EpisodeRecord], kinds: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Per track, per agent: :func:`crane_env.metrics.aggregate` of its episodes, plus the seeds and
    the median T*; the order is the records' (track, then agent). ``kinds``: what each agent is
    (:data:`agents.registry.KINDS`, e.g. ``residual``), kept under ``"kinds"`` for the leaderboard."""
    out: dict[str, Any] = {"tracks": {}, "kinds": dict(kinds or {})}
    groups: dict[tuple[str, str], list[EpisodeRecord]] = {}
    for r in records:
        groups.setdefault((r.track, r.agent), []).append(r)
    for (track, agent), rs in groups.items():
        s = aggregate([r.metrics for r in rs])
        seeds = sorted(r.seed for r in rs)
        s["seeds"] = f"{seeds[0]}–{seeds[-1]}" if len(seeds) > 1 else str(seeds[0])
        s["median_time_bound"] = float(np.median([r.metrics.time_bound for r in rs]))
        s["median_max_sway"] = float(np.median([r.metrics.max_sway for r in rs]))
        s["median_fine_precision"] = float(np.median([r.metrics.fine_precision for r in rs]))
        returns = [r.episode_return for r in rs]
        s["median_return"] = float(np.median(returns))
        s["return_p10"], s["return_p90"] = (float(q) for q in np.percentile(returns, [10, 90]))
        out["tracks"].setdefault(track, {})[agent] = s
    return out


def _f(x: float, digits: int = 3, unit: str = "") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return f"{x:.{digits}f}{unit}"


def _failures(f: Mapping[str, int]) -> str:
    return ", ".join(f"{n} {k}" for k, n in f.items()) or "none"


def format_summary(summary: Mapping[str, Any]) -> str:
    """One markdown table per track: every metric's median and the failures."""
    lines = ["# Benchmark (docs/model.md §8, strict)", ""]
    for track, agents in summary["tracks"].items():
        first = next(iter(agents.values()))
        lines += [
            f"## {track}",
            "",
            (
                f"{first['episodes']} episodes per agent (seeds {first['seeds']}); median T* "
                f"{first['median_time_bound']:.1f} s. Medians over the episodes (t_s over the successes); "
                "coarse: the v1 success."
            ),
            "",
            "| agent | success | coarse | t_s − T* | t_s / T* | final error | residual | fine precision | max sway | failures |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for agent, s in agents.items():
            lines.append(
                f"| {agent} | {s['successes']}/{s['episodes']} | {s['coarse_success_rate']:.0%} "
                f"| {_f(s['median_settle_excess'], 1, ' s')} | {_f(s['median_settle_ratio'], 2)} "
                f"| {_f(s['median_final_error'], 3, ' m')} | {_f(s['median_residual_amplitude'], 3, ' m')} "
                f"| {_f(s['median_fine_precision'], 2)} | {_f(s['median_max_sway'], 1, '°')} | {_failures(s['failures'])} |"
            )
        lines.append("")
    return "\n".join(lines)


def format_scores(summary: Mapping[str, Any]) -> str:
    """Per track, what a score means: each agent's strict successes beside its episode return (the
    sum of the env's rewards: median, and the 10th–90th percentile range), between markers
    ``<!-- scores:TRACK -->`` and ``<!-- /scores:TRACK -->`` that the docs' track pages include."""
    kinds = summary.get("kinds") or {}
    lines = ["# Scores per track: strict success and episode return", ""]
    for track, agents in summary["tracks"].items():
        first = next(iter(agents.values()))
        lines += [
            f"## {track}",
            "",
            f"<!-- scores:{track} -->",
            f"{first['episodes']} episodes per agent (seeds {first['seeds']}).",
            "",
            "| agent | kind | success | median return | return, 10th–90th percentile |",
            "|---|---|---|---|---|",
        ]
        for agent, s in agents.items():
            lines.append(
                f"| {agent} | {kinds.get(agent, '–')} | {s['successes']}/{s['episodes']} "
                f"| {s['median_return']:.0f} | {s['return_p10']:.0f} to {s['return_p90']:.0f} |"
            )
        lines += [f"<!-- /scores:{track} -->", ""]
    return "\n".join(lines)


def format_leaderboard(summary: Mapping[str, Any]) -> str:
    """Agents × tracks: success, median settle excess t_s − T*, median final error, median residual
    oscillation (medians of settle excess over successes, the others over all episodes)."""
    tracks = list(summary["tracks"])
    agents: list[str] = []
    for t in tracks:
        agents += [a for a in summary["tracks"][t] if a not in agents]
    kinds = summary.get("kinds") or {}
    head = "| agent | kind | " + " | ".join(tracks) + " |"
    rule = "|---|---|" + "---|" * len(tracks)
    rows = [head, rule]
    for a in agents:
        cells = []
        for t in tracks:
            s = summary["tracks"][t].get(a)
            if s is None:
                cells.append("–")
                continue
            cells.append(
                f"{s['successes']}/{s['episodes']} · {_f(s['median_settle_excess'], 1, ' s')} · "
                f"{_f(s['median_final_error'], 3, ' m')} · {_f(s['median_residual_amplitude'], 3, ' m')}"
            )
        rows.append(f"| {a} | {kinds.get(a, '–')} | " + " | ".join(cells) + " |")
    legend = (
        "Each cell: success (strict, docs/model.md §8) · median settle excess t_s − T* (successes) · "
        "median final error · median residual oscillation (all episodes). Kind: open-loop (a fixed "
        "command sequence), classical (closed-loop feedback), residual (a learned correction on a "
        "classical controller), plain (a learned policy alone), distilled (a network imitating a "
        "controller), baseline (no control)."
    )
    return "\n".join(rows) + "\n\n" + legend


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        x = float(obj)
        return None if math.isnan(x) else x
    if isinstance(obj, (np.integer, np.bool_)):
        return obj.item()
    return obj


def write_outputs(
    records: Sequence[EpisodeRecord],
    out: Path,
    meta: Mapping[str, Any],
    kinds: Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """Write results.csv, summary.json (with ``meta``: the command, seeds, timing), summary.md,
    scores.md and leaderboard.md into ``out``; returns the summary (``kinds`` as in :func:`summarise`)."""
    out.mkdir(parents=True, exist_ok=True)
    write_results_csv(records, out / "results.csv")
    summary = summarise(records, kinds)
    (out / "summary.json").write_text(json.dumps(_jsonable({**meta, **summary}), indent=2) + "\n")
    (out / "summary.md").write_text(format_summary(summary) + "\n")
    (out / "leaderboard.md").write_text(format_leaderboard(summary) + "\n")
    (out / "scores.md").write_text(format_scores(summary) + "\n")
    return summary


def readme_problem(readme: Path) -> str | None:
    """None if :func:`update_readme` can replace ``readme``'s leaderboard (a readable, writable text
    file with the begin marker before the end marker), else why not (the command line checks this
    before any episode runs)."""
    try:
        text = Path(readme).read_text()
    except (OSError, UnicodeDecodeError) as err:
        return f"cannot read it ({err})"
    begin, end = text.find(LEADERBOARD_BEGIN), text.find(LEADERBOARD_END)
    if begin < 0 or end < 0:
        return f"no leaderboard markers (a line {LEADERBOARD_BEGIN!r}, later one {LEADERBOARD_END!r})"
    if end < begin:
        return f"its leaderboard markers are in the wrong order ({LEADERBOARD_END!r} comes first)"
    if not os.access(readme, os.W_OK):
        return "it is not writable"
    return None


def update_readme(readme: Path, leaderboard: str, command: str) -> None:
    """Replace the README's leaderboard between its markers by ``leaderboard`` (ValueError naming the
    file if it cannot, see :func:`readme_problem`)."""
    problem = readme_problem(readme)
    if problem:
        raise ValueError(f"{readme}: {problem}")
    text = readme.read_text()
    a = text.index(LEADERBOARD_BEGIN) + len(LEADERBOARD_BEGIN)
    b = text.index(LEADERBOARD_END)
    block = f"\n\n`{command}`\n\n{leaderboard}\n\n"
    readme.write_text(text[:a] + block + text[b:])
