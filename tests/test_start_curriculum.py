"""The training-only curriculum over the paper move's distance (issue 23 §3): the env's moved-start
options (same target, the load at rest at the new start), the native batch's autoreset hook (used by
autoresets only, never by reset()), and StartCurriculum's schedule, draws and train.py's ``callback`` key."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from gymnasium.vector import AutoresetMode
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecMonitor

from agents.learning import training
from agents.learning.start_curriculum import StartCurriculum, alpha_max_at, start_pose_at
from crane_env.envs.crane_wind_vector import CraneWindVectorEnv
from crane_env.envs.episode import EnvOptions, with_paper_start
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


# --- the env's moved start ---------------------------------------------------------------------------
def test_with_paper_start_keeps_the_target_and_starts_at_the_pose() -> None:
    base = EnvOptions.create(wind_speed=(0.0, 0.0))
    start, target_pose, target, _, bound = base.paper_fixed_part
    halfway = start_pose_at(0.5, target_pose, start)
    moved = with_paper_start(base, halfway)
    m_start, m_pose, m_target, _, m_bound = moved.paper_fixed_part
    np.testing.assert_array_equal(m_start, halfway)
    np.testing.assert_array_equal(m_pose, target_pose)
    np.testing.assert_array_equal(m_target, target)
    assert 0.0 < m_bound < bound  # half the way is quicker
    assert base.paper_fixed_part[0] is start  # the options given are unchanged
    env = CraneWindVectorEnv(
        1, num_threads=1, autoreset_mode=AutoresetMode.SAME_STEP, wind_speed=(0.0, 0.0), max_episode_steps=20
    )
    env.options = with_paper_start(env.options, target_pose)
    obs, _ = env.reset(seed=3)
    assert _distance(env, obs)[0] == pytest.approx(0.0, abs=1e-5)  # at rest below the target pose


@pytest.mark.parametrize(
    ("pose", "kwargs", "match"),
    [
        ((0.0, 10.0, 1.0), {}, "start_pose"),
        ((0.0, 10.0, math.nan, 5.0), {}, "start_pose"),
        ((0.0, 10.0, 1.0, 1000.0), {}, "start_pose"),  # beyond the winch's limit
        ((0.0, 10.0, 1.0, 5.0), {"scenario": "pick_and_place"}, "scenario"),
        ((0.0, 10.0, 1.0, 5.0), {"randomize_load": True}, "scenario"),
    ],
)
def test_with_paper_start_refuses(pose: tuple, kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        with_paper_start(EnvOptions.create(**kwargs), pose)


def test_with_paper_start_refuses_a_load_in_the_ground() -> None:
    base = EnvOptions.create()
    low = np.array(base.crane_params.start_pose, dtype=float)
    low[3] = base.crane_params.limits[3, 1]  # the longest rope from the paper's start
    with pytest.raises(ValueError, match="ground"):
        with_paper_start(base, low)


# --- the autoreset hook ------------------------------------------------------------------------------
def test_the_autoreset_hook_draws_the_next_episodes_and_reset_ignores_it() -> None:
    env = CraneWindVectorEnv(
        3, num_threads=1, autoreset_mode=AutoresetMode.SAME_STEP, wind_speed=(0.0, 0.0), max_episode_steps=20
    )
    target_pose = env.options.paper_fixed_part[1]
    at_target = with_paper_start(env.options, target_pose)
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


@pytest.mark.parametrize("kwargs", [{"env_id": "CraneWindMixture-v0"}, {"scenario": "pick_and_place"}])
def test_curriculum_binds_to_the_paper_track_only(kwargs: dict) -> None:
    venv = CraneWindSB3VecEnv(num_envs=2, num_threads=1, **kwargs)
    with pytest.raises(ValueError, match="StartCurriculum"):
        StartCurriculum().bind(venv.venv)


def test_curriculum_draws_the_line_and_the_task_share() -> None:
    venv = CraneWindSB3VecEnv(num_envs=2, num_threads=1)
    near = StartCurriculum(start=0.0, task_share=0.0, levels=10, seed=1)
    near.bind(venv.venv)
    assert venv.venv.autoreset_options == near.draw
    target_pose = venv.venv.options.paper_fixed_part[1]
    drawn = [near.draw(0) for _ in range(20)]
    for options in drawn:  # α_max 0: every episode starts at the target pose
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
