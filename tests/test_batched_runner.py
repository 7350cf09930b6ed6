"""The benchmark's batched path (agents.benchmark.batched) gives the per-episode runner's records for
every kind of agent: the open-loop ones, a trained policy (PPO and SAC, with and without
VecNormalize), a clock schedule, a clocked residual on the compiled LQR, and the LQR itself."""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import agents
import crane_env  # noqa: F401  (registers the tracks)
from agents.base import BatchedCopies, batch_agent, batched_copies
from agents.baselines import ZeroAgent
from agents.benchmark.batched import run_batched
from agents.benchmark.runner import run, run_episode
from agents.classical.lqr_kernel import BatchedLQR
from agents.learning.sb3_agent import BatchedPolicy, SB3Agent
from crane_env.envs.contract import OBSERVATION
from crane_env.envs.tracks import TRACKS

STEPS = {"max_episode_steps": 220}  # long enough for the direct moves to reach their trim
SEEDS = [1003, 1004]


class _Spaces(gym.Env[np.ndarray, np.ndarray]):
    """Only the spaces, for SB3 to build a policy of the CraneWind observation and ``actions`` entries."""

    def __init__(self, actions: int) -> None:
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (OBSERVATION.size,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (actions,), dtype=np.float32)


def _run_folder(folder: Path, algo: str, actions: int, meta: dict[str, Any], normalize: bool = False) -> Path:
    """A train.py-like run folder of an untrained, seeded policy whose output layer is scaled up (so
    that its actions are large enough to matter), with a VecNormalize file if ``normalize``."""
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    folder.mkdir()
    env = _Spaces(actions)
    kwargs: dict[str, Any] = {"net_arch": [32, 32]}
    if algo == "ppo":
        model: Any = PPO("MlpPolicy", env, seed=5, policy_kwargs=kwargs, device="cpu")
        model.policy.action_net.weight.data.mul_(60.0)
    else:
        model = SAC("MlpPolicy", env, seed=5, policy_kwargs=kwargs, device="cpu", buffer_size=10)
        model.policy.actor.mu.weight.data.mul_(3.0)
    model.save(folder / "best_model.zip")
    hyper: dict[str, Any] = {}
    if normalize:
        vecnorm = VecNormalize(DummyVecEnv([lambda: _Spaces(actions)]), norm_reward=False)
        rng = np.random.default_rng(0)
        vecnorm.obs_rms.mean = rng.normal(size=OBSERVATION.size)
        vecnorm.obs_rms.var = rng.uniform(0.5, 4.0, size=OBSERVATION.size)
        with open(folder / "vecnormalize.pkl", "wb") as f:
            pickle.dump(vecnorm, f)
        hyper["normalize"] = {"norm_obs": True, "norm_reward": False}
    (folder / "run.json").write_text(json.dumps({"algo": algo, "hyperparams": hyper, **meta}))
    return folder


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("batched_runs")
    return {
        "plain_ppo": _run_folder(root / "plain_ppo", "ppo", 4, {}, normalize=True),
        "plain_sac": _run_folder(root / "plain_sac", "sac", 4, {}),
        "residual": _run_folder(
            root / "residual",
            "ppo",
            5,
            {"residual": {"reference": "lqr_fast", "scale": 0.05, "clock": 0.3}},
            normalize=True,
        ),
        "residual_direct": _run_folder(
            root / "residual_direct", "sac", 4, {"residual": {"reference": "direct_zv", "scale": 0.1}}
        ),
        "schedule": _run_folder(
            root / "schedule", "sac", 1, {"schedule": {"reference": "lqr_fast", "clock": 0.3, "period": 60}}
        ),
    }


def _alone(name: str) -> list[Any]:
    """The per-episode runner's records of ``name`` on every track's SEEDS."""
    agent = agents.load_agent(name)
    out = []
    for t in TRACKS:
        env = gym.make(t.id, **STEPS)
        out += [run_episode(env, agent, s, track=t.name, agent_name=name) for s in SEEDS]
        env.close()
    return out


def _assert_same(batched: list[Any], alone: list[Any], exact: bool) -> None:
    assert [(r.track, r.seed) for r in batched] == [(r.track, r.seed) for r in alone]
    for b, a in zip(batched, alone, strict=True):
        rb, ra = b.row(), a.row()
        if exact:
            assert rb.keys() == ra.keys()
            for key in rb:
                assert rb[key] == ra[key] or (rb[key] != rb[key] and ra[key] != ra[key]), key
            for series in ("time", "com", "sway", "target"):
                assert np.array_equal(getattr(b, series), getattr(a, series)), series
        else:
            # the compiled LQR's commands agree with the Python agent's to about 1e-13 before their
            # float32 cast: a command can round to the neighbouring float32 (test_lqr_kernel)
            for key, value in rb.items():
                if isinstance(value, float):
                    assert value == pytest.approx(ra[key], rel=1e-6, abs=1e-6, nan_ok=True), key
                else:
                    assert value == ra[key], key
            np.testing.assert_allclose(b.com, a.com, atol=1e-4)


@pytest.mark.parametrize("name", ["replay", "zv", "zvd", "direct_zv", "direct_zvd"])
def test_the_open_loop_agents_batched_give_bitwise_the_records_of_one_episode_at_a_time(name: str) -> None:
    batched = run([name], list(TRACKS), SEEDS, workers=1, progress=False, env_kwargs=STEPS)
    _assert_same(batched, _alone(name), exact=True)


@pytest.mark.parametrize(
    ("run_name", "exact"),
    [
        ("plain_ppo", True),
        ("plain_sac", True),
        ("residual_direct", True),
        ("residual", False),
        ("schedule", False),
    ],
)
def test_trained_agents_batched_give_the_records_of_one_episode_at_a_time(
    runs: dict[str, Path], run_name: str, exact: bool
) -> None:
    """A policy alone and on an open-loop reference: bitwise; on the LQR (a clocked residual, a clock
    schedule deciding every 60 steps): to the compiled LQR's rounding."""
    name = str(runs[run_name])
    loaded = agents.load_agent(name)
    assert batch_agent(loaded, 2) is not None  # the batched path, not the fallback
    batched = run([name], list(TRACKS), SEEDS, workers=1, progress=False, env_kwargs=STEPS)
    alone = _alone(name)
    _assert_same(batched, alone, exact=exact)
    if run_name == "residual":  # the clock moved: the records differ from the LQR's own
        lqr = run(["lqr_fast"], list(TRACKS)[:1], SEEDS, workers=1, progress=False, env_kwargs=STEPS)
        assert any(not np.array_equal(a.com, b.com) for a, b in zip(lqr, batched, strict=False))


def test_the_lqr_batched_gives_the_records_of_one_episode_at_a_time() -> None:
    batched = run(["lqr"], list(TRACKS), SEEDS, workers=1, progress=False, env_kwargs=STEPS)
    _assert_same(batched, _alone("lqr"), exact=False)


def test_a_policys_action_for_an_observation_does_not_depend_on_the_batch(runs: dict[str, Path]) -> None:
    """Row i of a batch is bitwise the observation's own action (torch's batched kernels are not),
    and equals torch's predict to float32 rounding."""
    rng = np.random.default_rng(3)
    obs = rng.normal(size=(37, OBSERVATION.size)).astype(np.float32)
    for key in ("plain_ppo", "plain_sac", "residual"):
        policy = SB3Agent(runs[key])
        assert policy.compiled is not None
        batch = policy.act_batch(obs)
        assert np.array_equal(batch, np.stack([policy.act(o, {}) for o in obs]))
        assert np.array_equal(batch[5:9], policy.act_batch(obs[5:9]))
        torch_actions = np.stack(
            [policy.model.predict(policy._normalize(o), deterministic=True)[0] for o in obs]
        )
        np.testing.assert_allclose(batch, torch_actions, atol=1e-5)
        group = BatchedPolicy(policy, len(obs))
        active = np.arange(len(obs)) % 3 == 0
        out = group.act(obs, active)
        assert np.array_equal(out[active], batch[active]) and not out[~active].any()


def test_the_batched_path_refuses_a_mismatched_batch_and_leaves_unknown_agents_to_the_episode_loop(
    runs: dict[str, Path],
) -> None:
    class Custom:
        name = "custom"

        def reset(self) -> None: ...

        def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
            return np.zeros(4, dtype=np.float32)

    assert batch_agent(Custom(), 3) is None

    class Opted(Custom):
        batched = batched_copies  # the user's agent opts in

    class Sub(ZeroAgent):  # a subclass may act otherwise: one episode at a time unless it opts in
        def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
            return np.ones(4, dtype=np.float32)

    assert isinstance(batch_agent(Opted(), 3), BatchedCopies)
    assert batch_agent(Sub(), 3) is None
    kwargs: dict[str, Any] = {
        "workers": 1,
        "progress": False,
        "env_kwargs": STEPS,
        "loader": lambda _: Opted(),
    }
    tracks = list(TRACKS)[:1]
    _assert_same(
        run(["opted"], tracks, SEEDS, **kwargs), run(["opted"], tracks, SEEDS, batched=False, **kwargs), True
    )
    pendulum = batch_agent(agents.load_agent("lqr_pendulum"), 3)  # the slow-mode design, compiled too
    assert isinstance(pendulum, BatchedLQR) and pendulum.config.rocking is None
    with pytest.raises(ValueError, match="agent"):
        run_batched(
            "CraneWind-v0", batch_agent(agents.load_agent("zv"), 3), [1, 2], track="paper", agent_name="zv"
        )
    with pytest.raises(ValueError, match="env_id"):
        run_batched(
            "CraneWindMixture-v0", batch_agent(agents.load_agent("zv"), 2), [1, 2], track="m", agent_name="zv"
        )
    with pytest.raises(ValueError, match="observation"):
        SB3Agent(runs["plain_ppo"]).act_batch(np.zeros(OBSERVATION.size))


def _load_zvd(name: str) -> Any:
    """A custom loader (module level, as the runner's worker processes need): zvd under any name."""
    agent = agents.load_agent("zvd")
    agent.name = name
    return agent


def test_a_custom_loaders_agents_run_batched_too_unless_asked_not_to(monkeypatch: pytest.MonkeyPatch) -> None:
    """e.g. select_checkpoint's candidates: batched whatever the loader, with the same records as
    ``batched=False``, one episode at a time."""
    from agents.benchmark import runner

    calls: list[int] = []
    original = runner.run_batched

    def spy(*args: Any, **kwargs: Any) -> Any:
        calls.append(1)
        return original(*args, **kwargs)

    monkeypatch.setattr(runner, "run_batched", spy)
    tracks = list(TRACKS)[:2]
    kwargs: dict[str, Any] = {"workers": 1, "progress": False, "env_kwargs": STEPS, "loader": _load_zvd}
    batched = run(["candidate"], tracks, SEEDS, **kwargs)
    assert len(calls) == len(tracks)
    alone = run(["candidate"], tracks, SEEDS, batched=False, **kwargs)
    assert len(calls) == len(tracks)
    _assert_same(batched, alone, exact=True)
