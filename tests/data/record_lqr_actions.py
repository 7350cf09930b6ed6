"""Record ``LQRAgent``'s actions on every track into ``lqr_actions.npz`` (the file
``tests/test_lqr_facade.py`` checks the agent against).

The recording was made with the pure-Python controller that preceded the facade over the compiled
kernel, so the test holds today's agent to what that one did. Each episode is driven by the recorded
actions, so a replay sees the same observations whatever the agent under test commands.

    python tests/data/record_lqr_actions.py   # rewrites tests/data/lqr_actions.npz
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

import crane_env  # noqa: F401  (registers the tracks)
from agents.classical import lqr as lqr_module
from agents.classical.lqr import LQRAgent
from crane_env.envs.tracks import TRACKS

#: The designs, the selection seed (1003: the noisy track's box turns and the filter switches
#: heading) and the steps per episode.
PRESETS = ("lqr", "lqr_fast", "lqr_pendulum")
SEEDS = (1003,)
STEPS = 300
OUT = Path(__file__).with_name("lqr_actions.npz")


def record() -> dict[str, np.ndarray]:
    """``{preset/track/seed: actions}`` (float32 (STEPS, 4)) and ``.../commands`` (float64, before the
    float32 cast and the clip)."""
    raw: list[np.ndarray] = []
    original = lqr_module.check_action

    def spy(command: np.ndarray, size: int = 4) -> np.ndarray:
        raw.append(np.array(command, dtype=np.float64))
        return original(command, size)

    lqr_module.check_action = spy  # type: ignore[assignment]
    out: dict[str, np.ndarray] = {}
    try:
        for preset in PRESETS:
            for track in TRACKS:
                for seed in SEEDS:
                    env = gym.make(track.id, max_episode_steps=STEPS)
                    agent = LQRAgent.from_preset(preset)
                    obs, info = env.reset(seed=seed)
                    actions, raw[:] = [], []
                    for _ in range(STEPS):
                        action = agent.act(obs, info)
                        actions.append(action)
                        obs, _, term, trunc, info = env.step(action)
                        if term or trunc:
                            break
                    key = f"{preset}/{track.name}/{seed}"
                    out[key] = np.asarray(actions, dtype=np.float32)
                    out[key + "/commands"] = np.asarray(raw)
    finally:
        lqr_module.check_action = original  # type: ignore[assignment]
    return out


if __name__ == "__main__":
    np.savez_compressed(OUT, **record())
    print(OUT, OUT.stat().st_size, "bytes")
