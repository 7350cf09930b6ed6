"""The report ``python train.py`` prints at the end of its default run: the run against lqr_fast and
zero commands on selection seeds, then the next commands (:mod:`agents.learning.run_report`)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

import agents
from agents.learning.run_report import run_report, run_tracks


@pytest.fixture
def paper_run(tmp_path: Path) -> Path:
    """The shipped residual as a run of the paper track (its run.json's env id), for a short report."""
    run = shutil.copytree(agents.MODELS_DIR / "ppo_residual", tmp_path / "ppo_quick")
    meta = json.loads((run / "run.json").read_text())
    meta["hyperparams"]["env_id"] = "CraneWind-v0"
    (run / "run.json").write_text(json.dumps(meta))
    return run


def test_the_report_scores_the_run_against_lqr_fast_and_zero_on_selection_seeds(paper_run: Path) -> None:
    text = run_report(paper_run, episodes=2, workers=1)
    assert "selection seeds 1000-1001" in text
    rows = {line.split(" | ")[0].strip("| "): line for line in text.splitlines() if line.startswith("| ")}
    assert set(rows) == {"agent", str(paper_run), "lqr_fast", "zero"}  # the header and three agents
    assert rows[str(paper_run)].startswith(f"| {paper_run} | residual | 2/2")
    assert "| zero | baseline | 0/2" in text and "| lqr_fast | classical | 2/2" in text
    # the next commands: benchmark it, watch it, train the shipped configurations
    assert f"python -m agents.benchmark --agents {paper_run},lqr_fast,ppo_residual --tracks paper" in text
    assert f"python -m agents.watch {paper_run} --track paper" in text
    assert "python train.py --algo sac --env CraneWindMixture-v0" in text


def test_the_report_refuses_evaluation_seeds(paper_run: Path) -> None:
    for seed, episodes in ((0, 5), (1998, 5)):
        with pytest.raises(ValueError, match="^seed: the report uses selection seeds"):
            run_report(paper_run, seed=seed, episodes=episodes)


def test_a_run_of_the_mixture_is_reported_on_every_track() -> None:
    assert run_tracks(agents.MODELS_DIR / "sac_residual") == ["paper", "pick_and_place", "noisy", "storm"]
