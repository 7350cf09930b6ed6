"""Fault tolerance of rendering (issue #13, item 6): a failed episode still renders, "human" mode
never raises out of step(), and an env that has rendered still pickles. Each test failed before the fix."""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # headless pygame, before it is imported

import copy
import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

import crane_env  # noqa: F401  (registers the ids)
from crane_env.envs import task
from crane_env.envs.crane_wind import CraneWindEnv
from crane_env.envs.crane_wind_vector import CraneWindVectorEnv
from crane_env.physics import dynamics
from crane_env.rendering import CraneRenderer, RenderFrame, demo_frame

pytest.importorskip("pygame")


def _poison(env: CraneWindEnv) -> None:
    """Make the next step's state NaN (as a diverged integration would)."""
    env.episode.state[task.S_Y + dynamics.Y_CABLE_RATE] = np.nan


def test_a_non_finite_episode_renders_its_last_frame() -> None:
    env = CraneWindEnv(render_mode="rgb_array")
    env.reset(seed=0)
    before = env.render()
    _poison(env)
    _, _, term, _, info = env.step(np.zeros(4, np.float32))
    assert term and info["failure"] == "non_finite"
    frame = env.render()  # raised ValueError (cannot convert float NaN to integer)
    assert isinstance(frame, np.ndarray) and frame.shape == before.shape and frame.dtype == np.uint8
    # the failure is shown: a red border and banner the ordinary frame does not have
    red = (frame[..., 0] > 180) & (frame[..., 1] < 60) & (frame[..., 2] < 60)
    red_before = (before[..., 0] > 180) & (before[..., 1] < 60) & (before[..., 2] < 60)
    assert red.sum() > red_before.sum() + 1000
    env.close()


def test_human_mode_does_not_raise_out_of_step_on_a_non_finite_state() -> None:
    env = gym.make("CraneWind-v0", render_mode="human")
    env.reset(seed=0)
    _poison(env.unwrapped)  # type: ignore[arg-type]
    _, reward, term, _, info = env.step(np.zeros(4, np.float32))  # raised from the render in step()
    assert term and info["failure"] == "non_finite" and math.isfinite(reward)
    assert env.render() is None
    env.close()


@pytest.mark.parametrize(
    "field", ["slew", "boom_foot", "tip", "boom_length", "attachment", "com", "rotation", "target", "wind"]
)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -1e12])
def test_a_frame_with_any_non_finite_or_huge_value_draws(field: str, bad: float) -> None:
    f = demo_frame(failure="non_finite")
    value = getattr(f, field)
    kwargs = {name: getattr(f, name) for name in RenderFrame.__dataclass_fields__}
    kwargs[field] = np.full_like(value, bad) if isinstance(value, np.ndarray) else bad
    renderer = CraneRenderer(width=160, height=120)
    out = renderer.render(RenderFrame(**kwargs))
    assert out is not None and out.shape == (120, 160, 3)
    renderer.close()


def test_an_env_pickles_after_render_and_the_copy_steps_identically() -> None:
    env = CraneWindEnv(render_mode="rgb_array")
    env.reset(seed=3)
    for _ in range(5):
        env.step(np.full(4, 0.5, np.float32))
    env.render()
    clone = pickle.loads(pickle.dumps(env))  # raised TypeError: cannot pickle 'pygame.font.Font' object
    deep = copy.deepcopy(env)
    for k in range(20):
        action = np.array([np.sin(k), 1.0, -1.0, np.cos(k)], np.float32)
        a, b, c = env.step(action), clone.step(action), deep.step(action)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[0], c[0])
        assert a[1] == b[1] == c[1] and a[4]["failure"] == b[4]["failure"] == c[4]["failure"]
    assert np.array_equal(env.render(), clone.render())  # the copy builds its own renderer
    env.close()
    clone.close()


def test_a_human_mode_env_pickles_after_render() -> None:
    env = CraneWindEnv(render_mode="human")
    env.reset(seed=0)
    env.step(np.zeros(4, np.float32))
    clone = pickle.loads(pickle.dumps(env))
    clone.step(np.zeros(4, np.float32))  # opens its own window
    env.close()
    clone.close()


def test_a_vector_env_pickles_after_render() -> None:
    venv = CraneWindVectorEnv(2, render_mode="rgb_array")
    venv.reset(seed=0)
    venv.step(np.ones((2, 4)))
    frames = venv.render()
    clone = pickle.loads(pickle.dumps(venv))
    a, b = venv.step(np.ones((2, 4))), clone.step(np.ones((2, 4)))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    again = clone.render()
    assert again is not None and frames is not None and len(again) == len(frames) == 2
    venv.close()
    clone.close()
