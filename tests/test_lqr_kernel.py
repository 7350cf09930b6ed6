"""The compiled LQR (agents.classical.lqr_kernel): a batch with auto-resets gives each episode's commands
bitwise as one controller alone (``LQRAgent``, the kernel with N = 1) on every track, and its gains
and observer model are the design module's (agents.classical.lqr_model) to 1e-9."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import crane_env  # noqa: F401  (registers the tracks)
from agents.classical.lqr import LQR_PRESETS, LQRAgent
from agents.classical.lqr_kernel import BatchedLQR
from agents.classical.lqr_model import (
    discrete_observer_model,
    lqr_gain,
    rocking_lqr_gain,
    sway_omega2,
)
from crane_env import LoadParams
from crane_env.envs.tracks import TRACKS


@pytest.mark.parametrize("name", ["lqr", "lqr_fast", "lqr_pendulum"])
def test_a_batch_gives_each_episode_the_commands_of_one_controller_alone_on_every_track(name: str) -> None:
    """One controller per track in one batch, each episode of its own length and auto-reset with the
    next seed (``reset(mask)``), driven by the lone controllers' actions. Selection seed 1003 on the noisy
    track is an episode in which the box turns and the filter switches heading (test_classical)."""
    # staggered, so the batch resets one controller at a time; the noisy box turns at step 220-263
    lengths = [230, 170, 330, 260]
    envs = [gym.make(t.id, max_episode_steps=n) for t, n in zip(TRACKS, lengths, strict=True)]
    python = [LQRAgent.from_preset(name) for _ in envs]
    batch = BatchedLQR(LQR_PRESETS[name], len(envs))
    seeds = [1003] * len(envs)
    pairs: list[tuple[Any, dict[str, Any]]] = [env.reset(seed=1003) for env in envs]
    worst, switched, resets = 0.0, 0, 0
    for _ in range(420):
        actions = batch.act(np.stack([obs for obs, _ in pairs]))
        done = np.zeros(len(envs), dtype=bool)
        for i, (env, agent) in enumerate(zip(envs, python, strict=True)):
            obs, info = pairs[i]
            command = agent.act(obs, info)
            worst = max(worst, float(np.max(np.abs(agent.kernel.last_commands[0] - batch.last_commands[i]))))
            assert np.array_equal(command, actions[i])
            if agent.quarter_turn is not None:
                assert agent.quarter_turn == bool(batch.quarter_turn[i])
                switched += agent.quarter_turn
            obs, _, term, trunc, info = env.step(command)
            if term or trunc:
                seeds[i] += 1
                obs, info = env.reset(seed=seeds[i])
                agent.reset()
                done[i] = True
            pairs[i] = (obs, info)
        if done.any():
            batch.reset(done)
            resets += int(done.sum())
    assert resets >= len(envs) and switched > 0  # the checks covered resets and the turned heading
    assert worst == 0.0, worst  # the same code on each row: the same bits


def test_the_batched_kernel_reads_a_missing_anemometer_as_calm_air_and_refuses_what_it_cannot_run() -> None:
    env = gym.make("CraneWindStorm-v0", observe_wind=False)
    obs, info = env.reset(seed=1001)
    agent, batch = LQRAgent.from_preset("lqr"), BatchedLQR(LQR_PRESETS["lqr"], 1)
    for _ in range(40):
        command = agent.act(obs, info)
        assert np.array_equal(batch.act(obs[None]), command[None])
        obs, _, _, _, info = env.step(command)
    with pytest.raises(ValueError, match="obs"):
        batch.act(obs[None, :40])
    with pytest.raises(ValueError, match="obs"):
        batch.act(np.stack([obs, obs]))
    with pytest.raises(ValueError, match="num_envs"):
        BatchedLQR(LQR_PRESETS["lqr"], 0)
    with pytest.raises(ValueError, match="clock_rate"):
        batch.set_clock_rate(2.5)


def test_the_benchmark_runs_the_lqr_presets_batched_with_the_python_agents_results() -> None:
    """The runner's default loader steps lqr_fast as one compiled batch per chunk: every record is the
    Python agent's on the same episode. The commands agree to about 1e-13 before their float32 cast,
    and a command near 0 can round to the neighbouring float32, so the trajectories agree to rounding
    (the same steps, failures and successes; the rest to 1e-6; C to 0.1 mm after 25 s)."""
    from agents.benchmark.runner import run, run_episode

    kwargs = {"max_episode_steps": 250}
    tracks = list(TRACKS)
    batched = run(["lqr_fast"], tracks, [1003, 1004], workers=1, progress=False, env_kwargs=kwargs)
    assert [(r.track, r.seed) for r in batched] == [(t.name, s) for t in tracks for s in (1003, 1004)]
    for record in batched:
        track = next(t for t in tracks if t.name == record.track)
        env = gym.make(track.id, **kwargs)
        alone = run_episode(
            env, LQRAgent.from_preset("lqr_fast"), record.seed, track=track.name, agent_name="lqr_fast"
        )
        row, other = record.row(), alone.row()
        for key, value in row.items():
            if isinstance(value, float):
                assert value == pytest.approx(other[key], rel=1e-6, abs=1e-6, nan_ok=True), key
            else:
                assert value == other[key], key
        np.testing.assert_allclose(record.com, alone.com, atol=1e-4)  # m: a float32 step grows in 25 s


_LOADS = [
    LoadParams(),
    LoadParams(mass=2000.0, length=2.0, width=1.0, height=1.0, attach_height=0.5),
    LoadParams(attach_height=0.0),
]


@pytest.mark.parametrize("load", _LOADS)
def test_the_kernels_gains_and_observer_model_are_the_design_modules(load: LoadParams) -> None:
    """The kernel's structured-doubling Riccati solve and Padé zero-order hold against the design
    module's scipy ones (lqr_model): the double pendulum's gain per inertia axis, the slow mode's gain
    (on the compound pendulum's ω², as the kernel computes it) and the observer's (Φ, Γ), over rope
    lengths, damping and the five weight sets of the wind schedule."""
    from agents.classical import lqr_kernel as k

    config = LQR_PRESETS["lqr"]
    params = k.kernel_params(config)
    dt, g = config.crane.control_period, config.crane.gravity
    scalars = np.zeros(k._S_SIZE)
    jxx, jyy, _ = load.inertia
    scalars[k._S_MASS], scalars[k._S_ATT] = load.mass, load.attach_height
    scalars[k._S_JXX], scalars[k._S_JYY] = jxx, jyy
    h = float(load.attach_height)
    for i, j in enumerate((float(jyy), float(jxx), 0.5 * float(jxx + jyy))):
        scalars[k._S_STIFF + i] = float(load.mass) * g * h / j if h > 0 else 0.0
    checked = 0
    for rho in (2.0, 5.0, 12.34, 25.0):
        for damping in (0.0, 0.05):
            for level, weights in enumerate(k.weight_sets(params)):
                keys = np.full((k._GAIN_SLOTS, 5), -1, dtype=np.int64)
                table = np.zeros((k._GAIN_SLOTS, 7))
                slow = k._pendulum_row(params, scalars, keys, table, rho, damping, level)
                expected = lqr_gain(sway_omega2(rho, load, g), damping, dt, weights)
                np.testing.assert_allclose(slow, expected, rtol=1e-9, atol=1e-9)
                checked += 1
                if h == 0:
                    continue
                for axis in (0, 1, -1):
                    row = k._gain_row(params, scalars, keys, table, rho, damping, level, axis)
                    design = rocking_lqr_gain(
                        rho, load, damping, dt, weights, config.rocking, g, None if axis < 0 else axis
                    )
                    np.testing.assert_allclose(row, design, rtol=1e-9, atol=1e-9)
                    checked += 1
            for axis in (0, 1, -1):
                keys = np.full((k._OBS_SLOTS, 3), -1, dtype=np.int64)
                models = np.zeros((k._OBS_SLOTS, 5, 6))
                model = k._observer_row(params, scalars, keys, models, rho, damping, axis)
                phi, gamma = discrete_observer_model(rho, load, damping, dt, g, None if axis < 0 else axis)
                np.testing.assert_allclose(model[:, :5], phi, rtol=1e-9, atol=1e-12)
                np.testing.assert_allclose(model[:, 5], gamma, rtol=1e-9, atol=1e-12)
    assert checked >= 24  # every case ran, none skipped by mistake
