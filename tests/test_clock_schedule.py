"""The clock schedule: a policy that only sets the LQR's clock rate (``agents.learning.clock_schedule``), its
training wrapper, its evaluation agent, and how train.py and ``load_agent`` carry it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from inprocess import run_main, script_main

import agents
import crane_env  # noqa: F401  (registers the tracks)
from agents.benchmark import run_episode
from agents.classical.lqr import LQRAgent, LQRConfig
from agents.learning.clock_schedule import ClockScheduleEnv, ScheduledAgent, check_schedule, schedule_rate
from agents.learning.training import schedule_of
from crane_env.envs.mixture import TrackMixtureEnv
from crane_env.metrics import HOLD

WRAPPER = "agents.learning.clock_schedule.ClockScheduleEnv"


class _ObsPolicy:
    """A deterministic stand-in for a trained schedule: the clock from the observation."""

    name = "obs_policy"

    def __init__(self) -> None:
        self.calls = 0

    def reset(self) -> None:
        pass

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        self.calls += 1
        return np.array([np.tanh(3.0 * obs[0] + obs[1])], dtype=np.float32)


def _minus_settle_time(record: Any) -> float:
    """What the schedule's reward must be for a benchmark record: −t_s if it settled, else −T_end."""
    m = record.metrics
    return -m.settle_time if m.settled else -m.episode_end


def test_the_rate_is_base_plus_clock_times_the_clipped_action() -> None:
    assert schedule_rate(np.array([0.5]), 1.1, 0.3) == pytest.approx(1.25)
    assert schedule_rate(np.array([-7.0]), 1.1, 0.3) == pytest.approx(0.8)  # clipped to −1
    for bad in (np.array([np.nan]), np.array([0.1, 0.2])):
        with pytest.raises(ValueError, match="action"):
            schedule_rate(bad, 1.1, 0.3)


@pytest.mark.parametrize(
    ("reference", "clock", "period", "field"),
    [
        ("zv", 0.3, 0, "reference"),  # no clock to schedule
        ("lqr_fast", 0.0, 0, "clock"),
        ("lqr_fast", 1.0, 0, "clock"),
        ("lqr_fast", float("nan"), 0, "clock"),
        ("lqr_fast", 0.95, 0, "clock"),  # 1.1 + 0.95 is past the LQR's fastest rate (2)
        ("lqr_fast", 0.3, -1, "period"),
        ("lqr_fast", 0.3, 2.5, "period"),
        ("lqr_fast", 0.3, True, "period"),
    ],
)
def test_a_bad_schedule_is_refused_naming_the_field(
    reference: str, clock: float, period: Any, field: str
) -> None:
    with pytest.raises(ValueError, match=field):
        check_schedule(agents.load_agent(reference), clock, period)
    with pytest.raises(ValueError, match=field):
        ClockScheduleEnv(TrackMixtureEnv(), reference, clock, period)


def test_one_decision_per_episode_is_the_lqr_at_that_rate_and_its_reward_minus_the_settle_time() -> None:
    """period 0: one step runs the whole episode. Its trajectory is bitwise that of ``LQRAgent`` at the
    chosen rate, and its reward is minus the settle time the benchmark measures on that episode."""
    env = ClockScheduleEnv(TrackMixtureEnv(tracks=["pick_and_place"]), "lqr_fast", clock=0.3)
    assert env.action_space.shape == (1,) and env.base_rate == pytest.approx(1.1)
    env.reset(seed=4321)
    _, reward, terminated, truncated, info = env.step(np.array([0.5], dtype=np.float32))
    assert terminated or truncated
    steps = env.unwrapped.options.max_episode_steps  # type: ignore[attr-defined]
    assert info["control_steps"] == steps == env.control_steps_total
    # the same episode, driven by the LQR at rate 1.1 + 0.3 · 0.5 through the benchmark's loop
    twin = TrackMixtureEnv(tracks=["pick_and_place"])
    record = run_episode(twin, LQRAgent(LQRConfig(clock_rate=1.25)), 4321, track="mix", agent_name="lqr")
    assert np.array_equal(record.com[-1], np.asarray(info["load_com"]))
    assert record.metrics.settled  # an episode the LQR settles: the reward is −t_s, not the penalty
    assert reward == -record.metrics.settle_time


def test_a_paired_reward_is_the_advantage_over_the_reference_on_the_same_episode() -> None:
    """paired: the reference runs a twin of each episode at its base rate first. The episode itself is
    bitwise the unpaired one, and the reward is −t_s at the chosen rate minus −t_s of ``lqr_fast`` on
    the same seed, as the benchmark's loop measures both; at a = 0 it is exactly 0."""
    seed, tracks = 4321, ["pick_and_place"]
    env = ClockScheduleEnv(TrackMixtureEnv(tracks=tracks), "lqr_fast", clock=0.3, paired=True)
    plain = ClockScheduleEnv(TrackMixtureEnv(tracks=tracks), "lqr_fast", clock=0.3)
    obs, _ = env.reset(seed=seed)
    assert np.array_equal(obs, plain.reset(seed=seed)[0])  # the twin leaves the episode as it was
    steps = env.unwrapped.options.max_episode_steps  # type: ignore[attr-defined]
    assert env.control_steps_total == steps  # the twin's steps count as training steps
    action = np.array([0.5], dtype=np.float32)
    _, reward, _, _, info = env.step(action)
    _, plain_reward, _, _, plain_info = plain.step(action)
    assert np.array_equal(info["load_com"], plain_info["load_com"])
    fast = run_episode(
        TrackMixtureEnv(tracks=tracks), LQRAgent(LQRConfig(clock_rate=1.1)), seed, track="m", agent_name="f"
    )
    assert info["reference_reward"] == _minus_settle_time(fast)
    assert reward == plain_reward - _minus_settle_time(fast) and reward != 0.0
    assert env.control_steps_total == 2 * steps
    env.reset(seed=seed)
    assert env.step(np.zeros(1, dtype=np.float32))[1] == 0.0  # the reference against itself


def test_a_paired_schedule_must_say_true_or_false() -> None:
    with pytest.raises(ValueError, match="paired"):
        ClockScheduleEnv(TrackMixtureEnv(), "lqr_fast", 0.3, paired="yes")  # type: ignore[arg-type]


def test_a_decision_every_period_steps_matches_the_scheduled_agent() -> None:
    """period 100: the wrapper's decisions and the evaluation agent's give the same trajectory; the
    reward is 0 until the step that ends the episode, which gets minus its settle time."""
    period, seed = 100, 77
    policy = _ObsPolicy()
    env = ClockScheduleEnv(TrackMixtureEnv(tracks=["storm"]), "lqr_fast", clock=0.3, period=period)
    obs, info = env.reset(seed=seed)
    rewards, counts = [], []
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy.act(obs, info))
        rewards.append(reward)
        counts.append(info["control_steps"])
        done = terminated or truncated
    decisions = len(rewards)
    assert counts[:-1] == [period] * (len(counts) - 1) and 0 < counts[-1] <= period
    agent = ScheduledAgent(agents.load_agent("lqr_fast"), _ObsPolicy(), 0.3, period, name="scheduled")
    twin = TrackMixtureEnv(tracks=["storm"])
    record = run_episode(twin, agent, seed, track="mix", agent_name="scheduled")
    assert agent.policy.calls == decisions  # type: ignore[attr-defined]
    assert np.array_equal(record.com[-1], np.asarray(info["load_com"]))
    assert rewards[:-1] == [0.0] * (decisions - 1) and rewards[-1] == _minus_settle_time(record)


def test_a_failure_costs_the_whole_scheduled_episode() -> None:
    """A sway limit the move must break ends the episode early; an episode that did not settle is
    rewarded minus the scheduled end T_end, at least a hold worse than any that settled."""
    env = ClockScheduleEnv(TrackMixtureEnv(tracks=["paper"], max_sway=np.radians(0.5)), "lqr_fast", 0.3)
    env.reset(seed=5)
    _, reward, terminated, _, info = env.step(np.zeros(1, dtype=np.float32))
    assert terminated and info["failure"] is not None
    options = env.unwrapped.options  # type: ignore[attr-defined]
    assert info["control_steps"] < options.max_episode_steps
    t_end = options.max_episode_steps * options.crane_params.control_period
    assert reward == pytest.approx(-t_end, abs=1e-9)
    assert reward < -(t_end - HOLD)  # below the worst settled episode (t_s ≤ T_end − hold)


def test_the_wrapper_refuses_a_step_before_reset_and_a_nan_clock() -> None:
    env = ClockScheduleEnv(TrackMixtureEnv(), "lqr_fast", 0.3)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([np.nan]))


@pytest.mark.parametrize("paired", [False, True])
def test_a_step_after_the_episode_ended_warns_and_changes_nothing(paired: bool) -> None:
    """As the wrapped env does: a late step warns and returns the last observation with reward 0; the
    wrapper's samples, reference rate and step count stay as they were (no duplicate sample), and the
    next episode is bitwise a fresh wrapper's."""

    def make() -> ClockScheduleEnv:
        return ClockScheduleEnv(TrackMixtureEnv(tracks=["paper"]), "lqr_fast", 0.3, paired=paired)

    env = make()
    env.reset(seed=3)
    obs, _, terminated, truncated, info = env.step(np.zeros(1, dtype=np.float32))
    assert terminated or truncated
    samples = env._samples
    assert samples is not None
    times, total, rate = list(samples.times), env.control_steps_total, env.reference.clock_rate  # type: ignore[attr-defined]
    with pytest.warns(UserWarning, match="after the episode ended"):
        late_obs, reward, late_term, late_trunc, late_info = env.step(np.array([0.7], dtype=np.float32))
    assert np.array_equal(late_obs, obs) and reward == 0.0
    assert (late_term, late_trunc) == (terminated, truncated) and late_info["control_steps"] == 0
    assert np.array_equal(late_info["load_com"], info["load_com"]) and late_info["time"] == info["time"]
    assert paired == ("reference_reward" in late_info)
    assert samples.times == times and env.control_steps_total == total
    assert env.reference.clock_rate == rate  # type: ignore[attr-defined]
    with pytest.raises(ValueError, match="action"):  # a NaN clock is refused, ended or not
        env.step(np.array([np.nan]))
    fresh = make()
    action = np.array([0.4], dtype=np.float32)
    assert np.array_equal(env.reset(seed=8)[0], fresh.reset(seed=8)[0])
    again, twin = env.step(action), fresh.step(action)
    assert again[1] == twin[1] and np.array_equal(again[4]["load_com"], twin[4]["load_com"])


def test_schedule_of_reads_rl_zoo3s_env_wrapper_and_refuses_what_it_does_not_know() -> None:
    hp: dict[str, Any] = {"env_wrapper": [{WRAPPER: {"reference": "lqr_fast", "clock": 0.3}}]}
    assert schedule_of(hp) == {"reference": "lqr_fast", "clock": 0.3, "period": 0}
    paired = {"env_wrapper": [{WRAPPER: {"reference": "lqr_fast", "clock": 0.3, "paired": True}}]}
    assert schedule_of(paired) == {"reference": "lqr_fast", "clock": 0.3, "period": 0, "paired": True}
    assert schedule_of({}) is None
    with pytest.raises(ValueError, match="env_wrapper"):
        schedule_of({"env_wrapper": ["gymnasium.wrappers.TimeLimit"]})
    with pytest.raises(ValueError, match="env_wrapper"):
        schedule_of({"env_wrapper": [{WRAPPER: {"reference": "lqr_fast"}}]})
    with pytest.raises(ValueError, match="combined"):
        schedule_of(
            {
                **hp,
                "vec_env_wrapper": [
                    {"agents.learning.residual.ResidualVecEnv": {"reference": "lqr", "scale": 0.1}}
                ],
            }
        )
    with pytest.raises(ValueError, match="CraneWindMixture"):
        schedule_of({**hp, "env_id": "CraneWind-v0"})


def test_train_py_trains_a_schedule_and_load_agent_rebuilds_it(tmp_path: Path) -> None:
    """A short run of the shipped file (ppo.yml's CraneWindMixture-v0 block, train.py's default for
    --algo ppo): run.json records the shipped ppo's configuration, the schedule and the control steps
    (the env-steps behind the decisions), and the loaded agent is the LQR on the rate its policy picks."""
    from agents.learning.training import main

    out = tmp_path / "run"
    code = main(
        [
            "--algo", "ppo", "--env", "CraneWindMixture-v0", "--timesteps", "16", "--n-envs", "2",
            "--out", str(out), "--eval-freq", "1000", "--eval-episodes", "1", "--checkpoint-freq", "1000",
            "--override", '{"n_steps": 8, "batch_size": 8}', "--no-progress",
        ]
    )  # fmt: skip
    assert code == 0
    meta = json.loads((out / "run.json").read_text())
    shipped = json.loads((agents.MODELS_DIR / "ppo" / "run.json").read_text())["hyperparams"]
    (wrapper,) = shipped.pop("env_wrapper")  # named by its module before agents/ had subpackages
    shipped["env_wrapper"] = [{WRAPPER: wrapper["agents.clock_schedule.ClockScheduleEnv"]}]
    assert meta["hyperparams"] == {**shipped, "n_steps": 8, "batch_size": 8}  # the shipped run's, overridden
    assert meta["schedule"] == {"reference": "lqr_fast", "clock": 0.3, "period": 0}
    assert meta["final_timesteps"] == 16
    assert meta["control_steps"] >= 16 * 100  # every decision ran an episode of hundreds of steps
    agent = agents.load_agent(out)
    assert isinstance(agent, ScheduledAgent) and "clock schedule of lqr_fast" in agent.name
    env = gym.make("CraneWind-v0")
    record = run_episode(env, agent, 1500, track="paper", agent_name="s")
    rate = agent.reference.clock_rate  # type: ignore[attr-defined]
    assert 0.8 - 1e-12 <= rate <= 1.4 + 1e-12
    twin = run_episode(env, LQRAgent(LQRConfig(clock_rate=rate)), 1500, track="paper", agent_name="lqr")
    assert np.array_equal(record.com, twin.com)
    # the learning curve's reference line: lqr_fast's schedule return on the run's evaluation episode,
    # which is the wrapper's reward for the action 0 (the base rate) on that episode
    from agents.learning.learning_curve import reference_returns

    # experiments/schedule_rates.py reads the schedule's first decisions per track, on selection seeds only
    # (tested here: it needs a trained schedule)
    script = Path(__file__).resolve().parents[1] / "experiments" / "schedule_rates.py"
    schedule_rates = script_main(script)  # run as `python script ARGS` would, in this process
    res = run_main(schedule_rates, [str(out), "--episodes", "3", "--seed", "1500"])
    assert res.returncode == 0, res.stderr[-2000:]
    rows = [line.split(" | ") for line in res.stdout.splitlines() if line.startswith(f"| {out} |")]
    assert [r[1] for r in rows] == ["paper", "pick_and_place", "noisy", "storm"]
    paper = gym.make("CraneWind-v0")
    agent.reset()
    agent.act(*paper.reset(seed=1500))
    first = agent.reference.clock_rate  # type: ignore[attr-defined]
    low, high = (float(x) for x in rows[0][5].strip(" |").split("–"))
    assert low - 5e-4 <= first <= high + 5e-4
    for bad in (["lqr", "--episodes", "1"], [str(out), "--episodes", "1", "--seed", "3"]):
        refused = run_main(schedule_rates, bad)
        assert refused.returncode == 2, refused.stderr

    (ref,) = reference_returns(out, "lqr_fast")
    wrapper = ClockScheduleEnv(TrackMixtureEnv(), "lqr_fast", 0.3)
    wrapper.reset(seed=meta["selection_seeds"][0])
    assert ref == pytest.approx(wrapper.step(np.zeros(1, dtype=np.float32))[1], abs=1e-9)


def test_a_paired_runs_reference_line_is_its_advantage_over_the_schedules_reference(tmp_path: Path) -> None:
    """learning_curve.reference_returns for a paired schedule: the reference's −t_s less that of the
    schedule's own reference (lqr_fast) on the run's evaluation episode, so lqr_fast's line is 0."""
    from agents.learning.learning_curve import reference_returns

    meta = {
        "hyperparams": {"env_id": "CraneWindMixture-v0"},
        "selection_seeds": [1000, 1000],
        "schedule": {"reference": "lqr_fast", "clock": 0.3, "period": 0, "paired": True},
    }
    (tmp_path / "run.json").write_text(json.dumps(meta))
    assert reference_returns(tmp_path, "lqr_fast").tolist() == [0.0]
    lqr, fast = (
        run_episode(TrackMixtureEnv(), agents.load_agent(name), 1000, track="m", agent_name=name)
        for name in ("lqr", "lqr_fast")
    )
    expected = _minus_settle_time(lqr) - _minus_settle_time(fast)
    assert reference_returns(tmp_path, "lqr").tolist() == [expected]
