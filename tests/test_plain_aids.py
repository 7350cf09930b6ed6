"""The plain policies' interface and training aids: the action curve (an env option), the error
features and the circle bonus (training wrappers), a trained agent carrying its curve and features, and
the stages command with the zero-command baseline."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from inprocess import run_main
from stable_baselines3.common.vec_env import VecMonitor

import crane_env  # noqa: F401
from agents import load_agent
from agents.benchmark import stages
from agents.learning import training
from agents.learning.circle_bonus import CircleBonusVecEnv, circle_bonus
from agents.learning.observation_features import ERROR_NAMES, ErrorFeatureVecEnv, error_features
from crane_env.envs.sb3 import CraneWindSB3VecEnv
from crane_env.envs.task import ACTION_CURVES, CURVE_CUBIC, curve_commands

STAGES_CONFIG = (
    Path(__file__).resolve().parents[1] / "experiments" / "hyperparams" / "ppo_plain_paper_stages.yml"
)


# --- the action curve ----------------------------------------------------------------------------------
def test_the_cubic_env_is_the_linear_env_driven_by_the_cubed_action() -> None:
    """Bit for bit, observation (its previous action included), reward and info, over 200 steps."""
    cubic, linear = gym.make("CraneWind-v0", action_curve="cubic"), gym.make("CraneWind-v0")
    oc, _ = cubic.reset(seed=1010)
    ol, _ = linear.reset(seed=1010)
    rng = np.random.default_rng(0)
    for _ in range(200):
        a = rng.uniform(-1.3, 1.3, 4)  # beyond ±1 too: the curve takes the clipped action
        c = np.clip(a, -1, 1)
        oc, rc, tc, _, ic = cubic.step(a)
        ol, rl, tl, _, il = linear.step(c * c * c)  # the kernel's a·a·a (numpy's ** 3 rounds otherwise)
        np.testing.assert_array_equal(oc, ol)
        assert rc == rl and tc == tl and ic["reward_terms"] == il["reward_terms"]


def test_the_linear_curve_is_the_default_and_the_curve_is_validated() -> None:
    a, b = gym.make("CraneWind-v0"), gym.make("CraneWind-v0", action_curve="linear")
    oa, _ = a.reset(seed=1011)
    ob, _ = b.reset(seed=1011)
    for _ in range(20):
        oa, *_ = a.step(np.full(4, 0.4))
        ob, *_ = b.step(np.full(4, 0.4))
    np.testing.assert_array_equal(oa, ob)
    with pytest.raises(ValueError, match="action_curve"):
        gym.make("CraneWind-v0", action_curve="quadratic")
    assert ACTION_CURVES == ("linear", "cubic")


def test_the_cubic_curve_resolves_standing_still() -> None:
    a = np.array([[0.1, -0.1, 1.5, -2.0]])
    out = np.empty_like(a)
    curve_commands(a, CURVE_CUBIC, out)
    np.testing.assert_allclose(out, [[0.001, -0.001, 1.0, -1.0]])


# --- the error features and the circle bonus ----------------------------------------------------------
def test_error_features_append_tanh_of_each_error_at_each_scale() -> None:
    venv = CraneWindSB3VecEnv(num_envs=2, num_threads=1)
    names = list(venv.get_attr("observation_names")[0])
    wrapped = ErrorFeatureVecEnv(venv, scales=(0.05, 0.5))
    venv.seed(1012)
    obs = wrapped.reset()
    assert obs.shape == (2, len(names) + 2 * len(ERROR_NAMES)) == (2, wrapped.observation_space.shape[0])
    idx = [names.index(n) for n in ERROR_NAMES]
    np.testing.assert_allclose(obs[:, len(names) : len(names) + 7], np.tanh(obs[:, idx] / 0.05), rtol=1e-6)
    np.testing.assert_allclose(obs[:, len(names) + 7 :], np.tanh(obs[:, idx] / 0.5), rtol=1e-6)
    with pytest.raises(ValueError, match="scales"):
        ErrorFeatureVecEnv(venv, scales=(0.05, -1.0))


def test_the_circle_bonus_pays_exactly_inside_the_radius() -> None:
    obs = np.zeros((3, 5))
    obs[0, :3] = (0.05, 0.0, 0.0)
    obs[1, :3] = (0.06, 0.08, 0.0)  # 0.10 m: on the circle, outside
    obs[2, :3] = (0.0, 0.0, 0.3)
    np.testing.assert_array_equal(circle_bonus(obs, np.arange(3), 0.5, 0.1), [0.5, 0.0, 0.0])
    venv = VecMonitor(CraneWindSB3VecEnv(num_envs=2, num_threads=1, start_fraction=0.0, wind_speed=0.0))
    venv.seed(1013)
    plain, bonus = (
        venv,
        CircleBonusVecEnv(
            VecMonitor(CraneWindSB3VecEnv(num_envs=2, num_threads=1, start_fraction=0.0, wind_speed=0.0)),
            bonus=0.5,
        ),
    )
    bonus.venv.seed(1013)
    plain.reset()
    bonus.reset()
    for _ in range(5):  # at rest at the target in calm air: inside the circle every step
        _, r0, *_ = plain.step(np.zeros((2, 4)))
        _, r1, *_ = bonus.step(np.zeros((2, 4)))
        np.testing.assert_allclose(r1 - r0, 0.5, rtol=1e-6)
    with pytest.raises(ValueError, match="bonus"):
        CircleBonusVecEnv(venv, bonus=-1.0)


# --- a plain policy trained with them, as an agent ---------------------------------------------------
@pytest.fixture(scope="module")
def plain_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny train.py run of the paper stages' block and its aids (curve, features, bonus, curriculum)."""
    block = yaml.safe_load(STAGES_CONFIG.read_text())["CraneWind-v0"]
    block.update(n_envs=4, n_steps=64, batch_size=128, n_epochs=1, policy_kwargs={"net_arch": [16]})
    block["env_kwargs"] = {**block["env_kwargs"], "max_episode_steps": 50}
    folder = tmp_path_factory.mktemp("plain")
    config = folder / "plain.yml"
    config.write_text(yaml.safe_dump({"CraneWind-v0": block}))
    out = folder / "run"
    args = ["--config", str(config), "--timesteps", "512", "--seed", "4001", "--eval-freq", "256"]
    assert training.main([*args, "--eval-episodes", "2", "--no-progress", "--out", str(out)]) == 0
    return out


def test_train_py_records_the_features_and_the_curve(plain_run: Path) -> None:
    meta = json.loads((plain_run / "run.json").read_text())
    assert meta["observation_features"] == {"scales": [0.05, 0.5]}
    assert meta["hyperparams"]["env_kwargs"]["action_curve"] == "cubic"
    assert len(meta["observation_names"]) == 44  # the env's own entries; the features are appended


def test_the_agent_acts_on_the_default_env_as_the_policy_on_its_training_env(plain_run: Path) -> None:
    agent = load_agent(plain_run)
    assert agent.feature_scales == (0.05, 0.5) and agent.action_curve == "cubic"  # type: ignore[attr-defined]
    default, trained = gym.make("CraneWind-v0"), gym.make("CraneWind-v0", action_curve="cubic")
    od, _ = default.reset(seed=1014)
    ot, _ = trained.reset(seed=1014)
    for _ in range(50):
        command = agent.act(od, {})
        x = agent._normalize(error_features(ot[None], agent.observation_names, (0.05, 0.5)))  # type: ignore[attr-defined]
        raw = agent.model.predict(x[0], deterministic=True)[0]  # type: ignore[attr-defined]
        np.testing.assert_allclose(command, np.clip(raw, -1, 1) ** 3, rtol=1e-5, atol=1e-7)
        od, *_ = default.step(command)
        ot, *_ = trained.step(raw)
        np.testing.assert_allclose(od, ot, rtol=1e-5, atol=1e-5)


# --- the stages command --------------------------------------------------------------------------------
def test_stages_reports_the_hold_against_zero_commands() -> None:
    res = run_main(
        stages.main, ["--agents", "zero,lqr_fast", "--stages", "hold", "--episodes", "2", "--seed", "1000"]
    )
    assert res.returncode == 0, res.stderr
    rows = [line.split(" | ") for line in res.stdout.splitlines() if line.startswith("| hold |")]
    assert [r[1] for r in rows] == ["zero", "lqr_fast"]
    assert rows[1][2] == "2/2"  # the LQR holds the load from rest at the target
    assert float(rows[1][3].split()[0]) < 0.05


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--stages", "fly"], "stages"),
        (["--episodes", "0"], "--episodes"),
        (["--agents", ""], "--agents"),
        (["--workers", "0"], "--workers"),
    ],
)
def test_stages_refuses_bad_arguments_in_one_line(argv: list[str], match: str) -> None:
    res = run_main(stages.main, argv)
    assert res.returncode == 2 and match in res.stderr and "Traceback" not in res.stderr
    assert res.stdout == ""
