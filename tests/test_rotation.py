"""Orientation: quaternion ↔ matrix ↔ Bryant angles, and the paper's eq. (1) for ω in the body frame."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from crane_env.physics.rotation import (
    bryant_rates_to_body_omega,
    bryant_to_matrix,
    matrix_to_bryant,
    matrix_to_quat,
    quat_derivative,
    quat_to_matrix,
)

angle = st.floats(-3.1, 3.1)
tilt = st.floats(-1.5, 1.5)  # away from the Bryant singularity at ±90°


def _rot(q: np.ndarray) -> np.ndarray:
    r = np.empty((3, 3))
    quat_to_matrix(q, r)
    return r


def _skew_inv(w: np.ndarray) -> np.ndarray:
    return np.array([w[2, 1], w[0, 2], w[1, 0]])


def test_bryant_convention_is_rx_ry_rz() -> None:
    # a pure ϑ about body y maps body x to (cos ϑ, 0, −sin ϑ)
    r = bryant_to_matrix(0.0, 0.3, 0.0)
    np.testing.assert_allclose(r[:, 0], [np.cos(0.3), 0.0, -np.sin(0.3)])
    np.testing.assert_allclose(
        bryant_to_matrix(0.2, 0.3, 0.4),
        bryant_to_matrix(0.2, 0, 0) @ bryant_to_matrix(0, 0.3, 0) @ bryant_to_matrix(0, 0, 0.4),
    )


@settings(max_examples=60, deadline=None)
@given(angle, tilt, angle)
def test_round_trips(psi: float, theta: float, phi: float) -> None:
    r = bryant_to_matrix(psi, theta, phi)
    q = matrix_to_quat(r)
    np.testing.assert_allclose(_rot(q), r, atol=1e-12)
    out = np.empty(3)
    matrix_to_bryant(r, out)
    np.testing.assert_allclose(out, [psi, theta, phi], atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(angle, tilt, angle, st.floats(-2, 2), st.floats(-2, 2), st.floats(-2, 2))
def test_eq1_body_omega_matches_rotation_rate(
    psi: float, th: float, ph: float, d1: float, d2: float, d3: float
) -> None:
    """ω_body from the paper's eq. (1) equals vee(Rᵀ·Ṙ), with Ṙ by central differences."""
    eps = 1e-6
    angles, rates = np.array([psi, th, ph]), np.array([d1, d2, d3])
    rp = bryant_to_matrix(*(angles + eps * rates))
    rm = bryant_to_matrix(*(angles - eps * rates))
    r_dot = (rp - rm) / (2 * eps)
    omega_body = _skew_inv(bryant_to_matrix(*angles).T @ r_dot)
    np.testing.assert_allclose(bryant_rates_to_body_omega(angles, rates), omega_body, atol=1e-7)


@settings(max_examples=40, deadline=None)
@given(angle, tilt, angle, st.floats(-2, 2), st.floats(-2, 2), st.floats(-2, 2))
def test_quaternion_derivative_is_world_angular_velocity(
    psi: float, th: float, ph: float, wx: float, wy: float, wz: float
) -> None:
    """d/dt R(q(t)) = [ω]×·R for q̇ from quat_derivative with a world-frame ω."""
    q = matrix_to_quat(bryant_to_matrix(psi, th, ph))
    w = np.array([wx, wy, wz])
    qd = np.empty(4)
    quat_derivative(q, w, qd)
    eps = 1e-6
    r_dot = (_rot(q + eps * qd) - _rot(q - eps * qd)) / (2 * eps)
    np.testing.assert_allclose(_skew_inv(r_dot @ _rot(q).T), w, atol=1e-7)
    assert abs(q @ qd) < 1e-12  # keeps |q| = 1
