"""Wind load on the box: drag on its effective (projected) area (MODEL.md §3).

``F_w = ½·ρ_air·C_D·A_eff·|V|·V`` at the centre of mass C, with ``V = V_wind − v_C`` (relative wind, the
default, which also damps the load) or ``V = V_wind`` (the paper's absolute form). The exact projected
area of a box of edges a, b, c seen along the unit direction ŵ is the paper's eq. (21) with the
absolute values it lacks: ``A_eff = a·b·|e_z·ŵ| + a·c·|e_y·ŵ| + b·c·|e_x·ŵ|``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .params import M_CD, M_FIXED_AREA, M_LEN_A, M_LEN_B, M_LEN_C, M_RELATIVE, M_RHO_AIR

__all__ = ["effective_area", "drag_force"]


@njit(cache=True)
def effective_area(
    rot: np.ndarray, ux: float, uy: float, uz: float, a: float, b: float, c: float
) -> float:
    """Projected area (m²) of the box with body-to-world rotation ``rot`` seen along the unit vector
    ``(ux, uy, uz)`` (world frame); box edges a, b, c (m) along body x, y, z."""
    # components of the direction on the body axes (the columns of rot)
    dx = rot[0, 0] * ux + rot[1, 0] * uy + rot[2, 0] * uz
    dy = rot[0, 1] * ux + rot[1, 1] * uy + rot[2, 1] * uz
    dz = rot[0, 2] * ux + rot[1, 2] * uy + rot[2, 2] * uz
    return a * b * abs(dz) + a * c * abs(dy) + b * c * abs(dx)


@njit(cache=True)
def drag_force(
    rot: np.ndarray,
    wind: np.ndarray,
    com_velocity: np.ndarray,
    model: np.ndarray,
    out: np.ndarray,
) -> float:
    """Drag force on the load (N, world frame, written into ``out``); returns the area used (m²).

    Args:
        rot: body-to-world rotation of the load.
        wind: wind velocity at the load (m/s, world frame).
        com_velocity: velocity of the centre of mass C (m/s), used when the model's relative flag is set.
        model: packed model array (see ``params.pack_model``).
    """
    rel = model[M_RELATIVE] > 0.5
    vx = wind[0] - com_velocity[0] if rel else wind[0]
    vy = wind[1] - com_velocity[1] if rel else wind[1]
    vz = wind[2] - com_velocity[2] if rel else wind[2]
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    if speed == 0.0:
        out[0] = 0.0
        out[1] = 0.0
        out[2] = 0.0
        return 0.0 if model[M_FIXED_AREA] < 0.0 else model[M_FIXED_AREA]
    if model[M_FIXED_AREA] < 0.0:
        area = effective_area(
            rot, vx / speed, vy / speed, vz / speed, model[M_LEN_A], model[M_LEN_B], model[M_LEN_C]
        )
    else:
        area = model[M_FIXED_AREA]
    k = 0.5 * model[M_RHO_AIR] * model[M_CD] * area * speed
    out[0] = k * vx
    out[1] = k * vy
    out[2] = k * vz
    return area
