"""``python -m agents.manual``: the keyboard's commands, the episode loop it drives (with scripted
keys), its strict metrics against the benchmark's, and usage errors before a window opens."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from inprocess import run_main

import crane_env  # noqa: F401  (registers the tracks)
from agents import manual
from agents.baselines import ZeroAgent
from agents.manual import action_from_keys, drive, main
from agents.rollout import run_episode


@pytest.mark.parametrize(
    ("held", "action"),
    [
        (set(), [0, 0, 0, 0]),
        ({"right"}, [1, 0, 0, 0]),
        ({"left", "right"}, [0, 0, 0, 0]),  # both: no command
        ({"w", "down", "q"}, [0, 1, 1, -1]),
        ({"a", "left shift"}, [0, 0, 0, manual.SLOW]),
        ({"space", "x"}, [0, 0, 0, 0]),  # keys without a drive
    ],
)
def test_the_keys_held_give_the_commands(held: set[str], action: list[float]) -> None:
    np.testing.assert_array_equal(action_from_keys(held), np.asarray(action, dtype=np.float32))


def test_no_keys_for_a_whole_episode_is_the_zero_agent_on_the_same_seed() -> None:
    env = gym.make("CraneWind-v0")
    driven = drive(env, lambda: set(), seed=1000)
    record = run_episode(env, ZeroAgent(), 1000, track="paper", agent_name="zero")
    assert driven["steps"] == record.steps == 900
    assert driven["final_error"] == record.metrics.final_error and not driven["success"]
    assert driven["episode_return"] == pytest.approx(record.episode_return, rel=1e-12)


def test_hauling_in_shortens_the_rope_and_none_ends_the_episode_early() -> None:
    env = gym.make("CraneWind-v0", wind_speed=0.0)
    winch = env.unwrapped.observation_names.index("winch")
    obs, _ = env.reset(seed=1000)
    start = float(obs[winch])
    script = iter([{"q"}] * 30 + [None])
    result = drive(env, lambda: next(script), seed=1000)
    assert result["steps"] == 30
    obs, *_ = env.step(np.zeros(4, np.float32))
    assert float(obs[winch]) < start - 0.5  # 30 steps hauling in at up to 0.27 m/s


@pytest.mark.parametrize(
    ("argv", "message"), [(["--track", "moon"], "--track: "), (["--seed", "-1"], "--seed: expected")]
)
def test_usage_errors_are_one_line_and_exit_2_before_a_window(
    tmp_path: Path, argv: list[str], message: str
) -> None:
    res = run_main(main, argv, cwd=tmp_path)
    assert res.returncode == 2 and message in res.stderr.strip().splitlines()[-1]
    assert "Traceback" not in res.stderr


def test_the_command_drives_a_window_and_prints_the_strict_metrics(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("pygame")
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")  # a window without a display
    script = iter([{"right"}] * 3 + [None])
    monkeypatch.setattr(manual, "_pygame_keys", lambda: lambda: next(script))
    assert main(["--seed", "1001"]) == 0
    out = capsys.readouterr().out.strip().splitlines()[-1]
    assert out.startswith("no success (strict") and "3 steps" in out
