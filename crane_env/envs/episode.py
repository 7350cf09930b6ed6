"""Environment options and the per-episode draw (scenario, wind, load) shared by the single and the
vector environment, so both produce bitwise the same episodes from the same seed."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from functools import cached_property
from typing import Any

import numpy as np

from ..physics.aerodynamics import effective_area
from ..physics.dynamics import STATE
from ..physics.integrators import plan_joint_trajectory
from ..physics.kinematics import tip_position
from ..physics.layout import Layout
from ..physics.params import CraneParams, LoadParams, pack_model
from ..physics.prng import seed_streams
from ..physics.wind import WindParams, wind_parameters
from ..scenarios import paper_cycle
from . import contract, task
from .sensors import SensorParams, sensor_params
from .time_bound import point_time_bound

__all__ = [
    "DEFAULT_REWARD_WEIGHTS",
    "LOAD_RANGES",
    "RESET_OPTIONS",
    "EnvOptions",
    "Episode",
    "check_seed",
    "draw_episode",
    "moved_start",
    "paper_end_pose",
]

SCENARIOS = ("paper", "pick_and_place")
_SCENARIO_ALIASES = {"random": "pick_and_place"}  # the name before the tracks (docs/model.md §9)

#: Random tasks are drawn so that each leaves time to settle and hold (docs/model.md §9): T* at most this (s).
MAX_TIME_BOUND = 45.0
AREA_MODES = ("variable", "fixed")

#: Ranges of the load drawn when ``randomize_load=True`` (uniform; the attachment is the top face).
LOAD_RANGES: dict[str, tuple[float, float]] = {
    "mass": (2000.0, 12000.0),  # kg
    "length": (2.0, 5.0),  # m
    "width": (1.0, 2.0),  # m
    "height": (1.0, 2.0),  # m; at most 2 m keeps the paper start (ρ = 5 m) 0.5 m clear of the ground
    "drag_coefficient": (0.8, 1.3),  # -
}

#: Reward weights (:data:`~.contract.REWARD_TERMS`) and parameters (``precision_scale``, m), by name.
DEFAULT_REWARD_WEIGHTS: dict[str, float] = {
    **{t.name: t.weight for t in contract.REWARD_TERMS},
    **{k: v for k, (v, _) in contract.REWARD_PARAMETERS.items()},
}

#: Options that ``reset(options=...)`` may override for one episode.
RESET_OPTIONS = (
    "scenario",
    "wind_speed",
    "wind_direction",
    "turbulence_intensity",
    "gusts",
    "start_pose",
    "start_fraction",
)

# random scenario: joint ranges for start and target poses, and the clearance of the box above ground
_RANDOM_R = (8.0, 20.0)
_RANDOM_THETA = (math.radians(15.0), math.radians(75.0))
_RANDOM_RHO = (2.0, 15.0)
_CLEARANCE = 0.5  # m

# the fields of the wind template that other options set (so the template must leave them alone)
_WIND_OWNED = {
    "mean_speed": "wind_speed",
    "mean_direction": "wind_direction",
    "turbulence_intensity": "turbulence_intensity",
    "gusts": "gusts",
}


def _real(value: Any, name: str) -> float:
    """A finite real number (Python or numpy, not bool) as a float, or ValueError naming ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name}: expected a real number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    return x


def _integer(value: Any, name: str, low: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral) or value < low:
        raise ValueError(f"{name}: expected an integer >= {low}, got {value!r}")
    return int(value)


def _range(value: Any, name: str, lo: float, hi: float) -> tuple[float, float]:
    if isinstance(value, (tuple, list, np.ndarray)):
        if len(value) != 2:
            raise ValueError(f"{name}: expected a value or a (low, high) range, got {value!r}")
        a, b = _real(value[0], name), _real(value[1], name)
    else:
        a = b = _real(value, name)
    if not (lo <= a <= b <= hi):
        raise ValueError(f"{name}: expected values in [{lo}, {hi}] with low <= high, got {value!r}")
    return a, b


def _choice(value: Any, name: str, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise ValueError(f"{name}: expected one of {allowed}, got {value!r}")
    return str(value)


@dataclass(frozen=True)
class EnvOptions:
    """Validated options of CraneWind-v0 (see the environment's docstring for their meaning).

    The defaults here are the only statement of them. Construction validates and normalises every
    field (a ``ValueError`` names the field); ``dataclasses.replace`` validates again, which is how a
    reset's overrides are applied (:meth:`with_reset_options`).
    """

    scenario: str = "paper"
    wind_speed: tuple[float, float] | float = (0.0, 20.0)  # m/s, a value or a (low, high) range
    wind_direction: float | None = None  # rad, blowing toward; None: uniform per episode
    turbulence_intensity: float = 0.14
    gusts: bool = True
    relative_wind: bool = True
    effective_area: str = "variable"
    randomize_load: bool = False
    load: LoadParams | None = None  # None: LoadParams()
    crane: CraneParams | None = None  # None: CraneParams()
    observe_wind: bool = True
    max_episode_steps: int = 900
    max_sway: float = math.radians(30.0)  # rad
    reward_weights: Mapping[str, float] | tuple[tuple[str, float], ...] | None = None  # None: the defaults
    wind: WindParams | None = None  # template: length scales, gusts' rate and shape, height profile
    substeps: int = 1  # fixed Dormand–Prince 5 steps per control period
    sensors: SensorParams | str | None = None  # None: the true state; "realistic": docs/model.md §9's sensors
    action_curve: str = "linear"  # the command the drives follow: "linear" a, "cubic" a³ (task.ACTION_CURVES)
    start_pose: tuple[float, float, float, float] | None = (
        None  # (φ rad, r m, θ rad, ρ m); None: the scenario's
    )
    start_fraction: float | None = None  # 0: start at the target pose, 1: the scenario's start; None: 1

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)  # frozen: normalise in place, once

        put("scenario", _choice(_SCENARIO_ALIASES.get(self.scenario, self.scenario), "scenario", SCENARIOS))
        put("wind_speed", _range(self.wind_speed, "wind_speed", 0.0, 60.0))
        if self.wind_direction is not None:
            put("wind_direction", _real(self.wind_direction, "wind_direction"))
        ti = _real(self.turbulence_intensity, "turbulence_intensity")
        if not 0.0 <= ti <= 1.0:
            raise ValueError(
                f"turbulence_intensity: expected a number in [0, 1], got {self.turbulence_intensity!r}"
            )
        put("turbulence_intensity", ti)
        put("effective_area", _choice(self.effective_area, "effective_area", AREA_MODES))
        put("action_curve", _choice(self.action_curve, "action_curve", task.ACTION_CURVES))
        for name in ("gusts", "relative_wind", "randomize_load", "observe_wind"):
            value = getattr(self, name)
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{name}: expected True or False, got {value!r}")
            put(name, bool(value))
        for name, cls in (("load", LoadParams), ("crane", CraneParams)):
            value = getattr(self, name)
            if value is None:
                put(name, cls())
            elif not isinstance(value, cls):
                raise ValueError(f"{name}: expected {cls.__name__} or None, got {value!r}")
        put("max_episode_steps", _integer(self.max_episode_steps, "max_episode_steps", 1))
        sway = _real(self.max_sway, "max_sway")
        if not 0.0 < sway < math.pi / 2:
            raise ValueError(f"max_sway: expected an angle in (0, π/2) rad, got {self.max_sway!r}")
        put("max_sway", sway)
        put("reward_weights", _reward_weights(self.reward_weights))
        put("substeps", _integer(self.substeps, "substeps", 1))
        put("sensors", sensor_params(self.sensors))
        if self.sensors is not None:
            self.sensors.steps(self.crane_params.control_period)  # type: ignore[union-attr]  # whole periods
        wind = self.wind if self.wind is not None else WindParams()
        if not isinstance(wind, WindParams):
            raise ValueError(f"wind: expected WindParams or None, got {wind!r}")
        # the template carries what the options don't set; the options' own fields win, and a
        # template that sets them differently is refused rather than silently overridden
        default = WindParams()
        for key, option in _WIND_OWNED.items():
            given = getattr(wind, key)
            if given != getattr(default, key) and given != getattr(self, option):
                raise ValueError(
                    f"wind.{key}: set by the {option}= option, not by the wind template (got {given!r})"
                )
        # ... and then cleared to their defaults, so that the template holds only what it owns
        put("wind", replace(wind, **{key: getattr(default, key) for key in _WIND_OWNED}))
        if self.scenario == "paper" and not self.randomize_load:
            _check_paper_clearance(self.crane_params, self.load_params)
        self._check_start()

    def _check_start(self) -> None:
        """Validate and normalise ``start_pose`` and ``start_fraction`` (module docstring of the env)."""
        if self.start_pose is not None and self.start_fraction is not None:
            raise ValueError(
                f"start_pose: give start_pose or start_fraction, not both (got {self.start_pose!r} "
                f"and {self.start_fraction!r})"
            )
        if self.start_fraction is not None:
            alpha = _real(self.start_fraction, "start_fraction")
            if not 0.0 <= alpha <= 1.0:
                raise ValueError(f"start_fraction: expected a number in [0, 1], got {self.start_fraction!r}")
            object.__setattr__(self, "start_fraction", alpha)
        if self.start_pose is None:
            return
        try:
            pose = np.array(self.start_pose, dtype=float)
        except (TypeError, ValueError):
            pose = np.zeros(0)
        if pose.shape != (4,) or not np.all(np.isfinite(pose)):
            raise ValueError(
                f"start_pose: expected four finite numbers (φ, r, θ, ρ), got {self.start_pose!r}"
            )
        crane = self.crane_params
        lim = crane.limits
        if np.any(pose < lim[:, 0]) or np.any(pose > lim[:, 1]):
            raise ValueError(f"start_pose: {pose.tolist()} lies outside the joint limits {lim.tolist()}")
        # the tallest box the episodes can draw, so that no episode's reset can fail on it
        height = LOAD_RANGES["height"][1] if self.randomize_load else self.load_params.height
        attach = height / 2 if self.randomize_load else self.load_params.attach_height
        tip_z = float(tip_position(pose, crane.boom_foot_offset, crane.boom_foot_height)[2])
        bottom = tip_z - pose[3] - attach - height / 2
        if bottom <= 0.0:
            raise ValueError(f"start_pose: {pose.tolist()} hangs the box {-bottom:.2f} m into the ground")
        object.__setattr__(self, "start_pose", tuple(float(x) for x in pose))

    @classmethod
    def create(cls, **kwargs: Any) -> EnvOptions:
        """Validate keyword arguments (ValueError naming the field) and build the options."""
        known = {f.name for f in fields(cls)}
        unknown = set(kwargs) - known
        if unknown:
            raise TypeError(f"unexpected keyword arguments: {sorted(unknown)}")
        return cls(**kwargs)

    def with_reset_options(self, options: Mapping[str, Any] | None) -> EnvOptions:
        """The options for one episode, with the overrides ``reset(options=...)`` allows
        (:data:`RESET_OPTIONS`); validated like the constructor's."""
        if not options:
            return self
        if not isinstance(options, Mapping):
            raise ValueError(f"options: expected a dict or None, got {options!r}")
        unknown = set(options) - set(RESET_OPTIONS)
        if unknown:
            raise ValueError(f"options: unknown keys {sorted(unknown)}; allowed are {sorted(RESET_OPTIONS)}")
        return replace(self, **dict(options))

    # the normalised fields, typed as what __post_init__ made of them
    @property
    def load_params(self) -> LoadParams:
        assert isinstance(self.load, LoadParams)
        return self.load

    @property
    def crane_params(self) -> CraneParams:
        assert isinstance(self.crane, CraneParams)
        return self.crane

    @property
    def wind_template(self) -> WindParams:
        assert isinstance(self.wind, WindParams)
        return self.wind

    @property
    def speed_range(self) -> tuple[float, float]:
        assert isinstance(self.wind_speed, tuple)
        return self.wind_speed

    @property
    def weights(self) -> dict[str, float]:
        """Reward weights and parameters by name."""
        return dict(self.reward_weights)  # type: ignore[arg-type]

    @cached_property
    def paper_fixed_part(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
        """What the paper scenario's episodes share with the options' load (computed once; a
        cached_property writes the instance's __dict__, which a frozen dataclass allows)."""
        return _fixed_part(self, self.load_params)

    @property
    def observation_layout(self) -> Layout:
        """The observation's table: :data:`~.contract.OBSERVATION`, without the anemometer if not observed."""
        return contract.OBSERVATION if self.observe_wind else contract.OBSERVATION_NO_WIND

    @property
    def observation_size(self) -> int:
        return self.observation_layout.size

    @property
    def observation_names(self) -> tuple[str, ...]:
        """One name per observation entry (:data:`~.contract.OBSERVATION`)."""
        return self.observation_layout.entry_names

    def config_array(self) -> np.ndarray:
        """The shared ``config`` array of the task kernel (layout :data:`~.contract.CONFIG`)."""
        crane = self.crane_params
        config = np.zeros(contract.CONFIG.size)

        def put(name: str, value: Any) -> None:
            config[contract.CONFIG.slice(name)] = value

        put("max_speed", crane.max_speeds)
        put("max_acceleration", crane.max_accelerations)
        put("limit_low", crane.limits[:, 0])
        put("limit_high", crane.limits[:, 1])
        put("control_period", crane.control_period)
        put("substeps", self.substeps)
        put("max_steps", self.max_episode_steps)
        put("max_sway", self.max_sway)
        weights = self.weights
        for t in contract.REWARD_TERMS:
            put(f"weight_{t.name}", weights[t.name])
        for k in contract.REWARD_PARAMETERS:
            put(k, weights[k])
        put("reference_height", self.wind_template.reference_height)
        put("shear_exponent", self.wind_template.shear_exponent)
        put("observe_wind", 1.0 if self.observe_wind else 0.0)
        sensors = self.sensors
        if isinstance(sensors, SensorParams):
            delay, window, dead = sensors.steps(crane.control_period)
            put("sensors", 1.0)
            put("joint_angle_sigma", sensors.joint_angle_sigma)
            put("joint_length_sigma", sensors.joint_length_sigma)
            put("rope_angle_sigma", sensors.rope_angle_sigma)
            put("rope_delay", delay)
            put("anemometer_sigma", sensors.anemometer_sigma)
            put("anemometer_window", window)
            put("dead_time", dead)
        put("action_curve", task.ACTION_CURVES.index(self.action_curve))
        low, high = contract.observation_bounds(crane)
        put("obs_low", low)
        put("obs_high", high)
        return config

    def observation_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the observation (float64): the joint limits and top speeds of the crane, and
        generous physical bounds elsewhere (the kernel clips to them; normal operation stays far inside)."""
        return contract.observation_bounds(self.crane_params, self.observation_layout)


def _reward_weights(given: Any) -> tuple[tuple[str, float], ...]:
    """All reward weights and parameters, the defaults overridden by ``given`` (a mapping or pairs)."""
    weights = dict(DEFAULT_REWARD_WEIGHTS)
    if given is None:
        return tuple(weights.items())
    try:
        items = dict(given).items()
    except (TypeError, ValueError):
        raise ValueError(f"reward_weights: expected a dict of term -> weight, got {given!r}") from None
    for key, value in items:
        if key not in weights:
            raise ValueError(f"reward_weights: unknown term {key!r}; terms are {sorted(weights)}")
        x = _real(value, f"reward_weights.{key}")
        if x < 0 or (key in contract.REWARD_PARAMETERS and x <= 0):
            raise ValueError(
                f"reward_weights: {key} must be a finite weight >= 0 (a scale > 0), got {value!r}"
            )
        weights[key] = x
    return tuple(weights.items())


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
    def time_bound(self) -> float:
        """T* of this episode's task (s): :func:`~.time_bound.point_time_bound` (docs/model.md §8)."""
        return float(self.episode[_E_BOUND])

    @property
    def wind(self) -> WindParams:
        """The wind parameters of this episode (built on demand; resets do not need them)."""
        o = self.options
        return replace(
            o.wind_template,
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


def check_seed(seed: Any, name: str = "seed") -> int | None:
    """A seed for ``np_random``: None or an integer >= 0 (numpy integers too), else ValueError."""
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise ValueError(f"{name}: expected None or an integer >= 0, got {seed!r}")
    return int(seed)


def _pick_and_place(
    rng: np.random.Generator, crane: CraneParams, load: LoadParams
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(start pose, target pose, target point, T*) of a random task: both poses hang the load clear of
    the ground, and the target is redrawn until T* <= MAX_TIME_BOUND (a long telescope or winch move
    can need more than 45 s; the slew alone never does)."""
    start = _random_pose(rng, crane, load)
    for _ in range(1000):
        target_pose = _random_pose(rng, crane, load)
        target = _hanging_com(target_pose, crane, load)
        bound = point_time_bound(start, target, crane, load).time
        if bound <= MAX_TIME_BOUND:
            return start, target_pose, target, bound
    raise RuntimeError(f"could not draw a target within T* <= {MAX_TIME_BOUND} s; check the crane's limits")


def _check_paper_clearance(crane: CraneParams, load: LoadParams) -> None:
    """A load that cannot hang clear of the ground at the paper's start and end poses would fail
    every reset: refuse it up front, naming the field."""
    for name, pose in (("start", np.asarray(crane.start_pose, dtype=float)), ("end", paper_end_pose(crane))):
        bottom = float(_hanging_com(pose, crane, load)[2]) - load.height / 2
        if bottom <= 0.0:
            raise ValueError(
                f"load: a {load.height:g} m high box attached {load.attach_height:g} m above its centre "
                f"hangs {-bottom:.2f} m into the ground at the paper's {name} pose (rope {pose[3]:.2f} m)"
            )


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


_E = contract.EPISODE
_S = contract.TASK_STATE
_Y_QUAT_W = _S.offset("load") + STATE.offset("quaternion")
# a reset's hot path: the slices once, not a table lookup each
_E_MODEL, _E_TARGET, _E_POSE, _E_WIND = (_E.slice(n) for n in ("model", "target", "target_pose", "wind"))
_E_BOUND = _E.offset("time_bound")
_S_JOINTS = _S.slice("joints")


def _episode_array(
    model: np.ndarray, target: np.ndarray, target_pose: np.ndarray, time_bound: float
) -> np.ndarray:
    """The kernel's episode array without its wind block (layout :data:`~.contract.EPISODE`)."""
    episode = np.zeros(_E.size)
    episode[_E_MODEL] = model
    episode[_E_TARGET] = target
    episode[_E_POSE] = target_pose
    episode[_E_BOUND] = time_bound
    return episode


def _fixed_part(
    options: EnvOptions, load: LoadParams
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """(start pose, target pose, target, kernel episode array, T*) of the paper scenario: the same
    every episode unless the load is drawn, so the environments compute it once per options."""
    crane = options.crane_params
    target_pose = np.array(paper_end_pose(crane), dtype=float)
    start = moved_start(options, np.asarray(crane.start_pose, dtype=float), target_pose, load)
    target = _hanging_com(target_pose, crane, load)
    bound = point_time_bound(start, target, crane, load).time
    model = pack_model(load, crane, relative_wind=options.relative_wind)
    return start, target_pose, target, _episode_array(model, target, target_pose, bound), bound


def moved_start(
    options: EnvOptions, drawn_start: np.ndarray, target_pose: np.ndarray, load: LoadParams
) -> np.ndarray:
    """The episode's start pose (φ rad, r m, θ rad, ρ m): ``start_pose`` if given; else ``start_fraction``
    α of the way from the target pose to the scenario's own start ``drawn_start``, joint by joint
    (q* + α·(q0 − q*), in joint space, so α = 1 is the scenario's own start); else ``drawn_start``.

    On the line the box can hang lower than at either end (the tip's height is not linear in the
    joints): there the rope is shortened until the box is as far above the ground as at the lower end.
    """
    if options.start_pose is not None:
        return np.array(options.start_pose, dtype=float)
    if options.start_fraction is None or options.start_fraction == 1.0:
        return drawn_start
    crane = options.crane_params
    pose = target_pose + options.start_fraction * (np.asarray(drawn_start, dtype=float) - target_pose)

    def bottom(p: np.ndarray) -> float:
        return float(_hanging_com(p, crane, load)[2]) - load.height / 2

    lowest = min(bottom(target_pose), bottom(np.asarray(drawn_start, dtype=float)))
    dip = lowest - bottom(pose)
    if dip > 0.0:
        pose[3] -= dip
    return pose


def draw_episode(rng: np.random.Generator, options: EnvOptions) -> Episode:
    """Draw one episode from ``rng`` in a fixed order: seven uniforms (load, wind speed and direction),
    the scenario poses, then the seeds of the wind's streams (the wind itself is drawn period by
    period in the kernel)."""
    crane = options.crane_params
    u = rng.random(7)  # always all drawn, so the draws after them line up whatever the options
    load = options.load_params
    if options.randomize_load:
        values = {k: lo + (hi - lo) * x for (k, (lo, hi)), x in zip(LOAD_RANGES.items(), u)}
        load = LoadParams(attach_height=values["height"] / 2, **values)
    fixed_part = None
    if options.scenario == "paper":
        if options.randomize_load:
            fixed_part = _fixed_part(options, load)
        else:  # a reset's hot path: everything but the wind is the same every episode
            fixed_part = options.paper_fixed_part
        start, target_pose, target, template, bound = fixed_part
    else:
        start, target_pose, target, bound = _pick_and_place(rng, crane, load)
        if options.start_pose is not None or options.start_fraction is not None:
            start = moved_start(options, start, target_pose, load)
            bound = point_time_bound(start, target, crane, load).time
    lo, hi = options.speed_range
    speed = lo + (hi - lo) * u[5]
    direction = 2 * math.pi * u[6] if options.wind_direction is None else float(options.wind_direction)
    streams = seed_streams(rng, task.N_STREAMS)
    wind = wind_parameters(
        options.wind_template,
        crane.control_period,
        mean_speed=speed,
        mean_direction=direction,
        turbulence_intensity=options.turbulence_intensity,
        gusts=options.gusts,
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
        episode = _episode_array(model, target, target_pose, bound)
    episode[_E_WIND] = wind
    state = np.zeros(_S.size)
    state[_Y_QUAT_W] = 1.0  # at rest, hanging straight down, upright: ξ = η = 0, q = (1, 0, 0, 0)
    state[_S_JOINTS] = start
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
