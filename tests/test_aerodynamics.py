"""Wind load: the exact effective area against a brute-force projection, and the drag law."""

from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from crane_env import CraneParams, LoadParams
from crane_env.physics.aerodynamics import drag_force, effective_area
from crane_env.physics.params import pack_model
from crane_env.physics.rotation import bryant_to_matrix

A, B, C = 3.5, 1.5, 2.0


def _hull_area(rot: np.ndarray, w: np.ndarray) -> float:
    """Area of the convex hull of the 8 vertices projected on the plane normal to w."""
    verts = np.array(list(itertools.product((-A / 2, A / 2), (-B / 2, B / 2), (-C / 2, C / 2)))) @ rot.T
    e1 = np.cross(w, [1.0, 0.0, 0.0] if abs(w[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(w, e1)
    pts = np.column_stack((verts @ e1, verts @ e2))
    return ConvexHull(pts).volume  # in 2-D, "volume" is the area


@settings(max_examples=100, deadline=None)
@given(
    st.floats(-3.1, 3.1),
    st.floats(-1.5, 1.5),
    st.floats(-3.1, 3.1),
    st.floats(-1, 1),
    st.floats(-1, 1),
    st.floats(-1, 1),
)
def test_effective_area_is_the_projected_box(psi, th, ph, wx, wy, wz) -> None:
    w = np.array([wx, wy, wz])
    if np.linalg.norm(w) < 1e-3:
        w = np.array([1.0, 0.0, 0.0])
    w /= np.linalg.norm(w)
    rot = bryant_to_matrix(psi, th, ph)
    area = effective_area(rot, w[0], w[1], w[2], A, B, C)
    assert area == np.float64(area)
    np.testing.assert_allclose(area, _hull_area(rot, w), rtol=1e-9)


def test_face_on_areas() -> None:
    eye = np.eye(3)
    assert effective_area(eye, 1.0, 0.0, 0.0, A, B, C) == B * C
    assert effective_area(eye, 0.0, -1.0, 0.0, A, B, C) == A * C
    assert effective_area(eye, 0.0, 0.0, 1.0, A, B, C) == A * B


def test_drag_law_relative_and_absolute() -> None:
    load, crane = LoadParams(), CraneParams()
    rot = np.eye(3)
    wind = np.array([20.0, 0.0, 0.0])
    v_c = np.array([1.0, 0.5, 0.0])
    out = np.empty(3)
    # absolute: F = ½ ρ C_D A U² along x, A = b·c
    area = drag_force(rot, wind, v_c, pack_model(load, crane, relative_wind=False), out)
    assert area == B * C
    np.testing.assert_allclose(out, [0.5 * 1.225 * 1.05 * B * C * 400.0, 0.0, 0.0], rtol=1e-14)
    # relative: on V = wind − v_C, with the area seen along V
    area = drag_force(rot, wind, v_c, pack_model(load, crane), out)
    v = wind - v_c
    expected_area = effective_area(rot, *(v / np.linalg.norm(v)), A, B, C)
    assert area == expected_area
    np.testing.assert_allclose(out, 0.5 * 1.225 * 1.05 * expected_area * np.linalg.norm(v) * v, rtol=1e-14)
    # fixed area overrides the projection
    area = drag_force(rot, wind, v_c, pack_model(load, crane, fixed_area=2.0), out)
    assert area == 2.0
    np.testing.assert_allclose(np.linalg.norm(out), 0.5 * 1.225 * 1.05 * 2.0 * np.linalg.norm(v) ** 2)
    # still air on a load at rest: no force
    drag_force(rot, np.zeros(3), np.zeros(3), pack_model(load, crane), out)
    assert np.all(out == 0)
    # a load moving through still air is damped: the force opposes its velocity
    drag_force(rot, np.zeros(3), v_c, pack_model(load, crane), out)
    assert out @ v_c < 0 and math.isclose(np.linalg.norm(np.cross(out, v_c)), 0.0, abs_tol=1e-9)
