"""Actuators: the paper's trapezoids exactly, rate limits, and joint limits that are never overshot."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crane_env import CraneParams, paper_cycle
from crane_env.physics.actuators import braking_distance
from crane_env.physics.integrators import plan_joint_trajectory

CRANE = CraneParams()


def _plan(commands: np.ndarray, crane: CraneParams = CRANE, start=None, qd0=None):
    lim = crane.limits
    return plan_joint_trajectory(
        np.asarray(crane.start_pose if start is None else start, dtype=float),
        np.zeros(4) if qd0 is None else np.asarray(qd0, dtype=float),
        np.ascontiguousarray(commands, dtype=float),
        np.asarray(crane.max_speeds),
        crane.max_accelerations,
        np.ascontiguousarray(lim[:, 0]),
        np.ascontiguousarray(lim[:, 1]),
        crane.control_period,
    )


def test_paper_cycle_commands() -> None:
    c = paper_cycle()
    assert c.shape == (900, 4)
    assert np.all(c[:195, 0] == 1) and np.all(c[195:, 0] == 0)
    assert np.all(c[200:395, 1] == 1) and c[199, 1] == 0 and c[395, 1] == 0
    assert np.all(c[400:595, 2] == -1) and c[595, 2] == 0
    assert np.all(c[600:795, 3] == 1) and np.all(c[795:, 3] == 0)
    with pytest.raises(ValueError, match="^duration"):
        paper_cycle(duration=90.05)


def test_step_command_gives_the_papers_trapezoid() -> None:
    q, qd, qdd = _plan(paper_cycle())
    vmax = np.asarray(CRANE.max_speeds)
    t = np.arange(901) * 0.1
    for joint, start, sign in ((0, 0.0, 1), (1, 20.0, 1), (2, 40.0, -1), (3, 60.0, 1)):
        # ideal trapezoid: 0.5 s ramp up, 19 s at top speed, 0.5 s ramp down
        tau = t - start
        ideal = sign * vmax[joint] * np.clip(np.minimum(tau, 20.0 - tau) / 0.5, 0.0, 1.0)
        np.testing.assert_allclose(qd[:, joint], ideal, atol=1e-12)
        np.testing.assert_allclose(np.abs(qdd[:, joint]).max(), vmax[joint] / 0.5, rtol=1e-12)
    np.testing.assert_allclose(q[-1], [3.51, 13.51, math.radians(60) - 0.036 * 19.5, 10.265], atol=1e-12)
    assert math.degrees(q[-1, 2]) == pytest.approx(19.78, abs=0.01)


def test_partial_commands_and_rate_limit() -> None:
    cmd = np.zeros((20, 4))
    cmd[:, 1] = 0.5
    _, qd, qdd = _plan(cmd)
    # half speed is reached in 0.25 s at the full acceleration limit (constant inside each period)
    np.testing.assert_allclose(qd[:, 1].max(), 0.09, atol=1e-12)
    assert np.abs(qdd[:, 1]).max() <= CRANE.max_accelerations[1] + 1e-12


def test_driving_into_a_bound_stops_exactly_on_it() -> None:
    for joint, sign, bound in (
        (1, 1, 20.0),
        (1, -1, 8.0),
        (2, 1, math.radians(80)),
        (2, -1, math.radians(10)),
        (3, -1, 1.0),
        (3, 1, 25.0),
    ):
        cmd = np.zeros((1200, 4))
        cmd[:, joint] = sign
        q, qd, _ = _plan(cmd)
        lo, hi = CRANE.limits[joint]
        assert q[:, joint].min() >= lo - 1e-12 and q[:, joint].max() <= hi + 1e-12
        assert q[-1, joint] == pytest.approx(bound, abs=1e-9)
        assert qd[-1, joint] == pytest.approx(0.0, abs=1e-9)
        # and it got there at top speed most of the way, not by creeping
        assert np.abs(qd[:, joint]).max() == pytest.approx(CRANE.max_speeds[joint])


def test_braking_distance_matches_braking() -> None:
    a_max, dt = 0.36, 0.1
    for v in (0.0, 0.01, 0.036, 0.05, 0.072, 0.1, 0.18):
        x, vv = 0.0, v
        while vv > 0:
            a = max(-a_max, -vv / dt)
            x += vv * dt + 0.5 * a * dt * dt
            vv += a * dt
        assert braking_distance(v, a_max, dt) == pytest.approx(x, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.lists(st.floats(-1.5, 1.5), min_size=4, max_size=4), min_size=5, max_size=40),
    st.integers(1, 30),
    st.floats(8.0, 20.0),
    st.floats(math.radians(10), math.radians(80)),
    st.floats(1.0, 25.0),
)
def test_limits_and_rates_hold_under_random_commands(rows, hold, r0, th0, rho0) -> None:
    crane = CraneParams(start_pose=(0.0, r0, th0, rho0))
    cmd = np.repeat(np.array(rows), hold, axis=0)  # held commands, so joints reach their bounds
    q, qd, qdd = _plan(cmd, crane, start=crane.start_pose)
    lim = crane.limits
    assert np.all(q >= lim[:, 0] - 1e-9) and np.all(q <= lim[:, 1] + 1e-9)
    assert np.all(np.abs(qd) <= np.asarray(crane.max_speeds) + 1e-12)
    assert np.all(np.abs(qdd) <= crane.max_accelerations + 1e-9)
