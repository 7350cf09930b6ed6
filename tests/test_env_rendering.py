"""Rendering through the environment: rgb_array frames, human mode headless, RecordVideo."""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # headless pygame, before it is imported

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import RecordVideo

import crane_env
from crane_env.envs.crane_wind_vector import CraneWindVectorEnv


def test_rgb_array_frames_follow_the_load() -> None:
    env = gym.make("CraneWind-v0", render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first.dtype == np.uint8 and first.shape == (400, 600, 3)
    for action in crane_env.paper_cycle()[:100]:
        env.step(action.astype(np.float32))
    later = env.render()
    assert (np.abs(later.astype(int) - first.astype(int)).sum(axis=2) > 30).mean() > 0.002  # the boom slewed
    env.close()


def test_human_mode_runs_headless() -> None:
    env = gym.make("CraneWind-v0", render_mode="human")
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros(4, np.float32))
    assert env.render() is None
    env.close()


def test_render_without_mode_warns_and_returns_none() -> None:
    env = crane_env.envs.CraneWindEnv()
    env.reset(seed=0)
    import pytest

    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_record_video_writes_an_mp4(tmp_path) -> None:
    env = RecordVideo(
        gym.make("CraneWind-v0", render_mode="rgb_array", max_episode_steps=20),
        str(tmp_path / "videos"),  # a fresh folder, so nothing is overwritten
        episode_trigger=lambda _: True,
        disable_logger=True,
    )
    env.reset(seed=0)
    done = False
    while not done:
        _, _, term, trunc, _ = env.step(np.zeros(4, np.float32))
        done = term or trunc
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


def test_vector_env_renders_every_sub_environment() -> None:
    venv = CraneWindVectorEnv(2, render_mode="rgb_array")
    venv.reset(seed=0)
    frames = venv.render()
    assert len(frames) == 2 and all(f.shape == (400, 600, 3) for f in frames)
    venv.close()


def test_the_env_frames_its_own_crane() -> None:
    """The env hands its crane to the renderer, so a bigger crane is framed on its own envelope."""
    from crane_env import CraneParams
    from crane_env.envs import CraneWindEnv
    from crane_env.rendering import working_envelope

    big = CraneParams(telescope_limits=(10.0, 60.0), boom_foot_height=10.0, winch_limits=(1.0, 40.0))
    env = CraneWindEnv(crane=big, scenario="pick_and_place", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame is not None and frame.shape == (400, 600, 3)
    assert env._renderer is not None and env._renderer.envelope == working_envelope(big)
    assert env._renderer.envelope != working_envelope(CraneParams())
    env.close()
