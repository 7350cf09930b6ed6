"""CraneWind-v0: registration, spaces, checkers, determinism, bad input, failures, the paper replay."""

from __future__ import annotations

import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest

import crane_env
from crane_env import CraneParams, paper_cycle, simulate
from crane_env.envs import CraneWindEnv
from crane_env.envs.contract import OBSERVATION
from crane_env.envs.episode import LOAD_RANGES
from crane_env.envs.task import S_Y
from crane_env.physics.dynamics import Y_CABLE_RATE

CALM = {"wind_speed": 0.0, "turbulence_intensity": 0.0, "gusts": False}


def _rollout(
    env: gym.Env, seed: int, steps: int, action_seed: int = 0
) -> tuple[np.ndarray, np.ndarray, list[dict]]:
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(action_seed)
    all_obs, rewards, infos = [obs], [], [info]
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(rng.uniform(-0.3, 0.3, 4).astype(np.float32))
        all_obs.append(obs)
        rewards.append(r)
        infos.append(info)
        if term or trunc:
            break
    return np.array(all_obs), np.array(rewards), infos


def _total_reward(env: CraneWindEnv, action: np.ndarray) -> float:
    env.reset(seed=0)
    total, done = 0.0, False
    while not done:
        _, r, term, trunc, _ = env.step(action)
        total += r
        done = term or trunc
    return total


def test_registered_on_import() -> None:
    env = gym.make("CraneWind-v0")
    assert isinstance(env.unwrapped, CraneWindEnv) and env.spec.max_episode_steps == 900
    assert isinstance(gym.make("crane_env:CraneWind-v0").unwrapped, CraneWindEnv)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
    assert (
        env.observation_space.shape == (OBSERVATION.size,) == (44,)
        and env.observation_space.dtype == np.float32
    )
    assert gym.make("CraneWind-v0", observe_wind=False).observation_space.shape == (42,)


def test_gymnasium_and_sb3_checkers_pass_without_warnings() -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make("CraneWind-v0").unwrapped)
        check_env(gym.make("CraneWind-v0", render_mode="rgb_array").unwrapped)
        sb3_check_env(CraneWindEnv(), warn=True)


def test_same_seed_same_trajectory_bitwise() -> None:
    a_obs, a_rew, a_inf = _rollout(gym.make("CraneWind-v0"), seed=3, steps=200)
    b_obs, b_rew, b_inf = _rollout(gym.make("CraneWind-v0"), seed=3, steps=200)
    assert np.array_equal(a_obs, b_obs) and np.array_equal(a_rew, b_rew)
    assert all(np.array_equal(x["load_com"], y["load_com"]) for x, y in zip(a_inf, b_inf))
    c_obs, _, _ = _rollout(gym.make("CraneWind-v0"), seed=4, steps=200)
    assert not np.array_equal(a_obs[: len(c_obs)], c_obs[: len(a_obs)])


def test_reset_without_seed_continues_the_generator() -> None:
    env = CraneWindEnv()
    env.reset(seed=5)
    w1 = env.episode.wind.mean_speed
    env.reset()
    assert env.episode.wind.mean_speed != w1
    again = CraneWindEnv()
    again.reset(seed=5)
    again.reset()
    assert again.episode.wind.mean_speed == env.episode.wind.mean_speed


def test_pickles_mid_episode() -> None:
    env = CraneWindEnv(scenario="random")
    env.reset(seed=11)
    for _ in range(30):
        env.step(np.full(4, 0.4, np.float32))
    clone = pickle.loads(pickle.dumps(env))
    a = np.array([0.2, -0.5, 0.3, 0.1], np.float32)
    for _ in range(30):
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = clone.step(a)
        assert np.array_equal(o1, o2) and r1 == r2


def test_subproc_vec_env_works() -> None:
    from stable_baselines3.common.vec_env import SubprocVecEnv

    # "crane_env:" makes the fresh interpreter import the package, which registers the id
    venv = SubprocVecEnv([lambda: gym.make("crane_env:CraneWind-v0") for _ in range(2)], start_method="spawn")
    try:
        venv.seed(0)
        obs = venv.reset()
        assert obs.shape == (2, OBSERVATION.size)
        obs, rewards, _dones, infos = venv.step(np.zeros((2, 4), np.float32))
        assert obs.shape == (2, OBSERVATION.size) and np.all(np.isfinite(rewards)) and len(infos) == 2
    finally:
        venv.close()


def test_nan_action_raises_and_leaves_the_state_alone() -> None:
    env, ref = CraneWindEnv(), CraneWindEnv()
    env.reset(seed=1)
    ref.reset(seed=1)
    for bad in (np.array([np.nan, 0, 0, 0]), np.array([0, np.inf, 0, 0]), np.array([0, 0, 0, -np.inf])):
        with pytest.raises(ValueError, match="^action"):
            env.step(bad)
    a = np.array([0.5, 0.5, -0.5, 0.5], np.float32)
    assert np.array_equal(env.step(a)[0], ref.step(a)[0])


def test_out_of_range_actions_are_clipped() -> None:
    env, ref = CraneWindEnv(), CraneWindEnv()
    env.reset(seed=2)
    ref.reset(seed=2)
    for _ in range(10):
        o1, *_ = env.step(np.array([5.0, -3.0, 2.0, 1.5]))
        o2, *_ = ref.step(np.array([1.0, -1.0, 1.0, 1.0]))
    assert np.array_equal(o1, o2)


def test_info_and_observation_agree() -> None:
    env = CraneWindEnv()
    obs, info = env.reset(seed=0)
    for _ in range(50):
        obs, reward, _, _, info = env.step(np.array([1.0, 0.0, 0.0, 0.0], np.float32))
    keys = {
        "time",
        "joints",
        "joint_velocities",
        "tip",
        "attachment",
        "load_com",
        "load_velocity",
        "bryant",
        "omega",
        "sway_angle",
        "cable_tension",
        "wind_velocity",
        "wind_force",
        "effective_area",
        "target",
        "position_error",
        "reward_terms",
        "failure",
    }
    assert keys <= set(info)
    assert info["time"] == pytest.approx(5.0)
    np.testing.assert_allclose(
        obs[OBSERVATION.slice("com_error")], info["load_com"] - info["target"], rtol=1e-6, atol=1e-6
    )
    assert info["position_error"] == pytest.approx(np.linalg.norm(info["load_com"] - info["target"]))
    assert reward == pytest.approx(sum(info["reward_terms"].values()))
    assert info["reward_terms"]["position"] == pytest.approx(-0.1 * info["position_error"])
    assert info["reward_terms"]["sway"] == pytest.approx(-2.0 * info["sway_angle"] ** 2)
    d = info["position_error"]
    assert info["reward_terms"]["precision"] == pytest.approx(-(1 - math.exp(-((d / 0.25) ** 2))))
    assert info["reward_terms"]["failure"] == 0.0
    np.testing.assert_allclose(
        np.linalg.norm(info["attachment"] - info["tip"]), info["joints"][3], rtol=1e-12
    )
    assert info["cable_tension"] > 0 and info["failure"] is None
    # obs carries the anemometer reading; the wind at the tip and at the load are the same air without shear
    np.testing.assert_allclose(obs[OBSERVATION.slice("anemometer")], info["anemometer"][:2], rtol=1e-6)
    # info arrays are private copies: a later step does not change them
    com = info["load_com"].copy()
    env.step(np.zeros(4))
    assert np.array_equal(info["load_com"], com)


def test_the_env_steps_the_same_wind_process_as_sample_wind_series() -> None:
    """The wind the env applies is the physics.wind process with the episode's mean wind and stream
    seeds, period by period, gusts included; switching gusts off leaves its turbulence unchanged."""
    from crane_env.physics.wind import WindParams, wind_parameters, wind_series

    env = CraneWindEnv(wind_speed=12.0)
    winds, anemometer = [], []
    _, info = env.reset(seed=5)
    anemometer.append(info["anemometer"])
    ep = env.episode
    for _ in range(899):
        _, _, term, trunc, info = env.step(np.zeros(4, np.float32))
        assert not (term or trunc)
        winds.append(info["wind_velocity"])
        anemometer.append(info["anemometer"])
    params = ep.wind
    expected = wind_series(wind_parameters(params, 0.1), ep.streams.copy(), 900)
    # no shear by default: the load and the tip feel the reference-height wind
    assert np.array_equal(np.array(winds), expected[:899])
    assert np.array_equal(np.array(anemometer), expected)
    assert np.std(np.array(winds)[:, 2]) > 0.1  # turbulence is on

    no_gusts = wind_series(
        wind_parameters(WindParams(**{**params.__dict__, "gusts": False}), 0.1), ep.streams.copy(), 900
    )
    c, s = math.cos(params.mean_direction), math.sin(params.mean_direction)
    along = lambda w: w[:, 0] * c + w[:, 1] * s
    cross = lambda w: -w[:, 0] * s + w[:, 1] * c
    assert np.abs(along(expected) - along(no_gusts)).max() > 1.0  # this episode has a gust
    np.testing.assert_allclose(cross(no_gusts), cross(expected), atol=1e-12)
    np.testing.assert_array_equal(no_gusts[:, 2], expected[:, 2])


def test_paper_target_and_start() -> None:
    env = CraneWindEnv(**CALM)
    obs, info = env.reset(seed=0)
    load = env.episode.load
    np.testing.assert_allclose(info["load_com"], info["tip"] - [0, 0, 5.0 + load.attach_height], atol=1e-12)
    end = env.episode.target_pose
    np.testing.assert_allclose(end, [3.51, 13.51, math.radians(60) - 0.702, 10.265], atol=1e-9)
    assert np.all(obs[OBSERVATION.slice("joint_rates")] == 0) and info["sway_angle"] == 0.0


def test_replaying_the_paper_cycle_matches_the_accurate_solver() -> None:
    """Turbulence off, gusts off, 20 m/s along x: the env's 900 steps end within 2 mm of DOP853."""
    env = CraneWindEnv(wind_speed=20.0, wind_direction=0.0, turbulence_intensity=0.0, gusts=False)
    env.reset(seed=0)
    coms = []
    for action in paper_cycle():
        _, _, term, trunc, info = env.step(action.astype(np.float32))
        coms.append(info["load_com"])
        assert not term
    assert trunc
    ref = simulate(paper_cycle(), duration=90.0, wind_speed=20.0, wind_direction=0.0, method="accurate")
    err = np.linalg.norm(np.array(coms) - ref.com[1:], axis=1)
    assert err[-1] < 2e-3 and err.max() < 2e-3, f"final {err[-1]:.2e} m, max {err.max():.2e} m"
    np.testing.assert_allclose(info["joints"], ref.joints[-1], atol=1e-12)
    # the env steps exactly simulate()'s fixed-step core: one numba integrator, not a second copy
    fixed = simulate(paper_cycle(), duration=90.0, wind_speed=20.0, wind_direction=0.0, method="dp5")
    np.testing.assert_allclose(np.array(coms), fixed.com[1:], rtol=0, atol=1e-12)


def test_truncation_at_the_time_limit() -> None:
    env = gym.make("CraneWind-v0", **CALM)
    env.reset(seed=0)
    for k in range(900):
        obs, _, term, trunc, info = env.step(np.zeros(4, np.float32))
        assert not term and trunc == (k == 899)
    assert obs[OBSERVATION.index("time_left")] == 0.0 and info["time"] == pytest.approx(90.0)


def test_load_touching_the_ground_terminates() -> None:
    env = CraneWindEnv(**CALM)
    env.reset(seed=0)
    for _ in range(200):
        _, _, term, _, info = env.step(np.array([0, 0, 0, 1.0], np.float32))  # pay out
        if term:
            break
    assert term and info["failure"] == "ground"
    # the box's bottom face (1 m below C) reached the ground: C had come down to about 1 m
    assert info["load_com"][2] == pytest.approx(1.0, abs=0.03)
    steps_left = 900 - round(info["time"] / 0.1)
    assert info["reward_terms"]["failure"] == pytest.approx(-5.0 * steps_left)
    # crashing early earns less than idling through the whole episode
    crash = _total_reward(CraneWindEnv(**CALM), np.array([0, 0, 0, 1.0], np.float32))
    idle = _total_reward(CraneWindEnv(**CALM), np.zeros(4, np.float32))
    assert crash < idle < 0


def test_large_sway_terminates() -> None:
    fast = CraneParams(max_speeds=(1.5, 0.18, 0.036, 0.27), ramp_time=0.1)
    env = CraneWindEnv(crane=fast, **CALM)
    env.reset(seed=0)
    for _ in range(100):
        _, _, term, _, info = env.step(np.array([1.0, 0, 0, 0], np.float32))
        if term:
            break
    assert term and info["failure"] == "sway" and info["sway_angle"] > math.radians(30)


def test_non_finite_state_ends_the_episode() -> None:
    env = CraneWindEnv()
    env.reset(seed=0)
    env.episode.state[S_Y + Y_CABLE_RATE] = np.nan  # corrupt ξ̇ (as a diverging model would)
    obs, reward, term, _trunc, info = env.step(np.zeros(4, np.float32))
    assert term and info["failure"] == "non_finite"
    assert np.all(np.isfinite(obs)) and math.isfinite(reward)


def test_reset_options_override_one_episode() -> None:
    env = CraneWindEnv(wind_speed=15.0)
    _, info = env.reset(seed=0, options=CALM)
    assert np.all(info["wind_velocity"] == 0)
    _, info = env.reset(seed=0)
    assert np.linalg.norm(info["wind_velocity"]) > 5
    env.reset(seed=0, options={"wind_speed": (3.0, 4.0), "wind_direction": 1.0})
    assert 3.0 <= env.episode.wind.mean_speed <= 4.0 and env.episode.wind.mean_direction == 1.0
    with pytest.raises(ValueError, match="^options"):
        env.reset(options={"mass": 1.0})
    with pytest.raises(ValueError, match="^wind_speed"):
        env.reset(options={"wind_speed": -1.0})


def test_random_scenario_draws_reachable_poses() -> None:
    env = CraneWindEnv(scenario="random", **CALM)
    targets = []
    for seed in range(20):
        _, info = env.reset(seed=seed)
        ep = env.episode
        lim = env.options.crane.limits
        for pose in (ep.start_pose, ep.target_pose):
            assert np.all(pose[1:] >= lim[1:, 0]) and np.all(pose[1:] <= lim[1:, 1])
        assert info["load_com"][2] - ep.load.height / 2 >= 0.5 and ep.target[2] - ep.load.height / 2 >= 0.5
        targets.append(ep.target)
    assert len({tuple(np.round(t, 6)) for t in targets}) == 20


def test_randomized_load() -> None:
    env = CraneWindEnv(randomize_load=True)
    masses = []
    for seed in range(10):
        env.reset(seed=seed)
        load = env.episode.load
        assert LOAD_RANGES["mass"][0] <= load.mass <= LOAD_RANGES["mass"][1]
        assert load.attach_height == pytest.approx(load.height / 2)
        masses.append(load.mass)
    assert np.ptp(masses) > 1000


def test_fixed_area_and_absolute_wind_options() -> None:
    env = CraneWindEnv(
        effective_area="fixed", wind_speed=10.0, wind_direction=0.0, turbulence_intensity=0.0, gusts=False
    )
    env.reset(seed=0)
    for _ in range(30):
        _, _, _, _, info = env.step(np.array([1.0, 0, 0, 0], np.float32))
    assert info["effective_area"] == pytest.approx(1.5 * 2.0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"scenario": "moon"}, "scenario"),
        ({"wind_speed": -1.0}, "wind_speed"),
        ({"wind_speed": (10.0, 5.0)}, "wind_speed"),
        ({"wind_direction": float("nan")}, "wind_direction"),
        ({"turbulence_intensity": 2.0}, "turbulence_intensity"),
        ({"effective_area": "huge"}, "effective_area"),
        ({"gusts": "yes"}, "gusts"),
        ({"load": 7000}, "load"),
        ({"crane": "big"}, "crane"),
        ({"render_mode": "ascii"}, "render_mode"),
        ({"reward_weights": {"speed": 1.0}}, "reward_weights"),
        ({"reward_weights": {"sway": -1.0}}, "reward_weights"),
        ({"reward_weights": {"precision_scale": 0.0}}, "reward_weights"),
        ({"max_episode_steps": 0}, "max_episode_steps"),
    ],
)
def test_bad_arguments_raise_naming_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=f"^{field}"):
        CraneWindEnv(**kwargs)


def test_observations_stay_finite_under_random_play() -> None:
    env = CraneWindEnv(scenario="random", randomize_load=True)
    for seed in range(3):
        obs, _, _ = _rollout(env, seed=seed, steps=900, action_seed=seed)
        assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs[-1])


def test_package_exports() -> None:
    assert crane_env.envs.CraneWindEnv is CraneWindEnv
