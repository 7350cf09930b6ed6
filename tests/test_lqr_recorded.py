"""``LQRAgent`` acts as recorded: its actions on every track, for the shipped designs, against the
recording in ``tests/data/lqr_actions.npz`` (``tests/data/record_lqr_actions.py``). Each episode is
driven by the recorded actions, so the agent sees the recorded observations; a change to the
controller's arithmetic shows as a changed action."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import crane_env  # noqa: F401  (registers the tracks)
from agents.classical.lqr import LQRAgent
from crane_env.envs.tracks import TRACKS

RECORDING = Path(__file__).parent / "data" / "lqr_actions.npz"
SEED = 1003  # a selection seed; on the noisy track the box turns and the filter switches heading


@pytest.mark.parametrize("preset", ["lqr", "lqr_fast", "lqr_pendulum"])
def test_lqr_agent_gives_the_recorded_actions_on_every_track(preset: str) -> None:
    recorded = np.load(RECORDING)
    for track in TRACKS:
        actions = recorded[f"{preset}/{track.name}/{SEED}"]
        assert len(actions) >= 200, track.name  # the recording covers the moves, not a stub
        env = gym.make(track.id, max_episode_steps=len(actions))
        agent = LQRAgent.from_preset(preset)
        obs, info = env.reset(seed=SEED)
        for step, expected in enumerate(actions):
            action = agent.act(obs, info)
            # float32 actions: a float64 command equal to 1e-13 may round to the neighbouring float32
            np.testing.assert_allclose(action, expected, rtol=0, atol=1e-6, err_msg=f"{track.name} {step}")
            obs, _, _, _, info = env.step(expected)
