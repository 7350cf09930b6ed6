"""Boom-tip kinematics: analytic velocity and acceleration against differentiated positions."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from crane_env.physics.kinematics import tip_kinematics, tip_position


def _poly(t: float, c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint trajectory q(t) = c0 + c1 t + c2 t² + c3 t³ and its derivatives."""
    return (
        c[0] + c[1] * t + c[2] * t**2 + c[3] * t**3,
        c[1] + 2 * c[2] * t + 3 * c[3] * t**2,
        2 * c[2] + 6 * c[3] * t,
    )


def test_start_pose_position() -> None:
    tip = tip_position(np.array([0.0, 10.0, math.radians(60), 5.0]), 1.0, 2.5)
    np.testing.assert_allclose(tip, [-1.0 + 10 * math.sin(math.radians(60)), 0.0, 2.5 + 5.0], atol=1e-12)
    tip = tip_position(np.array([math.pi / 2, 10.0, math.pi / 2, 5.0]), 1.0, 2.5)
    np.testing.assert_allclose(tip, [0.0, 9.0, 2.5], atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=16, max_size=16), st.floats(0.0, 3.0))
def test_velocity_and_acceleration_are_exact_derivatives(coeffs: list[float], t: float) -> None:
    c = np.array(coeffs).reshape(4, 4).T * np.array([[3.0], [1.0], [0.3], [0.1]])
    c[0] += np.array([0.0, 12.0, 0.8, 6.0])  # a reasonable pose
    r0, h0 = 1.0, 2.5
    q, qd, qdd = _poly(t, c)
    pos, vel, acc = np.empty(3), np.empty(3), np.empty(3)
    tip_kinematics(q, qd, qdd, r0, h0, pos, vel, acc)
    np.testing.assert_allclose(pos, tip_position(q, r0, h0))
    eps = 1e-4
    p_plus, p_minus = tip_position(_poly(t + eps, c)[0], r0, h0), tip_position(_poly(t - eps, c)[0], r0, h0)
    np.testing.assert_allclose(vel, (p_plus - p_minus) / (2 * eps), atol=1e-6)
    np.testing.assert_allclose(acc, (p_plus - 2 * pos + p_minus) / eps**2, atol=2e-4)
