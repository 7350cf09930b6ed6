"""The linear model, the LQR design and the reference path of the classical anti-sway controller.

Per horizontal world axis (x and y alike) the load is the equivalent pendulum of the rope-and-box
compound pendulum's slow mode, ``ω² = (2π / T)²`` with ``T`` from :func:`~agents.classical.shaping.pendulum_period`
(mean of the radial and tangential planes), driven by the boom tip's horizontal acceleration ``u``
(m/s²). With ``c`` the centre of mass C's horizontal position error (m), ``s`` C's horizontal offset from
the tip (m, minus its static wind offset) and ``I = ∫c dt`` (m·s)::

    c̈ = −ω²·s − b·ċ
    s̈ = −ω²·s − b·ċ − u               (s = c − p, p the tip: s̈ = c̈ − u)
    İ = c

``b`` (1/s) is the linearised aerodynamic damping ``1.5·ρ_air·C_D·A·|W| / m`` of the load in the mean
wind ``W`` (the drag's derivative along and across the wind, averaged), so the gains are scheduled on
the rope length (through ``ω``) and on the load's mass, area and the wind (through ``b``). The state
``z = (c, ċ, s, ṡ, I)`` is discretised exactly for the 0.1 s control period with the acceleration
held over the period (zero-order hold; the drives realise a commanded velocity change as a constant
acceleration), and the gain ``K`` solves the discrete LQR ``min Σ zᵀQz + uᵀRu``
(:func:`scipy.linalg.solve_discrete_are`); the feedback is ``u = −K z``.

The reference (:func:`plan_reference`) moves the joints to the time-optimal hanging pose of
:func:`~crane_env.envs.time_bound.point_time_bound`: slew, telescope and luff on synchronised
trapezoids (a speed and acceleration margin left for the feedback), each ZV-shaped for the sway
period at the reference's current rope length; the winch hoists first (a hoist runs from the start)
and lowers last (a lowering ends with the shaped move), so the load never dips below the lower of
its start and target heights. The reference pendulum is the linear model driven by the reference's
tip acceleration, so the feedback only acts on deviations from it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.linalg

from crane_env import CraneParams, LoadParams
from crane_env.envs.time_bound import point_time_bound
from crane_env.physics.kinematics import tip_state

from .shaping import pendulum_period

__all__ = [
    "DEFAULT_WEIGHTS",
    "STORM_WEIGHTS",
    "LQRWeights",
    "ReferencePlan",
    "ReferenceSample",
    "axis_model",
    "closed_loop_eigenvalues",
    "discrete_axis_model",
    "discrete_observer_model",
    "lqr_gain",
    "observer_model",
    "plan_reference",
    "rocking_axis_model",
    "rocking_lqr_gain",
    "sway_omega2",
]


@dataclass(frozen=True)
class LQRWeights:
    """Bryson-style LQR weights: the largest acceptable value of each state and of the input.

    ``Q = diag(1/c², 1/ċ², 1/s², 1/ṡ², 1/I²)``, ``R = 1/u²``.

    Args:
        c: C's position error (m).
        c_rate: C's velocity error (m/s).
        s: C's offset from the tip (m).
        s_rate: its rate (m/s).
        integral: the integral of C's position error (m·s).
        u: tip acceleration (m/s²).
    """

    c: float = 0.15
    c_rate: float = 0.4
    s: float = 0.4
    s_rate: float = 0.25
    integral: float = 0.5
    u: float = 0.25

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """(Q (5, 5), R (1, 1))."""
        q = np.diag([1.0 / v**2 for v in (self.c, self.c_rate, self.s, self.s_rate, self.integral)])
        return q, np.array([[1.0 / self.u**2]])


DEFAULT_WEIGHTS = LQRWeights()
#: Stiffer on C's position and freer in the tip's acceleration: the gusts of a strong wind push the
#: load about more than a calm-air design rejects (chosen on selection seeds: docs/studies/strong-wind-weights.md).
STORM_WEIGHTS = LQRWeights(c=0.05, u=0.6)


@functools.lru_cache(maxsize=65536)
def sway_omega2(rope_length: float, load: LoadParams, gravity: float = 9.81) -> float:
    """ω² (1/s²) of the equivalent pendulum: the slow mode's period, mean of the two planes (cached:
    a plan asks for it at every row, and the rope length is the same on most rows)."""
    period = 0.5 * (
        pendulum_period(rope_length, load, gravity, "radial")
        + pendulum_period(rope_length, load, gravity, "tangential")
    )
    return (2.0 * math.pi / period) ** 2


def axis_model(omega2: float, damping: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Continuous (A (5, 5), B (5, 1)) of one axis, state ``(c, ċ, s, ṡ, I)``, input ``u`` (m/s²)."""
    a = np.zeros((5, 5))
    a[0, 1] = 1.0
    a[1, 2], a[1, 1] = -omega2, -damping
    a[2, 3] = 1.0
    a[3, 2], a[3, 1] = -omega2, -damping
    a[4, 0] = 1.0
    b = np.zeros((5, 1))
    b[3, 0] = -1.0
    return a, b


def _zero_order_hold(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Φ (n, n), Γ (n,)) of ẋ = A x + B u with u held over ``dt`` (s): the exact discretisation."""
    n = a.shape[0]
    m = np.zeros((n + 1, n + 1))
    m[:n, :n], m[:n, n] = a, b[:, 0]
    e = scipy.linalg.expm(m * dt)
    return e[:n, :n], e[:n, n]


def discrete_axis_model(omega2: float, damping: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The exact zero-order-hold discretisation (Φ, Γ) of :func:`axis_model` over ``dt`` (s)."""
    phi, gamma = _zero_order_hold(*axis_model(omega2, damping), dt)
    return phi, gamma.reshape(5, 1)


def _discrete_lqr(phi: np.ndarray, gamma: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The gain K (n,) of ``min Σ zᵀQz + uᵀRu`` for ``z' = Φz + Γu`` (Γ (n, 1)), read-only (cached)."""
    p = scipy.linalg.solve_discrete_are(phi, gamma, q, r)
    k = np.linalg.solve(r + gamma.T @ p @ gamma, gamma.T @ p @ phi)
    k.setflags(write=False)
    return k.reshape(-1)


@functools.lru_cache(maxsize=8192)
def _gain(omega2: float, damping: float, dt: float, weights: LQRWeights) -> np.ndarray:
    phi, gamma = discrete_axis_model(omega2, damping, dt)
    return _discrete_lqr(phi, gamma, *weights.matrices())


def lqr_gain(
    omega2: float, damping: float = 0.0, dt: float = 0.1, weights: LQRWeights = DEFAULT_WEIGHTS
) -> np.ndarray:
    """The discrete LQR gain K (5,) of one axis, ``u = −K·(c, ċ, s, ṡ, I)``.

    Scheduled on ω² (1/s²) and the damping b (1/s); both are rounded (ω² to 0.1 %, b to 0.002/s) so
    that the gains are cached on a fine grid instead of recomputed every step.
    """
    key_w = float(np.exp(np.round(np.log(omega2), 3)))
    key_b = round(float(damping) / 0.002) * 0.002
    return _gain(key_w, key_b, float(dt), weights)


def closed_loop_eigenvalues(
    omega2: float, damping: float = 0.0, dt: float = 0.1, weights: LQRWeights = DEFAULT_WEIGHTS
) -> np.ndarray:
    """Eigenvalues of Φ − ΓK of the discrete design (stable: all inside the unit circle)."""
    phi, gamma = discrete_axis_model(omega2, damping, dt)
    k = lqr_gain(omega2, damping, dt, weights)
    return np.linalg.eigvals(phi - gamma @ k.reshape(1, 5))


# --- the observer's model (noisy track) ------------------------------------------------------------
def _rocking_stiffness(load: LoadParams, gravity: float, axis: int | None) -> float:
    """``k = m·g·h / J`` (1/s²) of the box rocking on its attachment: ``J`` about C for a swing along
    world ``axis`` 0 (``Jyy``) or 1 (``Jxx``) in the start heading, ``None`` the mean of the two."""
    h = float(load.attach_height)
    jxx, jyy, _ = load.inertia
    j = 0.5 * float(jxx + jyy) if axis is None else float(jyy if axis == 0 else jxx)
    return float(load.mass) * float(gravity) * h / j if h > 0 else 0.0


def observer_model(
    rope_length: float, load: LoadParams, damping: float = 0.0, gravity: float = 9.81, axis: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Continuous (A (5, 5), B (5, 1)) of the rope-and-box double pendulum along one horizontal axis.

    The state ``x = (a, ȧ, e, ė, d)``: the attachment P's horizontal offset from the tip
    ``a = L·sin α`` (m, what the rope-angle sensor measures), the box's own offset of C from P
    ``e = h·sin β`` (m, invisible to the sensor: the box rocking on its attachment), their rates, and
    ``d`` (m/s²) the force per mass on C that the anemometer's drag does not explain (a random walk).
    The input ``v = f − u − b·ṗ`` (m/s²): the anemometer's drag per mass ``f``, the tip's horizontal
    acceleration ``u`` and the aerodynamic damping ``b`` (1/s) of the tip's velocity ``ṗ``. Linearised
    about the hanging load (``J`` the box's moment of inertia about C for a swing along world ``axis``
    0 (x: about body y, ``Jyy``) or 1 (y: ``Jxx``) with the box in its start heading, body axes along
    the world's; ``None``: the mean of the two)::

        C̈ = p̈ + ä + ë = −g·a/L + f + d − b·(ṗ + ȧ + ė)       (the box's translation)
        ë = k·(h·a/L − e),  k = m·g·h / J                      (its rotation about C: J·β̈ = m·g·h·(α − β))

    With ``h = 0`` the box cannot rock (``e ≡ 0``) and this is the simple pendulum. C's offset from
    the tip, the LQR's ``s``, is ``a + e``.
    """
    length, h, g = max(float(rope_length), 1e-3), float(load.attach_height), float(gravity)
    k = _rocking_stiffness(load, g, axis)
    a = np.zeros((5, 5))
    a[0, 1] = 1.0
    a[1] = (-(g + k * h) / length, -damping, k, -damping, 1.0)
    a[2, 3] = 1.0
    a[3, 0], a[3, 2] = k * h / length, -k
    b = np.zeros((5, 1))
    b[1, 0] = 1.0
    return a, b


def discrete_observer_model(
    rope_length: float,
    load: LoadParams,
    damping: float,
    dt: float,
    gravity: float = 9.81,
    axis: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The zero-order-hold discretisation (Φ, Γ) of :func:`observer_model` over ``dt`` (s)."""
    return _zero_order_hold(*observer_model(rope_length, load, damping, gravity, axis), dt)


def rocking_axis_model(
    rope_length: float, load: LoadParams, damping: float = 0.0, gravity: float = 9.81, axis: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Continuous (A (7, 7), B (7, 1)) of one axis of the rope-and-box double pendulum for the LQR.

    The state ``z = (c, ċ, a, ȧ, e, ė, I)``: C's position error (m) and rate, the attachment's offset
    from the tip ``a`` and the box's offset of C from the attachment ``e`` (m, as in
    :func:`observer_model`, minus their reference and static wind offsets) and their rates, and
    ``I = ∫c dt`` (m·s); the input ``u`` the tip's horizontal acceleration (m/s²)::

        c̈ = −g·a/L − b·ċ
        ä = c̈ − u − ë
        ë = k·(h·a/L − e),  k = m·g·h / J
        İ = c
    """
    length, h, g = max(float(rope_length), 1e-3), float(load.attach_height), float(gravity)
    k = _rocking_stiffness(load, g, axis)
    a = np.zeros((7, 7))
    a[0, 1] = 1.0
    a[1, 1], a[1, 2] = -damping, -g / length
    a[2, 3] = 1.0
    a[3, 1], a[3, 2], a[3, 4] = -damping, -(g + k * h) / length, k
    a[4, 5] = 1.0
    a[5, 2], a[5, 4] = k * h / length, -k
    a[6, 0] = 1.0
    b = np.zeros((7, 1))
    b[3, 0] = -1.0
    return a, b


#: How the seven states of :func:`rocking_axis_model` map to the five the weights are given on:
#: (c, ċ, s = a + e, ṡ = ȧ + ė, I).
_FIVE_OF_SEVEN = np.array(
    [
        [1, 0, 0, 0, 0, 0, 0],
        [0, 1, 0, 0, 0, 0, 0],
        [0, 0, 1, 0, 1, 0, 0],
        [0, 0, 0, 1, 0, 1, 0],
        [0, 0, 0, 0, 0, 0, 1],
    ],
    dtype=float,
)


@functools.lru_cache(maxsize=8192)
def _rocking_gain(
    rope_length: float,
    load: LoadParams,
    damping: float,
    dt: float,
    weights: LQRWeights,
    rocking: float,
    gravity: float,
    axis: int | None,
) -> np.ndarray:
    phi, gamma = _zero_order_hold(*rocking_axis_model(rope_length, load, damping, gravity, axis), dt)
    q5, r = weights.matrices()
    q = _FIVE_OF_SEVEN.T @ q5 @ _FIVE_OF_SEVEN
    q[5, 5] += 1.0 / rocking**2
    return _discrete_lqr(phi, gamma.reshape(7, 1), q, r)


def rocking_lqr_gain(
    rope_length: float,
    load: LoadParams,
    damping: float = 0.0,
    dt: float = 0.1,
    weights: LQRWeights = DEFAULT_WEIGHTS,
    rocking: float = 0.1,
    gravity: float = 9.81,
    axis: int | None = None,
) -> np.ndarray:
    """The discrete LQR gain K (7,) of :func:`rocking_axis_model`, ``u = −K·(c, ċ, a, ȧ, e, ė, I)``.

    The weights are those of the five-state design on (c, ċ, a + e, ȧ + ė, I), plus ``1/rocking²``
    on the rocking rate ė (``rocking`` in m/s): the box's rocking is damped by the feedback instead
    of being left to the air. ρ is rounded to 1 cm and b to 0.002/s for the cache. A load without an
    attachment offset (``h = 0``) cannot rock: ValueError (use :func:`lqr_gain`).
    """
    if not load.attach_height > 0:
        raise ValueError(f"load.attach_height: the rocking design needs h > 0, got {load.attach_height!r}")
    key_l = round(float(rope_length), 2)
    key_b = round(float(damping) / 0.002) * 0.002
    return _rocking_gain(key_l, load, key_b, float(dt), weights, float(rocking), float(gravity), axis)


# --- the reference path ------------------------------------------------------------------------
@dataclass(frozen=True)
class ReferencePlan:
    """The reference, sampled at the control steps ``k = 0 … n − 1`` (held after the last).

    Attributes:
        q, qd (n, 4): joints (φ rad unwrapped, r m, θ rad, ρ m) and their velocities.
        tip (n, 3), tip_velocity (n, 3): the boom tip Ω of the reference (m, m/s).
        tip_acceleration (n, 2): mean horizontal tip acceleration over step k (m/s²).
        sway (n, 2), sway_rate (n, 2): the reference pendulum's C-minus-tip offset (m, m/s).
        com (n, 3): C of the reference (tip + sway offset horizontally; hanging below the tip).
        target (3,): the target point of C (m); pose (4,): the reference's end pose.
        end: first step at which the reference is at rest at its end pose.
    """

    q: np.ndarray
    qd: np.ndarray
    tip: np.ndarray
    tip_velocity: np.ndarray
    tip_acceleration: np.ndarray
    sway: np.ndarray
    sway_rate: np.ndarray
    com: np.ndarray
    target: np.ndarray
    pose: np.ndarray
    end: int

    def at(self, k: int) -> int:
        """The row for step ``k`` (the last row after the end)."""
        return min(max(k, 0), len(self.q) - 1)

    def sample(self, tau: float, rate: float = 1.0) -> ReferenceSample:
        """The reference at reference time ``tau`` (control steps, fractional: linear between rows,
        held before the first and after the last) run at ``rate`` reference steps per control step:
        velocities scale by ``rate``, accelerations by ``rate²`` (the rate taken as constant). At an
        integer ``tau`` and ``rate`` 1 it is exactly the plan's row."""
        if not (math.isfinite(tau) and math.isfinite(rate)):
            raise ValueError(f"tau, rate: expected finite numbers, got {tau!r}, {rate!r}")
        k = math.floor(tau)
        w = tau - k
        i, j = self.at(k), self.at(k + 1)

        def row(x: np.ndarray) -> np.ndarray:
            return x[i] if w == 0.0 or i == j else (1.0 - w) * x[i] + w * x[j]

        sample = ReferenceSample(
            q=row(self.q),
            qd=row(self.qd),
            tip_velocity=row(self.tip_velocity),
            tip_acceleration=row(self.tip_acceleration),
            sway=row(self.sway),
            sway_rate=row(self.sway_rate),
            com=row(self.com),
        )
        if rate == 1.0:
            return sample
        return sample._replace(
            qd=rate * sample.qd,
            tip_velocity=rate * sample.tip_velocity,
            tip_acceleration=rate * rate * sample.tip_acceleration,
            sway_rate=rate * sample.sway_rate,
        )


class ReferenceSample(NamedTuple):
    """One instant of a :class:`ReferencePlan` (:meth:`ReferencePlan.sample`), rows of its arrays:
    q, qd (4,) (rad, m; rad/s, m/s), tip_velocity (3,) (m/s), tip_acceleration (2,) (m/s²), sway,
    sway_rate (2,) (m, m/s), com (3,) (m)."""

    q: np.ndarray
    qd: np.ndarray
    tip_velocity: np.ndarray
    tip_acceleration: np.ndarray
    sway: np.ndarray
    sway_rate: np.ndarray
    com: np.ndarray


def _trapezoid(distance: float, duration: float, accel: float, n: int, dt: float) -> np.ndarray:
    """Velocity samples (n,) at ``t = k·dt`` of a rest-to-rest trapezoid covering ``distance`` in
    ``duration`` with acceleration ``accel``, scaled so that its trapezoidal-rule integral is exact."""
    v = np.zeros(n)
    d = abs(distance)
    if d == 0.0 or duration <= 0.0:
        return v
    disc = max(accel * accel * duration * duration - 4.0 * accel * d, 0.0)
    peak = 0.5 * (accel * duration - math.sqrt(disc))
    ramp = peak / accel
    t = np.arange(n) * dt
    v = peak * np.clip(np.minimum(t, duration - t) / ramp, 0.0, 1.0)
    return _scaled(np.sign(distance) * v, distance, dt)


def _scaled(v: np.ndarray, distance: float, dt: float) -> np.ndarray:
    moved = float(np.sum(0.5 * (v[1:] + v[:-1])) * dt)
    return v * (distance / moved) if moved != 0.0 else v


def _rest_to_rest(d: float, v: float, a: float) -> float:
    d = abs(d)
    return d / v + v / a if d * a >= v * v else 2.0 * math.sqrt(d / a)


def plan_reference(
    start: Sequence[float] | np.ndarray,
    target: Sequence[float] | np.ndarray,
    load: LoadParams,
    crane: CraneParams,
    speed_margin: float = 0.9,
    accel_margin: float = 0.8,
) -> ReferencePlan:
    """The ZV-shaped reference from the joints ``start`` (at rest) to hang C at ``target`` (m).

    Args:
        start: (φ, r, θ, ρ) at the start (φ as observed; the plan's φ continues from it).
        target: C's target point (m).
        load, crane: the load's nominal parameters and the crane (limits, drives, geometry).
        speed_margin, accel_margin: fractions of the top speeds and accelerations the reference uses
            (the rest is left to the feedback).
    """
    dt = crane.control_period
    q0 = np.asarray(start, dtype=float)
    bound = point_time_bound(q0, target, crane, load)
    pose = np.asarray(bound.pose, dtype=float)
    dist = pose - q0
    vmax = np.asarray(crane.max_speeds, dtype=float) * speed_margin
    amax = np.asarray(crane.max_accelerations, dtype=float) * accel_margin
    times = [_rest_to_rest(dist[j], vmax[j], amax[j]) for j in range(4)]
    t_move = max(times[:3])
    t_move = max(t_move, times[3]) if dist[3] != 0 else t_move
    n_move = math.ceil(t_move / dt) + 1
    g = crane.gravity

    def delay_of(rho: float) -> int:
        """The ZV shaper's delay (control periods): half the sway period at rope length ``rho``."""
        return math.floor(math.pi / math.sqrt(sway_omega2(max(rho, 1e-3), load, g)) / dt + 0.5)

    d_end = delay_of(pose[3])
    d_max = max(delay_of(q0[3]), d_end)
    n = n_move + d_max + 2
    # winch: hoist first (from the start), lower last (ending with the shaped move)
    t_w = times[3]
    n_w = math.ceil(t_w / dt) + 1
    vw = _trapezoid(dist[3], t_w, amax[3], n_w, dt)
    qd = np.zeros((n, 4))
    if dist[3] < 0:
        qd[:n_w, 3] = vw
    elif dist[3] > 0:
        end = min(n_move + d_end, n)
        qd[end - n_w : end, 3] = vw
    rho = q0[3] + np.concatenate(([0.0], np.cumsum(0.5 * (qd[1:, 3] + qd[:-1, 3]) * dt)))
    delays = np.array([delay_of(float(x)) for x in rho])
    for j in range(3):
        v = _trapezoid(dist[j], t_move, amax[j], n_move, dt)
        raw = np.zeros(n)
        raw[:n_move] = v
        shaped = 0.5 * raw.copy()
        late = np.arange(n) - delays
        on = late >= 0
        shaped[on] += 0.5 * raw[late[on]]
        qd[:, j] = _scaled(shaped, dist[j], dt) if dist[j] != 0 else 0.0
    q = q0 + np.vstack((np.zeros(4), np.cumsum(0.5 * (qd[1:] + qd[:-1]) * dt, axis=0)))
    q[-1] = pose
    qd[-1] = 0.0
    r0, h0 = crane.boom_foot_offset, crane.boom_foot_height
    tips = np.array(
        [
            tip_state(q[k, 0], q[k, 1], q[k, 2], qd[k, 0], qd[k, 1], qd[k, 2], 0.0, 0.0, 0.0, r0, h0)
            for k in range(n)
        ]
    )
    tip, tip_vel = tips[:, :3], tips[:, 3:6]
    acc = np.zeros((n, 2))
    acc[:-1] = (tip_vel[1:, :2] - tip_vel[:-1, :2]) / dt
    # the reference pendulum: the linear model driven by the reference's tip acceleration
    sway, sway_rate = np.zeros((n, 2)), np.zeros((n, 2))
    for k in range(n - 1):  # on scalars: a loop over the rows of small numpy arrays costs more than the plan
        w2 = sway_omega2(max(float(q[k, 3]), 1e-3), load, g)
        w = math.sqrt(w2)
        cw, sw = math.cos(w * dt), math.sin(w * dt)
        a_s, a_v, a_u = sw / w, (1.0 - cw) / w2, -w * sw
        for axis in range(2):
            x, xd, u = float(sway[k, axis]), float(sway_rate[k, axis]), -float(acc[k, axis])
            sway[k + 1, axis] = cw * x + a_s * xd + a_v * u
            sway_rate[k + 1, axis] = a_u * x + cw * xd + a_s * u
    sway[-1] = sway_rate[-1] = 0.0
    moving = np.nonzero(np.any(np.abs(qd) > 1e-12, axis=1))[0]
    end = int(moving[-1]) + 1 if len(moving) else 0
    sway[end:] = sway_rate[end:] = 0.0
    com = tip.copy()
    com[:, :2] += sway
    com[:, 2] -= q[:, 3] + load.attach_height
    return ReferencePlan(
        q=q,
        qd=qd,
        tip=tip,
        tip_velocity=tip_vel,
        tip_acceleration=acc,
        sway=sway,
        sway_rate=sway_rate,
        com=com,
        target=np.asarray(target, dtype=float),
        pose=pose,
        end=end,
    )
