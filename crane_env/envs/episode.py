"""Environment options and the per-episode draw (scenario, wind, load) shared by the single and the
vector environment, so both produce bitwise the same episodes from the same seed."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np

from ..physics.aerodynamics import effective_area
from ..physics.integrators import plan_joint_trajectory
from ..physics.kinematics import tip_position
from ..physics.params import CraneParams, LoadParams, pack_model
from ..physics.prng import seed_streams
from ..physics.wind import N_STREAMS, WindParams, pack_wind
from ..scenarios import paper_cycle
from . import task

__all__ = ["DEFAULT_REWARD_WEIGHTS", "LOAD_RANGES", "EnvOptions", "Episode", "draw_episode", "paper_end_pose"]

SCENARIOS = ("paper", "random")
AREA_MODES = ("variable", "fixed")

#: Ranges of the load drawn when ``randomize_load=True`` (uniform; the attachment is the top face).
LOAD_RANGES: dict[str, tuple[float, float]] = {
    "mass": (2000.0, 12000.0),  # kg
    "length": (2.0, 5.0),  # m
    "width": (1.0, 2.0),  # m
    "height": (1.0, 2.0),  # m; at most 2 m keeps the paper start (ρ = 5 m) 0.5 m clear of the ground
    "drag_coefficient": (0.8, 1.3),  # -
}

#: Reward weights: per metre of position error, per rad² of sway, per (rad/s)² of rope swing rate,
#: per squared change of the normalised action, per step an episode's failure cuts off, and the depth
#: of the precision well ``1 − exp(−(d / precision_scale)²)`` (``precision_scale`` in m).
DEFAULT_REWARD_WEIGHTS: dict[str, float] = {
    "position": 0.1,
    "sway": 2.0,
    "sway_rate": 1.0,
    "action_change": 0.01,
    "failure": 5.0,  # above any per-step cost in normal operation, so failing never pays
    "precision": 1.0,
    "precision_scale": 0.25,
}

# random scenario: joint ranges for start and target poses, and the clearance of the box above ground
_RANDOM_R = (8.0, 20.0)
_RANDOM_THETA = (math.radians(15.0), math.radians(75.0))
_RANDOM_RHO = (2.0, 15.0)
_CLEARANCE = 0.5  # m


def _range(
    value: float | tuple[float, float] | list[float], name: str, lo: float, hi: float
) -> tuple[float, float]:
    if isinstance(value, (tuple, list, np.ndarray)):
        if len(value) != 2:
            raise ValueError(f"{name}: expected a value or a (low, high) range, got {value!r}")
        a, b = float(value[0]), float(value[1])
    else:
        a = b = float(value)
    if not (math.isfinite(a) and math.isfinite(b) and lo <= a <= b <= hi):
        raise ValueError(f"{name}: expected values in [{lo}, {hi}] with low <= high, got {value!r}")
    return a, b


@dataclass(frozen=True)
class EnvOptions:
    """Validated options of CraneWind-v0 (see the environment's docstring for their meaning)."""

    scenario: str = "paper"
    wind_speed: tuple[float, float] = (0.0, 20.0)
    wind_direction: float | None = None
    turbulence_intensity: float = 0.14
    gusts: bool = True
    relative_wind: bool = True
    effective_area: str = "variable"
    randomize_load: bool = False
    load: LoadParams = field(default_factory=LoadParams)
    crane: CraneParams = field(default_factory=CraneParams)
    observe_wind: bool = True
    max_episode_steps: int = 900
    max_sway: float = math.radians(30.0)
    reward_weights: tuple[tuple[str, float], ...] = tuple(DEFAULT_REWARD_WEIGHTS.items())
    wind: WindParams = field(default_factory=WindParams)
    substeps: int = 1  # fixed Dormand–Prince 5 steps per control period

    @classmethod
    def create(cls, **kwargs: Any) -> EnvOptions:
        """Validate keyword arguments (ValueError naming the field) and build the options."""
        scenario = kwargs.pop("scenario", "paper")
        if scenario not in SCENARIOS:
            raise ValueError(f"scenario: expected one of {SCENARIOS}, got {scenario!r}")
        speed = _range(kwargs.pop("wind_speed", (0.0, 20.0)), "wind_speed", 0.0, 60.0)
        direction = kwargs.pop("wind_direction", None)
        if direction is not None and not (isinstance(direction, (int, float)) and math.isfinite(direction)):
            raise ValueError(f"wind_direction: expected None or a finite angle in rad, got {direction!r}")
        ti = kwargs.pop("turbulence_intensity", 0.14)
        if not (isinstance(ti, (int, float)) and math.isfinite(ti) and 0 <= ti <= 1):
            raise ValueError(f"turbulence_intensity: expected a number in [0, 1], got {ti!r}")
        area = kwargs.pop("effective_area", "variable")
        if area not in AREA_MODES:
            raise ValueError(f"effective_area: expected one of {AREA_MODES}, got {area!r}")
        load = kwargs.pop("load", None) or LoadParams()
        crane = kwargs.pop("crane", None) or CraneParams()
        if not isinstance(load, LoadParams):
            raise ValueError(f"load: expected LoadParams, got {type(load).__name__}")
        if not isinstance(crane, CraneParams):
            raise ValueError(f"crane: expected CraneParams, got {type(crane).__name__}")
        steps = kwargs.pop("max_episode_steps", 900)
        if not (isinstance(steps, (int, np.integer)) and steps >= 1):
            raise ValueError(f"max_episode_steps: expected an integer >= 1, got {steps!r}")
        weights = dict(DEFAULT_REWARD_WEIGHTS)
        given = kwargs.pop("reward_weights", None) or {}
        for key, value in dict(given).items():
            if key not in weights:
                raise ValueError(f"reward_weights: unknown term {key!r}; terms are {sorted(weights)}")
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"reward_weights: {key} must be a finite weight >= 0, got {value!r}")
            if key == "precision_scale" and value <= 0:
                raise ValueError(f"reward_weights: precision_scale must be > 0 m, got {value!r}")
            weights[key] = float(value)
        wind = kwargs.pop("wind", None) or WindParams()
        if not isinstance(wind, WindParams):
            raise ValueError(f"wind: expected WindParams, got {type(wind).__name__}")
        substeps = kwargs.pop("substeps", 1)
        if not (isinstance(substeps, (int, np.integer)) and substeps >= 1):
            raise ValueError(f"substeps: expected an integer >= 1, got {substeps!r}")
        flags = {}
        for name in ("gusts", "relative_wind", "randomize_load", "observe_wind"):
            value = kwargs.pop(name, getattr(cls, name))
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{name}: expected True or False, got {value!r}")
            flags[name] = bool(value)
        if kwargs:
            raise TypeError(f"unexpected keyword arguments: {sorted(kwargs)}")
        return cls(
            scenario=scenario,
            wind_speed=speed,
            wind_direction=None if direction is None else float(direction),
            turbulence_intensity=float(ti),
            effective_area=area,
            load=load,
            crane=crane,
            max_episode_steps=int(steps),
            reward_weights=tuple(weights.items()),
            wind=wind,
            substeps=int(substeps),
            **flags,
        )

    def with_reset_options(self, options: Mapping[str, Any] | None) -> EnvOptions:
        """The options for one episode, with the overrides ``reset(options=...)`` allows."""
        if not options:
            return self
        allowed = {"scenario", "wind_speed", "wind_direction", "turbulence_intensity", "gusts"}
        unknown = set(options) - allowed
        if unknown:
            raise ValueError(f"options: unknown keys {sorted(unknown)}; allowed are {sorted(allowed)}")
        base = {
            "scenario": self.scenario,
            "wind_speed": self.wind_speed,
            "wind_direction": self.wind_direction,
            "turbulence_intensity": self.turbulence_intensity,
            "gusts": self.gusts,
        }
        base.update(options)
        checked = EnvOptions.create(**base)
        return replace(
            self,
            scenario=checked.scenario,
            wind_speed=checked.wind_speed,
            wind_direction=checked.wind_direction,
            turbulence_intensity=checked.turbulence_intensity,
            gusts=checked.gusts,
        )

    @cached_property
    def paper_fixed_part(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """What the paper scenario's episodes share with the options' load (computed once; a
        cached_property writes the instance's __dict__, which a frozen dataclass allows)."""
        return _fixed_part(self, self.load)

    @property
    def observation_size(self) -> int:
        return task.OBS_DIM if self.observe_wind else task.OBS_DIM_NO_WIND

    def config_array(self) -> np.ndarray:
        """The shared ``config`` array of the task kernel."""
        crane = self.crane
        weights = dict(self.reward_weights)
        config = np.zeros(task.CONFIG_LEN)
        config[task.C_MAX_SPEED : task.C_MAX_SPEED + 4] = crane.max_speeds
        config[task.C_MAX_ACC : task.C_MAX_ACC + 4] = crane.max_accelerations
        config[task.C_LIM_LO : task.C_LIM_LO + 4] = crane.limits[:, 0]
        config[task.C_LIM_HI : task.C_LIM_HI + 4] = crane.limits[:, 1]
        config[task.C_DT] = crane.control_period
        config[task.C_N_SUB] = self.substeps
        config[task.C_MAX_STEPS] = self.max_episode_steps
        config[task.C_MAX_SWAY] = self.max_sway
        config[task.C_W_POSITION] = weights["position"]
        config[task.C_W_SWAY] = weights["sway"]
        config[task.C_W_SWAY_RATE] = weights["sway_rate"]
        config[task.C_W_ACTION] = weights["action_change"]
        config[task.C_W_FAILURE] = weights["failure"]
        config[task.C_W_PRECISION] = weights["precision"]
        config[task.C_PRECISION_SCALE] = weights["precision_scale"]
        config[task.C_Z_REF] = self.wind.reference_height
        config[task.C_SHEAR] = self.wind.shear_exponent
        config[task.C_OBSERVE_WIND] = 1.0 if self.observe_wind else 0.0
        low, high = self.observation_bounds(full=True)
        config[task.C_OBS_LOW : task.C_OBS_LOW + task.OBS_DIM] = low
        config[task.C_OBS_HIGH : task.C_OBS_HIGH + task.OBS_DIM] = high
        return config

    def observation_bounds(self, full: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the observation (float64): the joint limits and top speeds of the crane, and
        generous physical bounds elsewhere (the kernel clips to them; normal operation stays far inside).

        Args:
            full: all ``OBS_DIM`` entries, even when the anemometer is not observed.
        """
        lim = self.crane.limits
        span = lim[1:, 1] - lim[1:, 0]
        speeds = np.asarray(self.crane.max_speeds)
        pi = math.pi
        high = np.concatenate(
            (
                [pi],
                lim[1:, 1],  # joints
                speeds,  # joint velocities
                [pi],
                span,  # joint errors
                [100.0] * 3,  # C − target (m)
                [50.0] * 3,  # v_C (m/s)
                [pi / 2] * 2,  # sway angles (rad)
                [100.0] * 2,  # sway rates (rad/s)
                [1.0] * 6,  # body axes
                [100.0] * 3,  # ω (rad/s)
                [1.0],  # time left
                [100.0] * 2,  # anemometer (m/s)
            )
        )
        low = -high
        low[1:4] = lim[1:, 0]
        low[task.O_TIME_LEFT] = 0.0
        n = task.OBS_DIM if full else self.observation_size
        return low[:n], high[:n]


@dataclass(frozen=True)
class Episode:
    """What one reset drew: the load, the poses, the target and the wind.

    Attributes:
        load: the load of this episode.
        start_pose, target_pose: joints (φ rad, r m, θ rad, ρ m) at t = 0 and at the goal.
        target: where the centre of mass hangs at rest below the target pose (m).
        wind_speed, wind_direction: the mean wind drawn for this episode (m/s; rad, blowing toward).
        options: the options it was drawn with.
        state, episode: the task kernel's arrays at the start (the kernel starts the wind process);
        streams: the seeds of the wind's random streams (uint64, the kernel advances a copy).
    """

    load: LoadParams
    start_pose: np.ndarray
    target_pose: np.ndarray
    target: np.ndarray
    wind_speed: float
    wind_direction: float
    options: EnvOptions
    state: np.ndarray
    episode: np.ndarray
    streams: np.ndarray

    @property
    def wind(self) -> WindParams:
        """The wind parameters of this episode (built on demand; resets do not need them)."""
        o = self.options
        return replace(
            o.wind,
            mean_speed=self.wind_speed,
            mean_direction=self.wind_direction,
            turbulence_intensity=o.turbulence_intensity,
            gusts=o.gusts,
        )


_PAPER_END_CACHE: dict[CraneParams, np.ndarray] = {}


def paper_end_pose(crane: CraneParams) -> np.ndarray:
    """Joint pose at the end of the paper's cycle, from the actuator model itself (cached per crane)."""
    if crane not in _PAPER_END_CACHE:
        lim = crane.limits
        q, _, _ = plan_joint_trajectory(
            np.asarray(crane.start_pose),
            np.zeros(4),
            paper_cycle(control_period=crane.control_period),
            np.asarray(crane.max_speeds),
            crane.max_accelerations,
            np.ascontiguousarray(lim[:, 0]),
            np.ascontiguousarray(lim[:, 1]),
            crane.control_period,
        )
        _PAPER_END_CACHE[crane] = q[-1].copy()
    return _PAPER_END_CACHE[crane]


def _hanging_com(pose: np.ndarray, crane: CraneParams, load: LoadParams) -> np.ndarray:
    """Centre of mass of a load hanging at rest straight below the tip of ``pose`` (no wind)."""
    tip = tip_position(pose, crane.boom_foot_offset, crane.boom_foot_height)
    return tip - np.array([0.0, 0.0, pose[3] + load.attach_height])


def _random_pose(rng: np.random.Generator, crane: CraneParams, load: LoadParams) -> np.ndarray:
    lim = crane.limits
    lo = np.array(
        [
            -math.pi,
            max(_RANDOM_R[0], lim[1, 0]),
            max(_RANDOM_THETA[0], lim[2, 0]),
            max(_RANDOM_RHO[0], lim[3, 0]),
        ]
    )
    hi = np.array(
        [
            math.pi,
            min(_RANDOM_R[1], lim[1, 1]),
            min(_RANDOM_THETA[1], lim[2, 1]),
            min(_RANDOM_RHO[1], lim[3, 1]),
        ]
    )
    for _ in range(1000):
        pose = lo + (hi - lo) * rng.random(4)
        bottom = _hanging_com(pose, crane, load)[2] - load.height / 2
        if bottom >= _CLEARANCE:
            return pose
    raise RuntimeError("could not draw a pose with the load clear of the ground; check the crane's limits")


def _episode_array(model: np.ndarray, target: np.ndarray, target_pose: np.ndarray) -> np.ndarray:
    """The kernel's episode array without its wind block (layout ``task.E_*``)."""
    episode = np.zeros(task.EPISODE_LEN)
    episode[task.E_MODEL : task.E_MODEL + model.size] = model
    episode[task.E_TARGET : task.E_TARGET + 3] = target
    episode[task.E_TARGET_POSE : task.E_TARGET_POSE + 4] = target_pose
    return episode


def _fixed_part(
    options: EnvOptions, load: LoadParams
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(start pose, target pose, target, kernel episode array) of the paper scenario: the same every
    episode unless the load is drawn, so the environments compute it once per options."""
    crane = options.crane
    start = np.asarray(crane.start_pose, dtype=float)
    target_pose = np.array(paper_end_pose(crane), dtype=float)
    target = _hanging_com(target_pose, crane, load)
    model = pack_model(load, crane, relative_wind=options.relative_wind)
    return start, target_pose, target, _episode_array(model, target, target_pose)


def draw_episode(rng: np.random.Generator, options: EnvOptions) -> Episode:
    """Draw one episode from ``rng`` in a fixed order: seven uniforms (load, wind speed and direction),
    the scenario poses, then the seeds of the wind's streams (the wind itself is drawn period by
    period in the kernel)."""
    crane = options.crane
    u = rng.random(7)  # always all drawn, so the draws after them line up whatever the options
    load = options.load
    if options.randomize_load:
        values = {k: lo + (hi - lo) * x for (k, (lo, hi)), x in zip(LOAD_RANGES.items(), u)}
        load = LoadParams(attach_height=values["height"] / 2, **values)
    fixed_part = None
    if options.scenario == "paper":
        if options.randomize_load:
            fixed_part = _fixed_part(options, load)
        else:  # a reset's hot path: everything but the wind is the same every episode
            fixed_part = options.paper_fixed_part
        start, target_pose, target, template = fixed_part
    else:
        start = _random_pose(rng, crane, load)
        target_pose = _random_pose(rng, crane, load)
        target = _hanging_com(target_pose, crane, load)
    lo, hi = options.wind_speed
    speed = lo + (hi - lo) * u[5]
    direction = 2 * math.pi * u[6] if options.wind_direction is None else options.wind_direction
    streams = seed_streams(rng, N_STREAMS)
    w = options.wind
    wind = pack_wind(
        speed,
        direction,
        options.turbulence_intensity,
        *w.length_scales,
        w.gust_rate if options.gusts else 0.0,
        *w.gust_amplitude,
        w.gust_duration,
        crane.control_period,
    )

    if fixed_part is not None and options.effective_area == "variable":
        episode = template.copy()
    else:
        fixed = None
        if options.effective_area == "fixed":  # the upright box seen along the mean wind
            fixed = effective_area(
                np.eye(3), math.cos(direction), math.sin(direction), 0.0, load.length, load.width, load.height
            )
        model = pack_model(load, crane, relative_wind=options.relative_wind, fixed_area=fixed)
        episode = _episode_array(model, target, target_pose)
    episode[task.E_WIND : task.E_WIND + wind.size] = wind
    state = np.zeros(task.STATE_LEN)
    state[task.S_Y + 4] = 1.0  # at rest, hanging straight down, upright: ξ = η = 0, q = (1, 0, 0, 0)
    state[task.S_Q : task.S_Q + 4] = start
    return Episode(
        load,
        start.copy(),
        target_pose.copy(),
        target.copy(),
        speed,
        direction,
        options,
        state,
        episode,
        streams,
    )
