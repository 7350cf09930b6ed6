"""The reference's clock: the LQR's plan run faster or slower (``ReferencePlan.sample``,
``LQRAgent.clock_rate``), and the clocked residual that lets a policy set it (``ResidualVecEnv`` and
``ResidualAgent`` with ``clock``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import agents
import crane_env  # noqa: F401  (registers the tracks)
from agents.base import observed_load
from agents.benchmark import run_episode
from agents.classical.lqr import LQRAgent, LQRConfig
from agents.classical.lqr_model import plan_reference
from agents.learning.residual import ResidualAgent, ResidualVecEnv, clock_rate_of
from crane_env import CraneParams
from crane_env.envs.contract import OBSERVATION

CRANE = CraneParams()
CALM = {"wind_speed": 0.0, "turbulence_intensity": 0.0, "gusts": False}


def _plan():
    env = gym.make("CraneWindPickPlace-v0")
    obs, info = env.reset(seed=1003)
    env.close()
    joints = obs[OBSERVATION.slice("joints")].astype(float)
    return plan_reference(joints, np.asarray(info["target"]), observed_load(obs), CRANE)


# --- sampling the plan -------------------------------------------------------------------------
def test_sampling_the_plan_at_its_steps_gives_its_rows_and_between_them_the_line() -> None:
    plan = _plan()
    n = len(plan.q)
    for k in (0, 7, n // 2, n - 1):
        got = plan.sample(float(k))
        for name in ("q", "qd", "tip_velocity", "tip_acceleration", "sway", "sway_rate", "com"):
            np.testing.assert_array_equal(getattr(got, name), getattr(plan, name)[k], err_msg=name)
    k = n // 3
    mid = plan.sample(k + 0.25)
    np.testing.assert_allclose(mid.com, 0.75 * plan.com[k] + 0.25 * plan.com[k + 1], rtol=0, atol=1e-12)
    # held before the start and after the end
    np.testing.assert_array_equal(plan.sample(-3.5).q, plan.q[0])
    np.testing.assert_array_equal(plan.sample(n + 10.5).com, plan.com[-1])
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ValueError, match="tau"):
            plan.sample(bad)


def test_a_faster_clock_is_the_plan_in_scaled_time() -> None:
    """Run at ``rate``, the sampled velocities are the time derivative of the sampled positions in
    control time (velocities × rate, accelerations × rate²)."""
    plan, dt, rate = _plan(), CRANE.control_period, 1.3
    base, fast = plan.sample(40.0), plan.sample(40.0, rate)
    np.testing.assert_allclose(fast.qd, rate * base.qd, rtol=1e-15)
    np.testing.assert_allclose(fast.tip_acceleration, rate**2 * base.tip_acceleration, rtol=1e-15)
    np.testing.assert_array_equal(fast.q, base.q)  # positions do not depend on the rate
    # the whole move run at the rate: the velocities integrated over control time (trapezoids of dt)
    # give the displacement, which the plan covers in 1/rate of its own time
    taus = np.arange(0.0, plan.end + 2 * rate, rate)
    qd = np.array([plan.sample(t, rate).qd for t in taus])
    moved = dt * 0.5 * (qd[1:] + qd[:-1]).sum(axis=0)
    np.testing.assert_allclose(moved, plan.q[-1] - plan.q[0], rtol=0.01, atol=1e-3)
    assert len(taus) < plan.end / rate + 3


# --- the LQR's clock -----------------------------------------------------------------------------
def test_the_lqr_refuses_a_bad_clock_and_reset_restores_its_own() -> None:
    for bad in (0.0, -1.0, 2.5, float("nan")):
        with pytest.raises(ValueError, match="clock_rate"):
            LQRAgent(LQRConfig(clock_rate=bad))
        agent = LQRAgent()
        with pytest.raises(ValueError, match="clock_rate"):
            agent.clock_rate = bad
        assert agent.clock_rate == 1.0  # unchanged by the refused value
    agent = LQRAgent(LQRConfig(clock_rate=1.2))
    agent.clock_rate = 0.7
    agent.reset()
    assert agent.clock_rate == 1.2


def _settle_time(rate: float) -> float:
    env = gym.make("CraneWind-v0", **CALM)
    record = run_episode(
        env, LQRAgent(LQRConfig(clock_rate=rate)), 1000, track="paper", agent_name=f"clock {rate}"
    )
    env.close()
    assert record.metrics.success, rate
    return record.metrics.settle_time


def test_the_clock_sets_when_the_load_arrives() -> None:
    """The paper move in calm air: run slower, the load settles later; a little faster, sooner."""
    slow, real, fast = (_settle_time(r) for r in (0.8, 1.0, 1.1))
    assert slow > real + 2.0  # the 20 s plan stretched to 25 s
    assert fast < real - 0.5


# --- the clocked residual ----------------------------------------------------------------------
class _Fixed:
    """A policy that always gives the same action."""

    name = "fixed"

    def __init__(self, action: np.ndarray) -> None:
        self.action = np.asarray(action, dtype=np.float32)

    def reset(self) -> None:
        pass

    def act(self, obs: np.ndarray, info: dict) -> np.ndarray:
        return self.action.copy()


def test_a_clocked_residual_agent_is_the_lqr_on_the_clock_it_sets() -> None:
    """A policy giving (0, 0, 0, 0, 0.2) with clock 0.5 drives the LQR (its own rate 1) at 1.1: bitwise
    the LQR built with clock_rate=1.1. The rate is the reference's own plus clock · a₅."""
    assert clock_rate_of(np.array([0, 0, 0, 0, 0.2]), 0.5, 1.0) == pytest.approx(1.1)
    assert clock_rate_of(np.array([0, 0, 0, 0, 7.0]), 0.5, 1.0) == 1.5  # clipped to [-1, 1] first
    assert clock_rate_of(np.array([0, 0, 0, 0, -0.4]), 0.5, 1.1) == pytest.approx(0.9)
    batch = clock_rate_of(np.array([[0, 0, 0, 0, 0.2], [0, 0, 0, 0, -2.0]]), 0.3, 1.1)
    np.testing.assert_allclose(batch, [1.16, 0.8])
    env = gym.make("CraneWindPickPlace-v0")
    clocked = ResidualAgent(LQRAgent(), _Fixed(np.array([0, 0, 0, 0, 0.2])), 0.1, name="clocked", clock=0.5)
    plain = LQRAgent(LQRConfig(clock_rate=1.0 + 0.5 * float(np.float32(0.2))))
    for agent in (clocked, plain):
        agent.reset()
    obs, info = env.reset(seed=1001)
    for _ in range(200):
        a, b = clocked.act(obs, info), plain.act(obs, info)
        np.testing.assert_array_equal(a, b)
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
    env.close()


def test_a_clocked_residual_refuses_a_reference_without_a_clock_and_a_bad_authority() -> None:
    with pytest.raises(ValueError, match="clock"):
        ResidualAgent(agents.load_agent("zv"), _Fixed(np.zeros(5)), 0.1, name="x", clock=0.5)
    for bad in (-0.1, 1.0, float("nan")):
        with pytest.raises(ValueError, match="clock"):
            ResidualAgent(LQRAgent(), _Fixed(np.zeros(5)), 0.1, name="x", clock=bad)
    slow = LQRAgent(LQRConfig(clock_rate=0.5))
    with pytest.raises(ValueError, match="stop or reverse"):  # 0.5 − 0.6 < 0: a₅ = −1 would run it backwards
        ResidualAgent(slow, _Fixed(np.zeros(5)), 0.1, name="x", clock=0.6)


def test_the_clocked_training_wrapper_has_a_fifth_action_and_sets_each_references_clock() -> None:
    from stable_baselines3.common.vec_env import DummyVecEnv

    def make() -> gym.Env:
        return gym.make("CraneWindPickPlace-v0", max_episode_steps=20)

    plain = ResidualVecEnv(DummyVecEnv([make] * 2), "lqr", 0.1)
    assert plain.action_space.shape == (4,)
    venv = ResidualVecEnv(DummyVecEnv([make] * 2), "lqr", 0.1, clock=0.5)
    assert venv.action_space.shape == (5,)
    venv.reset()
    actions = np.array([[0, 0, 0, 0, 0.4], [0, 0, 0, 0, -0.6]], dtype=np.float32)
    venv.step(actions)
    np.testing.assert_allclose(venv.clock_rates, [1.2, 0.7], rtol=1e-6)
    python = ResidualVecEnv(DummyVecEnv([make] * 2), "lqr", 0.1, clock=0.5, compiled=False)
    python.reset()
    python.step(actions)
    np.testing.assert_allclose(python.clock_rates, [1.2, 0.7], rtol=1e-6)
    fast = ResidualVecEnv(DummyVecEnv([make] * 2), "lqr_fast", 0.1, clock=0.3)  # its own rate is 1.1
    fast.reset()
    fast.step(actions)
    np.testing.assert_allclose(fast.clock_rates, [1.1 + 0.3 * 0.4, 1.1 - 0.3 * 0.6], rtol=1e-6)
    with pytest.raises(ValueError, match="clock"):
        ResidualVecEnv(DummyVecEnv([make]), "zv", 0.1, clock=0.5)


def test_the_training_wrapper_runs_the_lqr_compiled_with_the_python_agents_commands() -> None:
    """``ResidualVecEnv`` on an LQR preset steps the compiled batch (agents.classical.lqr_kernel): over auto-resets
    (episodes of 25 steps) and a varying clock, the sub-environments see the commands of one Python
    agent each, to rounding."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    def make() -> gym.Env:
        return gym.make("CraneWindStorm-v0", max_episode_steps=25)

    runs = []
    for compiled in (True, False):
        venv = ResidualVecEnv(DummyVecEnv([make] * 3), "lqr_fast", 0.1, clock=0.5, compiled=compiled)
        assert (venv.batch is not None) == compiled
        venv.seed(1000)
        obs = [venv.reset()]
        rng = np.random.default_rng(1000)
        ends = 0
        for _ in range(60):
            out, _, dones, _ = venv.step(rng.uniform(-1, 1, (3, 5)).astype(np.float32))
            obs.append(out)
            ends += int(np.sum(dones))
        assert ends == 6  # two auto-resets per sub-environment
        runs.append(np.array(obs))
    np.testing.assert_allclose(runs[0], runs[1], atol=1e-5)
