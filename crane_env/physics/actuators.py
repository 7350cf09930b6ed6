"""Joint drives: rate-limited velocity commands and joint limits that are never overshot (MODEL.md §5).

A command ``c ∈ [−1, 1]`` asks joint i for the velocity ``c·v_max,i``. The drive reaches it at most at
``a_max,i = v_max,i / ramp_time``, with one constant acceleration per control period ``dt``, so inside a
period every joint is an exact quadratic in time and a step command gives the paper's trapezoid.

Limits: the drive keeps every joint inside the set of states from which a sequence of per-period
constant decelerations (each at most ``a_max``) stops it at its bound. The largest distance such braking
needs from speed ``v`` is :func:`braking_distance`; the acceleration chosen each period is the commanded
one clipped so that the state at the period's end stays inside that envelope, which lands a joint driven
into a bound exactly on it, at rest.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["braking_distance", "plan_accelerations", "joints_at"]

_BISECTION_STEPS = 64


@njit(cache=True)
def braking_distance(v: float, a_max: float, dt: float) -> float:
    """Distance (m or rad) needed to stop from speed ``v >= 0`` braking at most at ``a_max`` with one
    constant deceleration per period ``dt``, stopping at a period boundary (0 for ``v <= 0``)."""
    if v <= 0.0:
        return 0.0
    dv = a_max * dt
    k = math.floor(v / dv)
    # full-strength periods v, v−dv, …, v−k·dv, then one partial period to rest
    return dt * (0.5 * v + k * v - dv * k * (k + 1) * 0.5)


@njit(cache=True)
def _overshoot_high(a: float, x: float, v: float, hi: float, a_max: float, dt: float) -> float:
    v1 = v + a * dt
    return x + v * dt + 0.5 * a * dt * dt + braking_distance(v1, a_max, dt) - hi


@njit(cache=True)
def _overshoot_low(a: float, x: float, v: float, lo: float, a_max: float, dt: float) -> float:
    v1 = v + a * dt
    return lo - (x + v * dt + 0.5 * a * dt * dt - braking_distance(-v1, a_max, dt))


@njit(cache=True)
def _largest_safe_acc(x: float, v: float, hi: float, a_max: float, dt: float) -> float:
    """Largest a in [−a_max, a_max] keeping the end-of-period state inside the upper envelope."""
    if _overshoot_high(a_max, x, v, hi, a_max, dt) <= 0.0:
        return a_max
    lo_a, hi_a = -a_max, a_max
    if _overshoot_high(lo_a, x, v, hi, a_max, dt) > 0.0:
        return lo_a  # already outside the envelope: brake as hard as allowed
    for _ in range(_BISECTION_STEPS):  # the overshoot grows monotonically with a
        mid = 0.5 * (lo_a + hi_a)
        if _overshoot_high(mid, x, v, hi, a_max, dt) <= 0.0:
            lo_a = mid
        else:
            hi_a = mid
    return lo_a


@njit(cache=True)
def _smallest_safe_acc(x: float, v: float, lo: float, a_max: float, dt: float) -> float:
    """Smallest a in [−a_max, a_max] keeping the end-of-period state inside the lower envelope."""
    if _overshoot_low(-a_max, x, v, lo, a_max, dt) <= 0.0:
        return -a_max
    lo_a, hi_a = -a_max, a_max
    if _overshoot_low(hi_a, x, v, lo, a_max, dt) > 0.0:
        return hi_a
    for _ in range(_BISECTION_STEPS):
        mid = 0.5 * (lo_a + hi_a)
        if _overshoot_low(mid, x, v, lo, a_max, dt) <= 0.0:
            hi_a = mid
        else:
            lo_a = mid
    return hi_a


@njit(cache=True)
def plan_accelerations(
    q: np.ndarray,
    qd: np.ndarray,
    command: np.ndarray,
    max_speed: np.ndarray,
    max_acc: np.ndarray,
    limit_lo: np.ndarray,
    limit_hi: np.ndarray,
    dt: float,
    out: np.ndarray,
) -> None:
    """The constant joint accelerations for one control period (written into ``out``, 4 values).

    Args:
        q, qd: joint positions and velocities at the period's start.
        command: normalised velocity commands, clipped to [−1, 1] here.
        max_speed, max_acc: per-joint top speed and acceleration.
        limit_lo, limit_hi: joint bounds (±inf for none).
        dt: control period (s).
    """
    for i in range(4):
        c = min(1.0, max(-1.0, command[i]))
        a = (c * max_speed[i] - qd[i]) / dt
        a = min(max_acc[i], max(-max_acc[i], a))
        if math.isfinite(limit_hi[i]):
            a = min(a, _largest_safe_acc(q[i], qd[i], limit_hi[i], max_acc[i], dt))
        if math.isfinite(limit_lo[i]):
            a = max(a, _smallest_safe_acc(q[i], qd[i], limit_lo[i], max_acc[i], dt))
        out[i] = a


@njit(cache=True)
def joints_at(
    tau: float,
    q0: np.ndarray,
    qd0: np.ndarray,
    qdd: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
) -> None:
    """Joint positions and velocities a time ``tau`` (s) into a constant-acceleration period.

    The outputs may alias the inputs (``joints_at(dt, q, qd, a, q, qd)`` advances in place).
    """
    for i in range(4):
        q[i] = q0[i] + qd0[i] * tau + 0.5 * qdd[i] * tau * tau
        qd[i] = qd0[i] + qdd[i] * tau

