"""``simulate()``: one open-loop run of the crane–load model, with either integrator.

This is a thin driver over :mod:`crane_env.physics`: it validates the inputs, plans the joint motion
with the actuator model, integrates with the fast RK4 or the accurate DOP853 and samples the result.
"""

from __future__ import annotations

import math
import numbers
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .physics import dynamics as dyn
from .physics.aerodynamics import effective_area
from .physics.integrators import (
    FAILURE_NAMES,
    SCHEME_DP5,
    SCHEME_RK4,
    evaluate_samples,
    integrate_accurate,
    plan_joint_trajectory,
    rollout_fixed,
)
from .physics.kinematics import tip_kinematics
from .physics.params import CraneParams, LoadParams, pack_model
from .physics.rotation import bryant_to_matrix, matrix_to_quat

__all__ = ["METHODS", "OpenLoopPlan", "SimulationResult", "initial_state", "plan_open_loop", "simulate"]

#: Integration methods of :func:`simulate`.
METHODS = ("accurate", "dp5", "rk4", "paper")
_DEFAULT_SUBSTEPS = {"dp5": 1, "rk4": 2}  # per control period

Controls = np.ndarray | Callable[[float], Sequence[float]] | None


@dataclass(frozen=True)
class SimulationResult:
    """Sampled trajectory of :func:`simulate` (world frame, z up, SI units).

    Every array has the sample axis first; samples are ``sample_dt`` apart from 0 to ``duration``
    (fewer if the run failed). Quantities that depend on the joint accelerations (tension, wind force
    through the load's velocity) take those of the control period that ends at the sample (left limit).

    Attributes:
        t: sample times (s).
        com: centre of mass C (m).
        attachment: rope attachment point P (m).
        tip: boom tip Ω (m).
        bryant: Bryant angles (Ψ, ϑ, Φ) of the load (rad).
        omega: angular velocity of the load (rad/s, world frame).
        tension: rope tension (N).
        wind_force: drag on the load (N).
        effective_area: area the drag acts on (m²).
        sway_angle: angle between the rope and the downward vertical (rad).
        joints: (φ rad, r m, θ rad, ρ m).
        joint_velocities: their rates (rad/s, m/s).
        attachment_velocity, com_velocity: velocities of P and C (m/s).
        energy: kinetic + potential energy of the load (J, potential from the ground).
        states: the integrator's state vectors (see :mod:`crane_env.physics.dynamics`).
        failure: None, ``"slack_rope"`` or ``"non_finite"``; on failure the samples stop before it.
        failure_time: when it failed (s), NaN if it did not; a slack rope's is the located event,
            inside its control period, with every method.
        n_rhs: right-hand-side evaluations.
        method: the integrator used.
    """

    t: np.ndarray
    com: np.ndarray
    attachment: np.ndarray
    tip: np.ndarray
    bryant: np.ndarray
    omega: np.ndarray
    tension: np.ndarray
    wind_force: np.ndarray
    effective_area: np.ndarray
    sway_angle: np.ndarray
    joints: np.ndarray
    joint_velocities: np.ndarray
    attachment_velocity: np.ndarray
    com_velocity: np.ndarray
    energy: np.ndarray
    states: np.ndarray
    failure: str | None
    failure_time: float
    n_rhs: int
    method: str


def _vector3(value: Sequence[float] | np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected 3 finite numbers, got {value!r}")
    return arr


def _whole_periods(value: float, dt: float, name: str) -> int:
    if not (isinstance(value, (int, float, np.integer, np.floating)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name}: must be a positive finite number of seconds, got {value!r}")
    n = round(value / dt)
    if n < 1 or abs(n * dt - value) > 1e-9 * max(1.0, value):
        raise ValueError(f"{name}: must be a whole number of control periods ({dt} s), got {value!r}")
    return n


def initial_state(
    load: LoadParams,
    crane: CraneParams,
    *,
    offset: Sequence[float] | None = None,
    velocity: Sequence[float] | None = None,
    bryant: Sequence[float] = (0.0, 0.0, 0.0),
    omega: Sequence[float] = (0.0, 0.0, 0.0),
    joint_velocities: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
) -> np.ndarray:
    """The state vector for a load at the crane's start pose.

    Args:
        load, crane: parameters (the rope length is ``crane.start_pose[3]``).
        offset: P − Ω (m, z up); default hanging straight down. Its length must equal the rope length
            within 1 mm and P must hang below Ω; the vertical component is then recomputed from the
            constraint.
        velocity: velocity of P (m/s); default at rest relative to the tip. Relative to the tip it must
            be tangent to the rope sphere (or match the winch speed), within 1e-6 of the speed scale.
        bryant: Bryant angles of the load (rad).
        omega: angular velocity (rad/s, world frame).
        joint_velocities: joint rates at t = 0 (rad/s, m/s).

    Raises:
        ValueError: naming the offending argument.
    """
    q = np.asarray(crane.start_pose, dtype=float)
    qd = np.asarray(joint_velocities, dtype=float)
    rho = q[3]
    tip, vtip, atip = np.empty(3), np.empty(3), np.empty(3)
    tip_kinematics(q, qd, np.zeros(4), crane.boom_foot_offset, crane.boom_foot_height, tip, vtip, atip)
    s = np.array([0.0, 0.0, -rho]) if offset is None else _vector3(offset, "initial_offset")
    if s[2] >= 0:
        raise ValueError(f"initial_offset: the attachment must hang below the tip (z < 0), got {s.tolist()}")
    if abs(np.linalg.norm(s) - rho) > 1e-3:
        raise ValueError(
            f"initial_offset: its length {np.linalg.norm(s):.6f} m must equal the rope length {rho} m (±1 mm)"
        )
    if s[0] ** 2 + s[1] ** 2 >= rho**2:
        raise ValueError("initial_offset: the rope cannot be horizontal")
    s[2] = -math.sqrt(rho**2 - s[0] ** 2 - s[1] ** 2)
    v_rel = np.zeros(3) if velocity is None else _vector3(velocity, "initial_velocity") - vtip
    radial = float(s @ v_rel) - rho * qd[3]
    if abs(radial) > 1e-6 * rho * max(1.0, float(np.linalg.norm(v_rel))):
        raise ValueError(
            "initial_velocity: relative to the tip it must be tangent to the rope sphere "
            f"(s·v = ρ·ρ̇); its radial part is {radial / rho:.3g} m/s"
        )
    rot = bryant_to_matrix(*_vector3(bryant, "initial_bryant"))
    y = np.empty(dyn.STATE_SIZE)
    y[0:2] = s[0:2]
    y[2:4] = v_rel[0:2]
    y[4:8] = matrix_to_quat(rot)
    y[8:11] = _vector3(omega, "initial_omega")
    return y


def _commands(controls: Controls, n: int, dt: float) -> np.ndarray:
    if controls is None:
        return np.zeros((n, 4))
    if callable(controls):
        rows = [np.asarray(controls(k * dt), dtype=float) for k in range(n)]
        arr = np.array(rows)
    else:
        arr = np.asarray(controls, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 4 or arr.shape[0] < n:
        raise ValueError(f"controls: expected at least {n} rows of 4 commands, got shape {arr.shape}")
    arr = arr[:n]
    if not np.all(np.isfinite(arr)):
        raise ValueError("controls: commands must be finite")
    return np.clip(arr, -1.0, 1.0)


@dataclass(frozen=True)
class OpenLoopPlan:
    """Everything the integrators need for one open-loop run (see :func:`plan_open_loop`).

    Attributes:
        y0: initial state; q, qd: joints and joint velocities at each period start, (N+1, 4);
        qdd: each period's constant joint accelerations, (N, 4); winds: wind per period (m/s), (N, 3);
        model: packed parameters; dt: control period (s).
    """

    y0: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    winds: np.ndarray
    model: np.ndarray
    dt: float


def plan_open_loop(
    controls: Controls = None,
    *,
    duration: float,
    wind_speed: float = 0.0,
    wind_direction: float = 0.0,
    relative_wind: bool = True,
    fixed_area: bool = False,
    load: LoadParams | None = None,
    crane: CraneParams | None = None,
    initial_offset: Sequence[float] | None = None,
    initial_velocity: Sequence[float] | None = None,
    initial_bryant: Sequence[float] = (0.0, 0.0, 0.0),
    initial_omega: Sequence[float] = (0.0, 0.0, 0.0),
) -> OpenLoopPlan:
    """Validate a run's inputs and plan its joint motion; the arguments are those of :func:`simulate`.

    Raises:
        ValueError: for invalid arguments, naming the argument.
    """
    load = LoadParams() if load is None else load
    crane = CraneParams() if crane is None else crane
    # ValueError, not TypeError: every invalid argument raises ValueError naming it (documented)
    if not isinstance(load, LoadParams):
        raise ValueError(f"load: expected LoadParams, got {type(load).__name__}")
    if not isinstance(crane, CraneParams):
        raise ValueError(f"crane: expected CraneParams, got {type(crane).__name__}")
    dt = crane.control_period
    n = _whole_periods(duration, dt, "duration")
    if not (math.isfinite(wind_speed) and wind_speed >= 0):
        raise ValueError(f"wind_speed: must be a finite speed >= 0 m/s, got {wind_speed!r}")
    if not math.isfinite(wind_direction):
        raise ValueError(f"wind_direction: must be finite, got {wind_direction!r}")
    commands = _commands(controls, n, dt)
    y0 = initial_state(
        load,
        crane,
        offset=initial_offset,
        velocity=initial_velocity,
        bryant=initial_bryant,
        omega=initial_omega,
    )
    wind = wind_speed * np.array([math.cos(wind_direction), math.sin(wind_direction), 0.0])
    area = None
    if fixed_area:
        rot0 = bryant_to_matrix(*initial_bryant)
        area = effective_area(
            rot0,
            math.cos(wind_direction),
            math.sin(wind_direction),
            0.0,
            load.length,
            load.width,
            load.height,
        )
    model = pack_model(load, crane, relative_wind=relative_wind, fixed_area=area)
    limits = crane.limits
    q, qd, qdd = plan_joint_trajectory(
        np.asarray(crane.start_pose),
        np.zeros(4),
        commands,
        np.asarray(crane.max_speeds),
        crane.max_accelerations,
        np.ascontiguousarray(limits[:, 0]),
        np.ascontiguousarray(limits[:, 1]),
        dt,
    )
    return OpenLoopPlan(y0, q, qd, qdd, np.tile(wind, (n, 1)), model, dt)


def simulate(
    controls: Controls = None,
    *,
    duration: float,
    wind_speed: float = 0.0,
    wind_direction: float = 0.0,
    relative_wind: bool = True,
    fixed_area: bool = False,
    load: LoadParams | None = None,
    crane: CraneParams | None = None,
    initial_offset: Sequence[float] | None = None,
    initial_velocity: Sequence[float] | None = None,
    initial_bryant: Sequence[float] = (0.0, 0.0, 0.0),
    initial_omega: Sequence[float] = (0.0, 0.0, 0.0),
    method: str = "accurate",
    rtol: float = 1e-10,
    atol: float = 1e-10,
    sample_dt: float = 0.1,
    substeps: int | None = None,
    progress: bool = False,
) -> SimulationResult:
    """Simulate the crane and its load under open-loop velocity commands and a steady wind.

    Args:
        controls: None (boom at rest at the start pose), an array with one row of 4 normalised commands
            (slew, telescope, luff, winch) per control period, or a function of time (s) returning one
            row; commands are clipped to [−1, 1]. :func:`crane_env.paper_cycle` gives the paper's cycle.
        duration: simulated time (s), a whole number of control periods.
        wind_speed: steady wind speed (m/s), >= 0.
        wind_direction: direction the wind blows toward (rad, from +x counter-clockwise).
        relative_wind: drag on the wind relative to the load (True) or on the absolute wind (paper).
        fixed_area: use the area the wind sees at the initial orientation instead of the variable one.
        load, crane: parameters (defaults: docs/model.md §6).
        initial_offset: P − Ω at t = 0 (m, z up); default hanging straight down.
        initial_velocity: velocity of P at t = 0 (m/s), tangent to the rope sphere.
        initial_bryant: Bryant angles at t = 0 (rad).
        initial_omega: angular velocity at t = 0 (rad/s, world frame).
        method: ``"accurate"`` (DOP853, ``rtol``/``atol``), ``"dp5"`` (fixed-step Dormand–Prince 5, the
            numba core the environments step, one step per control period), ``"rk4"`` (fixed-step
            classical RK4, two sub-steps per control period) or ``"paper"`` (RK45 with a 1 ms step
            cap, the paper's ode45 setting, with Matlab's default tolerances 1e-3/1e-6).
        rtol, atol: tolerances of the accurate solver.
        sample_dt: spacing of the returned samples (s); with ``"dp5"`` and ``"rk4"`` a whole number of
            control periods.
        substeps: steps per control period of ``"dp5"`` or ``"rk4"`` (>= 1; default 1 and 2).
        progress: show a progress bar (tqdm) for the adaptive solvers.

    Returns:
        a :class:`SimulationResult`.

    Raises:
        ValueError: for invalid arguments, naming the argument.
    """
    _check_method(method)
    plan = plan_open_loop(
        controls,
        duration=duration,
        wind_speed=wind_speed,
        wind_direction=wind_direction,
        relative_wind=relative_wind,
        fixed_area=fixed_area,
        load=load,
        crane=crane,
        initial_offset=initial_offset,
        initial_velocity=initial_velocity,
        initial_bryant=initial_bryant,
        initial_omega=initial_omega,
    )
    sample_dt, substeps = _check_sampling(sample_dt, duration, substeps, method, rtol, atol)
    sample_times = np.arange(math.floor(duration / sample_dt + 1e-9) + 1) * sample_dt
    if method in _DEFAULT_SUBSTEPS:
        times, states, periods, code, t_fail, n_rhs = _integrate_fixed(plan, method, substeps, sample_dt)
    else:
        times, states, periods, code, t_fail, n_rhs = _integrate_adaptive(
            plan, method, sample_times, rtol, atol, progress
        )
    failure = FAILURE_NAMES[code]
    if failure is not None:
        warnings.warn(f"simulate: stopped by {failure} at t = {t_fail:.3f} s", RuntimeWarning, stacklevel=2)
    return _result(plan, method, times, states, periods, failure, t_fail, n_rhs)


#: (sample times (s), states, control periods, failure code, failure time (s), right-hand-side evaluations)
_Integrated = tuple[np.ndarray, np.ndarray, np.ndarray, int, float, int]


def _check_method(method: str) -> None:
    if method not in METHODS:
        raise ValueError(f"method: expected one of {METHODS}, got {method!r}")


def _check_sampling(
    sample_dt: float, duration: float, substeps: int | None, method: str, rtol: float, atol: float
) -> tuple[float, int]:
    """``sample_dt`` (s) and ``substeps`` validated (the method's default substeps for None), and the
    tolerances; ValueError naming the argument."""
    # numpy scalars are numbers too (numbers.Real); bools are not
    if (
        isinstance(sample_dt, (bool, np.bool_))
        or not isinstance(sample_dt, numbers.Real)
        or not (math.isfinite(sample_dt) and 0 < sample_dt <= duration)
    ):
        raise ValueError(f"sample_dt: must lie in (0, duration], got {sample_dt!r}")
    if substeps is None:
        substeps = _DEFAULT_SUBSTEPS.get(method, 1)
    if not (isinstance(substeps, (int, np.integer)) and substeps >= 1):
        raise ValueError(f"substeps: must be an integer >= 1, got {substeps!r}")
    for name, tol in (("rtol", rtol), ("atol", atol)):
        if not (math.isfinite(tol) and tol > 0):
            raise ValueError(f"{name}: must be > 0, got {tol!r}")
    return float(sample_dt), int(substeps)


def _integrate_fixed(plan: OpenLoopPlan, method: str, substeps: int, sample_dt: float) -> _Integrated:
    """The numba core's fixed-step rollout (``"dp5"``, ``"rk4"``), sampled every ``sample_dt``:
    (times, states, periods, failure code, failure time, right-hand-side evaluations)."""
    dt = plan.dt
    stride = _whole_periods(sample_dt, dt, "sample_dt")
    scheme = SCHEME_DP5 if method == "dp5" else SCHEME_RK4
    states_all, code, done, t_fail = rollout_fixed(
        plan.y0, plan.q, plan.qd, plan.qdd, plan.winds, plan.model, dt, substeps, scheme
    )
    idx = np.arange(0, done + 1, stride)
    # dp5: a fresh first stage per period (the accelerations and wind jump there), then six per step
    n_rhs = (4 * substeps if method == "rk4" else 6 * substeps + 1) * done
    return idx * dt, states_all[idx], np.maximum(idx - 1, 0), code, t_fail, n_rhs


def _integrate_adaptive(
    plan: OpenLoopPlan, method: str, sample_times: np.ndarray, rtol: float, atol: float, progress: bool
) -> _Integrated:
    """SciPy's adaptive solvers (``"accurate"``: DOP853; ``"paper"``: RK45 capped at 1 ms, Matlab's
    default tolerances), at ``sample_times``: as :func:`_integrate_fixed`."""
    bar = None
    if progress:
        from tqdm.auto import tqdm  # optional: the plot extra

        bar = tqdm(total=plan.qdd.shape[0], desc=f"simulate ({method})", unit="period", leave=False)
    accurate = method == "accurate"
    try:
        sol = integrate_accurate(
            plan.y0,
            plan.q,
            plan.qd,
            plan.qdd,
            plan.winds,
            plan.model,
            plan.dt,
            sample_times,
            method="DOP853" if accurate else "RK45",
            rtol=rtol if accurate else 1e-3,
            atol=atol if accurate else 1e-6,
            max_step=math.inf if accurate else 1e-3,
            progress=bar,
        )
    finally:
        if bar is not None:
            bar.close()
    return sol.times, sol.states, sol.periods, sol.failure, sol.failure_time, sol.n_rhs


def _result(
    plan: OpenLoopPlan,
    method: str,
    times: np.ndarray,
    states: np.ndarray,
    periods: np.ndarray,
    failure: str | None,
    t_fail: float,
    n_rhs: int,
) -> SimulationResult:
    """The samples' derived quantities (positions, forces, energy) as a :class:`SimulationResult`."""
    joints, joint_vel, obs, aux, energy = evaluate_samples(
        times, states, periods, plan.q, plan.qd, plan.qdd, plan.winds, plan.model, plan.dt
    )
    return SimulationResult(
        t=times,
        com=obs[:, dyn.OBS_COM : dyn.OBS_COM + 3],
        attachment=obs[:, dyn.OBS_ATTACH : dyn.OBS_ATTACH + 3],
        tip=obs[:, dyn.OBS_TIP : dyn.OBS_TIP + 3],
        bryant=obs[:, dyn.OBS_BRYANT : dyn.OBS_BRYANT + 3],
        omega=states[:, 8:11],
        tension=aux[:, dyn.AUX_TENSION],
        wind_force=aux[:, dyn.AUX_FORCE : dyn.AUX_FORCE + 3],
        effective_area=aux[:, dyn.AUX_AREA],
        sway_angle=obs[:, dyn.OBS_SWAY],
        joints=joints,
        joint_velocities=joint_vel,
        attachment_velocity=obs[:, dyn.OBS_VEL_P : dyn.OBS_VEL_P + 3],
        com_velocity=obs[:, dyn.OBS_VEL_C : dyn.OBS_VEL_C + 3],
        energy=energy,
        states=states,
        failure=failure,
        failure_time=t_fail,
        n_rhs=n_rhs,
        method=method,
    )
