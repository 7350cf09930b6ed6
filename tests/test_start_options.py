"""The env's start options: ``start_pose`` (a given start) and ``start_fraction`` (a start on the line from
the target pose to the scenario's own start), on every scenario, validated like every option."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import crane_env  # noqa: F401
from crane_env.envs.crane_wind_vector import CraneWindVectorEnv
from crane_env.envs.episode import EnvOptions, _hanging_com, draw_episode

RANDOM = {"scenario": "pick_and_place", "randomize_load": True}
IDS = ("CraneWind-v0", "CraneWindPickPlace-v0", "CraneWindNoisy-v0", "CraneWindStorm-v0")


def _episode(env_id: str, seed: int, **options: object) -> tuple[np.ndarray, dict]:
    env = gym.make(env_id)
    obs, info = env.reset(seed=seed, options=options or None)
    return obs, info


@pytest.mark.parametrize("env_id", IDS)
def test_start_fraction_zero_starts_at_rest_at_the_episodes_own_target(env_id: str) -> None:
    _, plain = _episode(env_id, 1003)
    _, held = _episode(env_id, 1003, start_fraction=0.0)
    np.testing.assert_array_equal(held["target"], plain["target"])  # the same draw: target, wind, load
    if env_id != "CraneWindNoisy-v0":  # the noisy track observes the start through its sensors
        assert held["position_error"] < 1e-6
    assert held["time_bound"] < 1e-3 < plain["time_bound"]


@pytest.mark.parametrize("env_id", IDS)
def test_start_fraction_one_is_the_task_itself_bit_for_bit(env_id: str) -> None:
    a, b = gym.make(env_id), gym.make(env_id)
    oa, _ = a.reset(seed=1004)
    ob, _ = b.reset(seed=1004, options={"start_fraction": 1.0})
    np.testing.assert_array_equal(oa, ob)
    for _ in range(30):
        action = np.array([0.3, 0.1, -0.1, 0.0])
        oa, ra, *_ = a.step(action)
        ob, rb, *_ = b.step(action)
    np.testing.assert_array_equal(oa, ob)
    assert ra == rb


def test_start_fraction_halfway_lies_on_the_joint_line() -> None:
    options = EnvOptions.create()
    start, target_pose = options.paper_fixed_part[0], options.paper_fixed_part[1]
    half = EnvOptions.create(start_fraction=0.5).paper_fixed_part
    np.testing.assert_allclose(half[0], target_pose + 0.5 * (start - target_pose))
    np.testing.assert_array_equal(half[1], target_pose)
    assert 0.0 < half[4] < options.paper_fixed_part[4]  # half the way is quicker


def test_start_fraction_never_hangs_the_box_below_the_lower_end() -> None:
    """The tip's height is not linear in the joints, so the line can dip: the rope is shortened there."""
    base = EnvOptions.create(**RANDOM)
    rng = np.random.default_rng(0)
    worst = math.inf
    for k in range(60):
        seed = int(rng.integers(2**31))
        full = draw_episode(np.random.default_rng(seed), base)
        ends = [full.start_pose, full.target_pose]
        lowest = min(float(_hanging_com(p, base.crane_params, full.load)[2]) for p in ends)
        for alpha in (0.1, 0.3, 0.5, 0.7, 0.9):
            moved = draw_episode(
                np.random.default_rng(seed), EnvOptions.create(**RANDOM, start_fraction=alpha)
            )
            z = float(_hanging_com(moved.start_pose, base.crane_params, moved.load)[2])
            worst = min(worst, z - lowest)
    assert worst >= -1e-9


@pytest.mark.parametrize("env_id", IDS)
def test_start_pose_starts_there_with_the_drawn_target(env_id: str) -> None:
    pose = (0.5, 12.0, math.radians(40.0), 6.0)
    env = gym.make(env_id)
    _, plain = env.reset(seed=1005)
    _, moved = env.reset(seed=1005, options={"start_pose": pose})
    np.testing.assert_array_equal(moved["target"], plain["target"])
    np.testing.assert_allclose(env.unwrapped.episode.start_pose, pose)
    assert moved["time_bound"] != plain["time_bound"]


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"start_pose": (0.0, 10.0, 1.0)}, "start_pose"),
        ({"start_pose": (0.0, 10.0, math.nan, 5.0)}, "start_pose"),
        ({"start_pose": "here"}, "start_pose"),
        ({"start_pose": (0.0, 10.0, 1.0, 1000.0)}, "start_pose"),  # beyond the winch's limit
        ({"start_pose": (0.0, 8.0, math.radians(75.0), 40.0)}, "start_pose"),  # into the ground, if in limits
        ({"start_fraction": 1.5}, "start_fraction"),
        ({"start_fraction": -0.1}, "start_fraction"),
        ({"start_fraction": "half"}, "start_fraction"),
        ({"start_pose": (0.0, 10.0, 1.0, 5.0), "start_fraction": 0.5}, "start_pose"),
    ],
)
def test_a_bad_start_is_refused_by_name_and_changes_nothing(options: dict, match: str) -> None:
    env, fresh = gym.make("CraneWindPickPlace-v0"), gym.make("CraneWindPickPlace-v0")
    env.reset(seed=1006)
    fresh.reset(seed=1006)
    with pytest.raises(ValueError, match=match):
        env.reset(options=options)
    np.testing.assert_array_equal(env.reset()[0], fresh.reset()[0])  # the generator did not move


def test_the_constructor_takes_the_start_options_too() -> None:
    env = gym.make("CraneWind-v0", start_fraction=0.0)
    _, info = env.reset(seed=1007)
    assert info["position_error"] < 1e-6
    with pytest.raises(ValueError, match="start_fraction"):
        gym.make("CraneWind-v0", start_fraction=2.0)


def test_the_vector_env_takes_per_env_start_options_bit_for_bit_the_single_env() -> None:
    venv = CraneWindVectorEnv(2, num_threads=1, scenario="pick_and_place")
    obs, _ = venv.reset(seed=[1008, 1009], options=[{"start_fraction": 0.0}, {"start_fraction": 0.5}])
    for i, (seed, alpha) in enumerate(((1008, 0.0), (1009, 0.5))):
        single = gym.make("CraneWindPickPlace-v0", scenario="pick_and_place", randomize_load=False)
        o, _ = single.reset(seed=seed, options={"start_fraction": alpha})
        np.testing.assert_array_equal(obs[i], o)
