"""Three integrators over the one right-hand side :func:`dynamics.rhs`.

* :func:`dp5_period` — fixed-step Dormand–Prince 5 compiled with numba, the environments' integrator:
  one step per control period, no Python objects, no allocation. The hot path.
* :func:`rk4_period` — fixed-step classical RK4 compiled with numba, ``n_sub`` sub-steps aligned to one
  control period (inside which the joint motion is an exact quadratic), no Python objects, no
  allocation (``simulate(method="rk4")``).
* :func:`integrate_accurate` — scipy's adaptive DOP853 with settable tolerances, restarted at every
  change of the joint accelerations or of the wind (where the right-hand side jumps), with terminal
  events for a slack rope and for the sway limit of the coordinates.

Failure codes returned by all three: ``FAIL_NONE``, ``FAIL_SLACK`` (the rope tension went negative),
``FAIL_NONFINITE`` (the state stopped being finite), ``FAIL_SWAY_LIMIT`` (the rope swung past
``dynamics.MAX_MODEL_SWAY``, near the horizontal, where the minimal coordinates are singular).

A slack rope is an event inside a step: the fixed-step period functions stop at the first (sub-)step
that saw a negative tension, at a stage or at its end, and return ``FAIL_SLACK`` with the state at
that step's end (their optional ``t_reached`` output says when). The caller's failure path then calls
:func:`dp5_slack_event` or :func:`rk4_slack_event`, which undo that step and locate the crossing
inside it, leaving the state there as the accurate solver's terminal event does. The search is a
separate function, not a branch of the period functions, because any code on their failure branches
stops numba pruning the reference counts of their scratch rows, which costs a third of a period.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from .actuators import joint_at, joints_at, plan_accelerations
from .dynamics import (
    AUX_SIZE,
    AUX_TENSION,
    OBS_SIZE,
    STATE_SIZE,
    mechanical_energy,
    observe,
    rhs,
    rhs_inline,
    sway_margin,
)
from .failures import FAIL_NONE, FAIL_NONFINITE, FAIL_SLACK, FAIL_SWAY_LIMIT, FAILURE_NAMES

__all__ = [
    "DP5_SCRATCH_ROWS",
    "FAILURE_NAMES",
    "FAIL_NONE",
    "FAIL_NONFINITE",
    "FAIL_SLACK",
    "FAIL_SWAY_LIMIT",
    "AccurateSolution",
    "dp5_period",
    "dp5_slack_event",
    "evaluate_samples",
    "integrate_accurate",
    "plan_joint_trajectory",
    "rk4_period",
    "rk4_slack_event",
    "rollout_fixed",
    "rollout_rk4",
]

SCHEME_RK4 = 0
SCHEME_DP5 = 1


@njit(cache=True, error_model="numpy")
def plan_joint_trajectory(
    q_start: np.ndarray,
    qd_start: np.ndarray,
    commands: np.ndarray,
    max_speed: np.ndarray,
    max_acc: np.ndarray,
    limit_lo: np.ndarray,
    limit_hi: np.ndarray,
    dt: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint states at every period start and the constant accelerations of each period.

    Args:
        q_start, qd_start: joints and joint velocities at t = 0.
        commands: (N, 4) normalised velocity commands, one row per control period.
        max_speed, max_acc, limit_lo, limit_hi: per-joint drive limits and bounds.
        dt: control period (s).

    Returns:
        ``q`` (N+1, 4), ``qd`` (N+1, 4) at the period starts and ``qdd`` (N, 4).
    """
    n = commands.shape[0]
    q = np.empty((n + 1, 4))
    qd = np.empty((n + 1, 4))
    qdd = np.empty((n, 4))
    q[0] = q_start
    qd[0] = qd_start
    for k in range(n):
        plan_accelerations(q[k], qd[k], commands[k], max_speed, max_acc, limit_lo, limit_hi, dt, qdd[k])
        joints_at(dt, q[k], qd[k], qdd[k], q[k + 1], qd[k + 1])
    return q, qd, qdd


@njit(cache=True, error_model="numpy")
def _end_of_step(
    y: np.ndarray,
    finite: bool,
    lam_min: float,
    t_end: float,
    q0: np.ndarray,
    qd0: np.ndarray,
    qdd: np.ndarray,
) -> int:
    """The checks after a sub-step of either scheme that ends at ``t_end`` (s into the period):
    ``FAIL_NONFINITE`` if the new state (``finite`` False) or a stage's tension ``lam_min`` (N) is not
    finite; else the quaternion of ``y`` renormalised in place, and ``FAIL_SWAY_LIMIT`` if the rope
    is past its sway limit at the rope length of ``t_end``; else ``FAIL_NONE``."""
    if not finite or not math.isfinite(lam_min):
        return FAIL_NONFINITE
    norm = math.sqrt(y[4] * y[4] + y[5] * y[5] + y[6] * y[6] + y[7] * y[7])
    for i in range(4, 8):
        y[i] /= norm
    rho, _ = joint_at(t_end, q0[3], qd0[3], qdd[3])
    if sway_margin(y, rho) < 0.0:
        return FAIL_SWAY_LIMIT
    return FAIL_NONE


@njit(cache=True, error_model="numpy")
def _tension_check(lam_min: float) -> int:
    """The failure code of the least tension ``lam_min`` (N) over a sub-step's stages:
    ``FAIL_NONFINITE``, ``FAIL_SLACK`` (a slack rope) or ``FAIL_NONE``."""
    if not math.isfinite(lam_min):
        return FAIL_NONFINITE
    return FAIL_SLACK if lam_min < 0.0 else FAIL_NONE


@njit(cache=True, error_model="numpy")
def rk4_period(
    y: np.ndarray,
    q0: np.ndarray,
    qd0: np.ndarray,
    qdd: np.ndarray,
    wind: np.ndarray,
    model: np.ndarray,
    dt: float,
    n_sub: int,
    k: np.ndarray,
    aux: np.ndarray,
    t_reached: np.ndarray | None = None,
) -> int:
    """Advance ``y`` in place over one control period of length ``dt`` with ``n_sub`` RK4 sub-steps.

    Args:
        y: state (``STATE_SIZE``), updated in place; its quaternion is renormalised each sub-step.
        q0, qd0, qdd: joints at the period's start and the period's constant joint accelerations.
        wind: wind velocity at the load (m/s), held over the period.
        model: packed parameters.
        k: scratch (5, ``STATE_SIZE``); aux: scratch (``AUX_SIZE``).
        t_reached: optional output (1,): the time since the period's start (s) that ``y`` is at on
            return: ``dt``, or the end of the sub-step that failed.

    Returns:
        a failure code (``FAIL_*``). On failure the period stops at the first sub-step that failed
        and ``y`` holds its result; ``k`` holds its stages, so that on ``FAIL_SLACK``
        :func:`rk4_slack_event` can locate the event inside it.
    """
    h = dt / n_sub
    k1, k2, k3, k4, yt = k[0], k[1], k[2], k[3], k[4]
    n = y.shape[0]
    for j in range(n_sub):
        tau = j * h
        rhs_inline(tau, y, q0, qd0, qdd, wind, model, k1, aux)
        lam_min = aux[AUX_TENSION]
        for i in range(n):
            yt[i] = y[i] + 0.5 * h * k1[i]
        rhs_inline(tau + 0.5 * h, yt, q0, qd0, qdd, wind, model, k2, aux)
        lam_min = min(lam_min, aux[AUX_TENSION])
        for i in range(n):
            yt[i] = y[i] + 0.5 * h * k2[i]
        rhs_inline(tau + 0.5 * h, yt, q0, qd0, qdd, wind, model, k3, aux)
        lam_min = min(lam_min, aux[AUX_TENSION])
        for i in range(n):
            yt[i] = y[i] + h * k3[i]
        rhs_inline(tau + h, yt, q0, qd0, qdd, wind, model, k4, aux)
        lam_min = min(lam_min, aux[AUX_TENSION])
        finite = True
        for i in range(n):
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            finite = finite and math.isfinite(y[i])
        code = _end_of_step(y, finite, lam_min, tau + h, q0, qd0, qdd)
        if code == FAIL_NONE:
            code = _tension_check(lam_min)
        if code != FAIL_NONE:
            if t_reached is not None:
                t_reached[0] = tau + h
            return code
    if t_reached is not None:
        t_reached[0] = dt
    return FAIL_NONE


# Dormand–Prince 5(4) (Hairer, Nørsett & Wanner, Solving ODEs I, table 5.2), used at fixed steps
# for its fifth-order solution; its last stage is the derivative at the new state (FSAL)
_A21 = 1.0 / 5.0
_A31, _A32 = 3.0 / 40.0, 9.0 / 40.0
_A41, _A42, _A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
_A51, _A52, _A53, _A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
_A61, _A62, _A63, _A64, _A65 = (
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
)
_B1, _B3, _B4, _B5, _B6 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
_C2, _C3, _C4, _C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
#: Rows of the stage scratch that :func:`dp5_period` needs (seven stages and a trial state).
DP5_SCRATCH_ROWS = 8

#: A slack rope is located inside a step to this fraction of the step length.
_EVENT_RTOL = 1e-6
_EVENT_MAX_ITER = 60


@njit(cache=True, error_model="numpy")
def _trial_step(
    scheme: int,
    y0: np.ndarray,
    tau0: float,
    s: float,
    q0: np.ndarray,
    qd0: np.ndarray,
    qdd: np.ndarray,
    wind: np.ndarray,
    model: np.ndarray,
    k: np.ndarray,
    aux: np.ndarray,
) -> float:
    """One RK4 or DP5 step of length ``s`` (s) from the state ``y0`` at ``tau0``, whose derivative is in
    ``k[0]``; returns the tension (N) at the step's end state.

    The end state goes to the scheme's trial row (``k[4]`` for RK4, ``k[7]`` for DP5) and its
    derivative to ``k[1]`` (RK4) or ``k[6]`` (DP5, as :func:`dp5_period` leaves it); ``aux`` holds the
    right-hand side's outputs there. ``y0`` and ``k[0]`` are not touched.
    """
    n = y0.shape[0]
    k1 = k[0]
    if scheme == SCHEME_DP5:
        k2, k3, k4, k5, k6, end, d_end = k[1], k[2], k[3], k[4], k[5], k[7], k[6]
        for i in range(n):
            end[i] = y0[i] + s * _A21 * k1[i]
        rhs(tau0 + _C2 * s, end, q0, qd0, qdd, wind, model, k2, aux)
        for i in range(n):
            end[i] = y0[i] + s * (_A31 * k1[i] + _A32 * k2[i])
        rhs(tau0 + _C3 * s, end, q0, qd0, qdd, wind, model, k3, aux)
        for i in range(n):
            end[i] = y0[i] + s * (_A41 * k1[i] + _A42 * k2[i] + _A43 * k3[i])
        rhs(tau0 + _C4 * s, end, q0, qd0, qdd, wind, model, k4, aux)
        for i in range(n):
            end[i] = y0[i] + s * (_A51 * k1[i] + _A52 * k2[i] + _A53 * k3[i] + _A54 * k4[i])
        rhs(tau0 + _C5 * s, end, q0, qd0, qdd, wind, model, k5, aux)
        for i in range(n):
            end[i] = y0[i] + s * (_A61 * k1[i] + _A62 * k2[i] + _A63 * k3[i] + _A64 * k4[i] + _A65 * k5[i])
        rhs(tau0 + s, end, q0, qd0, qdd, wind, model, k6, aux)
        for i in range(n):
            end[i] = y0[i] + s * (_B1 * k1[i] + _B3 * k3[i] + _B4 * k4[i] + _B5 * k5[i] + _B6 * k6[i])
    else:
        k2, k3, k4, end, d_end = k[1], k[2], k[3], k[4], k[1]
        for i in range(n):
            end[i] = y0[i] + 0.5 * s * k1[i]
        rhs(tau0 + 0.5 * s, end, q0, qd0, qdd, wind, model, k2, aux)
        for i in range(n):
            end[i] = y0[i] + 0.5 * s * k2[i]
        rhs(tau0 + 0.5 * s, end, q0, qd0, qdd, wind, model, k3, aux)
        for i in range(n):
            end[i] = y0[i] + s * k3[i]
        rhs(tau0 + s, end, q0, qd0, qdd, wind, model, k4, aux)
        for i in range(n):
            end[i] = y0[i] + s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    norm = math.sqrt(end[4] * end[4] + end[5] * end[5] + end[6] * end[6] + end[7] * end[7])
    for i in range(4, 8):
        end[i] /= norm
    rhs(tau0 + s, end, q0, qd0, qdd, wind, model, d_end, aux)
    return aux[AUX_TENSION]


@njit(cache=True, error_model="numpy")
def _undo_step(scheme: int, y: np.ndarray, h: float, k: np.ndarray) -> None:
    """Take ``y`` back over the step of length ``h`` that just ended there, from its stages in ``k``.

    The step added ``h·Σ bᵢ kᵢ`` and divided the quaternion by the norm it then had; as the quaternion
    was a unit one before, that norm is the positive root of ``|norm·u − d|² = 1`` (u: the quaternion
    now, d: its increment), so the start is recovered to rounding without having been saved.
    """
    n = y.shape[0]
    d = k[7] if scheme == SCHEME_DP5 else k[4]  # the trial-state row, free here
    for i in range(n):
        if scheme == SCHEME_DP5:
            d[i] = h * (_B1 * k[0, i] + _B3 * k[2, i] + _B4 * k[3, i] + _B5 * k[4, i] + _B6 * k[5, i])
        else:
            d[i] = h / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
    ud = y[4] * d[4] + y[5] * d[5] + y[6] * d[6] + y[7] * d[7]
    dd = d[4] * d[4] + d[5] * d[5] + d[6] * d[6] + d[7] * d[7]
    norm = ud + math.sqrt(ud * ud - dd + 1.0)
    for i in range(4, 8):
        y[i] *= norm
    for i in range(n):
        y[i] -= d[i]


@njit(cache=True, error_model="numpy")
def _locate_slack(
    scheme: int,
    y: np.ndarray,
    tau0: float,
    h: float,
    q0: np.ndarray,
    qd0: np.ndarray,
    qdd: np.ndarray,
    wind: np.ndarray,
    model: np.ndarray,
    k: np.ndarray,
    aux: np.ndarray,
) -> float:
    """Where in the step ``[tau0, tau0 + h]`` that ended at ``y`` the rope went slack; ``y`` is left there.

    For :func:`dp5_slack_event` and :func:`rk4_slack_event`, after a step from ``tau0`` saw a negative
    tension (at a stage or at its end) and stopped. ``y`` is first taken back to the step's start
    from the stages still in ``k`` (:func:`_undo_step`). With g(s) the tension at the end of one step
    of length s from there (:func:`_trial_step`): if g(0) < 0 the event is at ``tau0``; else the
    first sign change is bracketed by [0, h] (or, when only an inner stage was negative and
    g(h) >= 0, by the first negative g on a grid of eighths of h) and narrowed to ``_EVENT_RTOL·h`` by
    the Illinois variant of regula falsi, typically in 5–10 trial steps. ``y`` is left at the slack
    end of the bracket (tension just below zero), ``aux`` and the derivative rows as
    :func:`_trial_step` leaves them at that state. If no trial step shows a negative tension (a dip
    seen by an inner stage only, shorter than an eighth of the step), ``y`` is left where the tension
    was lowest.

    Returns:
        the time since the period's start (s) that ``y`` is left at.
    """
    _undo_step(scheme, y, h, k)
    rhs(tau0, y, q0, qd0, qdd, wind, model, k[0], aux)
    g_lo = aux[AUX_TENSION]
    s_fail = 0.0
    if g_lo >= 0.0:
        lo, hi = 0.0, h
        g_hi = _trial_step(scheme, y, tau0, h, q0, qd0, qdd, wind, model, k, aux)
        if not g_hi < 0.0:
            s_fail, g_min = h, g_hi
            for m in range(1, 8):
                s = m * h / 8.0
                g = _trial_step(scheme, y, tau0, s, q0, qd0, qdd, wind, model, k, aux)
                if g < 0.0:
                    hi, g_hi = s, g
                    break
                lo, g_lo = s, g
                if g < g_min:
                    s_fail, g_min = s, g
        if g_hi < 0.0:
            side = 0
            for _ in range(_EVENT_MAX_ITER):
                if hi - lo <= _EVENT_RTOL * h:
                    break
                s = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
                if not lo < s < hi:
                    s = 0.5 * (lo + hi)
                g = _trial_step(scheme, y, tau0, s, q0, qd0, qdd, wind, model, k, aux)
                if g < 0.0:
                    hi, g_hi = s, g
                    if side < 0:  # the same end kept twice: halve its value (Illinois)
                        g_lo *= 0.5
                    side = -1
                else:
                    lo, g_lo = s, g
                    if side > 0:
                        g_hi *= 0.5
                    side = 1
            s_fail = hi
    _trial_step(scheme, y, tau0, s_fail, q0, qd0, qdd, wind, model, k, aux)
    end = k[7] if scheme == SCHEME_DP5 else k[4]
    for i in range(y.shape[0]):
        y[i] = end[i]
    return tau0 + s_fail


@njit(cache=True, error_model="numpy")
def dp5_period(
    y: np.ndarray,
    q0: np.ndarray,
    qd0: np.ndarray,
    qdd: np.ndarray,
    wind: np.ndarray,
    model: np.ndarray,
    dt: float,
    n_sub: int,
    k: np.ndarray,
    aux: np.ndarray,
    t_reached: np.ndarray | None = None,
) -> int:
    """Advance ``y`` in place over one control period with ``n_sub`` fixed Dormand–Prince 5 steps.

    Six new right-hand sides per step; the seventh, at the new state, is the next step's first
    (FSAL). One step per 0.1 s period is as accurate as two RK4 sub-steps and costs 7 evaluations
    instead of 8 plus the one a caller needs at the period's end anyway: on return ``aux`` holds the
    tension, wind force and area *at the new state* (this period's accelerations and wind), and
    ``k[6]`` its derivative.

    Args: as :func:`rk4_period`, with ``k`` of shape (``DP5_SCRATCH_ROWS``, ``STATE_SIZE``).

    Returns:
        a failure code (``FAIL_*``). On failure the period stops at the first step that failed and
        ``y`` holds its result; ``k[0:6]`` hold its stages, so that on ``FAIL_SLACK`` (after the end
        evaluation: ``aux`` and ``k[6]`` are at ``y``) :func:`dp5_slack_event` can locate the event
        inside it.
    """
    h = dt / n_sub
    k1, k2, k3, k4, k5, k6, k7, yt = k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7]
    n = y.shape[0]
    rhs_inline(0.0, y, q0, qd0, qdd, wind, model, k1, aux)
    lam_min = aux[AUX_TENSION]
    for j in range(n_sub):
        tau = j * h
        if j > 0:  # FSAL: the last stage of the previous step
            for i in range(n):
                k1[i] = k7[i]
            lam_min = aux[AUX_TENSION]
        for i in range(n):
            yt[i] = y[i] + h * _A21 * k1[i]
        rhs_inline(tau + _C2 * h, yt, q0, qd0, qdd, wind, model, k2, aux)
        lam_min = min(lam_min, aux[AUX_TENSION])
        for i in range(n):
            yt[i] = y[i] + h * (_A31 * k1[i] + _A32 * k2[i])
        rhs_inline(tau + _C3 * h, yt, q0, qd0, qdd, wind, model, k3, aux)
        lam_min = min(lam_min, aux[AUX_TENSION])
        for i in range(n):
            yt[i] = y[i] + h * (_A41 * k1[i] + _A42 * k2[i] + _A43 * k3[i])
        rhs_inline(tau + _C4 * h, yt, q0, qd0, qdd, wind, model, k4, aux)
        lam_min = min(lam_min, aux[AUX_TENSION])
        for i in range(n):
            yt[i] = y[i] + h * (_A51 * k1[i] + _A52 * k2[i] + _A53 * k3[i] + _A54 * k4[i])
        rhs_inline(tau + _C5 * h, yt, q0, qd0, qdd, wind, model, k5, aux)
        lam_min = min(lam_min, aux[AUX_TENSION])
        for i in range(n):
            yt[i] = y[i] + h * (_A61 * k1[i] + _A62 * k2[i] + _A63 * k3[i] + _A64 * k4[i] + _A65 * k5[i])
        rhs_inline(tau + h, yt, q0, qd0, qdd, wind, model, k6, aux)
        lam_min = min(lam_min, aux[AUX_TENSION])
        finite = True
        for i in range(n):
            y[i] += h * (_B1 * k1[i] + _B3 * k3[i] + _B4 * k4[i] + _B5 * k5[i] + _B6 * k6[i])
            finite = finite and math.isfinite(y[i])
        code = _end_of_step(y, finite, lam_min, tau + h, q0, qd0, qdd)
        if code == FAIL_NONE:
            rhs_inline(
                tau + h, y, q0, qd0, qdd, wind, model, k7, aux
            )  # at the new state: FSAL and the caller's
            code = _tension_check(min(lam_min, aux[AUX_TENSION]))
        if code != FAIL_NONE:
            if t_reached is not None:
                t_reached[0] = tau + h
            return code
    if t_reached is not None:
        t_reached[0] = dt
    return FAIL_NONE


@njit(cache=True, error_model="numpy")
def dp5_slack_event(
    y: np.ndarray,
    t_end: float,
    q0: np.ndarray,
    qd0: np.ndarray,
    qdd: np.ndarray,
    wind: np.ndarray,
    model: np.ndarray,
    dt: float,
    n_sub: int,
    k: np.ndarray,
    aux: np.ndarray,
) -> float:
    """Move ``y`` back from the end of the step where :func:`dp5_period` found a slack rope to the
    slack event inside that step.

    Call it only right after :func:`dp5_period` returned ``FAIL_SLACK``, with the same arguments and
    ``t_end`` = its ``t_reached[0]`` (``dt`` when ``n_sub`` = 1). It costs a few dozen right-hand sides.

    Returns:
        the event time since the period's start (s), to ``1e-6·dt/n_sub``. ``y`` is left there, on the
        slack side (the tension in ``aux`` just below zero), with ``aux`` and ``k[6]`` at that state
        as :func:`dp5_period` leaves them after a period. See :func:`_locate_slack`.
    """
    h = dt / n_sub
    return _locate_slack(SCHEME_DP5, y, t_end - h, h, q0, qd0, qdd, wind, model, k, aux)


@njit(cache=True, error_model="numpy")
def rk4_slack_event(
    y: np.ndarray,
    t_end: float,
    q0: np.ndarray,
    qd0: np.ndarray,
    qdd: np.ndarray,
    wind: np.ndarray,
    model: np.ndarray,
    dt: float,
    n_sub: int,
    k: np.ndarray,
    aux: np.ndarray,
) -> float:
    """:func:`dp5_slack_event` for :func:`rk4_period`; ``aux`` is left at the event's state."""
    h = dt / n_sub
    return _locate_slack(SCHEME_RK4, y, t_end - h, h, q0, qd0, qdd, wind, model, k, aux)


@njit(cache=True, error_model="numpy")
def rollout_fixed(
    y0: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    winds: np.ndarray,
    model: np.ndarray,
    dt: float,
    n_sub: int,
    scheme: int,
) -> tuple[np.ndarray, int, int, float]:
    """Integrate a planned joint trajectory period by period with :func:`rk4_period`
    (``scheme`` = ``SCHEME_RK4``) or :func:`dp5_period` (``SCHEME_DP5``).

    Args:
        y0: initial state; q, qd, qdd: from :func:`plan_joint_trajectory`; winds: (N, 3) wind per period.

    Returns:
        ``states`` (N+1, STATE_SIZE) at the period ends (rows after a failure are NaN), the failure
        code, the number of periods completed and the failure time (s; NaN if none): for a slack
        rope the located event, else the end of the sub-step that failed.
    """
    n = qdd.shape[0]
    states = np.full((n + 1, STATE_SIZE), np.nan)
    y = y0.copy()
    states[0] = y
    k = np.empty((DP5_SCRATCH_ROWS, STATE_SIZE))
    aux = np.empty(AUX_SIZE)
    t_reached = np.empty(1)
    for p in range(n):
        if scheme == SCHEME_DP5:
            code = dp5_period(y, q[p], qd[p], qdd[p], winds[p], model, dt, n_sub, k, aux, t_reached)
        else:
            code = rk4_period(y, q[p], qd[p], qdd[p], winds[p], model, dt, n_sub, k, aux, t_reached)
        if code != FAIL_NONE:
            t = t_reached[0]
            if code == FAIL_SLACK and scheme == SCHEME_DP5:
                t = dp5_slack_event(y, t, q[p], qd[p], qdd[p], winds[p], model, dt, n_sub, k, aux)
            elif code == FAIL_SLACK:
                t = rk4_slack_event(y, t, q[p], qd[p], qdd[p], winds[p], model, dt, n_sub, k, aux)
            return states, code, p, p * dt + t
        states[p + 1] = y
    return states, FAIL_NONE, n, math.nan


def rollout_rk4(
    y0: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    winds: np.ndarray,
    model: np.ndarray,
    dt: float,
    n_sub: int,
) -> tuple[np.ndarray, int, int]:
    """:func:`rollout_fixed` with RK4: its states, failure code and periods completed."""
    states, code, done, _ = rollout_fixed(y0, q, qd, qdd, winds, model, dt, n_sub, SCHEME_RK4)
    return states, code, done


@dataclass(frozen=True)
class AccurateSolution:
    """States at requested times from :func:`integrate_accurate`.

    Attributes:
        times: sample times reached (s).
        states: (len(times), STATE_SIZE) states there.
        periods: index of the control period whose accelerations apply at each sample (left limit).
        failure: failure code; on failure the samples stop before it and ``failure_time`` says when.
        failure_time: time of the failure (s), NaN if none.
        n_rhs: right-hand-side evaluations made by the solver.
    """

    times: np.ndarray
    states: np.ndarray
    periods: np.ndarray
    failure: int
    failure_time: float
    n_rhs: int


def _segments(qdd: np.ndarray, winds: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs of periods with identical accelerations and wind: the RHS is smooth inside each."""
    change = np.any(qdd[1:] != qdd[:-1], axis=1) | np.any(winds[1:] != winds[:-1], axis=1)
    starts = np.concatenate(([0], np.flatnonzero(change) + 1))
    ends = np.concatenate((starts[1:], [len(qdd)]))
    return list(zip(starts.tolist(), ends.tolist()))


def _segment_functions(
    q0: np.ndarray,
    qd0: np.ndarray,
    a: np.ndarray,
    w: np.ndarray,
    model: np.ndarray,
    dy: np.ndarray,
    aux: np.ndarray,
) -> tuple[
    Callable[[float, np.ndarray], np.ndarray],
    Callable[[float, np.ndarray], float],
    Callable[[float, np.ndarray], float],
]:
    """The right-hand side and the two terminal events (slack rope, sway limit) of one smooth segment
    for :func:`scipy.integrate.solve_ivp`; ``dy`` and ``aux`` are scratch."""

    def f(tau: float, yy: np.ndarray) -> np.ndarray:
        rhs(tau, yy, q0, qd0, a, w, model, dy, aux)
        return dy.copy()

    def slack(tau: float, yy: np.ndarray) -> float:
        rhs(tau, yy, q0, qd0, a, w, model, dy, aux)
        return aux[AUX_TENSION]

    def sway_limit(tau: float, yy: np.ndarray) -> float:
        rho, _ = joint_at(tau, q0[3], qd0[3], a[3])
        return sway_margin(yy, rho)

    for event in (slack, sway_limit):
        event.terminal = True  # type: ignore[attr-defined]
        event.direction = -1  # type: ignore[attr-defined]
    return f, slack, sway_limit


def integrate_accurate(
    y0: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    winds: np.ndarray,
    model: np.ndarray,
    dt: float,
    sample_times: np.ndarray,
    *,
    method: str = "DOP853",
    rtol: float = 1e-10,
    atol: float = 1e-10,
    max_step: float = math.inf,
    events: bool = True,
    progress: object | None = None,
) -> AccurateSolution:
    """Integrate a planned joint trajectory with an adaptive scipy solver, restarted at each jump.

    Args:
        y0: initial state; q, qd, qdd: from :func:`plan_joint_trajectory`; winds: (N, 3) wind per period.
        model: packed parameters; dt: control period (s).
        sample_times: increasing times in [0, N·dt] (s) at which to report the state.
        method, rtol, atol, max_step: passed to :func:`scipy.integrate.solve_ivp`.
        events: stop at a slack rope (tension < 0) or past the sway limit (terminal events).
        progress: optional object with ``update(n)`` called with the periods done per segment.
    """
    sample_times = np.asarray(sample_times, dtype=float)
    dy = np.empty(STATE_SIZE)
    aux = np.empty(AUX_SIZE)
    out_t: list[float] = []
    out_y: list[np.ndarray] = []
    y = np.array(y0, dtype=float)
    n_rhs = 0
    t_end_total = len(qdd) * dt
    if sample_times.size and (sample_times[0] < -1e-12 or sample_times[-1] > t_end_total + 1e-9):
        raise ValueError("sample_times: must lie within the planned trajectory")
    if sample_times.size and sample_times[0] <= 1e-12:
        out_t.append(float(sample_times[0]))
        out_y.append(y.copy())
    for start, end in _segments(qdd, winds):
        t0, t1 = start * dt, end * dt
        f, slack, sway_limit = _segment_functions(
            q[start], qd[start], qdd[start], winds[start], model, dy, aux
        )
        if events and slack(0.0, y) < 0.0:  # an event needs a crossing: catch a segment starting slack
            return _solution(out_t, out_y, dt, FAIL_SLACK, t0, n_rhs)
        inside = sample_times[(sample_times > t0 + 1e-12) & (sample_times <= t1 + 1e-9)]
        rel = np.minimum(inside - t0, t1 - t0)
        # always end on the segment's end, the restart point of the next segment
        t_eval = rel if rel.size and rel[-1] == t1 - t0 else np.append(rel, t1 - t0)
        sol = solve_ivp(
            f,
            (0.0, t1 - t0),
            y,
            method=method,
            t_eval=t_eval,
            rtol=rtol,
            atol=atol,
            max_step=max_step,
            events=[slack, sway_limit] if events else None,
        )
        n_rhs += sol.nfev
        for j in range(min(rel.size, len(sol.t))):
            out_t.append(t0 + float(sol.t[j]))
            out_y.append(sol.y[:, j].copy())
        if sol.status != 0:
            code = FAIL_NONFINITE
            t_fail = t0 + (float(sol.t[-1]) if len(sol.t) else 0.0)
            if sol.status == 1 and sol.t_events is not None:
                for event_code, hits in zip((FAIL_SLACK, FAIL_SWAY_LIMIT), sol.t_events):
                    if hits.size:
                        code, t_fail = event_code, t0 + float(hits[0])
            return _solution(out_t, out_y, dt, code, t_fail, n_rhs)
        y = sol.y[:, -1].copy()
        if not np.all(np.isfinite(y)):
            return _solution(out_t, out_y, dt, FAIL_NONFINITE, t1, n_rhs)
        if progress is not None:
            progress.update(end - start)  # type: ignore[attr-defined]
    return _solution(out_t, out_y, dt, FAIL_NONE, math.nan, n_rhs)


def _solution(
    out_t: list[float], out_y: list[np.ndarray], dt: float, code: int, t_fail: float, n_rhs: int
) -> AccurateSolution:
    times = np.array(out_t)
    # the period whose accelerations hold just before each sample (left limit; period 0 at t = 0)
    periods = np.maximum(np.ceil(times / dt - 1e-9).astype(int) - 1, 0)
    return AccurateSolution(times, np.array(out_y).reshape(-1, STATE_SIZE), periods, code, t_fail, n_rhs)


@njit(cache=True, error_model="numpy")
def evaluate_samples(
    times: np.ndarray,
    states: np.ndarray,
    periods: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    winds: np.ndarray,
    model: np.ndarray,
    dt: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Joints, observations, auxiliary outputs and energy at sampled states.

    Each sample ``j`` lies in control period ``periods[j]``, whose accelerations are used.

    Returns:
        ``joints`` (n, 4), ``joint_velocities`` (n, 4), ``obs`` (n, OBS_SIZE), ``aux`` (n, AUX_SIZE),
        ``energy`` (n,) in J.
    """
    n = times.shape[0]
    joints = np.empty((n, 4))
    joint_vel = np.empty((n, 4))
    obs = np.empty((n, OBS_SIZE))
    aux = np.empty((n, AUX_SIZE))
    energy = np.empty(n)
    dy = np.empty(STATE_SIZE)
    for j in range(n):
        p = periods[j]
        tau = times[j] - p * dt
        joints_at(tau, q[p], qd[p], qdd[p], joints[j], joint_vel[j])
        rhs(tau, states[j], q[p], qd[p], qdd[p], winds[p], model, dy, aux[j])
        observe(states[j], joints[j], joint_vel[j], model, obs[j])
        energy[j] = mechanical_energy(states[j], obs[j], model)
    return joints, joint_vel, obs, aux, energy
