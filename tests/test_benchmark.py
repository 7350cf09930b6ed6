"""agents.benchmark: the MODEL.md §8 metrics on synthetic trajectories, the minimum-time bound, the
evaluation loop (same wind for every agent, failures) and the command line with the replay agent."""

from __future__ import annotations

import csv
import json
import math

import gymnasium as gym
import numpy as np
import pytest

import crane_env
from agents.benchmark import (
    CONDITIONS,
    episode_metrics,
    evaluate,
    final_error,
    load_agents,
    main,
    max_sway,
    minimum_time_bound,
    paper_bound,
    residual_amplitude,
    residual_sway,
    resolve_conditions,
    rest_to_rest_time,
    run_episode,
    settle_time,
    summarise,
)
from agents.replay import ReplayAgent

T = np.round(np.arange(901) * 0.1, 10)  # 0 … 90 s, like an episode's samples


# --- metrics -------------------------------------------------------------------------------------


def test_settle_time_is_the_first_sample_of_the_final_stay_inside() -> None:
    t = np.arange(11) * 1.0
    d = np.array([5, 3, 1, 0.1, 0.1, 0.3, 0.15, 0.2, 0.05, 0.0, 0.1])  # last excursion at t = 5
    assert settle_time(t, d) == 6.0  # 0.2 exactly counts as inside
    assert settle_time(t, np.full(11, 0.1)) == 0.0  # inside from the start
    d_end_out = d.copy()
    d_end_out[-1] = 0.25
    assert math.isnan(settle_time(t, d_end_out))  # outside at the end: never settled
    d_nan = d.copy()
    d_nan[7] = np.nan
    assert settle_time(t, d_nan) == 8.0  # a NaN distance counts as outside
    assert settle_time(t, d, tolerance=1.0) == 2.0  # d = 1 at t = 2 s is inside a 1 m radius


def test_settle_time_of_an_exponential_approach() -> None:
    d = 15.0 * np.exp(-T)  # inside 0.2 m from t = ln 75 = 4.317 s on: first sample 4.4 s
    assert settle_time(T, d) == pytest.approx(4.4)


def test_residual_window_metrics_use_the_last_10_s_only() -> None:
    sway = np.where(T < 80.0, np.radians(25.0), np.radians(3.0))
    sway[T == 80.0] = np.radians(4.0)  # the window's first sample (t = 80 s) belongs to it
    assert residual_sway(T, sway) == pytest.approx(4.0)
    assert max_sway(sway) == pytest.approx(25.0)

    com = np.tile([2.0, -1.0, 5.0], (T.size, 1))
    com[T < 79.0, 0] += 50.0  # far away before the window: ignored
    com[-1, 1] += 1.0  # one sample 1 m off: the mean moves by 1/101 m
    assert residual_amplitude(T, com) == pytest.approx(1.0 - 1.0 / 101.0, rel=1e-12)
    com[-1, 2] += 7.0  # vertical offsets do not count
    assert residual_amplitude(T, com) == pytest.approx(1.0 - 1.0 / 101.0, rel=1e-12)


def test_residual_amplitude_of_a_circular_swing() -> None:
    a, period = 0.7, 2.0  # 10 s window = 5 full periods (+1 closing sample)
    w = 2 * np.pi / period
    com = np.column_stack((3 + a * np.cos(w * T), -4 + a * np.sin(w * T), np.full(T.size, 2.0)))
    assert residual_amplitude(T, com) == pytest.approx(a, rel=0.02)


def test_episode_metrics_and_success() -> None:
    target = np.array([1.0, 2.0, 3.0])
    com = target + np.outer(np.exp(-T / 5.0), [10.0, 0.0, 0.0])  # inside 0.2 m from 5 ln 50 = 19.56 s
    sway = np.radians(10.0) * np.exp(-T / 5.0)
    m = episode_metrics(T, com, sway, target)
    assert m["settle_time"] == pytest.approx(19.6)
    assert m["settled"] and m["success"]
    assert m["final_error"] == pytest.approx(10 * math.exp(-18.0))
    assert m["max_sway"] == pytest.approx(10.0)
    assert m["residual_sway"] == pytest.approx(10 * math.exp(-16.0))
    assert final_error(com, target) == m["final_error"]
    failed = episode_metrics(T, com, sway, target, failure="sway")
    assert math.isnan(failed["settle_time"]) and not failed["settled"] and not failed["success"]


# --- the bound -----------------------------------------------------------------------------------


def test_rest_to_rest_trapezoid_and_triangle() -> None:
    v, a = 0.18, 0.36  # slew: 0.5 s ramps
    assert rest_to_rest_time(3.51, v, a) == pytest.approx(3.51 / 0.18 + 0.5)  # 20.0 s
    assert rest_to_rest_time(-3.51, v, a) == pytest.approx(20.0)
    assert rest_to_rest_time(0.01, v, a) == pytest.approx(2 * math.sqrt(0.01 / 0.36))  # triangle: 1/3 s
    assert rest_to_rest_time(v * v / a, v, a) == pytest.approx(2 * v / a)  # both formulas meet at 1 s
    assert rest_to_rest_time(0.0, v, a) == 0.0
    with pytest.raises(ValueError):
        rest_to_rest_time(1.0, 0.0, a)


def test_minimum_time_bound_by_hand() -> None:
    crane = crane_env.CraneParams()
    start = (0.0, 10.0, math.radians(60.0), 5.0)
    target = (1.0, 10.01, math.radians(60.0), 9.0)
    b = minimum_time_bound(start, target, crane.max_speeds, crane.max_accelerations)
    # slew 1 rad: 1/0.18 + 0.5; telescope 1 cm: triangle 2·sqrt(0.01/0.36); luff 0; winch 4 m: 4/0.27 + 0.5
    expected = (1 / 0.18 + 0.5, 2 * math.sqrt(0.01 / 0.36), 0.0, 4 / 0.27 + 0.5)
    assert b.joint_times == pytest.approx(expected)
    assert b.time == pytest.approx(4 / 0.27 + 0.5) and b.limiting_joints == ("winch",)
    # the slew the short way round: 3.51 rad forward = 2π − 3.51 rad backward
    wrapped = minimum_time_bound((0, 10, 1, 5), (3.51, 10, 1, 5), crane.max_speeds, crane.max_accelerations)
    assert wrapped.distances[0] == pytest.approx(2 * math.pi - 3.51)
    assert wrapped.time == pytest.approx((2 * math.pi - 3.51) / 0.18 + 0.5)
    unwrapped = minimum_time_bound(
        (0, 10, 1, 5), (3.51, 10, 1, 5), crane.max_speeds, crane.max_accelerations, wrap_slew=False
    )
    assert unwrapped.time == pytest.approx(20.0)


def test_paper_bound_is_20_s() -> None:
    # every joint of the paper's cycle moves 19.5 s at top speed plus 0.5 s of ramps: 20 s (the slew,
    # taken the short way round, only 15.9 s)
    b = paper_bound()
    assert b.time == pytest.approx(20.0, abs=1e-6)
    assert b.joint_times[1:] == pytest.approx((20.0, 20.0, 20.0), abs=1e-6)
    assert b.joint_times[0] == pytest.approx((2 * math.pi - 3.51) / 0.18 + 0.5, abs=1e-6)
    assert set(b.limiting_joints) == {"telescope", "luff", "winch"}


# --- evaluation ----------------------------------------------------------------------------------


class _WinchDown:
    """Pays the rope out at full speed: the box hits the ground within a few seconds."""

    name = "winch_down"

    def __init__(self) -> None:
        self.resets = 0

    def reset(self) -> None:
        self.resets += 1

    def act(self, obs: np.ndarray, info: dict) -> np.ndarray:
        return np.array([0.0, 0.0, 0.0, 1.0], dtype=np.float32)


def test_run_episode_records_a_failure() -> None:
    env = gym.make("CraneWind-v0", scenario="paper")
    agent = _WinchDown()
    r = run_episode(env, agent, seed=0, options=CONDITIONS["steady_x_0"].options)
    assert agent.resets == 1
    assert r.failure == "ground" and r.steps < 900 and r.duration == pytest.approx(r.steps * 0.1)
    assert not r.success and not r.settled and math.isnan(r.settle_time)
    assert r.time.shape == (r.steps + 1,) and r.com.shape == (r.steps + 1, 3)


def test_evaluate_gives_every_agent_the_same_wind() -> None:
    conds = resolve_conditions("stochastic,steady_y_20")
    results = evaluate(
        {"a": ReplayAgent(), "b": ReplayAgent, "fall": _WinchDown}, conds, episodes=2, seed=5, progress=False
    )
    assert len(results) == 3 * (2 + 1)
    by = {(r.agent, r.condition, r.episode): r for r in results}
    for cond, n in (("stochastic", 2), ("steady_y_20", 1)):
        for i in range(n):
            a, b, f = by["a", cond, i], by["b", cond, i], by["fall", cond, i]
            assert a.seed == b.seed == f.seed == 5 + i
            assert a.wind_speed == b.wind_speed == f.wind_speed
            np.testing.assert_array_equal(a.com, b.com)  # same wind, same agent: bitwise the same
    assert by["a", "stochastic", 0].wind_speed != by["a", "stochastic", 1].wind_speed
    assert by["a", "steady_y_20", 0].wind_speed == 20.0
    assert by["a", "steady_y_20", 0].wind_direction == pytest.approx(math.pi / 2)
    summary = summarise(results)
    assert summary["table"]["stochastic"]["fall"]["failures"] == {"ground": 2}
    assert summary["table"]["stochastic"]["fall"]["success_rate"] == 0.0
    assert summary["table"]["stochastic"]["a"]["settle_time"]["n"] == 0


def test_unknown_agents_and_conditions_are_reported() -> None:
    with pytest.raises(ValueError, match="no_such_agent"):
        load_agents("no_such_agent")
    with pytest.raises(ValueError, match="unknown condition 'gale'"):
        resolve_conditions("gale")
    assert [c.name for c in resolve_conditions("steady_x")] == ["steady_x_0", "steady_x_10", "steady_x_20"]
    with pytest.raises(SystemExit) as exc:
        main(["--agents", "no_such_agent", "--no-progress", "--no-plots"])
    assert exc.value.code == 2


# --- the command line ----------------------------------------------------------------------------


def test_cli_with_the_replay_agent(tmp_path) -> None:
    assert (
        main(
            ["--agents", "replay", "--episodes", "1", "--seed", "0", "--out", str(tmp_path), "--no-progress"]
        )
        == 0
    )
    for name in ("results.csv", "summary.json", "summary.md", "sway.png", "path.png", "settle_time.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    with open(tmp_path / "results.csv") as fh:
        rows = {r["condition"]: r for r in csv.DictReader(fh)}
    assert set(rows) == set(CONDITIONS)
    assert all(r["agent"] == "replay" and r["failure"] == "" and r["steps"] == "900" for r in rows.values())
    # the open-loop cycle never settles: the load still swings metres around the target at 90 s
    assert all(
        r["settle_time"] == "" and r["settled"] == "False" and r["success"] == "False" for r in rows.values()
    )
    calm = rows["steady_x_0"]
    assert float(calm["final_error"]) == pytest.approx(1.543, abs=0.01)
    assert float(calm["residual_amplitude"]) == pytest.approx(2.648, abs=0.01)
    # max and residual sway agree with the accurate solver's paper reproduction (figures/summary.md:
    # 19.438° and 11.576° for the calm cycle, 18.743° and 8.230° at 20 m/s along x)
    assert float(calm["max_sway"]) == pytest.approx(19.44, abs=0.05)
    assert float(calm["residual_sway"]) == pytest.approx(11.58, abs=0.05)
    assert float(rows["steady_x_20"]["max_sway"]) == pytest.approx(18.74, abs=0.05)
    assert float(rows["steady_x_20"]["residual_sway"]) == pytest.approx(8.23, abs=0.05)
    assert rows["steady_y_0"]["final_error"] == calm["final_error"]  # calm is calm, whatever the direction
    assert float(rows["steady_x_20"]["final_error"]) < float(calm["final_error"])  # the wind damps the swing

    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["bound"]["time_s"] == pytest.approx(20.0)
    assert summary["table"]["stochastic"]["replay"]["success_rate"] == 0.0
    assert summary["table"]["stochastic"]["replay"]["settle_time"]["median"] is None  # NaN → null
    md = (tmp_path / "summary.md").read_text()
    assert "Minimum-time bound: 20.00 s" in md and "| replay |" in md and "not settled" in md


def test_agents_come_from_load_agent_when_it_exists(monkeypatch) -> None:
    import agents

    def fake_load_agent(spec: str):
        if spec == "broken":
            raise KeyError("no such model")
        return ReplayAgent()

    monkeypatch.setattr(agents, "load_agent", fake_load_agent, raising=False)
    loaded = load_agents("replay, runs/ppo_a/,runs/ppo_a,replay")
    assert list(loaded) == [
        "replay",
        "runs/ppo_a",
        "runs/ppo_a#2",
        "replay#2",
    ]  # labels: the specs, made unique
    with pytest.raises(ValueError, match="cannot load agent 'broken': KeyError"):
        load_agents("replay,broken")
