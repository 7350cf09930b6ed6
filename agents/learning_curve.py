"""Learning curves of train.py runs: the evaluation return over training steps.

python -m agents.learning_curve runs/ppo_residual runs/sac_residual --out figures/learning_curve.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

__all__ = ["main", "plot_learning_curves"]


def plot_learning_curves(
    runs: list[Path], out: Path, title: str = "CraneWind-v0: evaluation on the paper scenario"
) -> Path:
    """Plot each run's ``evaluations.npz`` (mean ± std of the episode return per evaluation) to ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.5), dpi=100)
    ax = fig.add_subplot()
    for run in runs:
        data = np.load(run / "evaluations.npz")
        steps, returns = data["timesteps"], data["results"]
        meta = json.loads((run / "run.json").read_text()) if (run / "run.json").exists() else {}
        label = meta.get("algo", run.name).upper()
        if meta.get("residual"):
            label += f" (residual on {meta['residual']['reference']})"
        mean, std = returns.mean(axis=1), returns.std(axis=1)
        ax.plot(steps, mean, label=label)
        ax.fill_between(steps, mean - std, mean + std, alpha=0.2)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("episode return (mean ± std over evaluation episodes)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders of train.py")
    parser.add_argument("--out", type=Path, default=Path("learning_curve.png"))
    args = parser.parse_args(argv)
    for run in args.runs:
        if not (run / "evaluations.npz").exists():
            parser.error(f"{run}: no evaluations.npz (not a train.py run folder?)")
    print(plot_learning_curves(args.runs, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
