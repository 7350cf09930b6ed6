"""Property-based tests (hypothesis) over the valid parameter space of the environments (issue #13).

For any valid options and any actions, including ±1, values far outside [−1, 1] and sudden reversals:
nothing is raised except the documented errors (a ``ValueError`` naming the field at construction,
for the combinations validation refuses; a ``ValueError`` for a NaN action, which changes nothing);
observations are finite and in the observation space; rewards are finite; info values are finite
unless the failure is ``"non_finite"``; and every early end is named by a failure of
:data:`crane_env.physics.failures.FAILURE_NAMES`. ``benchmarks/fuzz_env.py`` runs the large campaign.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import fields
from typing import Any

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.strategies import DrawFn, composite

from crane_env import LoadParams
from crane_env.envs.contract import unbatch_info
from crane_env.envs.crane_wind import CraneWindEnv
from crane_env.envs.crane_wind_vector import CraneWindVectorEnv
from crane_env.envs.episode import DEFAULT_REWARD_WEIGHTS, EnvOptions
from crane_env.envs.sensors import SensorParams
from crane_env.physics.failures import FAILURE_NAMES
from crane_env.physics.wind import WindParams

FAILURES = {name for name in FAILURE_NAMES.values() if name is not None}
#: The fields a refusal at construction may name (its message starts with one of them).
OPTION_FIELDS = {f.name for f in fields(EnvOptions)}

FUZZ = settings(
    max_examples=100,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

reals = st.floats  # every strategy below draws finite values: validation refuses the others


@composite
def wind_speeds(draw: DrawFn) -> float | tuple[float, float]:
    if draw(st.booleans()):
        return draw(reals(0.0, 60.0))
    a, b = sorted(draw(st.tuples(reals(0.0, 60.0), reals(0.0, 60.0))))
    return (a, b)


@composite
def loads(draw: DrawFn) -> LoadParams:
    height = draw(reals(0.2, 6.0))
    return LoadParams(
        mass=draw(reals(50.0, 40_000.0)),
        length=draw(reals(0.2, 8.0)),
        width=draw(reals(0.2, 6.0)),
        height=height,
        drag_coefficient=draw(reals(0.0, 3.0)),
        attach_height=draw(reals(0.0, 1.0)) * height / 2,
    )


@composite
def reward_weights(draw: DrawFn) -> dict[str, float] | None:
    if draw(st.booleans()):
        return None
    keys = draw(st.sets(st.sampled_from(sorted(DEFAULT_REWARD_WEIGHTS)), max_size=4))
    return {k: draw(reals(1e-3 if k == "precision_scale" else 0.0, 50.0)) for k in keys}


@composite
def wind_templates(draw: DrawFn) -> WindParams | None:
    if draw(st.booleans()):
        return None
    lo = draw(reals(0.0, 4.0))
    return WindParams(
        length_scales=(draw(reals(1.0, 300.0)), draw(reals(1.0, 100.0)), draw(reals(0.5, 30.0))),
        gust_rate=draw(reals(0.0, 1.0)),
        gust_factor=(lo, lo + draw(reals(0.0, 3.0))),
        gust_duration=draw(reals(0.5, 30.0)),
        reference_height=draw(reals(1.0, 50.0)),
        shear_exponent=draw(reals(0.0, 0.5)),
    )


@composite
def sensors(draw: DrawFn) -> SensorParams | str | None:
    kind = draw(st.sampled_from(["none", "realistic", "custom"]))
    if kind == "none":
        return None
    if kind == "realistic":
        return "realistic"
    return SensorParams(
        joint_angle_sigma=draw(reals(0.0, 0.05)),
        joint_length_sigma=draw(reals(0.0, 0.05)),
        rope_angle_sigma=draw(reals(0.0, 0.1)),
        rope_angle_latency=0.1 * draw(st.integers(0, 10)),
        anemometer_sigma=draw(reals(0.0, 5.0)),
        anemometer_window=0.1 * draw(st.integers(1, 20)),
        dead_time=0.1 * draw(st.integers(0, 10)),
    )


@composite
def env_kwargs(draw: DrawFn) -> dict[str, Any]:
    return {
        "scenario": draw(st.sampled_from(["paper", "pick_and_place", "random"])),
        "wind_speed": draw(wind_speeds()),
        "wind_direction": draw(st.none() | reals(-1e3, 1e3)),
        "turbulence_intensity": draw(reals(0.0, 1.0)),
        "gusts": draw(st.booleans()),
        "relative_wind": draw(st.booleans()),
        "effective_area": draw(st.sampled_from(["variable", "fixed"])),
        "randomize_load": draw(st.booleans()),
        "load": draw(st.none() | loads()),
        "observe_wind": draw(st.booleans()),
        "max_episode_steps": draw(st.integers(1, 60)),
        "max_sway": draw(reals(0.01, math.pi / 2 - 0.01)),
        "reward_weights": draw(reward_weights()),
        "wind": draw(wind_templates()),
        "substeps": draw(st.integers(1, 3)),
        "sensors": draw(sensors()),
    }


#: How a run's actions are drawn (the fuzz campaign uses the same kinds).
ACTION_KINDS = ("uniform", "bang_bang", "out_of_range", "reversals", "extreme")


def actions_for(kind: str, rng: np.random.Generator, n: int, shape: tuple[int, ...] = (4,)) -> np.ndarray:
    """``n`` actions of ``shape``: uniform in [−1, 1], ±1, uniform in [−5, 5], ±1 reversing every few
    steps, or finite float32 extremes (±3.4e38, ±1e6, 0)."""
    size = (n, *shape)
    if kind == "uniform":
        return rng.uniform(-1, 1, size)
    if kind == "bang_bang":
        return rng.choice([-1.0, 1.0], size)
    if kind == "out_of_range":
        return rng.uniform(-5, 5, size)
    if kind == "reversals":
        sign = np.where((np.arange(n) // rng.integers(1, 6)) % 2 == 0, 1.0, -1.0)
        return sign.reshape((n,) + (1,) * len(shape)) * rng.choice([-1.0, 1.0], (1, *shape))
    big = float(np.finfo(np.float32).max)
    return rng.choice([-big, big, -1e6, 1e6, 0.0, -1.0, 1.0], size)


def _numbers(info: dict[str, Any]) -> list[np.ndarray]:
    out = []
    for key, value in info.items():
        if key in ("failure", "final_obs", "final_info") or key.startswith("_"):
            continue
        if isinstance(value, dict):
            out += _numbers(value)
        else:
            out.append(np.asarray(value, dtype=np.float64))
    return out


#: Failures after which info may hold NaN: "non_finite", when the state was already non-finite at the
#: step's start (any other failing step reports the last state inside the model; the fuzzing found
#: NaN info after "sway_limit" and, rarely, "slack_rope" ends before that was so)
NAN_INFO_FAILURES = {"non_finite"}


def check_info(info: dict[str, Any], failure: Any) -> None:
    assert failure is None or failure in FAILURES, failure
    if failure not in NAN_INFO_FAILURES:
        for value in _numbers(info):
            assert np.all(np.isfinite(value)), info


def make_or_refused(cls: type, **kwargs: Any) -> Any:
    """The environment, or None for a combination validation refuses (a ValueError naming a field)."""
    try:
        return cls(**kwargs)
    except ValueError as e:
        field = str(e).split(":")[0].split(".")[0]
        assert field in OPTION_FIELDS, f"a refusal must name the field: {e}"
        event(f"refused: {field}")
        return None


@FUZZ
@given(
    kwargs=env_kwargs(), kind=st.sampled_from(ACTION_KINDS), seed=st.integers(0, 2**32 - 1), nan=st.booleans()
)
def test_any_valid_configuration_runs_cleanly(
    kwargs: dict[str, Any], kind: str, seed: int, nan: bool
) -> None:
    env = make_or_refused(CraneWindEnv, **kwargs)
    if env is None:
        return
    rng = np.random.default_rng(seed)
    steps = env.options.max_episode_steps
    obs, info = env.reset(seed=seed)
    assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
    start_failure = info["failure"]
    check_info(info, start_failure)
    actions = actions_for(kind, rng, steps).astype(np.float32)
    for k, action in enumerate(actions):
        if nan and k == steps // 2:  # a NaN action is refused and changes nothing
            state = env.episode.state.copy()
            with pytest.raises(ValueError, match="^action"):
                env.step(np.array([0.0, math.nan, 0.0, 0.0], np.float32))
            assert np.array_equal(env.episode.state, state, equal_nan=True)
        obs, reward, terminated, truncated, info = env.step(action)
        assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs), obs
        assert isinstance(reward, float) and math.isfinite(reward)
        check_info(info, info["failure"])
        assert terminated == (info["failure"] is not None)  # every early end is named
        if k == 0 and start_failure is not None:  # an invalid start ends on the first step, named
            assert terminated and info["failure"] == start_failure
        if terminated or truncated:
            assert truncated == (not terminated and k + 1 == steps)
            event(f"ended: {info['failure'] or 'truncated'}")
            break
    else:
        pytest.fail("the episode outlived max_episode_steps")
    with warnings.catch_warnings():  # stepping after the end warns and changes nothing
        warnings.simplefilter("ignore")
        after = env.step(actions[0])
    assert after[1] == 0.0 and np.array_equal(after[0], obs)


@FUZZ
@given(
    kwargs=env_kwargs(),
    num_envs=st.integers(1, 4),
    same_step=st.booleans(),
    kind=st.sampled_from(ACTION_KINDS),
    seed=st.integers(0, 2**32 - 1),
)
def test_any_valid_configuration_runs_cleanly_in_the_vector_env(
    kwargs: dict[str, Any], num_envs: int, same_step: bool, kind: str, seed: int
) -> None:
    kwargs["max_episode_steps"] = min(kwargs["max_episode_steps"], 20)  # so that autoresets happen
    mode = AutoresetMode.SAME_STEP if same_step else AutoresetMode.NEXT_STEP
    venv = make_or_refused(CraneWindVectorEnv, num_envs=num_envs, autoreset_mode=mode, **kwargs)
    if venv is None:
        return
    rng = np.random.default_rng(seed)
    obs, infos = venv.reset(seed=seed)
    assert np.all(np.isfinite(obs)) and venv.observation_space.contains(obs)
    space = venv.single_observation_space
    starts_invalid = np.array([f is not None for f in infos["failure"]])
    episode_steps = np.zeros(num_envs, dtype=int)
    prev_done = np.zeros(num_envs, dtype=bool)
    for action in actions_for(kind, rng, 40, (num_envs, 4)):
        obs, rewards, terminated, truncated, infos = venv.step(action)
        assert np.all(np.isfinite(rewards))
        done = terminated | truncated
        for i in range(num_envs):
            if not same_step and prev_done[i]:  # this step reset it: the new episode's first info
                episode_steps[i], starts_invalid[i] = 0, infos["failure"][i] is not None
                assert not done[i] and rewards[i] == 0.0
            else:
                episode_steps[i] += 1
            info = unbatch_info(infos["final_info"], i) if same_step and done[i] else unbatch_info(infos, i)
            # every early end is named
            assert terminated[i] == (episode_steps[i] > 0 and info["failure"] is not None), info
            if episode_steps[i] == 1 and starts_invalid[i]:  # an invalid start ends on its first step
                assert terminated[i]
            row = infos["final_obs"][i] if same_step and done[i] else obs[i]
            assert np.all(np.isfinite(row)) and space.contains(row), row
            check_info(info, info["failure"])
            if terminated[i]:
                event(f"ended: {info['failure']}")
            if same_step and done[i]:  # reset in this step: the top-level info is the new episode's
                episode_steps[i], starts_invalid[i] = 0, infos["failure"][i] is not None
                assert np.all(np.isfinite(obs[i])) and space.contains(obs[i])
                check_info(unbatch_info(infos, i), infos["failure"][i])
        prev_done = done
    venv.close()


# a strong updraft on a 50 kg load slackens the rope at t = 0 (found by the fuzz test above)
INVALID_START = {
    "wind_speed": 25.0,
    "turbulence_intensity": 1.0,
    "gusts": False,
    "relative_wind": False,
    "load": LoadParams(mass=50.0, length=1.0, width=1.0, height=1.0, drag_coefficient=1.0, attach_height=0.0),
    "wind": WindParams(length_scales=(1.0, 1.0, 1.0), reference_height=1.0),
}


def test_vector_invalid_start_observation() -> None:
    """The step that ends an invalid initial state returns what the single env returns: the reset's
    observation and measurements (in bounds, finite), not an uninitialised row."""
    single = CraneWindEnv(**INVALID_START)
    obs0, info0 = single.reset(seed=2)
    assert info0["failure"] == "slack_rope"
    obs1, *_, info1 = single.step(np.zeros(4, np.float32))
    assert np.array_equal(obs1, obs0) and info1["time"] == info0["time"]  # holds for the single env
    venv = CraneWindVectorEnv(1, **INVALID_START)
    venv.reset(seed=2)
    obs, _, terminated, _, infos = venv.step(np.zeros((1, 4)))
    assert terminated[0] and infos["failure"][0] == "slack_rope"
    assert np.array_equal(obs[0], obs1) and infos["time"][0] == info1["time"]


# a 50 kg box in a 32 m/s gale with the winch still: reset(seed=45) swings past 85° on the 11th step
SWAY_LIMIT = {**INVALID_START, "wind_speed": 32.0, "wind": None, "max_sway": 1.5}


def test_sway_limit_info_is_finite() -> None:
    env = CraneWindEnv(**SWAY_LIMIT)
    env.reset(seed=45)
    for _ in range(11):
        obs, reward, terminated, _, info = env.step(np.zeros(4, np.float32))
    assert terminated and info["failure"] == "sway_limit"
    assert np.all(np.isfinite(obs)) and math.isfinite(reward)  # these hold
    check_info(info, None)  # was NaN in attachment, load_com, load_velocity, tension, position error
