"""The agent interface: every agent acts within bounds, the replay is the paper's cycle, models load."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import agents
import crane_env
from agents.base import Agent, check_action
from agents.classical.replay import ReplayAgent
from crane_env import paper_cycle, simulate
from crane_env.envs.contract import OBSERVATION

CALM_X = {"wind_speed": 20.0, "wind_direction": 0.0, "turbulence_intensity": 0.0, "gusts": False}


def _episode(agent: Agent, steps: int = 900, **env_kwargs) -> list[dict]:
    env = gym.make("CraneWind-v0", **env_kwargs)
    obs, info = env.reset(seed=0)
    agent.reset()
    infos = [info]
    for _ in range(steps):
        action = agent.act(obs, info)
        assert action.shape == (4,) and action.dtype == np.float32
        assert np.all(action >= -1) and np.all(action <= 1)
        obs, _, term, trunc, info = env.step(action)
        infos.append(info)
        if term or trunc:
            break
    return infos


@pytest.mark.parametrize("name", ["replay", "zv", "zvd"])
def test_named_agents_follow_the_interface(name: str) -> None:
    agent = agents.load_agent(name)
    assert isinstance(agent, Agent) and agent.name == name
    infos = _episode(agent, steps=50)
    # deterministic: the same episode twice gives the same actions
    env = gym.make("CraneWind-v0")
    obs, info = env.reset(seed=1)
    agent.reset()
    first = [agent.act(obs, info) for _ in range(30)]
    agent.reset()
    again = [agent.act(obs, info) for _ in range(30)]
    assert np.array_equal(np.array(first), np.array(again)) and len(infos) == 51


def test_replay_reproduces_simulate_of_the_paper_cycle() -> None:
    infos = _episode(ReplayAgent(), **CALM_X)
    assert len(infos) == 901 and infos[-1]["failure"] is None
    ref = simulate(paper_cycle(), duration=90.0, wind_speed=20.0, wind_direction=0.0, method="dp5")
    coms = np.array([i["load_com"] for i in infos])
    np.testing.assert_allclose(coms, ref.com, atol=1e-9)
    np.testing.assert_allclose(infos[-1]["joints"], ref.joints[-1], atol=1e-12)


def test_replay_holds_still_after_its_schedule() -> None:
    agent = ReplayAgent(duration=1.0)
    acts = [agent.act(np.zeros(OBSERVATION.size, np.float32), {}) for _ in range(15)]
    assert np.all(acts[0] == [1, 0, 0, 0]) and np.all(acts[-1] == 0)


def test_check_action() -> None:
    np.testing.assert_array_equal(check_action([2.0, -3.0, 0.5, 0.0]), np.array([1, -1, 0.5, 0], np.float32))
    with pytest.raises(ValueError, match="^action"):
        check_action([np.nan, 0, 0, 0])


def test_unknown_agent_and_missing_model_raise() -> None:
    with pytest.raises(ValueError, match="^name_or_path"):
        agents.load_agent("dqn")
    if not (agents.MODELS_DIR / "ppo_residual").exists():
        with pytest.raises(FileNotFoundError, match="ppo_residual"):
            agents.load_agent("ppo_residual")


@pytest.mark.parametrize(("old", "new"), [("ppo", "ppo_residual"), ("sac", "sac_residual")])
def test_the_old_names_load_the_renamed_residuals_with_a_warning(old: str, new: str) -> None:
    with pytest.warns(DeprecationWarning, match=new):
        agent = agents.load_agent(old)
    assert agent.name.startswith(f"{new} (residual on lqr_fast")
    assert old not in agents.AGENT_NAMES and new in agents.TRAINED_NAMES


#: shipped model -> (the hyperparameter file in agents/learning/hyperparams/, its block) it was trained with
SHIPPED_CONFIGS = {
    "ppo_residual": ("ppo.yml", "CraneWindMixture-v0"),
    "sac_residual": ("sac.yml", "CraneWindMixture-v0"),
    "ppo_plain": ("ppo_plain.yml", "CraneWind-v0"),
}
#: what each shipped model is: a per-step residual on lqr_fast, a clock schedule of it, or plain
SHIPPED_KINDS = {
    "ppo_residual": "residual",
    "sac_residual": "residual",
    "ppo_plain": "plain",
    "mlp_distilled": "distilled",
}


@pytest.mark.parametrize("name", agents.TRAINED_NAMES)
def test_shipped_models_load_and_act(name: str) -> None:
    agent = agents.load_agent(name)
    infos = _episode(agent, steps=100)
    assert len(infos) > 1
    meta = json.loads((agents.MODELS_DIR / name / "run.json").read_text())
    # ppo and sac are per-step residuals on lqr_fast with its
    # clock (since 2026-12-21; clock schedules before), the plain one is the policy alone
    from agents.learning.clock_schedule import ScheduledAgent
    from agents.learning.residual import ResidualAgent

    kind = SHIPPED_KINDS[name]
    # the residuals trained on every track; the plain PPO on the paper track (docs/studies/plain-stages.md)
    assert meta["hyperparams"]["env_id"] == ("CraneWind-v0" if kind == "plain" else "CraneWindMixture-v0")
    assert agents.kind_of(name) == kind  # what the leaderboard's kind column says
    if kind == "distilled":  # imitation of lqr_fast (agents.learning.distill): no train.py config
        assert not meta.get("schedule") and not meta.get("residual")
        assert not isinstance(agent, (ScheduledAgent, ResidualAgent))
        assert meta["distillation"]["expert"] == "lqr_fast"
        assert min(meta["distillation"]["data_seeds"]) >= 1_000_000  # training seeds
        return
    if kind == "plain":
        assert not meta.get("schedule") and not meta.get("residual")
        assert not isinstance(agent, (ScheduledAgent, ResidualAgent))
    elif kind == "residual":
        assert not meta.get("schedule")
        assert meta["residual"] == {"reference": "lqr_fast", "scale": 0.1, "clock": 0.3}
        assert isinstance(agent, ResidualAgent) and agent.clock == 0.3  # load_agent built it so
        assert agent.reference.name == "lqr_fast" and agent.base_rate == 1.1
        assert meta["hyperparams"]["vec_env_wrapper"][1] == {
            "agents.learning.settle_reward.SettleTimeRewardVecEnv": {"failure_penalty": 100.0}
        }
    else:
        assert not meta.get("residual")
        assert meta["schedule"] == {"reference": "lqr_fast", "clock": 0.3, "period": 0}
        assert isinstance(agent, ScheduledAgent) and agent.clock == 0.3
        assert agent.reference.name == "lqr_fast"
    # the shipped YAML reproduces the shipped run's configuration (train.py --config, rl-zoo3 --conf-file)
    from agents.learning import training
    from crane_env.envs.tracks import seed_range

    recorded = meta["hyperparams"]
    # the SAC run's run.json has the use_sde=False that SB3's SAC wrote into policy_kwargs in place
    # (train.py now passes a copy); it is SAC's default, so the configuration is the same
    if recorded.get("policy_kwargs", {}).get("use_sde") is False:
        recorded["policy_kwargs"] = {k: v for k, v in recorded["policy_kwargs"].items() if k != "use_sde"}
    # portable: no machine's absolute path (the runs before agents/ had subpackages: agents/hyperparams/)
    assert meta["config"].startswith(("agents/hyperparams/", "agents/learning/hyperparams/"))
    # the wrapper's module as it is named since agents/ has subpackages
    for wrapper in recorded.get("env_wrapper", []):
        wrapper["agents.learning.clock_schedule.ClockScheduleEnv"] = wrapper.pop(
            "agents.clock_schedule.ClockScheduleEnv"
        )
    # the file and block that hold it now (the run recorded its file before they were merged by algorithm)
    file, block = SHIPPED_CONFIGS[name]
    assert training.load_hyperparams(training.HYPERPARAMS / file, block) == recorded
    # the seed protocol: trained outside both ranges, chosen on selection seeds
    assert {seed_range(s) for s in meta["training_seeds"]} == {"training"}
    selection = json.loads((agents.MODELS_DIR / name / "selection.json").read_text())
    first, n = selection["seed"], selection["episodes"]
    assert {seed_range(s) for s in (first, first + n - 1)} == {"selection"}


def test_package_layers() -> None:
    """Imports run one way: the physics knows nothing above it, and crane_env never imports agents."""
    import ast

    root = Path(crane_env.__file__).resolve().parent
    for path in root.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                level = getattr(node, "level", 0)
                assert not any(n.split(".")[0] == "agents" for n in names if level == 0), path
                if "physics" in path.parts and level:
                    # relative imports from the physics core stay inside it
                    assert level == 1, f"{path} imports from above the physics core"


@pytest.mark.parametrize("kind", ["zv", "zvd"])
def test_direct_agent_goes_straight_to_the_target_pose(kind: str) -> None:
    """All joints at once, shaped, then trimmed: in calm air the joints end on the target pose and the
    transport is over within about the minimum time (20 s) plus the shaper's delay."""
    agent = agents.load_agent(f"direct_{kind}")
    env = gym.make("CraneWind-v0", wind_speed=0.0, turbulence_intensity=0.0, gusts=False)
    obs, info = env.reset(seed=0)
    agent.reset()
    errors = []
    for _ in range(900):
        obs, _, term, _trunc, info = env.step(agent.act(obs, info))
        errors.append(np.abs(obs[OBSERVATION.slice("joint_errors")]).max())
        assert not term
    assert errors[-1] < 1e-3  # joint pose reached (rad or m)
    assert max(errors[300:]) < 0.2  # the move was over by 30 s: only the trim is left after it
    assert info["position_error"] < 0.1 and np.degrees(info["sway_angle"]) < 3.0


class _Recorder:
    """A reference agent that records the info (and the action) of every act() call."""

    def __init__(self, agent: Agent) -> None:
        self.agent, self.name = agent, agent.name
        self.calls: list[tuple[dict, np.ndarray]] = []

    def reset(self) -> None:
        self.agent.reset()

    def act(self, obs: np.ndarray, info: dict) -> np.ndarray:
        action = self.agent.act(obs, info)
        self.calls.append((copy.deepcopy(info), action.copy()))
        return action


def test_residual_references_get_the_info_an_evaluation_loop_gives(monkeypatch) -> None:
    """In training (ResidualVecEnv over an SB3 VecEnv, with its automatic resets) a reference is called
    with the same info as in the benchmark's loop on the same seed: the reset's, then each step's."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from agents.benchmark import run_episode
    from agents.learning.residual import ResidualVecEnv

    steps, seed, n_envs = 12, 7, 2  # two episodes of `steps` in each sub-environment

    def make() -> gym.Env:
        return gym.make("CraneWind-v0", max_episode_steps=steps)

    real_load = agents.classical.make
    recorders: list[_Recorder] = []

    def load(name: str, **kwargs: str) -> _Recorder:
        recorders.append(_Recorder(real_load(name, **kwargs)))
        return recorders[-1]

    monkeypatch.setattr(agents.classical, "make", load)  # the residual builds its references so
    venv = DummyVecEnv([make] * n_envs)
    venv.seed(seed)  # sub-environment i: seed + i
    residual = ResidualVecEnv(venv, "zv", 0.3)  # zv reads info["joints"]
    residual.reset()
    for _ in range(2 * steps):
        residual.step(np.zeros((n_envs, 4), np.float32))  # no correction: the reference's actions

    for i, recorder in enumerate(recorders):
        plain = _Recorder(real_load("zv"))
        env = make()
        run_episode(env, plain, seed + i, track="paper", agent_name="plain")  # the benchmark loop
        obs, info = env.reset()  # the next episode, as SB3's autoreset starts it
        plain.reset()
        for _ in range(steps):
            obs, _, _, _, info = env.step(plain.act(obs, info))
        assert len(recorder.calls) == len(plain.calls) == 2 * steps
        assert recorder.calls[0][0] and "joints" in recorder.calls[0][0]  # not {}
        for k, ((got, got_action), (want, want_action)) in enumerate(zip(recorder.calls, plain.calls)):
            np.testing.assert_equal(got, want, err_msg=f"env {i}, call {k}")
            np.testing.assert_array_equal(got_action, want_action)


def test_residual_references_get_the_info_over_the_native_sb3_adapter(monkeypatch) -> None:
    """Training runs ResidualVecEnv over CraneWindSB3VecEnv (the native batch): its references get the
    single env's info too, the reset's first, then each step's, not {}."""
    from agents.learning.residual import ResidualVecEnv
    from crane_env.envs.sb3 import CraneWindSB3VecEnv

    real_load = agents.classical.make
    recorders: list[_Recorder] = []

    def load(name: str, **kwargs: str) -> _Recorder:
        recorders.append(_Recorder(real_load(name, **kwargs)))
        return recorders[-1]

    monkeypatch.setattr(agents.classical, "make", load)  # the residual builds its references so
    venv = CraneWindSB3VecEnv(num_envs=2, max_episode_steps=5)
    venv.seed(3)
    residual = ResidualVecEnv(venv, "zv", 0.3)
    residual.reset()
    for _ in range(8):
        residual.step(np.zeros((2, 4), np.float32))
    single = gym.make("CraneWind-v0", max_episode_steps=5)
    _, info = single.reset(seed=3)
    first = recorders[0].calls[0][0]
    assert first and set(first) >= {"joints", "load_com", "failure"}
    np.testing.assert_array_equal(first["load_com"], info["load_com"])
    assert recorders[0].calls[5][0]["time"] == 0.0  # after the autoreset: the new episode's first info


# --- a run that cannot act as trained is refused, naming the file -----------------------------------
@pytest.fixture
def shipped_copy(tmp_path):
    """A copy of the shipped PPO run folder, to break."""
    import shutil

    if not (agents.MODELS_DIR / "ppo_residual").exists():
        pytest.skip("no shipped ppo_residual model")
    return shutil.copytree(agents.MODELS_DIR / "ppo_residual", tmp_path / "ppo_residual")


def _refused(run, kind: type[Exception], *fragments: str) -> str:
    with pytest.raises(kind) as exc:
        agents.load_agent(run)
    message = str(exc.value)
    for fragment in fragments:
        assert fragment in message, message
    return message


def test_a_run_without_its_vecnormalize_file_is_refused(shipped_copy) -> None:
    (shipped_copy / "best_model_vecnormalize.pkl").unlink()
    _refused(
        shipped_copy,
        FileNotFoundError,
        str(shipped_copy / "best_model.zip"),
        "VecNormalize file is missing",
        "records observation normalisation",
    )


def test_a_ppo_zip_labelled_sac_is_refused(shipped_copy) -> None:
    import json

    meta = json.loads((shipped_copy / "run.json").read_text())
    (shipped_copy / "run.json").write_text(json.dumps({**meta, "algo": "sac"}))
    _refused(shipped_copy, ValueError, str(shipped_copy / "best_model.zip"), "holds a PPO model", "'sac'")


def test_a_broken_run_json_is_refused(shipped_copy) -> None:
    (shipped_copy / "run.json").write_text('{"algo": "ppo",')
    _refused(shipped_copy, ValueError, str(shipped_copy / "run.json"), "not valid JSON")


@pytest.mark.parametrize(
    ("name", "what"),
    [
        ("best_model_vecnormalize.pkl", "not a readable VecNormalize file"),
        ("best_model.zip", "not a readable SB3 model zip"),
    ],
)
def test_a_cut_short_file_is_refused(shipped_copy, name: str, what: str) -> None:
    path = shipped_copy / name
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    _refused(shipped_copy, ValueError, f"{path}: {what}")


def test_classical_make_builds_every_classical_name_and_refuses_others() -> None:
    """agents.classical.make is what load_agent uses for the classical names (the learned
    controllers' references are built with it, without the registry)."""
    from agents import classical

    assert set(classical.CLASSICAL_NAMES) <= set(agents.AGENT_NAMES)
    for name in classical.CLASSICAL_NAMES:
        agent, again = classical.make(name), agents.load_agent(name)
        assert type(agent) is type(again) and agent.name == again.name
    assert classical.make("lqr_fast").base_clock_rate == classical.FAST_CLOCK
    with pytest.raises(ValueError, match="^name"):
        classical.make("ppo")  # trained, not classical


def test_references_of_learned_controllers_are_classical() -> None:
    """A residual or a clock schedule is built on a classical controller (agents.classical.make), never
    on a trained one; another name is refused, naming the field."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from agents.learning.clock_schedule import ClockScheduleEnv
    from agents.learning.residual import ResidualVecEnv

    with pytest.raises(ValueError, match="^reference"):
        ClockScheduleEnv(gym.make("CraneWind-v0"), "ppo", 0.3)
    with pytest.raises(ValueError, match="^reference"):
        ResidualVecEnv(DummyVecEnv([lambda: gym.make("CraneWind-v0")]), "sac", 0.3)
