"""Pick a train.py run's best checkpoint by benchmark evaluation and ship it as an agent.

    python -m agents.select_checkpoint runs/ppo_residual --out agents/models/ppo --episodes 20 --seed 1000

Every checkpoint (and the run's final model) is scored on the stochastic paper condition with the same
seeds; the winner has the highest success rate, then the lowest median settle time, then the lowest
median final error. Use a seed other than the final benchmark's, so that selection does not tune to
the episodes the benchmark reports. The winner's model, its VecNormalize statistics and the run's
``run.json`` are copied to ``--out`` with a ``selection.json`` that lists every score, each file
atomically (a temporary file renamed over the old one), so an interrupted copy leaves whole files,
never a truncated one.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import statistics
from pathlib import Path
from typing import Any

from .base import Agent
from .benchmark import evaluate
from .sb3_agent import SB3Agent
from .training import atomic_save

__all__ = ["candidates", "main", "score"]


def candidates(run: Path) -> list[tuple[int, Path, Path | None]]:
    """(steps, model zip, VecNormalize file) of every checkpoint and of the final model."""
    out = []
    for model in (run / "checkpoints").glob("rl_model_*_steps.zip"):
        steps = int(model.stem.split("_")[-2])
        stats = run / "checkpoints" / f"rl_model_vecnormalize_{steps}_steps.pkl"
        out.append((steps, model, stats if stats.exists() else None))
    final = run / "final_model.zip"
    if final.exists():
        meta = json.loads((run / "run.json").read_text())
        stats = run / "vecnormalize.pkl"
        out.append((int(meta.get("final_timesteps", 0)), final, stats if stats.exists() else None))
    return sorted(out)


def score(results: list) -> dict[str, float]:
    """Success rate, median settle time (s; inf if none settled) and median final error (m)."""
    settle = [r.settle_time for r in results if r.success]
    return {
        "success_rate": sum(r.success for r in results) / len(results),
        "median_settle_time": statistics.median(settle) if settle else math.inf,
        "median_final_error": statistics.median(r.final_error for r in results),
        "median_residual_amplitude": statistics.median(r.residual_amplitude for r in results),
    }


def _agent(run: Path, model: Path, stats: Path | None) -> Agent:
    from . import load_agent
    from .residual import ResidualAgent

    policy = SB3Agent(model, stats=stats)
    meta = json.loads((run / "run.json").read_text())
    residual = meta.get("residual")
    if residual:
        return ResidualAgent(load_agent(residual["reference"]), policy, residual["scale"], name=model.stem)
    return policy


def _copy(src: Path, dst: Path) -> None:
    atomic_save(dst, lambda tmp: shutil.copyfile(src, tmp))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path, help="run folder of train.py")
    parser.add_argument(
        "--out", type=Path, required=True, help="where to ship the winner (e.g. agents/models/ppo)"
    )
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1000)
    parser.add_argument("--last", type=int, default=0, help="only the last N candidates (0: all)")
    args = parser.parse_args(argv)
    found = candidates(args.run)
    if not found:
        parser.error(f"{args.run}: no checkpoints or final model")
    if args.last:
        found = found[-args.last :]
    scores: list[dict[str, Any]] = []
    for steps, model, stats in found:
        results = evaluate(
            {model.stem: _agent(args.run, model, stats)},
            "stochastic",
            args.episodes,
            args.seed,
            progress=False,
        )
        s = {"steps": steps, "model": str(model), **score(results)}
        scores.append(s)
        print(
            f"{steps:>10,d} steps: success {s['success_rate']:.0%}, settle {s['median_settle_time']:.1f} s, "
            f"final error {s['median_final_error']:.3f} m, residual {s['median_residual_amplitude']:.3f} m"
        )
    best = min(scores, key=lambda s: (-s["success_rate"], s["median_settle_time"], s["median_final_error"]))
    args.out.mkdir(parents=True, exist_ok=True)
    stats = next(st for steps, m, st in found if str(m) == best["model"])
    if stats is not None:
        _copy(stats, args.out / "best_model_vecnormalize.pkl")
    elif (args.out / "best_model_vecnormalize.pkl").exists():  # an older selection's: not this model's
        (args.out / "best_model_vecnormalize.pkl").unlink()
    _copy(Path(best["model"]), args.out / "best_model.zip")
    _copy(args.run / "run.json", args.out / "run.json")
    selection = json.dumps(
        {
            "episodes": args.episodes,
            "seed": args.seed,
            "condition": "stochastic",
            "best": best,
            "scores": scores,
        },
        indent=2,
        default=str,
    )
    atomic_save(args.out / "selection.json", lambda tmp: Path(tmp).write_text(selection))
    print(f"best: {best['steps']:,d} steps -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
