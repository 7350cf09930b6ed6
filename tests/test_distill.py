"""The distilled policy (agents.learning.distill): the labels, the pipeline end to end, the shipped model."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from inprocess import run_main, script_main

import agents
from agents.base import BatchedCopies, batch_agent
from agents.benchmark.batched import run_batched
from agents.classical.lqr import LQR_PRESETS
from agents.classical.lqr_kernel import BatchedLQR
from agents.learning import distill
from agents.learning.sb3_agent import SB3Agent

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"


class _Still:
    """Zero commands: the crane does nothing."""

    name = "zero"

    def reset(self) -> None:
        pass

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return np.zeros(4, dtype=np.float32)


def test_the_labels_are_the_clean_lqr_actions_not_the_executed_ones() -> None:
    config = distill.DistillConfig(num_envs=3, steps=40, sigma_max=0.2)
    demos = distill.collect(config)
    assert demos.samples == 120 and demos.starts[0].all()
    # the same observations, fed to a fresh compiled lqr_fast with the same resets, give the labels bit
    # for bit: the label is what the expert says in that state, not what the crane was commanded
    expert = BatchedLQR(LQR_PRESETS["lqr_fast"], config.num_envs)
    for t in range(config.steps):
        if t and demos.starts[t].any():
            expert.reset(demos.starts[t])
        np.testing.assert_array_equal(expert.act(demos.observations[t]), demos.labels[t])
    # and the crane was commanded something else: the label plus noise of the episode's sigma
    noise = demos.executed - demos.labels
    assert np.all(np.abs(demos.labels) <= 1.0) and np.all(np.abs(demos.executed) <= 1.0)
    assert np.all((demos.sigma > 0) & (demos.sigma <= 0.2))
    inside = np.abs(demos.executed) < 1.0  # unclipped entries carry the noise whole
    ratio = np.std(noise[inside[..., 0], 0]) / np.mean(demos.sigma)
    assert 0.5 < ratio < 2.0, ratio


def test_the_distillation_runs_end_to_end_and_gives_a_loadable_agent(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ["--num-envs", "4", "--steps", "25", "--epochs", "2", "--batch-size", "32", "--out", str(out)]
    assert distill.main(args) == 0
    meta = json.loads((out / "run.json").read_text())
    assert meta["algo"] == "ppo" and meta["residual"] is None
    assert meta["distillation"]["samples"] == 100 and meta["distillation"]["expert"] == "lqr_fast"
    assert meta["distillation"]["data_seeds"] == [1_000_000, 1_000_003]
    assert meta["command"].startswith("-m agents.learning.distill") and meta["final_timesteps"] == 100
    agent = agents.load_agent(out)  # through the SB3 agent path, as ppo_plain
    assert isinstance(agent, SB3Agent) and agent.compiled is not None  # the benchmark's compiled policy
    assert agent.model.policy.mlp_extractor.policy_net[0].out_features == 256
    action = agent.act(np.zeros(44, dtype=np.float32), {})
    assert action.shape == (4,) and np.all(np.isfinite(action))


@pytest.mark.parametrize(
    ("args", "field"),
    [(["--seed", "5"], "seed"), (["--sigma-max", "-0.1"], "sigma_max"), (["--steps", "0"], "steps")],
)
def test_a_misused_command_is_one_line_and_status_2_before_any_work(
    tmp_path: Path, args: list[str], field: str
) -> None:
    out = tmp_path / "never"
    done = run_main(distill.main, [*args, "--out", str(out)])
    code, err = done.returncode, done.stderr
    assert code == 2 and field in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_the_shipped_model_drives_the_load_home_where_zero_commands_do_not() -> None:
    seeds = [1000, 1001]  # selection seeds
    agent = agents.load_agent("mlp_distilled")
    assert isinstance(agent, SB3Agent)
    batch = batch_agent(agent, len(seeds))
    assert batch is not None
    learned = run_batched("CraneWind-v0", batch, seeds, track="paper", agent_name="mlp_distilled")
    still = run_batched(
        "CraneWind-v0", BatchedCopies(_Still(), len(seeds)), seeds, track="paper", agent_name="zero"
    )
    for mine, zero in zip(learned, still, strict=True):
        assert mine.metrics.failure is None
        assert mine.metrics.final_error < 0.10 < zero.metrics.final_error


def test_the_memory_study_feeds_the_network_what_it_was_fitted_on() -> None:
    """experiments/distill_memory.py: the stacked training inputs are the ones its policy builds step by
    step (newest first, the episode's first observation repeated before it, the start's joints kept)."""
    study = sys.modules[script_main(EXPERIMENTS / "distill_memory.py").__module__]
    rng = np.random.default_rng(0)
    obs = rng.standard_normal((6, 2, 5)).astype(np.float32)
    starts = np.zeros((6, 2), dtype=bool)
    starts[0], starts[3, 1] = True, True  # the second sub-environment begins an episode at step 3
    x = study.stacked(obs, starts, 3, start=True)
    assert x.shape == (6, 2, 3 * 5 + 4)
    np.testing.assert_array_equal(x[1, 0, :15], np.concatenate([obs[1, 0], obs[0, 0], obs[0, 0]]))
    np.testing.assert_array_equal(x[4, 1, :15], np.concatenate([obs[4, 1], obs[3, 1], obs[3, 1]]))
    np.testing.assert_array_equal(x[5, 1, 15:], obs[3, 1, :4])  # the joints of its episode's first
    np.testing.assert_array_equal(x[5, 0, 15:], obs[0, 0, :4])


def test_the_memory_study_refuses_evaluation_seeds() -> None:
    done = run_main(script_main(EXPERIMENTS / "distill_memory.py"), ["--seed", "0"])
    assert done.returncode == 2 and "selection seeds" in done.stderr
