"""rl-zoo3 end to end: a log folder of ``python -m rl_zoo3.train`` (model zip, ``<env id>/`` with its
VecNormalize statistics, config.yml and args.yml) loads as a train.py run does: in the benchmark, in
``select_checkpoint`` and by :func:`agents.load_agent`, with its residual wrapper and statistics."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from inprocess import argv_main, run_main

import agents
from agents.benchmark.cli import main as benchmark_main
from agents.learning import select_checkpoint
from agents.learning.residual import ResidualAgent
from agents.learning.sb3_agent import resolve_model, run_meta

pytest.importorskip("rl_zoo3")

ROOT = Path(__file__).resolve().parents[1]
ENV = "CraneWind-v0"


@pytest.fixture(scope="module")
def zoo_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A short rl-zoo3 run of ppo.yml's paper block (the residual on lqr_fast), with two checkpoints."""
    from rl_zoo3.train import train

    tmp = tmp_path_factory.mktemp("zoo")
    res = run_main(
        argv_main(train, "rl_zoo3.train"),
        [
            "--algo", "ppo", "--env", ENV, "--gym-packages", "crane_env",
            "--conf-file", str(ROOT / "agents/learning/hyperparams/ppo.yml"), "-n", "512", "--seed", "1000000",
            "--eval-freq", "-1", "--save-freq", "128", "--vec-env", "dummy", "-f", str(tmp / "logs"),
            "--hyperparams", "n_envs:2", "n_steps:128", "batch_size:128",
        ],
        cwd=tmp,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    (run,) = (tmp / "logs" / "ppo").glob(f"{ENV}_*")
    return run


def test_a_zoo_log_folder_loads_with_its_statistics_and_wrappers(zoo_run: Path) -> None:
    model, algo, stats = resolve_model(zoo_run)
    assert (model, algo, stats) == (zoo_run / f"{ENV}.zip", "ppo", zoo_run / ENV / "vecnormalize.pkl")
    meta = run_meta(model)
    assert meta["residual"] == {"reference": "lqr_fast", "scale": 0.1, "clock": 0.3}  # from config.yml
    agent = agents.load_agent(zoo_run)
    assert isinstance(agent, ResidualAgent) and agent.reference.name == "lqr_fast" and agent.clock == 0.3
    assert agent.policy._obs_rms is not None  # acting on normalised observations, as trained
    assert agents.kind_of(zoo_run) == "residual"
    # without its statistics the run is refused, as a train.py run is
    (zoo_run / ENV / "vecnormalize.pkl").rename(zoo_run / "moved.pkl")
    try:
        with pytest.raises(FileNotFoundError, match="VecNormalize file is missing"):
            agents.load_agent(zoo_run)
    finally:
        (zoo_run / "moved.pkl").rename(zoo_run / ENV / "vecnormalize.pkl")


def test_the_benchmark_puts_a_zoo_run_on_the_leaderboard(zoo_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "bench"
    argv = ["--agents", f"{zoo_run},lqr_fast", "--tracks", "paper", "--episodes", "1", "--seed", "1000"]
    res = run_main(
        benchmark_main, [*argv, "--out", str(out), "--workers", "1", "--no-plots", "--no-progress"]
    )
    assert res.returncode == 0, res.stderr[-2000:]
    board = (out / "leaderboard.md").read_text()
    assert f"| {zoo_run} | residual | " in board and "| lqr_fast | classical | 1/1" in board


def test_select_checkpoint_scores_a_zoo_run_and_ships_it_loadable(zoo_run: Path, tmp_path: Path) -> None:
    found = select_checkpoint.candidates(zoo_run)
    assert [s for s, _, _ in found] == [128, 256, 384, 512, 512]  # the checkpoints and the final model
    assert (512, zoo_run / f"{ENV}.zip", zoo_run / ENV / "vecnormalize.pkl") in found
    # rl-zoo3 saves no statistics with its checkpoints: refused, not given the final model's
    with pytest.raises(FileNotFoundError, match="VecNormalize file is missing"):
        agents.load_agent(zoo_run / "rl_model_256_steps.zip")
    out = tmp_path / "shipped"
    argv = [
        str(zoo_run),
        "--out",
        str(out),
        "--episodes",
        "1",
        "--tracks",
        "paper",
        "--workers",
        "1",
    ]
    res = run_main(select_checkpoint.main, argv)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stderr.count("VecNormalize file is missing") == 4  # each checkpoint skipped with a note
    assert f"-> {out}" in res.stdout
    meta = json.loads((out / "run.json").read_text())
    assert (
        meta["algo"] == "ppo" and meta["source"] == "rl-zoo3" and meta["residual"]["reference"] == "lqr_fast"
    )
    shipped = agents.load_agent(out)
    assert isinstance(shipped, ResidualAgent)
    obs, info = gym.make(ENV).reset(seed=1000)
    shipped.reset()
    assert np.isfinite(shipped.act(obs, info)).all()
