"""The LQR (:mod:`agents.classical.lqr`) as compiled kernels over N controllers at once.

:class:`BatchedLQR` steps N controllers (one per sub-environment of a vector env) from an ``(N, 44)``
(or ``(N, 42)``, ``observe_wind=False``) observation array to an ``(N, 4)`` action array;
:class:`~agents.classical.lqr.LQRAgent` is this kernel with N = 1. The controller exists only here;
its design (the settings, the models, the reference plan) is :mod:`agents.classical.lqr_model`.

Layout, in the manner of gymnax and brax: the controllers' state lives in explicit arrays
(:class:`KernelState`, one row per controller) and the design in a frozen parameter vector
(:func:`kernel_params`); :func:`lqr_step` is a compiled function of (parameters, state,
observation) that writes the actions and advances the state in place. The per-episode set-up — the
reference plan (:func:`~agents.classical.lqr_model.plan_reference`) and the load's parameters — runs in
Python once per episode, on the first observation after :meth:`BatchedLQR.reset`; every per-step
operation is compiled: the wind feed-forward, the gain schedule, the drive model and the Kalman
filters under both headings with the Smith predictor, and the joint commands.

The gains: the design module (:mod:`agents.classical.lqr_model`) solves the discrete algebraic
Riccati equation by scipy's Schur method; the kernel solves it on a grid of the rope length (1 cm;
the observer's model on 1 mm), of ω² for the slow-mode design (0.1 %) and of the aerodynamic damping
(0.002/s), by the structured doubling algorithm in float64 iterated to convergence, and the
zero-order holds by a Padé(13) scaling-and-squaring matrix exponential, each cached per controller;
the two solvers agree to about 1e-12 (``tests/test_lqr_kernel.py`` checks the gains and the
observer's model against the design module's).

No fastmath: the same seed gives the same bits.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import njit

from crane_env import CraneParams
from crane_env.envs.contract import OBSERVATION, OBSERVATION_NO_WIND
from crane_env.physics.actuators import plan_joint
from crane_env.physics.kinematics import tip_state
from crane_env.physics.layout import Field, Layout

from ..base import observed_load
from .lqr_linalg import dlqr_gain, dlqr_gain7, matmul, zero_order_hold
from .lqr_model import (
    LQR_PRESETS,
    MAX_CLOCK_RATE,
    LQRConfig,
    LQRWeights,
    ReferencePlan,
    axis_matrices,
    observer_matrices,
    plan_reference,
    rocking_matrices,
)
from .shaping import compound_period

__all__ = [
    "BATCHED_PRESETS",
    "BatchedLQR",
    "KernelState",
    "box_offset",
    "kernel_params",
    "lqr_step",
    "plan_table",
    "weight_level",
    "weight_sets",
]

#: The registry's names (:func:`agents.load_agent`) of the designs this kernel runs, and their
#: :data:`~agents.classical.lqr.LQR_PRESETS` (``classical`` is ``lqr``).
BATCHED_PRESETS = {"lqr": "lqr", "classical": "lqr", "lqr_fast": "lqr_fast"}

# --- the layouts of the kernel's arrays (the offsets below are derived from them) ------------------
#: The frozen parameter vector (:func:`kernel_params`).
PARAMS = Layout(
    "lqr_params",
    [
        Field("control_period", 1, "s"),
        Field("gravity", 1, "m/s²"),
        Field("air_density", 1, "kg/m³"),
        Field("boom_foot_offset", 1, "m"),
        Field("boom_foot_height", 1, "m"),
        Field("winch_min", 1, "m", "the winch's lower limit"),
        Field("max_speeds", 4, "-", "per joint"),
        Field("max_accelerations", 4, "-", "per joint"),
        Field("limits_low", 4, "-", "per joint"),
        Field("limits_high", 4, "-", "per joint"),
        Field("null_gain", 1, "1/s"),
        Field("height_gain", 1, "1/s"),
        Field("integral_limit", 1, "m·s"),
        Field("wind_time_constant", 1, "s"),
        Field("mean_wind_time_constant", 1, "s"),
        Field("rope_sigma", 1, "rad"),
        Field("process_noise", 5, "-", "the filter's process noise, the diagonal over (a, ȧ, e, ė, d)"),
        Field("sensor_delay_steps", 1),
        Field("dead_time_steps", 1),
        Field("per_axis", 1),
        Field("heading_filter", 1),
        Field("heading_memory", 1, "s"),
        Field("heading_margin", 1),
        Field("rocking", 1, "m/s", "NaN: the slow-mode design"),
        Field("storm_low", 1, "m/s²"),
        Field("storm_high", 1, "m/s²"),
        Field("storm", 1, "-", "1 with storm weights"),
        Field("weights", 30, "-", "5 levels × (c, ċ, s, ṡ, I, u)"),
    ],
)
_P_DT, _P_G, _P_AIR = PARAMS.offset("control_period"), PARAMS.offset("gravity"), PARAMS.offset("air_density")
_P_R0, _P_H0 = PARAMS.offset("boom_foot_offset"), PARAMS.offset("boom_foot_height")
_P_WMIN = PARAMS.offset("winch_min")
_P_VMAX, _P_AMAX = PARAMS.offset("max_speeds"), PARAMS.offset("max_accelerations")
_P_LO, _P_HI = PARAMS.offset("limits_low"), PARAMS.offset("limits_high")
_P_NULL, _P_HEIGHT, _P_ILIM = (
    PARAMS.offset("null_gain"),
    PARAMS.offset("height_gain"),
    PARAMS.offset("integral_limit"),
)
_P_WTC, _P_MTC = PARAMS.offset("wind_time_constant"), PARAMS.offset("mean_wind_time_constant")
_P_SIGMA, _P_QN = PARAMS.offset("rope_sigma"), PARAMS.offset("process_noise")
_P_LS, _P_LD = PARAMS.offset("sensor_delay_steps"), PARAMS.offset("dead_time_steps")
_P_PERAXIS, _P_HEADING = PARAMS.offset("per_axis"), PARAMS.offset("heading_filter")
_P_MEMORY, _P_MARGIN = PARAMS.offset("heading_memory"), PARAMS.offset("heading_margin")
_P_ROCKING, _P_SLO, _P_SHI = PARAMS.offset("rocking"), PARAMS.offset("storm_low"), PARAMS.offset("storm_high")
_P_STORM, _P_WEIGHTS = PARAMS.offset("storm"), PARAMS.offset("weights")
_P_SIZE = PARAMS.size

#: The per-controller scalar state (:attr:`KernelState.scalars`).
SCALARS = Layout(
    "lqr_scalars",
    [
        Field("started", 1),
        Field("noisy", 1),
        Field("tau", 1, "-", "the reference's clock (control steps)"),
        Field("rate", 1, "-", "its rate"),
        Field("phi", 1, "rad", "the unwrapped slew"),
        Field("integral", 2, "m·s", "∫c"),
        Field("wind", 2, "m/s", "the filtered anemometer"),
        Field("mean_wind", 2, "m/s"),
        Field("q", 4, "-", "the drive model's joints"),
        Field("qd", 4, "-", "and rates"),
        Field("commands_given", 1),
        Field("turned", 1, "-", "the heading in use"),
        Field("score", 2, "-", "the two headings' log-likelihoods"),
        Field("mass", 1, "kg"),
        Field("length", 1, "m"),
        Field("width", 1, "m"),
        Field("height", 1, "m"),
        Field("attach_height", 1, "m"),
        Field("drag_coefficient", 1),
        Field("stiffness", 3, "1/s²", "m·g·h/J along world x, y (start heading) and with the mean J"),
        Field("plan_rows", 1),
        Field("plan_end", 1, "-", "the plan's end step"),
        Field("target", 3, "m", "C's target"),
        Field("gain_solves", 1, "-", "Riccati solves so far (diagnostics)"),
        Field("observer_solves", 1, "-", "observer discretisations so far (diagnostics)"),
        Field("jxx", 1, "kg·m²", "the box's inertia about body x (the slow mode's period)"),
        Field("jyy", 1, "kg·m²", "about body y"),
    ],
)
_S_STARTED, _S_NOISY, _S_TAU = SCALARS.offset("started"), SCALARS.offset("noisy"), SCALARS.offset("tau")
_S_RATE, _S_PHI, _S_INT = SCALARS.offset("rate"), SCALARS.offset("phi"), SCALARS.offset("integral")
_S_WIND, _S_MWIND = SCALARS.offset("wind"), SCALARS.offset("mean_wind")
_S_Q, _S_QD = SCALARS.offset("q"), SCALARS.offset("qd")
_S_K, _S_TURNED, _S_SCORE = (
    SCALARS.offset("commands_given"),
    SCALARS.offset("turned"),
    SCALARS.offset("score"),
)
_S_MASS, _S_LEN, _S_WID = SCALARS.offset("mass"), SCALARS.offset("length"), SCALARS.offset("width")
_S_HGT, _S_ATT, _S_CD = (
    SCALARS.offset("height"),
    SCALARS.offset("attach_height"),
    SCALARS.offset("drag_coefficient"),
)
_S_STIFF, _S_NPLAN, _S_END = (
    SCALARS.offset("stiffness"),
    SCALARS.offset("plan_rows"),
    SCALARS.offset("plan_end"),
)
_S_TARGET = SCALARS.offset("target")
_S_NGAIN, _S_NOBS = SCALARS.offset("gain_solves"), SCALARS.offset("observer_solves")
_S_JXX, _S_JYY = SCALARS.offset("jxx"), SCALARS.offset("jyy")
_S_SIZE = SCALARS.size

#: A row of the reference plan as the kernel reads it (:func:`plan_table`).
PLAN_ROW = Layout(
    "lqr_plan_row",
    [
        Field("q", 4),
        Field("qd", 4),
        Field("tip_velocity", 3, "m/s"),
        Field("tip_acceleration", 2, "m/s²"),
        Field("sway", 2, "m"),
        Field("sway_rate", 2, "m/s"),
        Field("com", 3, "m"),
    ],
)
_C_Q, _C_QD, _C_TV = PLAN_ROW.offset("q"), PLAN_ROW.offset("qd"), PLAN_ROW.offset("tip_velocity")
_C_ACC, _C_SW, _C_SWR = (
    PLAN_ROW.offset("tip_acceleration"),
    PLAN_ROW.offset("sway"),
    PLAN_ROW.offset("sway_rate"),
)
_C_COM = PLAN_ROW.offset("com")
_C_SIZE = PLAN_ROW.size

# recorded periods: rope length, damping, tip acceleration (2), mid-period tip velocity (2), drag (2)
_R_SIZE = 8

# per controller, 4-way set-associative (first in, first out within a set): (ρ cm, b index, weight
# level, inertia axis) and the solve that filled the slot → K (7). Direct-mapped, a slot's collisions
# re-solved 15-30 % of the gains (an episode visits up to about 700 points)
_GAIN_SLOTS = 1024
_GAIN_WAYS = 4
_OBS_SLOTS = 256  # per controller: (ρ mm, b index, inertia axis) → (Φ (5, 5), Γ (5))

_JOINTS = OBSERVATION.offset("joints")
_RATES = OBSERVATION.offset("joint_rates")
_COM_ERR = OBSERVATION.offset("com_error")
_COM_VEL = OBSERVATION.offset("com_velocity")
_SWAY = OBSERVATION.offset("sway")
_BODY_Z = OBSERVATION.offset("body_z")
_BODY_X = OBSERVATION.offset("body_x")
_WIND = OBSERVATION.offset("anemometer")
_OMEGA = OBSERVATION.offset("omega")


def kernel_params(config: LQRConfig) -> np.ndarray:
    """The frozen parameter vector (float64, read-only) of :func:`lqr_step` for ``config``: the crane,
    the design settings and the five weight sets of the wind schedule (:func:`weight_level`: the
    calm weights, three steps interpolated between, the storm weights)."""
    crane: CraneParams = config.crane
    p = np.zeros(_P_SIZE)
    p[_P_DT], p[_P_G], p[_P_AIR] = crane.control_period, crane.gravity, crane.air_density
    p[_P_R0], p[_P_H0], p[_P_WMIN] = crane.boom_foot_offset, crane.boom_foot_height, crane.winch_limits[0]
    limits = np.asarray(crane.limits, dtype=float)
    p[_P_VMAX : _P_VMAX + 4] = np.asarray(crane.max_speeds, dtype=float)
    p[_P_AMAX : _P_AMAX + 4] = np.asarray(crane.max_accelerations, dtype=float)
    p[_P_LO : _P_LO + 4], p[_P_HI : _P_HI + 4] = limits[:, 0], limits[:, 1]
    p[_P_NULL], p[_P_HEIGHT], p[_P_ILIM] = config.null_gain, config.height_gain, config.integral_limit
    p[_P_WTC], p[_P_MTC], p[_P_SIGMA] = (
        config.wind_time_constant,
        config.mean_wind_time_constant,
        config.rope_sigma,
    )
    qa, qe, qd = config.process_noise
    p[_P_QN : _P_QN + 5] = (0.0, qa * qa, 0.0, qe * qe, qd * qd)
    p[_P_LS], p[_P_LD] = config.sensor_delay_steps, config.dead_time_steps
    p[_P_PERAXIS] = float(config.per_axis)
    p[_P_HEADING] = float(config.heading_filter and config.per_axis)
    p[_P_MEMORY], p[_P_MARGIN] = config.heading_memory, config.heading_margin
    p[_P_ROCKING] = math.nan if config.rocking is None else config.rocking
    p[_P_SLO], p[_P_SHI] = config.storm_schedule
    p[_P_STORM] = float(config.storm_weights is not None)
    calm = dataclasses.astuple(config.weights)
    storm = calm if config.storm_weights is None else dataclasses.astuple(config.storm_weights)
    for i, level in enumerate((0.0, 0.25, 0.5, 0.75, 1.0)):
        if level == 0.0:
            w = calm
        elif level == 1.0:
            w = storm
        else:
            w = dataclasses.astuple(
                LQRWeights(*(a + level * (b - a) for a, b in zip(calm, storm, strict=True)))
            )
        p[_P_WEIGHTS + 6 * i : _P_WEIGHTS + 6 * i + 6] = w
    p.setflags(write=False)
    return p


@dataclasses.dataclass
class KernelState:
    """The state of N controllers, one row each (the arrays :func:`lqr_step` advances in place).

    Attributes:
        scalars (N, 41): the episode's scalars (started, noisy, reference clock and rate, unwrapped
            slew, ∫c, the filtered and mean wind, the drive model's joints, the commands given, the
            heading hypothesis and its scores, the load, its rocking stiffness and inertias, the plan's length,
            end and target, and the Riccati solves and observer discretisations so far).
        plan (N, rows, 20): the reference plan's rows (q, q̇, tip velocity and acceleration, the
            reference pendulum's offset and rate, C); grown when a plan is longer.
        commands (N, ld + 1, 4): the last commands given (noisy track), a ring by command index.
        periods (N, ls + 1, 8): the last recorded periods of the drives (noisy track), a ring.
        kf_x (N, 2, 5, 2), kf_p (N, 2, 2, 5, 5): the filter's state (a, ȧ, e, ė, d) per heading and
            axis one reading ago, and its covariance per heading and axis.
        estimate (N, 5, 2): the filter's last estimate predicted to when the command acts.
        gain_keys (N, 1024, 5), gains (N, 1024, 7): the cache of the LQR gains (key, the solve
            that filled the slot).
        obs_keys (N, 256, 3), obs_models (N, 256, 5, 6): the cache of the observer's (Φ | Γ).
    """

    scalars: np.ndarray
    plan: np.ndarray
    commands: np.ndarray
    periods: np.ndarray
    kf_x: np.ndarray
    kf_p: np.ndarray
    estimate: np.ndarray
    gain_keys: np.ndarray
    gains: np.ndarray
    obs_keys: np.ndarray
    obs_models: np.ndarray

    @classmethod
    def zeros(cls, num: int, config: LQRConfig, rows: int = 64) -> KernelState:
        """The state of ``num`` controllers before their first episode."""
        state = cls(
            scalars=np.zeros((num, _S_SIZE)),
            plan=np.zeros((num, rows, _C_SIZE)),
            commands=np.zeros((num, config.dead_time_steps + 1, 4)),
            periods=np.zeros((num, config.sensor_delay_steps + 1, _R_SIZE)),
            kf_x=np.zeros((num, 2, 5, 2)),
            kf_p=np.zeros((num, 2, 2, 5, 5)),
            estimate=np.zeros((num, 5, 2)),
            gain_keys=np.full((num, _GAIN_SLOTS, 5), -1, dtype=np.int64),
            gains=np.zeros((num, _GAIN_SLOTS, 7)),
            obs_keys=np.full((num, _OBS_SLOTS, 3), -1, dtype=np.int64),
            obs_models=np.zeros((num, _OBS_SLOTS, 5, 6)),
        )
        return state


# --- the models (agents.classical.lqr_model) ---------------------------------------------------------------
@njit(cache=True)
def _rocking_gain(
    rho: float,
    h: float,
    stiff: float,
    damping: float,
    dt: float,
    g: float,
    weights: np.ndarray,
    rocking: float,
    out: np.ndarray,
) -> None:
    """K (7,) of the double pendulum's LQR (classical_model.rocking_lqr_gain, at its grid point)."""
    a, b = rocking_matrices(rho, h, stiff, damping, g)
    phi, gamma = zero_order_hold(a, b, dt)
    # Q = Tᵀ diag(1/w²) T with T the map (c, ċ, a + e, ȧ + ė, I) of the seven states, plus 1/rocking² on ė
    qc, qcd, qs = 1.0 / weights[0] ** 2, 1.0 / weights[1] ** 2, 1.0 / weights[2] ** 2
    qsd, qi = 1.0 / weights[3] ** 2, 1.0 / weights[4] ** 2
    q = np.zeros((7, 7))
    q[0, 0], q[1, 1], q[6, 6] = qc, qcd, qi
    q[2, 2] = q[2, 4] = q[4, 2] = q[4, 4] = qs
    q[3, 3] = q[3, 5] = q[5, 3] = q[5, 5] = qsd
    q[5, 5] += 1.0 / rocking**2
    dlqr_gain7(phi, gamma, q, 1.0 / weights[5] ** 2, out)


@njit(cache=True)
def _pendulum_gain(omega2: float, damping: float, dt: float, weights: np.ndarray, out: np.ndarray) -> None:
    """K (5,) of the slow mode's LQR (classical_model.lqr_gain, at its grid point)."""
    a, b = axis_matrices(omega2, damping)
    phi, gamma = zero_order_hold(a, b, dt)
    q = np.zeros((5, 5))
    for i in range(5):
        q[i, i] = 1.0 / weights[i] ** 2
    dlqr_gain(phi, gamma, q, 1.0 / weights[5] ** 2, out)


@njit(cache=True)
def _slot(a: int, b: int, c: int, d: int, slots: int) -> int:
    h = (a * 1000003) ^ (b * 8191) ^ (c * 131) ^ (d * 7)
    return (h & 0x7FFFFFFF) % slots


@njit(cache=True)
def _gain_slot(keys: np.ndarray, s: np.ndarray, a: int, b: int, c: int, d: int) -> tuple[int, bool]:
    """The slot of key (a, b, c, d) in the set-associative table ``keys`` and whether it holds it
    (else: the set's oldest slot, now keyed (a, b, c, d), to be filled)."""
    h = (a * 73856093) ^ (b * 19349663) ^ (c * 83492791) ^ ((d + 2) * 2654435761)
    first = ((h & 0x7FFFFFFF) % (keys.shape[0] // _GAIN_WAYS)) * _GAIN_WAYS
    oldest = first
    for i in range(first, first + _GAIN_WAYS):
        if keys[i, 0] == a and keys[i, 1] == b and keys[i, 2] == c and keys[i, 3] == d:
            return i, True
        if keys[i, 4] < keys[oldest, 4]:
            oldest = i
    keys[oldest, 0], keys[oldest, 1], keys[oldest, 2], keys[oldest, 3] = a, b, c, d
    keys[oldest, 4] = int(s[_S_NGAIN])
    s[_S_NGAIN] += 1.0
    return oldest, False


@njit(cache=True)
def _gain_row(
    p: np.ndarray,
    s: np.ndarray,
    keys: np.ndarray,
    table: np.ndarray,
    rho: float,
    damping: float,
    level: int,
    axis: int,
) -> np.ndarray:
    """The cached gain row (7,) for rope length ρ, damping b, weight level and inertia axis (-1: mean)."""
    ib = int(np.rint(damping / 0.002))
    il = int(np.rint(rho * 100.0))
    i, held = _gain_slot(keys, s, il, ib, level, axis)
    if not held:
        w = p[_P_WEIGHTS + 6 * level : _P_WEIGHTS + 6 * level + 6]
        stiff = s[_S_STIFF + (2 if axis < 0 else axis)]
        _rocking_gain(il / 100.0, s[_S_ATT], stiff, ib * 0.002, p[_P_DT], p[_P_G], w, p[_P_ROCKING], table[i])
    return table[i]


@njit(cache=True)
def _pendulum_row(
    p: np.ndarray, s: np.ndarray, keys: np.ndarray, table: np.ndarray, rho: float, damping: float, level: int
) -> np.ndarray:
    """The cached slow-mode gain (5,) (lqr_model.lqr_gain of lqr_model.sway_omega2: the compound
    pendulum's period, the mean of the radial and tangential planes, on its grid of ω²)."""
    g, m, h = p[_P_G], s[_S_MASS], s[_S_ATT]
    period = 0.5 * (compound_period(m, rho, h, g, s[_S_JYY]) + compound_period(m, rho, h, g, s[_S_JXX]))
    omega2 = (2.0 * math.pi / period) ** 2
    iw = int(np.rint(math.log(omega2) * 1000.0))
    ib = int(np.rint(damping / 0.002))
    i, held = _gain_slot(keys, s, iw, ib, level, 99)
    if not held:
        w = p[_P_WEIGHTS + 6 * level : _P_WEIGHTS + 6 * level + 6]
        _pendulum_gain(math.exp(iw / 1000.0), ib * 0.002, p[_P_DT], w, table[i, :5])
    return table[i, :5]


@njit(cache=True)
def _observer_row(
    p: np.ndarray, s: np.ndarray, keys: np.ndarray, table: np.ndarray, rho: float, damping: float, axis: int
) -> np.ndarray:
    """The cached (Φ | Γ) (5, 6) of the observer's model (classical_model.discrete_observer_model) on
    the grid of ρ (1 mm) and b (0.002/s), along inertia ``axis`` (-1: the mean)."""
    il = int(np.rint(rho * 1000.0))
    ib = int(np.rint(damping / 0.002))
    i = _slot(il, ib, axis, 5, keys.shape[0])
    if keys[i, 0] != il or keys[i, 1] != ib or keys[i, 2] != axis:
        k = s[_S_STIFF + (2 if axis < 0 else axis)]
        a, b = observer_matrices(il / 1000.0, s[_S_ATT], k, ib * 0.002, p[_P_G])
        phi, gamma = zero_order_hold(a, b, p[_P_DT])
        table[i, :, :5] = phi
        table[i, :, 5] = gamma
        keys[i, 0], keys[i, 1], keys[i, 2] = il, ib, axis
        s[_S_NOBS] += 1.0
    return table[i]


@njit(cache=True)
def weight_level(p: np.ndarray, mean_drag: float) -> int:
    """The wind schedule's weight set (0 … 4, an index into the five of :func:`kernel_params`: the
    calm weights, three steps between, the storm weights) for the mean wind's drag per mass on the
    load ``mean_drag`` (m/s²); 0 without storm weights."""
    if p[_P_STORM] == 0.0:
        return 0
    lo, hi = p[_P_SLO], p[_P_SHI]
    return int(np.rint(4.0 * min(max((mean_drag - lo) / (hi - lo), 0.0), 1.0)))


def weight_sets(params: np.ndarray) -> list[LQRWeights]:
    """The five weight sets of the wind schedule in the parameter vector ``params``
    (:func:`kernel_params`), by :func:`weight_level`."""
    return [LQRWeights(*map(float, params[_P_WEIGHTS + 6 * i : _P_WEIGHTS + 6 * i + 6])) for i in range(5)]


# --- one controller's step ------------------------------------------------------------------------------
@njit(cache=True)
def _wrap(angle: float) -> float:
    if -math.pi <= angle < math.pi:
        return angle
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def _area(s: np.ndarray, wx: float, wy: float, hx: float, hy: float) -> float:
    speed = math.hypot(wx, wy)
    if speed < 1e-6:
        return 0.0
    ux, uy = wx / speed, wy / speed
    norm = max(math.hypot(hx, hy), 1e-9)
    ex0, ex1 = hx / norm, hy / norm
    ey0, ey1 = -ex1, ex0
    return s[_S_LEN] * s[_S_HGT] * abs(ey0 * ux + ey1 * uy) + s[_S_WID] * s[_S_HGT] * abs(ex0 * ux + ex1 * uy)


@njit(cache=True)
def _sample(plan: np.ndarray, n: int, tau: float, rate: float, out: np.ndarray) -> None:
    """ReferencePlan.sample: the plan's row at reference time ``tau``, run at ``rate`` (out (20,))."""
    k = math.floor(tau)
    w = tau - k
    i = min(max(k, 0), n - 1)
    j = min(max(k + 1, 0), n - 1)
    if w == 0.0 or i == j:
        out[:] = plan[i]
    else:
        for c in range(_C_SIZE):
            out[c] = (1.0 - w) * plan[i, c] + w * plan[j, c]
    if rate != 1.0:
        for c in range(_C_QD, _C_QD + 4):
            out[c] = rate * out[c]
        for c in range(_C_TV, _C_TV + 3):
            out[c] = rate * out[c]
        rr = rate * rate
        for c in range(_C_ACC, _C_ACC + 2):
            out[c] = rr * out[c]
        for c in range(_C_SWR, _C_SWR + 2):
            out[c] = rate * out[c]


@njit(cache=True)
def _blocked(p: np.ndarray, joint: int, value: float, direction: float) -> bool:
    lo, hi = p[_P_LO + joint], p[_P_HI + joint]
    margin = 0.01 * (hi - lo)
    return (direction > 0 and value >= hi - margin) or (direction < 0 and value <= lo + margin)


@njit(cache=True)
def _joint_command(
    p: np.ndarray,
    q: np.ndarray,
    vx: float,
    vy: float,
    ref: np.ndarray,
    ref1: np.ndarray,
    com_z: float,
    out: np.ndarray,
) -> None:
    """Normalised joint commands (into ``out`` (4,)) that give the tip the horizontal velocity (vx, vy)
    (m/s), the reference now (``ref``) and one control period on (``ref1``)."""
    phi, r, th = q[0], q[1], q[2]
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th)
    radius = r * st - p[_P_R0]
    v_rad = vx * cf + vy * sf
    v_tan = -vx * sf + vy * cf
    dphi = v_tan / radius
    delta = v_rad - (ref1[_C_QD + 1] * st + r * ct * ref1[_C_QD + 2])
    w_r, w_t = p[_P_VMAX + 1] * st, p[_P_VMAX + 2] * r * ct
    share = w_r / (w_r + w_t)
    if _blocked(p, 1, q[1], delta) and not _blocked(p, 2, th, delta * ct):
        share = 0.0
    elif _blocked(p, 2, th, delta * ct) and not _blocked(p, 1, q[1], delta):
        share = 1.0
    dr = ref1[_C_QD + 1] + share * delta / st
    dth = ref1[_C_QD + 2] + (1.0 - share) * delta / (r * ct)
    n0, n1 = r * ct, -st
    e0, e1 = ref1[_C_Q + 1] - r, ref1[_C_Q + 2] - th
    nu = p[_P_NULL] * (n0 * e0 + n1 * e1) / (n0 * n0 + n1 * n1)
    dr += nu * n0
    dth += nu * n1
    dz_tip = dr * ct - r * st * dth
    dz_ref = ref1[_C_TV + 2]
    ez = com_z - ref[_C_COM + 2]
    drho = ref1[_C_QD + 3] + (dz_tip - dz_ref) + p[_P_HEIGHT] * ez
    out[0] = dphi / p[_P_VMAX]
    out[1] = dr / p[_P_VMAX + 1]
    out[2] = dth / p[_P_VMAX + 2]
    out[3] = drho / p[_P_VMAX + 3]


@njit(cache=True)
def _drive_period(
    p: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    command: np.ndarray,
    drag0: float,
    drag1: float,
    damping: float,
    q1: np.ndarray,
    qd1: np.ndarray,
    record: np.ndarray,
) -> None:
    """One period of the drives (the model the noisy-track filter predicts with) from (q, q̇) under ``command``, and its record."""
    dt = p[_P_DT]
    qdd = np.empty(4)
    for j in range(4):
        qdd[j] = plan_joint(
            q[j], qd[j], command[j], p[_P_VMAX + j], p[_P_AMAX + j], p[_P_LO + j], p[_P_HI + j], dt
        )
    for j in range(4):
        q1[j] = q[j] + (qd[j] + 0.5 * qdd[j] * dt) * dt
        qd1[j] = qd[j] + qdd[j] * dt
    t = tip_state(q[0], q[1], q[2], qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2], p[_P_R0], p[_P_H0])
    record[0] = max(q[3], p[_P_WMIN])
    record[1] = damping
    record[2], record[3] = t[6], t[7]
    record[4], record[5] = t[3] + 0.5 * dt * t[6], t[4] + 0.5 * dt * t[7]
    record[6], record[7] = drag0, drag1


@njit(cache=True)
def _inertia_axis(p: np.ndarray, axis: int, turned: bool) -> int:
    if p[_P_PERAXIS] == 0.0:
        return -1
    return 1 - axis if turned else axis


@njit(cache=True)
def _observer_step(
    p: np.ndarray,
    s: np.ndarray,
    keys: np.ndarray,
    table: np.ndarray,
    x: np.ndarray,
    record: np.ndarray,
    turned: bool,
    out: np.ndarray,
) -> None:
    """The observer's state x (5, 2) over one recorded period into out (may not alias x)."""
    for axis in range(2):
        v = record[6 + axis] - record[2 + axis] - record[1] * record[4 + axis]
        m = _observer_row(p, s, keys, table, record[0], record[1], _inertia_axis(p, axis, turned))
        for i in range(5):
            acc = 0.0
            for k in range(5):
                acc += m[i, k] * x[k, axis]
            out[i, axis] = acc + m[i, 5] * v


@njit(cache=True)
def _estimate(
    p: np.ndarray,
    s: np.ndarray,
    obs: np.ndarray,
    joints: np.ndarray,
    drag0: float,
    drag1: float,
    damping: float,
    commands: np.ndarray,
    periods: np.ndarray,
    kf_x: np.ndarray,
    kf_p: np.ndarray,
    keys: np.ndarray,
    table: np.ndarray,
    q_out: np.ndarray,
    qd_out: np.ndarray,
    x_out: np.ndarray,
) -> None:
    """The noisy track's estimate: the joints, rates and the filter's state (5, 2) when this
    step's command acts (``dead_time_steps`` ahead)."""
    dt = p[_P_DT]
    k = int(s[_S_K])
    ls, ld = int(p[_P_LS]), int(p[_P_LD])
    nc, npr = commands.shape[0], periods.shape[0]
    zero = np.zeros(4)
    q = s[_S_Q : _S_Q + 4]
    qd = s[_S_QD : _S_QD + 4]
    q1, qd1 = np.empty(4), np.empty(4)
    if k == 0:
        for j in range(4):
            q[j] = joints[j]
            qd[j] = 0.0
    else:
        j = k - 1
        cmd = commands[(j - ld) % nc] if 0 <= j - ld < k else zero
        _drive_period(p, q, qd, cmd, drag0, drag1, damping, q1, qd1, periods[(k - 1) % npr])
        for i in range(4):
            innovation = joints[i] - q1[i]
            q[i] = q1[i] + 0.15 * innovation
            qd[i] = qd1[i] + 0.02 * innovation / dt
    n_periods = k  # recorded periods 0 … k − 1
    rest = np.zeros(_R_SIZE)
    rest[0] = max(q[3], p[_P_WMIN])
    rest[1] = damping
    rest[6], rest[7] = drag0, drag1
    j_old = k - ls - 1
    old = periods[j_old % npr] if 0 <= j_old < n_periods else rest
    if ls > 0:
        j_rho = k - ls
        rho = periods[j_rho % npr, 0] if 0 <= j_rho < n_periods else rest[0]
    else:
        rho = rest[0]
    tx, ty = math.tan(obs[_SWAY]), math.tan(obs[_SWAY + 1])
    scale = rho / math.sqrt(1.0 + tx * tx + ty * ty)
    y0, y1 = tx * scale, ty * scale
    r_meas = (rho * p[_P_SIGMA]) ** 2 + 1e-6
    forget = math.exp(-dt / p[_P_MEMORY])
    n_turns = 2 if p[_P_HEADING] != 0.0 and s[_S_ATT] > 0 else 1
    x = np.empty((5, 2))
    pp = np.empty((5, 5))
    tmp = np.empty((5, 5))
    for h in range(n_turns):
        turned = h == 1
        _observer_step(p, s, keys, table, kf_x[h], old, turned, x)
        log_likelihood = 0.0
        for axis in range(2):
            m = _observer_row(p, s, keys, table, old[0], old[1], _inertia_axis(p, axis, turned))
            phi = m[:, :5]
            cov = kf_p[h, axis]
            matmul(phi, cov, tmp)
            for i in range(5):
                for j in range(5):
                    acc = 0.0
                    for c in range(5):
                        acc += tmp[i, c] * phi[j, c]
                    pp[i, j] = acc
            for i in range(5):
                pp[i, i] += p[_P_QN + i]
            sv = pp[0, 0] + r_meas
            nu = (y0 if axis == 0 else y1) - x[0, axis]
            log_likelihood -= 0.5 * (nu * nu / sv + math.log(sv))
            for i in range(5):
                gain = pp[i, 0] / sv
                x[i, axis] = x[i, axis] + gain * nu
                for j in range(5):
                    cov[i, j] = pp[i, j] - gain * pp[0, j]
        kf_x[h] = x
        s[_S_SCORE + h] = forget * s[_S_SCORE + h] + log_likelihood
    now = int(s[_S_TURNED])
    other = 1 - now
    if n_turns == 2 and s[_S_SCORE + other] > s[_S_SCORE + now] + p[_P_MARGIN]:
        s[_S_TURNED] = float(other)
    turned = s[_S_TURNED] != 0.0
    x[:, :] = kf_x[int(s[_S_TURNED])]
    y = np.empty((5, 2))
    for j in range(k - ls, k):
        rec = periods[j % npr] if 0 <= j < n_periods else rest
        _observer_step(p, s, keys, table, x, rec, turned, y)
        x[:, :] = y
    qa, qda = q.copy(), qd.copy()
    record = np.empty(_R_SIZE)
    for j in range(k, k + ld):
        cmd = commands[(j - ld) % nc] if 0 <= j - ld < k else zero
        _drive_period(p, qa, qda, cmd, drag0, drag1, damping, q1, qd1, record)
        qa[:] = q1
        qda[:] = qd1
        _observer_step(p, s, keys, table, x, record, turned, y)
        x[:, :] = y
    q_out[:] = qa
    qd_out[:] = qda
    x_out[:, :] = x


@njit(cache=True)
def box_offset(obs: np.ndarray, attach_height: float) -> tuple[float, float, float, float]:
    """The box's own horizontal offset of C from the attachment P, ``e = C − P = −h·z_body`` (m, x and
    y), and its rate ``ω × e`` (m/s, x and y), from an observation of the true state (``body_z``,
    ``omega``; float64 (44,)) and the attachment offset h (m)."""
    h = attach_height
    a0, a1, a2 = -h * obs[_BODY_Z], -h * obs[_BODY_Z + 1], -h * obs[_BODY_Z + 2]
    o0, o1, o2 = obs[_OMEGA], obs[_OMEGA + 1], obs[_OMEGA + 2]
    return a0, a1, o1 * a2 - o2 * a1, o2 * a0 - o0 * a2


@njit(cache=True)
def _step_one(
    p: np.ndarray,
    s: np.ndarray,
    plan: np.ndarray,
    commands: np.ndarray,
    periods: np.ndarray,
    kf_x: np.ndarray,
    kf_p: np.ndarray,
    estimate: np.ndarray,
    gain_keys: np.ndarray,
    gains: np.ndarray,
    obs_keys: np.ndarray,
    obs_models: np.ndarray,
    obs: np.ndarray,
    out: np.ndarray,
) -> None:
    """One control step of one controller whose episode has started (its plan set)."""
    dt, g, air = p[_P_DT], p[_P_G], p[_P_AIR]
    n = int(s[_S_NPLAN])
    joints = obs[_JOINTS : _JOINTS + 4].copy()
    s[_S_PHI] = s[_S_PHI] + _wrap(joints[0] - s[_S_PHI])
    joints[0] = s[_S_PHI]
    mass, cdrag, h = s[_S_MASS], s[_S_CD], s[_S_ATT]
    alpha = dt / (p[_P_WTC] + dt)
    beta = dt / (p[_P_MTC] + dt)
    for i in range(2):
        s[_S_WIND + i] += alpha * (obs[_WIND + i] - s[_S_WIND + i])
        s[_S_MWIND + i] += beta * (obs[_WIND + i] - s[_S_MWIND + i])
    noisy = s[_S_NOISY] != 0.0
    hx, hy = 1.0, 0.0
    if not noisy and (obs[_BODY_X] != 0.0 or obs[_BODY_X + 1] != 0.0):
        hx, hy = obs[_BODY_X], obs[_BODY_X + 1]
    wx, wy = s[_S_WIND], s[_S_WIND + 1]
    area = _area(s, wx, wy, hx, hy)
    speed = math.hypot(wx, wy)
    coef = 0.5 * air * cdrag * area * speed
    drag0, drag1 = coef * wx / mass, coef * wy / mass
    damping = 1.5 * air * cdrag * area * speed / mass
    rate = s[_S_RATE]
    q, qd = np.empty(4), np.empty(4)
    x = np.empty((5, 2))
    r0, h0 = p[_P_R0], p[_P_H0]
    if noisy:
        _estimate(
            p,
            s,
            obs,
            joints,
            drag0,
            drag1,
            damping,
            commands,
            periods,
            kf_x,
            kf_p,
            obs_keys,
            obs_models,
            q,
            qd,
            x,
        )
        estimate[:, :] = x
        s0, s1 = x[0, 0] + x[2, 0], x[0, 1] + x[2, 1]
        sd0, sd1 = x[1, 0] + x[3, 0], x[1, 1] + x[3, 1]
        tau = s[_S_TAU] + p[_P_LD] * rate
    else:
        q[:] = joints
        qd[:] = obs[_RATES : _RATES + 4]
        t = tip_state(q[0], q[1], q[2], qd[0], qd[1], qd[2], 0.0, 0.0, 0.0, r0, h0)
        s0 = (obs[_COM_ERR] + s[_S_TARGET]) - t[0]
        s1 = (obs[_COM_ERR + 1] + s[_S_TARGET + 1]) - t[1]
        sd0 = obs[_COM_VEL] - t[3]
        sd1 = obs[_COM_VEL + 1] - t[4]
        e0, e1, ed0, ed1 = box_offset(obs, h)
        x[0, 0], x[0, 1] = s0 - e0, s1 - e1
        x[1, 0], x[1, 1] = sd0 - ed0, sd1 - ed1
        x[2, 0], x[2, 1] = e0, e1
        x[3, 0], x[3, 1] = ed0, ed1
        tau = s[_S_TAU]
    s[_S_TAU] += rate
    ref, ref1 = np.empty(_C_SIZE), np.empty(_C_SIZE)
    _sample(plan, n, tau, rate, ref)
    _sample(plan, n, tau + rate, rate, ref1)
    t = tip_state(q[0], q[1], q[2], qd[0], qd[1], qd[2], 0.0, 0.0, 0.0, r0, h0)
    rho = max(q[3], p[_P_WMIN])
    ss0, ss1 = (rho + h) * drag0 / g, (rho + h) * drag1 / g
    c0 = (t[0] + s0) - ref[_C_COM]
    c1 = (t[1] + s1) - ref[_C_COM + 1]
    cd0 = t[3] + sd0 - (ref[_C_TV] + ref[_C_SWR])
    cd1 = t[4] + sd1 - (ref[_C_TV + 1] + ref[_C_SWR + 1])
    if tau >= s[_S_END]:
        lim = p[_P_ILIM]
        s[_S_INT] = min(max(s[_S_INT] + c0 * dt, -lim), lim)
        s[_S_INT + 1] = min(max(s[_S_INT + 1] + c1 * dt, -lim), lim)
    mwx, mwy = s[_S_MWIND], s[_S_MWIND + 1]
    mean_speed = math.hypot(mwx, mwy)
    mean_area = _area(s, mwx, mwy, hx, hy)
    mean_drag = 0.5 * air * cdrag * mean_area * mean_speed**2 / mass
    level = weight_level(p, mean_drag)
    turned = s[_S_TURNED] != 0.0
    u = np.empty(2)
    cc, ccd = (c0, c1), (cd0, cd1)
    if not math.isnan(p[_P_ROCKING]) and h > 0:
        share = h / (rho + h)
        off, offr = (ref[_C_SW] + ss0, ref[_C_SW + 1] + ss1), (ref[_C_SWR], ref[_C_SWR + 1])
        for a in range(2):
            k7 = _gain_row(p, s, gain_keys, gains, rho, damping, level, _inertia_axis(p, a, turned))
            z = (
                cc[a],
                ccd[a],
                x[0, a] - (1 - share) * off[a],
                x[1, a] - (1 - share) * offr[a],
                x[2, a] - share * off[a],
                x[3, a] - share * offr[a],
                s[_S_INT + a],
            )
            acc = 0.0
            for i in range(7):
                acc += k7[i] * z[i]
            u[a] = -acc
    else:
        ss, sd = (s0, s1), (sd0, sd1)
        sss = (ss0, ss1)
        k5 = _pendulum_row(p, s, gain_keys, gains, rho, damping, level)
        for a in range(2):
            z5 = (cc[a], ccd[a], ss[a] - ref[_C_SW + a] - sss[a], sd[a] - ref[_C_SWR + a], s[_S_INT + a])
            acc = 0.0
            for i in range(5):
                acc += k5[i] * z5[i]
            u[a] = -acc
    vx = t[3] + (ref[_C_ACC] + u[0]) * dt
    vy = t[4] + (ref[_C_ACC + 1] + u[1]) * dt
    com_z = obs[_COM_ERR + 2] + s[_S_TARGET + 2]
    _joint_command(p, q, vx, vy, ref, ref1, com_z, out)
    if noisy:
        k = int(s[_S_K])
        slot = commands[k % commands.shape[0]]
        for j in range(4):
            slot[j] = min(max(out[j], -1.0), 1.0)
        s[_S_K] = k + 1


@njit(cache=True)
def lqr_step(
    p: np.ndarray,
    scalars: np.ndarray,
    plan: np.ndarray,
    commands: np.ndarray,
    periods: np.ndarray,
    kf_x: np.ndarray,
    kf_p: np.ndarray,
    estimate: np.ndarray,
    gain_keys: np.ndarray,
    gains: np.ndarray,
    obs_keys: np.ndarray,
    obs_models: np.ndarray,
    obs: np.ndarray,
    active: np.ndarray,
    out: np.ndarray,
) -> None:
    """One control step of N started controllers: ``obs`` (N, 44) float64 → ``out`` (N, 4) float64
    (unclipped commands), the state arrays (:class:`KernelState`) advanced in place; a controller
    not ``active`` (bool (N,)) is left as it is and commands 0."""
    for e in range(obs.shape[0]):
        if not active[e]:
            out[e, :] = 0.0
            continue
        _step_one(
            p,
            scalars[e],
            plan[e],
            commands[e],
            periods[e],
            kf_x[e],
            kf_p[e],
            estimate[e],
            gain_keys[e],
            gains[e],
            obs_keys[e],
            obs_models[e],
            obs[e],
            out[e],
        )


def plan_table(plan: ReferencePlan) -> np.ndarray:
    """The reference plan's rows as the kernel reads them (float64 (rows, 20)): q (4), q̇ (4), tip
    velocity (3), tip acceleration (2), the reference pendulum's offset (2) and rate (2), C (3)."""
    table = np.zeros((len(plan.q), _C_SIZE))
    table[:, _C_Q : _C_Q + 4] = plan.q
    table[:, _C_QD : _C_QD + 4] = plan.qd
    table[:, _C_TV : _C_TV + 3] = plan.tip_velocity
    table[:, _C_ACC : _C_ACC + 2] = plan.tip_acceleration
    table[:, _C_SW : _C_SW + 2] = plan.sway
    table[:, _C_SWR : _C_SWR + 2] = plan.sway_rate
    table[:, _C_COM : _C_COM + 3] = plan.com
    return table


# --- the batched agent ------------------------------------------------------------------------------
class BatchedLQR:
    """N LQR controllers stepped by one compiled call (module docstring).

    Args:
        config: the design (:class:`~agents.classical.lqr.LQRConfig`; e.g. ``LQR_PRESETS["lqr_fast"]``).
        num_envs: N (≥ 1).

    Use with an auto-resetting vector env: ``reset()`` before the first step, ``reset(mask)`` for
    the sub-environments whose episode ended (their next observation is a new episode's first), and
    ``act(obs)`` every step.
    """

    def __init__(self, config: LQRConfig | None = None, num_envs: int = 1) -> None:
        config = LQR_PRESETS["lqr"] if config is None else config
        if not isinstance(config, LQRConfig):
            raise ValueError(f"config: expected an LQRConfig, got {config!r}")
        if not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise ValueError(f"num_envs: expected an integer >= 1, got {num_envs!r}")
        self.config = config
        self.num_envs = int(num_envs)
        self.params = kernel_params(config)
        self.state = KernelState.zeros(self.num_envs, config)
        self.last_commands = np.zeros((self.num_envs, 4))
        #: (Riccati solves, observer discretisations) of the episodes forgotten so far (diagnostics)
        self.solves = np.zeros(2)
        self.reset()

    @property
    def clock_rate(self) -> np.ndarray:
        """The reference's clock rate per controller (-, (N,) copy); set with :meth:`set_clock_rate`."""
        return self.state.scalars[:, _S_RATE].copy()

    def set_clock_rate(self, rate: float | np.ndarray) -> None:
        """Every controller's (or each one's, (N,)) clock rate in (0, 2] until the next reset."""
        rates = np.broadcast_to(np.asarray(rate, dtype=float), (self.num_envs,))
        if not np.all(np.isfinite(rates) & (rates > 0.0) & (rates <= MAX_CLOCK_RATE)):
            raise ValueError(f"clock_rate: expected rates in (0, {MAX_CLOCK_RATE}], got {rate!r}")
        self.state.scalars[:, _S_RATE] = rates

    @property
    def quarter_turn(self) -> np.ndarray:
        """Per controller: the noisy-track filter's heading hypothesis in use (bool, (N,); False off it)."""
        return self.state.scalars[:, _S_TURNED] != 0.0

    @property
    def started(self) -> np.ndarray:
        """Per controller: whether its episode has begun (it has acted since its reset; bool, (N,))."""
        return self.state.scalars[:, _S_STARTED] != 0.0

    @property
    def noisy(self) -> np.ndarray:
        """Per controller: whether its episode is on the noisy track (read from the first observation;
        bool, (N,))."""
        return self.state.scalars[:, _S_NOISY] != 0.0

    def given(self, e: int, command: np.ndarray) -> None:
        """Controller ``e``'s drives were given ``command`` (normalised, (4,)) at its last step, not its
        own: its noisy-track filter predicts with it (a passive observer of another controller).
        Nothing before its first step or off the noisy track."""
        s = self.state.scalars[e]
        k = int(s[_S_K])
        if k > 0 and s[_S_NOISY] != 0.0:
            commands = self.state.commands[e]
            commands[(k - 1) % commands.shape[0]] = np.clip(np.asarray(command, dtype=float), -1.0, 1.0)

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Forget the episodes of the controllers in ``mask`` (bool (N,); None: all)."""
        idx = np.arange(self.num_envs) if mask is None else np.flatnonzero(np.asarray(mask, dtype=bool))
        st = self.state
        self.solves += st.scalars[idx][:, [_S_NGAIN, _S_NOBS]].sum(axis=0)
        st.scalars[idx] = 0.0
        st.scalars[idx, _S_RATE] = self.config.clock_rate
        st.commands[idx] = 0.0
        st.periods[idx] = 0.0
        st.kf_x[idx] = 0.0
        st.kf_p[idx] = np.diag([0.05, 0.05, 0.05, 0.05, 0.3]) ** 2
        st.estimate[idx] = 0.0
        st.gain_keys[idx] = -1
        st.obs_keys[idx] = -1

    def _start(self, e: int, obs: np.ndarray) -> None:
        """Plan controller ``e``'s episode from its first observation ."""
        config, st = self.config, self.state
        crane = config.crane
        load = observed_load(obs)
        joints = obs[:4].astype(float)
        pose = joints - obs[OBSERVATION.slice("joint_errors")]
        t = tip_state(
            pose[0],
            pose[1],
            pose[2],
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            crane.boom_foot_offset,
            crane.boom_foot_height,
        )
        target = np.array([t[0], t[1], t[2] - pose[3] - load.attach_height])
        plan = plan_reference(joints, target, load, crane, config.speed_margin, config.accel_margin)
        rows = len(plan.q)
        if rows > st.plan.shape[1]:
            grown = np.zeros((self.num_envs, max(rows, 2 * st.plan.shape[1]), _C_SIZE))
            grown[:, : st.plan.shape[1]] = st.plan
            st.plan = grown
        st.plan[e, :rows] = plan_table(plan)
        s = st.scalars[e]
        s[_S_STARTED] = 1.0
        s[_S_NOISY] = float(
            not np.any(obs[OBSERVATION.slice("body_z")])
            and not np.any(obs[OBSERVATION.slice("com_velocity")])
        )
        s[_S_PHI] = float(joints[0])
        s[_S_Q : _S_Q + 4], s[_S_QD : _S_QD + 4] = joints, 0.0
        s[_S_WIND : _S_WIND + 2] = obs[_WIND : _WIND + 2]
        s[_S_MWIND : _S_MWIND + 2] = obs[_WIND : _WIND + 2]
        s[_S_MASS], s[_S_LEN], s[_S_WID], s[_S_HGT] = load.mass, load.length, load.width, load.height
        s[_S_ATT], s[_S_CD] = load.attach_height, load.drag_coefficient
        h, g = float(load.attach_height), float(crane.gravity)
        jxx, jyy, _ = load.inertia
        for i, j in enumerate((float(jyy), float(jxx), 0.5 * float(jxx + jyy))):
            s[_S_STIFF + i] = float(load.mass) * g * h / j if h > 0 else 0.0
        s[_S_JXX], s[_S_JYY] = float(jxx), float(jyy)
        s[_S_NPLAN], s[_S_END] = rows, plan.end
        s[_S_TARGET : _S_TARGET + 3] = target
        if s[_S_NOISY]:
            tx, ty = math.tan(obs[_SWAY]), math.tan(obs[_SWAY + 1])
            scale = float(joints[3]) / math.sqrt(1.0 + tx * tx + ty * ty)
            st.kf_x[e, :, 0, 0] = tx * scale
            st.kf_x[e, :, 0, 1] = ty * scale

    def act(self, obs: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        """The actions (float32 (N, 4) in [−1, 1]) for the observations ``obs`` ((N, 44), or (N, 42)
        without the anemometer, read as calm air). ``active`` (bool (N,), None: all): the controllers
        that act; the others keep their state and command 0 (their rows of ``obs`` are not read).
        ValueError for another shape or a non-finite action."""
        run = np.ones(self.num_envs, dtype=bool) if active is None else np.asarray(active, dtype=bool)
        if run.shape != (self.num_envs,):
            raise ValueError(f"active: expected shape ({self.num_envs},), got {run.shape}")
        obs = np.asarray(obs, dtype=np.float64)
        if obs.ndim != 2 or obs.shape[0] != self.num_envs:
            raise ValueError(f"obs: expected shape ({self.num_envs}, {OBSERVATION.size}), got {obs.shape}")
        if obs.shape[1] == OBSERVATION_NO_WIND.size:
            obs = np.concatenate(
                (obs, np.zeros((self.num_envs, OBSERVATION.size - OBSERVATION_NO_WIND.size))), 1
            )
        elif obs.shape[1] != OBSERVATION.size:
            raise ValueError(f"obs: expected shape ({self.num_envs}, {OBSERVATION.size}), got {obs.shape}")
        st = self.state
        for e in np.flatnonzero((st.scalars[:, _S_STARTED] == 0.0) & run):
            self._start(int(e), obs[e])
        out = np.empty((self.num_envs, 4))
        lqr_step(
            self.params,
            st.scalars,
            st.plan,
            st.commands,
            st.periods,
            st.kf_x,
            st.kf_p,
            st.estimate,
            st.gain_keys,
            st.gains,
            st.obs_keys,
            st.obs_models,
            obs,
            run,
            out,
        )
        self.last_commands = out  # the commands in float64, before the float32 cast and the clip
        action = out.astype(np.float32)
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action: must be finite, got {action.tolist()}")
        return np.clip(action, -1.0, 1.0)
