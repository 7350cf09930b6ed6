"""Learning curves of train.py runs: the evaluation return over training steps.

python -m agents.learning.learning_curve runs/ppo_residual runs/sac_residual --out figures/learning_curve.png
python -m agents.learning.learning_curve runs/ppo_generalist runs/sac_generalist --reference lqr_pendulum --out curve.png

``--reference`` draws the return of a fixed agent on the same evaluation episodes as the first run's
(the same environment id, options and selection seeds), for a line to beat.

``--selection`` reads ``selection.json`` files of :mod:`agents.learning.select_checkpoint` instead:
the strict metrics of every checkpoint scored (success rate and median settle excess over the
selection episodes of all tracks), with the agents it was scored ``--against`` as lines. That is the
curve of what the benchmark measures, for runs whose training reward is not the env's::

    python -m agents.learning.learning_curve --selection agents/models/ppo_residual/selection.json --out figures/x.png
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import crane_env  # noqa: F401  (registers the ids)

from ..cli_errors import CliParser, output_file_problem
from ..registry import load_agent
from ..rollout import run_episode
from .clock_schedule import schedule_reward
from .run_folder import read_evaluations

__all__ = ["main", "plot_learning_curves", "plot_selection_curves"]

#: select_checkpoint's ranking settle excess (the mean of the tracks' medians); older files have the pooled one
_EXCESS = "track_settle_excess"
#: (colour, line style) of the reference lines, in the order given
_REFERENCE_STYLES = [("k", "--"), ("tab:red", ":"), ("tab:gray", "-.")]


def reference_returns(run: Path, agent_name: str) -> np.ndarray:
    """The episode returns of ``agent_name`` (:func:`agents.load_agent`) on the evaluation episodes of
    ``run``: its evaluation environment (``run.json``: env id and options), one episode per seed from
    the first evaluation seed on, as train.py's evaluation runs them when there are at most 8 (one
    sub-environment each, seeded ``seed + i``). For a clock schedule's run the return is the schedule's
    (:func:`agents.learning.clock_schedule.schedule_reward`: minus the settle time), not the env's; for a paired
    schedule, less the schedule's reference's own on the same episode (0 for the reference itself)."""
    meta = json.loads((run / "run.json").read_text())
    hp = meta["hyperparams"]
    first, last = meta["selection_seeds"]
    if last - first + 1 > 8:
        raise ValueError(f"{run}: {last - first + 1} evaluation episodes; a reference needs at most 8")
    kwargs = hp.get("eval_env_kwargs") if hp.get("eval_env_kwargs") is not None else hp.get("env_kwargs")
    agent = load_agent(agent_name)
    scheduled = bool(meta.get("schedule"))
    returns = []
    for seed in range(first, last + 1):
        env = gym.make(hp.get("env_id", "CraneWind-v0"), **dict(kwargs or {}))
        if scheduled:  # the schedule's return: from the episode's strict metrics
            record = run_episode(env, agent, seed, track="evaluation", agent_name=agent_name)
            advantage = schedule_reward(record.metrics)
            if meta["schedule"].get("paired"):  # less the schedule's own reference on the episode
                base = load_agent(meta["schedule"]["reference"])
                record = run_episode(env, base, seed, track="evaluation", agent_name="reference")
                advantage -= schedule_reward(record.metrics)
            returns.append(advantage)
            continue
        obs, info = env.reset(seed=seed)
        agent.reset()
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(agent.act(obs, info))
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    return np.array(returns)


def plot_learning_curves(
    runs: list[Path],
    out: Path,
    title: str = "CraneWind-v0: evaluation on the paper scenario",
    references: dict[str, np.ndarray] | None = None,
    ylim: tuple[float, float] | None = None,
) -> Path:
    """Plot each run's ``evaluations.npz`` (mean ± std of the episode return per evaluation) to ``out``,
    with each reference's mean return (see :func:`reference_returns`) as a horizontal line; ``ylim``
    (low, high) bounds the return axis."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.5), dpi=100)
    ax = fig.add_subplot()
    scheduled = paired = False
    for run in runs:
        data = np.load(run / "evaluations.npz")
        steps, returns = data["timesteps"], data["results"]
        meta = json.loads((run / "run.json").read_text()) if (run / "run.json").exists() else {}
        label = f"{run.name}: {meta.get('algo', '?').upper()}"
        residual, schedule = meta.get("residual"), meta.get("schedule")
        if schedule:
            label += f", clock schedule of {schedule['reference']} ±{schedule['clock']:g}"
            if schedule.get("paired"):
                label += ", paired reward"
                paired = True
            scheduled = True
        elif residual:
            label += f", residual on {residual['reference']}"
            if residual.get("clock"):
                label += f", clock ±{residual['clock']:g}"
        elif meta:
            label += ", plain"
        mean, std = returns.mean(axis=1), returns.std(axis=1)
        ax.plot(steps, mean, label=label)
        ax.fill_between(steps, mean - std, mean + std, alpha=0.2)
    for (name, ref), (color, ls) in zip((references or {}).items(), _REFERENCE_STYLES * 4):
        ax.axhline(
            float(ref.mean()),
            color=color,
            ls=ls,
            lw=1.2,
            label=f"{name} alone (mean {ref.mean():.{1 if scheduled else 0}f})",
        )
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.set_xlabel(
        "training steps (a clock schedule's: decisions, one per episode)"
        if scheduled
        else "environment steps"
    )
    if paired:  # short: the figure's height holds about 50 characters
        ax.set_ylabel("advantage over the reference, s (mean ± std)")
    elif scheduled:
        ax.set_ylabel("schedule return −t_s, s (mean ± std)")
    else:
        ax.set_ylabel("episode return (mean ± std over evaluation episodes)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    return out


def plot_selection_curves(selections: list[Path], out: Path, title: str | None = None) -> Path:
    """Plot the checkpoint scores of each ``selection.json`` (:mod:`agents.learning.select_checkpoint`)
    to ``out``: success rate (%) and median settle excess (s) over training steps, the selected
    checkpoint marked, and each agent scored ``--against`` as a horizontal line."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 4.2), dpi=100)
    ax_s, ax_t = fig.subplots(1, 2)
    lines_done: set[str] = set()
    first: dict | None = None
    for path in selections:
        data = json.loads(path.read_text())
        first = first or data
        scores = sorted(data["scores"], key=lambda s: s["steps"])
        steps = np.array([s["steps"] for s in scores], dtype=float)
        label = path.parent.name
        success = 100 * np.array([s["success_rate"] for s in scores])
        excess = np.array([_finite(s.get(_EXCESS, s["median_settle_excess"])) for s in scores], dtype=float)
        (line,) = ax_s.plot(steps, success, "o-", ms=3, label=label)
        ax_t.plot(steps, excess, "o-", ms=3, color=line.get_color(), label=label)
        best = data["best"]
        ax_s.plot([best["steps"]], [100 * best["success_rate"]], "*", ms=12, color=line.get_color())
        ax_t.plot(
            [best["steps"]],
            [_finite(best.get(_EXCESS, best["median_settle_excess"]))],
            "*",
            ms=12,
            color=line.get_color(),
        )
        for ref, (color, ls) in zip(data.get("against", []), _REFERENCE_STYLES * 4):
            if ref["agent"] in lines_done:
                continue
            lines_done.add(ref["agent"])
            ax_s.axhline(100 * ref["success_rate"], color=color, ls=ls, lw=1.2, label=ref["agent"])
            ref_excess = _finite(ref.get(_EXCESS, ref["median_settle_excess"]))
            if not math.isnan(ref_excess):  # an agent that never settles has no line to draw there
                ax_t.axhline(ref_excess, color=color, ls=ls, lw=1.2, label=ref["agent"])
    ax_s.set_ylabel("strict success, %")
    ax_t.set_ylabel("settle excess t_s − T*, s (track medians' mean)")
    for ax in (ax_s, ax_t):
        ax.set_xlabel("environment steps")
        ax.grid(alpha=0.3)
    ax_t.legend(fontsize=8)
    if first is not None:
        tracks = ", ".join(first["tracks"])
        seeds = f"seeds {first['seed']}–{first['seed'] + first['episodes'] - 1}"
        fig.suptitle(title or f"checkpoints on selection episodes ({tracks}; {seeds}); ★ selected")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    return out


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _is_excess(value: Any) -> bool:
    """A settle excess (s): a number, or +inf where no episode settled (select_checkpoint's rank)."""
    return _is_number(value) or (isinstance(value, float) and value == math.inf)


def _finite(value: float) -> float:
    """``value``, or NaN for an infinite one: a gap in the plot (no episode settled)."""
    return value if math.isfinite(value) else math.nan


def _score_problem(score: Any, where: str) -> str | None:
    """None if ``score`` (one entry of a selection.json) holds what the plot reads, else what not."""
    if not isinstance(score, dict):
        return f"{where} is not a mapping"
    if "agent" not in score and not _is_number(score.get("steps")):
        return f"{where} has no number 'steps'"
    if not _is_number(score.get("success_rate")):
        return f"{where} has no number 'success_rate'"
    if not _is_excess(score.get(_EXCESS, score.get("median_settle_excess"))):
        return f"{where} has no number {_EXCESS!r} nor 'median_settle_excess'"
    return None


def selection_problem(data: Any) -> str | None:
    """None if ``data`` (a selection.json's contents) holds everything :func:`plot_selection_curves`
    reads (a non-empty list of scores, the best, the tracks, the seeds, the agents scored against),
    else what does not."""
    if not isinstance(data, dict):
        return "not a JSON object"
    scores = data.get("scores")
    if not isinstance(scores, list) or not scores:
        return "'scores' is not a non-empty list"
    for k, score in enumerate(scores):
        if problem := _score_problem(score, f"scores[{k}]"):
            return problem
    if problem := _score_problem(data.get("best"), "'best'"):
        return problem
    tracks = data.get("tracks")
    if not isinstance(tracks, list) or not tracks or not all(isinstance(t, str) for t in tracks):
        return "'tracks' is not a non-empty list of names"
    for key in ("seed", "episodes"):
        if not isinstance(data.get(key), int) or isinstance(data.get(key), bool):
            return f"{key!r} is not an integer"
    against = data.get("against", [])
    if not isinstance(against, list):
        return "'against' is not a list"
    for k, ref in enumerate(against):
        if problem := _score_problem(ref, f"against[{k}]"):
            return problem
        if not isinstance(ref.get("agent"), str):
            return f"against[{k}] has no 'agent' name"
    return None


def main(argv: list[str] | None = None) -> int:
    parser = CliParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "runs", nargs="+", type=Path, help="run folders of train.py (--selection: selection.json files)"
    )
    parser.add_argument("--out", type=Path, default=Path("learning_curve.png"))
    parser.add_argument(
        "--selection", action="store_true", help="plot select_checkpoint's selection.json scores instead"
    )
    parser.add_argument("--title", default=None, help="figure title (default: from the first run's env id)")
    parser.add_argument(
        "--reference", action="append", default=[], help="agent name to draw on the same episodes"
    )
    parser.add_argument(
        "--ylim", nargs=2, type=float, default=None, metavar=("LOW", "HIGH"), help="bounds of the return axis"
    )
    args = parser.parse_args(argv)
    if args.ylim is not None and not args.ylim[0] < args.ylim[1]:
        parser.error(f"--ylim: expected LOW < HIGH, got {args.ylim}")
    if problem := output_file_problem(args.out):
        parser.error(f"--out: cannot write {args.out}: {problem}")
    if args.selection:
        for path in args.runs:
            try:
                data = json.loads(path.read_text())
            except (OSError, ValueError) as err:
                parser.error(f"{path}: not a selection.json of select_checkpoint ({err})")
            if problem := selection_problem(data):
                parser.error(f"{path}: not a selection.json of select_checkpoint: {problem}")
        print(plot_selection_curves(args.runs, args.out, title=args.title))
        return 0
    for run in args.runs:
        if not (run / "evaluations.npz").exists():
            parser.error(f"{run}: no evaluations.npz (not a train.py run folder?)")
        try:
            history = read_evaluations(run / "evaluations.npz")
        except ValueError as err:
            parser.error(str(err))
        if history is None or not len(history["timesteps"]):
            parser.error(f"{run}: evaluations.npz holds no evaluation yet")
        if (run / "run.json").exists():
            try:
                meta = json.loads((run / "run.json").read_text())
            except (OSError, ValueError) as err:
                parser.error(f"{run}/run.json does not load ({err})")
            if not isinstance(meta, dict):
                parser.error(f"{run}/run.json is not a JSON object")
    meta_path = args.runs[0] / "run.json"
    env_id = (
        json.loads(meta_path.read_text()).get("hyperparams", {}).get("env_id") if meta_path.exists() else None
    )
    title = args.title or (
        f"{env_id}: evaluation on selection seeds"
        if env_id
        else "CraneWind-v0: evaluation on the paper scenario"
    )
    try:
        refs = {name: reference_returns(args.runs[0], name) for name in args.reference}
    except (ValueError, KeyError, FileNotFoundError) as err:
        parser.error(f"--reference: {err}")
    ylim = tuple(args.ylim) if args.ylim is not None else None
    print(plot_learning_curves(args.runs, args.out, title=title, references=refs, ylim=ylim))  # type: ignore[arg-type]
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
