"""Newton–Euler dynamics of the box load on an inextensible rope (MODEL.md §2).

State (``STATE_SIZE`` = 11, world frame, z up)::

    0, 1   ξ, η      horizontal components of the cable vector s = P − Ω (m)
    2, 3   ξ̇, η̇      their rates (m/s)
    4..7   q         unit quaternion (w, x, y, z) of the load, body to world
    8..10  ω         angular velocity of the load (rad/s, world frame)

The third cable component is not a state: ``ζ = −√(ρ² − ξ² − η²)`` (P hangs below Ω), so the rope
constraint ``|s| = ρ(t)`` holds exactly at every instant and cannot drift (minimal coordinates).

Per right-hand-side call the unknowns (s̈, ω̇, λ) solve the Newton and Euler equations plus the
constraint ``s·s̈ = ρρ̈ + ρ̇² − ṡ·ṡ``. Eliminating ω̇ and s̈ leaves one scalar equation for the rope
tension λ with a strictly positive coefficient, so the paper's linear system ``D·Ẍ = E`` (eq. 14) is
solved in closed form, with no matrix factorisation and no singularity while the rope is taut.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .actuators import joints_at
from .aerodynamics import drag_force
from .kinematics import tip_kinematics
from .params import M_ATTACH, M_G, M_H0, M_LEN_A, M_LEN_B, M_LEN_C, M_MASS, M_R0
from .rotation import matrix_to_bryant, quat_derivative, quat_to_matrix

__all__ = [
    "STATE_SIZE",
    "AUX_SIZE",
    "AUX_TENSION",
    "AUX_FORCE",
    "AUX_AREA",
    "WORK_SIZE",
    "OBS_SIZE",
    "rhs",
    "observe",
    "mechanical_energy",
    "MAX_MODEL_SWAY",
    "sway_margin",
    "cable_vector",
]

STATE_SIZE = 11
# auxiliary outputs of one right-hand-side call
AUX_TENSION = 0  # rope tension λ (N); negative means the rope would push (slack)
AUX_FORCE = 1  # wind force (N, world), 3 values
AUX_AREA = 4  # effective area used (m²)
AUX_SIZE = 5
WORK_SIZE = 32  # scratch floats a right-hand-side call needs (avoids allocation in the hot path)

# layout of observe()'s output
OBS_TIP = 0  # boom tip Ω (m)
OBS_ATTACH = 3  # attachment point P (m)
OBS_COM = 6  # centre of mass C (m)
OBS_VEL_P = 9  # velocity of P (m/s)
OBS_VEL_C = 12  # velocity of C (m/s)
OBS_BRYANT = 15  # Bryant angles Ψ, ϑ, Φ (rad)
OBS_SWAY = 18  # angle between the rope and the downward vertical (rad)
OBS_SIZE = 19


#: Largest sway the minimal coordinates are trusted to (rad): (ξ, η) are singular at the horizontal.
MAX_MODEL_SWAY = math.radians(85.0)
_SIN2_MAX_SWAY = math.sin(MAX_MODEL_SWAY) ** 2


@njit(cache=True)
def sway_margin(y: np.ndarray, rho: float) -> float:
    """``ρ²·sin²(MAX_MODEL_SWAY) − ξ² − η²`` (m²): positive while the rope is inside the model's range."""
    return rho * rho * _SIN2_MAX_SWAY - y[0] * y[0] - y[1] * y[1]


@njit(cache=True)
def cable_vector(y: np.ndarray, rho: float, drho: float) -> tuple[float, float, float, float, float, float]:
    """Cable vector s = P − Ω and its rate from the minimal coordinates (NaN once |(ξ, η)| >= ρ)."""
    xi, eta, dxi, deta = y[0], y[1], y[2], y[3]
    zz = rho * rho - xi * xi - eta * eta
    if not zz > 0.0:
        nan = math.nan
        return xi, eta, nan, dxi, deta, nan
    zeta = -math.sqrt(zz)
    dzeta = (rho * drho - xi * dxi - eta * deta) / zeta
    return xi, eta, zeta, dxi, deta, dzeta


@njit(cache=True)
def _body_inverse_inertia(model: np.ndarray) -> tuple[float, float, float]:
    m, a, b, c = model[M_MASS], model[M_LEN_A], model[M_LEN_B], model[M_LEN_C]
    k = 12.0 / m
    return k / (b * b + c * c), k / (a * a + c * c), k / (a * a + b * b)


@njit(cache=True)
def _world_inertia_apply(rot: np.ndarray, jx: float, jy: float, jz: float, v: np.ndarray, out: np.ndarray) -> None:
    """out = R·diag(jx, jy, jz)·Rᵀ·v: a body-diagonal tensor applied in the world frame."""
    bx = (rot[0, 0] * v[0] + rot[1, 0] * v[1] + rot[2, 0] * v[2]) * jx
    by = (rot[0, 1] * v[0] + rot[1, 1] * v[1] + rot[2, 1] * v[2]) * jy
    bz = (rot[0, 2] * v[0] + rot[1, 2] * v[1] + rot[2, 2] * v[2]) * jz
    for i in range(3):
        out[i] = rot[i, 0] * bx + rot[i, 1] * by + rot[i, 2] * bz


@njit(cache=True)
def _cross(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    x = a[1] * b[2] - a[2] * b[1]
    y = a[2] * b[0] - a[0] * b[2]
    z = a[0] * b[1] - a[1] * b[0]
    out[0] = x
    out[1] = y
    out[2] = z


@njit(cache=True)
def rhs(
    tau: float,
    y: np.ndarray,
    q0: np.ndarray,
    qd0: np.ndarray,
    qdd: np.ndarray,
    wind: np.ndarray,
    model: np.ndarray,
    dy: np.ndarray,
    aux: np.ndarray,
    work: np.ndarray,
) -> None:
    """Time derivative of the state ``y`` a time ``tau`` (s) into a constant-joint-acceleration period.

    Args:
        tau: time since the period's start (s).
        y: state (``STATE_SIZE``).
        q0, qd0, qdd: joints and their velocities at the period's start, and the period's constant
            joint accelerations (φ, r, θ, ρ order).
        wind: wind velocity at the load (m/s, world), held over the period.
        model: packed parameters (``params.pack_model``).
        dy: output, ``STATE_SIZE`` derivatives.
        aux: output, ``AUX_SIZE`` values: tension (N), wind force (N, 3), effective area (m²).
        work: scratch of ``WORK_SIZE`` floats.
    """
    q = work[0:4]
    qd = work[4:8]
    joints_at(tau, q0, qd0, qdd, q, qd)
    tip = work[8:11]
    vtip = work[11:14]
    atip = work[14:17]
    tip_kinematics(q, qd, qdd, model[M_R0], model[M_H0], tip, vtip, atip)
    rho, drho, ddrho = q[3], qd[3], qdd[3]
    sx, sy, sz, dsx, dsy, dsz = cable_vector(y, rho, drho)

    rot = work[17:26].reshape((3, 3))
    quat_to_matrix(y[4:8], rot)
    omega = y[8:11]
    h = model[M_ATTACH]
    u = work[26:29]  # C → P, i.e. R·(0, 0, h)
    for i in range(3):
        u[i] = h * rot[i, 2]
    tmp = work[29:32]

    # velocity of C = v_P − ω × u, for the relative wind
    _cross(omega, u, tmp)
    vc = work[8:11]  # the tip position is no longer needed
    vc[0] = vtip[0] + dsx - tmp[0]
    vc[1] = vtip[1] + dsy - tmp[1]
    vc[2] = vtip[2] + dsz - tmp[2]
    force = work[0:3]  # q is no longer needed either
    area = drag_force(rot, wind, vc, model, force)

    m = model[M_MASS]
    g = model[M_G]
    jx, jy, jz = _body_inverse_inertia(model)
    # free angular acceleration α0 = J⁻¹·(−ω × Jω); the body-diagonal J is applied via 1/J⁻¹
    jw = work[11:14]  # the tip velocity is no longer needed
    _world_inertia_apply(rot, 1.0 / jx, 1.0 / jy, 1.0 / jz, omega, jw)
    _cross(omega, jw, tmp)
    tmp[0] = -tmp[0]
    tmp[1] = -tmp[1]
    tmp[2] = -tmp[2]
    alpha0 = work[4:7]  # qd no longer needed
    _world_inertia_apply(rot, jx, jy, jz, tmp, alpha0)

    # A0: s̈ with zero tension; B: ∂s̈/∂λ (negated)
    _cross(alpha0, u, tmp)
    wu_x = omega[1] * u[2] - omega[2] * u[1]
    wu_y = omega[2] * u[0] - omega[0] * u[2]
    wu_z = omega[0] * u[1] - omega[1] * u[0]
    a0x = force[0] / m - atip[0] + tmp[0] + (omega[1] * wu_z - omega[2] * wu_y)
    a0y = force[1] / m - atip[1] + tmp[1] + (omega[2] * wu_x - omega[0] * wu_z)
    a0z = -g + force[2] / m - atip[2] + tmp[2] + (omega[0] * wu_y - omega[1] * wu_x)

    nx, ny, nz = sx / rho, sy / rho, sz / rho
    wvec = work[11:14]
    wvec[0] = u[1] * nz - u[2] * ny
    wvec[1] = u[2] * nx - u[0] * nz
    wvec[2] = u[0] * ny - u[1] * nx
    jinv_w = work[14:17]  # the tip acceleration has been used
    _world_inertia_apply(rot, jx, jy, jz, wvec, jinv_w)
    _cross(jinv_w, u, tmp)
    bx = nx / m + tmp[0]
    by = ny / m + tmp[1]
    bz = nz / m + tmp[2]

    c = rho * ddrho + drho * drho - (dsx * dsx + dsy * dsy + dsz * dsz)
    lam = (sx * a0x + sy * a0y + sz * a0z - c) / (sx * bx + sy * by + sz * bz)

    dy[0] = dsx
    dy[1] = dsy
    dy[2] = a0x - lam * bx
    dy[3] = a0y - lam * by
    quat_derivative(y[4:8], omega, dy[4:8])
    for i in range(3):
        dy[8 + i] = alpha0[i] - lam * jinv_w[i]
    aux[AUX_TENSION] = lam
    aux[AUX_FORCE] = force[0]
    aux[AUX_FORCE + 1] = force[1]
    aux[AUX_FORCE + 2] = force[2]
    aux[AUX_AREA] = area


@njit(cache=True)
def observe(y: np.ndarray, q: np.ndarray, qd: np.ndarray, model: np.ndarray, out: np.ndarray) -> None:
    """Positions, velocities, Bryant angles and sway of the load for state ``y`` and joints ``(q, qd)``.

    Writes ``OBS_SIZE`` values into ``out`` (layout ``OBS_*``; m, m/s, rad). A torn rope state (|(ξ, η)|
    >= ρ) gives NaN.
    """
    tip = out[OBS_TIP : OBS_TIP + 3]
    vtip = np.empty(3)
    acc = np.empty(3)
    zero = np.zeros(4)
    tip_kinematics(q, qd, zero, model[M_R0], model[M_H0], tip, vtip, acc)
    sx, sy, sz, dsx, dsy, dsz = cable_vector(y, q[3], qd[3])
    rot = np.empty((3, 3))
    quat_to_matrix(y[4:8], rot)
    h = model[M_ATTACH]
    u = np.empty(3)
    for i in range(3):
        u[i] = h * rot[i, 2]
    wxu = np.empty(3)
    _cross(y[8:11], u, wxu)
    s = (sx, sy, sz)
    ds = (dsx, dsy, dsz)
    for i in range(3):
        out[OBS_ATTACH + i] = tip[i] + s[i]
        out[OBS_COM + i] = tip[i] + s[i] - u[i]
        out[OBS_VEL_P + i] = vtip[i] + ds[i]
        out[OBS_VEL_C + i] = vtip[i] + ds[i] - wxu[i]
    matrix_to_bryant(rot, out[OBS_BRYANT : OBS_BRYANT + 3])
    out[OBS_SWAY] = math.acos(min(1.0, max(-1.0, -sz / q[3])))


@njit(cache=True)
def mechanical_energy(y: np.ndarray, obs: np.ndarray, model: np.ndarray) -> float:
    """Kinetic plus potential energy of the load (J), potential measured from the ground (z = 0).

    Args:
        y: state; obs: its :func:`observe` output; model: packed parameters.
    """
    rot = np.empty((3, 3))
    quat_to_matrix(y[4:8], rot)
    jx, jy, jz = _body_inverse_inertia(model)
    jw = np.empty(3)
    _world_inertia_apply(rot, 1.0 / jx, 1.0 / jy, 1.0 / jz, y[8:11], jw)
    m = model[M_MASS]
    v = obs[OBS_VEL_C : OBS_VEL_C + 3]
    rot_ke = 0.5 * (y[8] * jw[0] + y[9] * jw[1] + y[10] * jw[2])
    return 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) + rot_ke + m * model[M_G] * obs[OBS_COM + 2]
