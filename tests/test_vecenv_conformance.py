"""The native batches against SB3's VecEnv API and against the single env: the SB3 adapter answers
``env_method``, ``get_attr``, ``set_attr``, ``env_is_wrapped`` and ``seed`` as DummyVecEnv over the
single env does (indices and all), the mixture batch calls its autoreset hook as the track batch does,
and the vector envs refuse a seed the single env refuses, naming ``seed``, before anything changes."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from crane_env.envs import CraneWindEnv
from crane_env.envs.crane_wind_vector import CraneWindVectorEnv
from crane_env.envs.mixture import TrackMixtureEnv
from crane_env.envs.mixture_vector import TrackMixtureVectorEnv
from crane_env.envs.sb3 import CraneWindSB3VecEnv
from crane_env.envs.tracks import track

N = 3


def _pair(env_id: str) -> tuple[Any, Any]:
    """(the adapter, DummyVecEnv over N single envs) of ``env_id``."""
    if env_id == "CraneWindMixture-v0":
        return CraneWindSB3VecEnv(N, env_id=env_id), DummyVecEnv([TrackMixtureEnv for _ in range(N)])
    kwargs = track(env_id).kwargs
    return (
        CraneWindSB3VecEnv(N, env_id=env_id),
        DummyVecEnv([lambda: CraneWindEnv(**kwargs) for _ in range(N)]),
    )


def _rng_states(venv: Any, indices: Any = None) -> list[Any]:
    return [rng.bit_generator.state for rng in venv.get_attr("np_random", indices)]


@pytest.mark.parametrize("env_id", ["CraneWind-v0", "CraneWindPickPlace-v0", "CraneWindMixture-v0"])
def test_the_adapter_answers_sb3s_calls_as_dummyvecenv(env_id: str) -> None:
    ours, theirs = _pair(env_id)
    assert ours.seed(5) == theirs.seed(5)
    np.testing.assert_array_equal(ours.reset(), theirs.reset())
    assert _rng_states(ours) == _rng_states(theirs)
    # one sub-environment reset, with a seed: only that one starts a new episode
    (obs_o, info_o), (obs_t, info_t) = (v.env_method("reset", seed=7, indices=[1])[0] for v in (ours, theirs))
    np.testing.assert_array_equal(obs_o, obs_t)
    assert info_o["time_bound"] == info_t["time_bound"]
    assert _rng_states(ours) == _rng_states(theirs)
    zeros = np.zeros((N, 4))
    np.testing.assert_array_equal(ours.step(zeros)[0], theirs.step(zeros)[0])
    # every sub-environment reset once by a call without indices (not N times)
    for (o, _), (t, _) in zip(ours.env_method("reset"), theirs.env_method("reset")):
        np.testing.assert_array_equal(o, t)
    assert _rng_states(ours) == _rng_states(theirs)
    for name in ("observation_space", "action_space", "observation_names", "render_mode"):
        assert ours.get_attr(name, [0, 2]) == theirs.get_attr(name, [0, 2]), name
    if env_id == "CraneWindMixture-v0":
        assert ours.get_attr("track") == theirs.get_attr("track")
    assert [o.config_array().tolist() for o in ours.get_attr("options", [2])] == [
        o.config_array().tolist() for o in theirs.get_attr("options", [2])
    ]
    # an attribute of one sub-environment's own
    for v in (ours, theirs):
        v.set_attr("tag", "first", indices=[0])
        v.set_attr("tag", "rest", indices=[1, 2])
    assert ours.get_attr("tag") == theirs.get_attr("tag") == ["first", "rest", "rest"]
    assert ours.env_is_wrapped(Monitor, [0, 1]) == theirs.env_is_wrapped(Monitor, [0, 1]) == [False, False]
    assert len(ours.env_method("render", indices=[0, 2])) == 2


def test_the_adapter_refuses_what_its_sub_environments_cannot_do_alone() -> None:
    venv = CraneWindSB3VecEnv(2)
    venv.reset()
    with pytest.raises(AttributeError, match="share 'render_mode'"):
        venv.set_attr("render_mode", "rgb_array", indices=[0])
    with pytest.raises(AttributeError, match="'step' cannot be called on one sub-environment"):
        venv.env_method("step", np.zeros(4), indices=[0])
    before = _rng_states(venv)
    with pytest.raises(ValueError, match="seed"):
        venv.env_method("reset", seed=-1, indices=[0])
    with pytest.raises(ValueError, match="wind_sped"):
        venv.env_method("reset", options={"wind_sped": 1.0}, indices=[0])
    assert _rng_states(venv) == before  # a refused call changes nothing
    with pytest.raises(IndexError, match="indices"):
        venv.get_attr("render_mode", indices=[5])


@pytest.mark.parametrize("batch", [CraneWindVectorEnv, TrackMixtureVectorEnv])
def test_both_native_batches_call_the_autoreset_hook(batch: type) -> None:
    env = batch(2, autoreset_mode="SameStep", max_episode_steps=3)
    calls: list[int] = []

    def hook(i: int) -> None:
        calls.append(i)

    env.autoreset_options = hook
    env.reset(seed=0)
    assert calls == []  # reset() never calls it
    for _ in range(3):
        env.step(np.zeros((2, 4)))
    assert sorted(calls) == [0, 1]  # both episodes ended at step 3 and restarted through the hook


def test_the_mixture_hooks_options_draw_the_next_episode() -> None:
    env = TrackMixtureVectorEnv(1, tracks=("paper",), autoreset_mode="SameStep", max_episode_steps=2)
    twin = TrackMixtureVectorEnv(1, tracks=("paper",), autoreset_mode="SameStep", max_episode_steps=2)
    calm = env.options.with_reset_options({"wind_speed": 0.0})
    env.autoreset_options = lambda i: calm
    for e in (env, twin):
        e.reset(seed=3)
        for _ in range(2):
            e.step(np.zeros((1, 4)))
    assert env.tracks == ("paper",)
    assert env._episodes[0] is not None and twin._episodes[0] is not None
    assert env._episodes[0].options is calm
    assert twin._episodes[0].options is not calm


BAD_SEEDS = [True, np.bool_(True), 1.5, "3", {"a": 1}, object()]


@pytest.mark.parametrize("batch", [CraneWindVectorEnv, TrackMixtureVectorEnv])
# ids without an address: pytest-xdist's workers must collect the same names
@pytest.mark.parametrize("seed", BAD_SEEDS, ids=lambda s: "object()" if type(s) is object else repr(s))
def test_the_vector_envs_refuse_a_seed_the_single_env_refuses(batch: type, seed: Any) -> None:
    env, twin = batch(2), batch(2)
    env.reset(seed=4)
    twin.reset(seed=4)
    with pytest.raises(ValueError, match="^seed"):
        env.reset(seed=seed)
    np.testing.assert_array_equal(env.reset()[0], twin.reset()[0])  # the refused call changed nothing
    if isinstance(seed, (bool, np.bool_, float)):  # as the single env does
        with pytest.raises(ValueError, match="seed"):
            CraneWindEnv().reset(seed=seed)
