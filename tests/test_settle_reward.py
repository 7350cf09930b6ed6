"""The settle-time training reward (agents.learning.settle_reward): its return is minus the strict
metrics' settle time."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from agents.learning.residual import ResidualVecEnv
from agents.learning.settle_reward import SettleTimeRewardVecEnv, settle_rewards
from agents.learning.training import make_vec_env, settle_of
from crane_env.metrics import episode_metrics


def test_an_overshoot_pays_back_its_stay_so_the_return_is_minus_the_settle_time() -> None:
    # C inside at steps 2-4, out at 5 (an overshoot), inside from 6 on: t_s is the 6th sample's time
    d = np.array([0.5, 0.05, 0.05, 0.05, 0.2, 0.05, 0.05, 0.05])
    inside = np.zeros(1)
    total = 0.0
    for k in range(d.size):
        r, inside = settle_rewards(d[k : k + 1], inside, np.zeros(1, bool), 0.1, 0.1, 100.0)
        total += float(r[0])
    assert total == pytest.approx(-0.5)  # five samples (0.1 s each) up to the last one outside
    r, _ = settle_rewards(np.array([0.0]), np.array([3.0]), np.array([True]), 0.1, 0.1, 100.0)
    assert r[0] == -100.0


@pytest.mark.parametrize("track", ["CraneWind-v0", "CraneWindPickPlace-v0"])
def test_the_return_is_the_benchmarks_settle_time_on_an_lqr_episode(track: str) -> None:
    """The LQR (a residual with a zero correction) over one episode: the undiscounted settle-time
    return equals −t_s of crane_env.metrics on the same samples, to one control step."""
    venv = SettleTimeRewardVecEnv(ResidualVecEnv(DummyVecEnv([lambda: gym.make(track)]), "lqr_fast", 0.1))
    venv.seed(1003)
    venv.reset()
    info0 = venv.venv.reset_infos[0]  # the residual's: the reward wrapper keeps SB3's empty default
    times, com, sway = [0.0], [info0["load_com"]], [info0["sway_angle"]]
    total, done = 0.0, False
    while not done:
        _, r, dones, infos = venv.step(np.zeros((1, 4), dtype=np.float32))
        done, info = bool(dones[0]), infos[0]
        total += float(r[0])
        times.append(times[-1] + 0.1)
        com.append(info["load_com"])
        sway.append(info["sway_angle"])
    m = episode_metrics(times, com, sway, info["target"], info["failure"], info["time_bound"])
    assert m.failure is None
    assert abs(-total - m.settle_time) <= 0.1 + 1e-6


def test_on_the_native_mixture_batch_it_reads_the_batch_and_the_ended_rows_from_their_infos() -> None:
    """On the native mixture (the compiled LQR in the loop) the rewards are those the per-env infos
    give, including the steps that end an episode (whose batch row is already the next episode's)."""
    venv = make_vec_env(
        3,
        1_000_000,
        {"max_episode_steps": 40},
        {"reference": "lqr_fast", "scale": 0.1},
        "CraneWindMixture-v0",
    )
    fast = SettleTimeRewardVecEnv(venv, radius=3.0)
    fast.reset()
    inside = np.zeros(3)
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(90):
        _, r, dones, infos = fast.step(rng.uniform(-1, 1, (3, 4)).astype(np.float32))
        d = np.array([float(info["position_error"]) for info in infos])
        failed = np.array(
            [bool(dn) and not info.get("TimeLimit.truncated", False) for dn, info in zip(dones, infos)]
        )
        want, inside = settle_rewards(d, inside, failed, 0.1, 3.0, 100.0)
        inside[np.asarray(dones, bool)] = 0.0
        np.testing.assert_allclose(r, want, rtol=1e-6)
        ends += int(np.sum(dones))
    assert ends >= 6


def test_bad_arguments_are_refused_by_name() -> None:
    venv = DummyVecEnv([lambda: gym.make("CraneWind-v0")])
    for kwargs, name in (
        ({"radius": 0.0}, "radius"),
        ({"failure_penalty": -1.0}, "failure_penalty"),
        ({"env_weight": float("nan")}, "env_weight"),
        ({"weight": True}, "weight"),
    ):
        with pytest.raises(ValueError, match=name):
            SettleTimeRewardVecEnv(venv, **kwargs)  # type: ignore[arg-type]
    hp = {
        "vec_env_wrapper": [
            {"agents.learning.settle_reward.SettleTimeRewardVecEnv": {"radius": 0.1, "hold": 3}}
        ]
    }
    with pytest.raises(ValueError, match="takes"):
        settle_of(hp)
    both = {
        "vec_env_wrapper": [
            "agents.learning.settle_reward.SettleTimeRewardVecEnv",
            "agents.learning.progress_shaping.ProgressShapingVecEnv",
        ]
    }
    with pytest.raises(ValueError, match="cannot be combined"):
        settle_of(both)


def test_the_selection_curve_plots_every_checkpoint_and_refuses_another_file(tmp_path) -> None:
    """``learning_curve --selection``: the strict-metric curve of select_checkpoint's scores."""
    import json

    from agents.learning import learning_curve

    scores = [  # a checkpoint with no settled episode ranks with an infinite excess: a gap in the plot
        {"steps": s, "success_rate": r, "median_settle_excess": e}
        for s, r, e in ((50, 0.0, float("inf")), (100, 0.8, 3.0), (200, 0.9, 2.5))
    ]
    data = {"episodes": 20, "seed": 1000, "tracks": ["paper"], "best": scores[1], "scores": scores}
    data["against"] = [
        {"agent": "lqr_fast", "success_rate": 0.85, "median_settle_excess": 2.8},
        {"agent": "zero", "success_rate": 0.0, "median_settle_excess": float("inf")},
    ]
    path = tmp_path / "run" / "selection.json"
    path.parent.mkdir()
    path.write_text(json.dumps(data))
    out = tmp_path / "curve.png"
    assert learning_curve.main(["--selection", str(path), "--out", str(out)]) == 0
    assert out.stat().st_size > 10_000  # a drawn figure, not an empty canvas
    bad = tmp_path / "run.json"
    bad.write_text(json.dumps({"algo": "ppo"}))
    with pytest.raises(SystemExit) as exc:
        learning_curve.main(["--selection", str(bad), "--out", str(out)])
    assert exc.value.code == 2
