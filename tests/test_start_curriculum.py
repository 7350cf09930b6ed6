"""The training-only curriculum over the task's distance: the native batch's autoreset hook (used by
autoresets only, never by reset()), and StartCurriculum's schedule, draws and train.py's ``callback``
key. The env's start options themselves: tests/test_start_options.py."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from gymnasium.vector import AutoresetMode
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecMonitor

from agents.learning import training
from agents.learning.start_curriculum import StartCurriculum, alpha_max_at
from crane_env.envs.crane_wind_vector import CraneWindVectorEnv
from crane_env.envs.episode import EnvOptions
from crane_env.envs.sb3 import CraneWindSB3VecEnv

CURRICULUM = "agents.learning.start_curriculum.StartCurriculum"


def _distance(env: CraneWindVectorEnv, obs: np.ndarray) -> np.ndarray:
    i = env.observation_names.index("com_error_x")
    return np.linalg.norm(obs[:, i : i + 3], axis=1)


def _run_to_autoreset(env: CraneWindVectorEnv) -> np.ndarray:
    """Step zero actions until every sub-environment has ended its first episode (time limit);
    the observations right after the autoreset (SAME_STEP mode)."""
    for _ in range(env.options.max_episode_steps):
        obs, _, terminated, truncated, _ = env.step(np.zeros((env.num_envs, 4)))
        if np.all(terminated | truncated):
            return obs.copy()
    raise AssertionError("no autoreset within an episode's steps")


# --- the autoreset hook ------------------------------------------------------------------------------
def test_the_autoreset_hook_draws_the_next_episodes_and_reset_ignores_it() -> None:
    env = CraneWindVectorEnv(
        3, num_threads=1, autoreset_mode=AutoresetMode.SAME_STEP, wind_speed=(0.0, 0.0), max_episode_steps=20
    )
    at_target = replace(env.options, start_fraction=0.0)
    asked: list[int] = []

    def hook(i: int) -> EnvOptions | None:
        asked.append(i)
        return at_target if i != 1 else None  # None: the env's own options

    env.autoreset_options = hook
    first, _ = env.reset(seed=11)
    paper_distance = _distance(env, first).copy()
    assert asked == []  # reset() never asks
    assert np.all(paper_distance > 5.0)
    after = _distance(env, _run_to_autoreset(env))
    assert sorted(asked) == [0, 1, 2]
    assert after[0] == pytest.approx(0.0, abs=1e-5) and after[2] == pytest.approx(0.0, abs=1e-5)
    assert after[1] == pytest.approx(paper_distance[1])
    np.testing.assert_array_equal(env.episode(0).target, env.episode(1).target)


# --- the curriculum ----------------------------------------------------------------------------------
def test_alpha_max_is_flat_then_linear_to_one() -> None:
    assert alpha_max_at(0.0, 0.1, 0.2, 0.6) == 0.1
    assert alpha_max_at(0.2, 0.1, 0.2, 0.6) == 0.1
    assert alpha_max_at(0.4, 0.1, 0.2, 0.6) == pytest.approx(0.55)
    assert alpha_max_at(0.6, 0.1, 0.2, 0.6) == 1.0
    assert alpha_max_at(1.0, 0.1, 0.2, 0.6) == 1.0


@pytest.mark.parametrize(
    "kwargs",
    [
        {"begin": 0.5, "finish": 0.5},
        {"start": 1.5},
        {"task_share": -0.1},
        {"levels": 0},
        {"levels": 2.5},
        {"seed": -1},
        {"start": math.nan},
    ],
)
def test_curriculum_refuses_bad_arguments(kwargs: dict) -> None:
    with pytest.raises(ValueError, match="begin|start|task_share|levels|seed"):
        StartCurriculum(**kwargs)


@pytest.mark.parametrize("kwargs", [{"env_id": "CraneWindMixture-v0"}, {"start_pose": (0.0, 10.0, 1.0, 5.0)}])
def test_curriculum_refuses_a_mixture_or_a_fixed_start(kwargs: dict) -> None:
    venv = CraneWindSB3VecEnv(num_envs=2, num_threads=1, **kwargs)
    with pytest.raises(ValueError, match="StartCurriculum"):
        StartCurriculum().bind(venv.venv)


def test_curriculum_runs_on_a_random_track() -> None:
    """On pick_and_place the line runs from each episode's own target pose to its own drawn start: at
    α_max 0 every autoreset starts at rest at the target."""
    venv = CraneWindSB3VecEnv(num_envs=2, num_threads=1, scenario="pick_and_place", max_episode_steps=5)
    near = StartCurriculum(start=0.0, task_share=0.0, levels=4, seed=1)
    near.bind(venv.venv)
    venv.seed(7)
    venv.reset()
    for _ in range(5):
        obs, *_ = venv.step(np.zeros((2, 4)))
    np.testing.assert_allclose(_distance(venv.venv, obs), 0.0, atol=1e-5)


def test_curriculum_draws_the_line_and_the_task_share() -> None:
    venv = CraneWindSB3VecEnv(num_envs=2, num_threads=1)
    near = StartCurriculum(start=0.0, task_share=0.0, levels=10, seed=1)
    near.bind(venv.venv)
    assert venv.venv.autoreset_options == near.draw
    target_pose = venv.venv.options.paper_fixed_part[1]
    drawn = [near.draw(0) for _ in range(20)]
    for options in drawn:  # α_max 0: every episode starts at the target pose
        assert options.start_fraction == 0.0
        np.testing.assert_array_equal(options.paper_fixed_part[0], target_pose)
    paper = venv.venv.options
    always = StartCurriculum(start=0.0, task_share=1.0, seed=1)
    always.bind(venv.venv)
    assert all(always.draw(i) is paper for i in range(20))
    spread = StartCurriculum(start=0.5, task_share=0.0, levels=10, seed=2)
    spread.bind(venv.venv)
    levels = [spread.draw(0) for _ in range(400)]
    assert all(o is not paper for o in levels)  # α ≤ 0.5 (the moved options compare equal: identity)
    assert int(spread.drawn[:6].sum()) == 400 and np.all(spread.drawn[:6] > 0)
    again = StartCurriculum(start=0.5, task_share=0.0, levels=10, seed=2)
    again.bind(venv.venv)
    for _ in range(400):
        again.draw(0)
    np.testing.assert_array_equal(again.drawn, spread.drawn)  # the seed repeats the draws


def test_a_narrow_spread_draws_the_frontier() -> None:
    """spread 0 puts every non-task episode at α_max; spread 0.4 at α in [0.6, 1]·α_max."""
    venv = CraneWindSB3VecEnv(num_envs=2, num_threads=1)
    frontier = StartCurriculum(start=0.5, task_share=0.0, levels=10, spread=0.0, seed=2)
    frontier.bind(venv.venv)
    assert {frontier.draw(0).start_fraction for _ in range(50)} == {0.5}
    band = StartCurriculum(start=1.0, task_share=0.0, levels=10, spread=0.4, seed=2)
    band.bind(venv.venv)
    for _ in range(400):
        band.draw(0)
    assert int(band.drawn[6:].sum()) == 400 and np.all(band.drawn[6:] > 0)
    with pytest.raises(ValueError, match="spread"):
        StartCurriculum(spread=1.5)


def test_train_py_runs_the_curriculum_from_the_callback_key(tmp_path: Path) -> None:
    """A CraneWind-v0 block with StartCurriculum trains on the native batch; the episodes that start
    after the first autoresets are nearer the target; a bad argument stops before any work (exit 2)."""
    block = {
        "policy": "MlpPolicy",
        "n_envs": 4,
        "n_steps": 64,
        "batch_size": 128,
        "n_epochs": 1,
        "normalize": {"norm_obs": True, "norm_reward": True},
        "policy_kwargs": {"net_arch": [16]},
        "callback": [{CURRICULUM: {"start": 0.0, "finish": 1.0, "task_share": 0.0, "seed": 3}}],
        "env_kwargs": {"max_episode_steps": 50},
    }
    assert CURRICULUM in training.CALLBACKS
    config = tmp_path / "curriculum.yml"
    config.write_text(yaml.safe_dump({"CraneWind-v0": block}))
    args = ["--config", str(config), "--timesteps", "512", "--seed", "4000", "--eval-freq", "256"]
    args += ["--eval-episodes", "2", "--no-progress"]
    assert training.main([*args, "--out", str(tmp_path / "run")]) == 0
    meta = json.loads((tmp_path / "run" / "run.json").read_text())
    assert meta["hyperparams"]["callback"] == block["callback"]
    PPO.load(tmp_path / "run" / "final_model.zip", device="cpu")
    # the same callback on a fresh batch: α_max follows the run's progress, one draw per autoreset
    venv = VecMonitor(CraneWindSB3VecEnv(num_envs=4, num_threads=1, max_episode_steps=50))
    venv.seed(5000)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=128, n_epochs=1, seed=5000, device="cpu")
    curriculum = StartCurriculum(start=0.0, begin=0.0, finish=1.0, task_share=0.0, levels=10, seed=3)
    model.learn(512, callback=curriculum)
    assert curriculum.alpha_max == alpha_max_at(model.num_timesteps / model._total_timesteps, 0.0, 0.0, 1.0)
    assert curriculum.drawn.sum() == 4 * (512 // 4 // 50)  # one draw per autoreset (time limits)
    # the autoresets came at 39 % and 78 % of the run, so no start beyond α_max = 0.78
    assert curriculum.drawn[9:].sum() == 0
    bad = {**block, "callback": [{CURRICULUM: {"task_share": 2.0}}]}
    config.write_text(yaml.safe_dump({"CraneWind-v0": bad}))
    with pytest.raises(SystemExit) as exit_info:
        training.main([*args, "--out", str(tmp_path / "bad")])
    assert exit_info.value.code == 2


def test_curriculum_sets_the_next_episodes_of_rl_zoo3s_batch() -> None:
    """On a DummyVecEnv of single track envs (what rl-zoo3 trains on) the curriculum sets each
    sub-environment's options when its episode ends: its next episodes start on the line."""
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env("CraneWindPickPlace-v0", n_envs=2, seed=6000, env_kwargs={"max_episode_steps": 20})
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=6000, device="cpu")
    # α_max 0 until 99 % of the run: every episode after the first starts at rest at its target
    curriculum = StartCurriculum(start=0.0, begin=0.99, finish=1.0, task_share=0.0, levels=4, seed=3)
    model.learn(128, callback=curriculum)
    assert int(curriculum.drawn.sum()) == 2 * (128 // 2 // 20)  # one draw per episode end
    assert all(e.unwrapped.options.start_fraction == 0.0 for e in venv.envs)
    _, info = venv.envs[0].reset()
    assert info["position_error"] < 1e-6
    with pytest.raises(ValueError, match="StartCurriculum"):
        StartCurriculum().bind(make_vec_env("CraneWindMixture-v0", n_envs=1))
