"""CraneWind-v0: bring a crane's swinging load to a target in stochastic wind."""

from __future__ import annotations

import copy
import sys
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..physics.failures import failure_name
from ..physics.rotation import bryant_to_matrix
from ..rendering import CraneRenderer, RenderFrame
from . import contract, task
from .episode import EnvOptions, Episode, check_seed, draw_episode

__all__ = [
    "CraneWindEnv",
    "check_action",
    "info_from_buffer",
    "make_for_gymnasium",
    "observation_space_for",
    "render_frame",
]


def observation_space_for(options: EnvOptions) -> spaces.Box:
    """The observation space: float32 of the documented size and bounds (values are never NaN)."""
    low, high = options.observation_bounds()
    return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)


def _vec(buf: np.ndarray, start: int, n: int = 3) -> np.ndarray:
    return buf[start : start + n].copy()


def info_from_buffer(buf: np.ndarray) -> dict[str, Any]:
    """The ``info`` dict of one environment from the kernel's info buffer (SI units; keys as in
    :data:`~.contract.INFO_MEASUREMENTS`, plus ``reward_terms`` and ``failure``).

    The arrays are views of one private copy of the buffer, so later steps never change them.
    """
    return contract.info_dict(buf)


def render_frame(buf: np.ndarray, episode: Episode, options: EnvOptions) -> Any:
    """The renderer's view of one environment, from its info buffer."""
    phi = float(buf[task.I_JOINTS])
    crane = options.crane_params
    return RenderFrame(
        slew=phi,
        boom_foot=np.array(
            [
                -crane.boom_foot_offset * np.cos(phi),
                -crane.boom_foot_offset * np.sin(phi),
                crane.boom_foot_height,
            ]
        ),
        tip=_vec(buf, task.I_TIP),
        boom_length=float(buf[task.I_JOINTS + 1]),
        attachment=_vec(buf, task.I_ATTACH),
        com=_vec(buf, task.I_COM),
        rotation=bryant_to_matrix(*buf[task.I_BRYANT : task.I_BRYANT + 3]),
        box_size=(episode.load.length, episode.load.width, episode.load.height),
        target=_vec(buf, task.I_TARGET),
        wind=_vec(buf, task.I_WIND),
        sway_deg=float(np.degrees(buf[task.I_SWAY])),
        time=float(buf[task.I_TIME]),
        failure=failure_name(int(buf[task.I_FAILURE])),
    )


def check_action(action: Any, shape: tuple[int, ...] = (4,), name: str = "action") -> np.ndarray:
    """``action`` as a float64 array of exactly ``shape``, or a ValueError naming ``name`` (a wrong
    shape is never reshaped: a (2, 2) array is not four commands). NaN is left to the kernel, which
    refuses it without touching the state."""
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected {shape} numbers, got {action!r}") from None
    if a.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {a.shape}")
    return a


def make_for_gymnasium(**kwargs: Any) -> CraneWindEnv:
    """The entry point ``gymnasium.make`` calls: a :class:`CraneWindEnv` that knows the episode length
    of the ``TimeLimit`` gymnasium is about to put around it.

    ``gymnasium.make(id, max_episode_steps=N)`` consumes ``N`` itself and never passes it on, but the
    environment needs it: the ``time_left`` observation and the failure charge count the steps left.
    So this reads it from ``make``'s frame (or else the spec's registered value) and passes it as the
    ``max_episode_steps`` option, which gives one episode length for the wrapper and the environment.
    ``tests/test_env.py`` checks that this holds for the installed gymnasium.
    """
    if "max_episode_steps" not in kwargs:
        frame = sys._getframe(1)
        if frame.f_code.co_name == "make":
            steps = frame.f_locals.get("max_episode_steps")
            spec = frame.f_locals.get("env_spec")
            if steps is None and spec is not None:
                steps = getattr(spec, "max_episode_steps", None)
            if steps is not None and steps != -1:
                kwargs["max_episode_steps"] = steps
        del frame
    return CraneWindEnv(**kwargs)


class CraneWindEnv(gym.Env[np.ndarray, np.ndarray]):
    r"""A truck crane moves a 7 t box on a rope to a target while stochastic wind pushes it.

    The physics is the validated 6-DOF model of :mod:`crane_env.physics` (rigid box on an inextensible
    rope from the boom tip, drag on the box's projected area, rate-limited joint drives), stepped by
    the numba core with one fixed Dormand–Prince 5 step per 0.1 s control period (within 0.21 mm of
    the adaptive DOP853 solution on the paper's cycle). Episodes last 900 steps (90 s).

    ## Action Space

    ``Box(-1, 1, (4,), float32)``: normalised velocity commands, scaled by the top speeds and followed
    by the drives at most at top speed / 0.5 s. Out-of-range values are clipped; NaN or inf raises
    ``ValueError`` without touching the state.

    | Num | Action | Top speed |
    |-----|--------|-----------|
    | 0 | slew φ (+ counter-clockwise) | 0.18 rad/s |
    | 1 | telescope r (+ extend) | 0.18 m/s |
    | 2 | luff θ (+ lowers the boom; θ from the vertical) | 0.036 rad/s |
    | 3 | winch ρ (+ pays out) | 0.27 m/s |

    ## Observation Space

    ``Box(low, high, (44,), float32)`` (42 without the anemometer, ``observe_wind=False``); world frame,
    SI units, never NaN. Read entries by name: ``env.unwrapped.observation_names`` holds one name per
    entry (the ``Name`` column), and ``observation_names.index("time_left")`` finds one. The target
    pose (φ*, r*, θ*, ρ*) is the joint pose whose hanging load is at the target. Bounds: the joint
    limits and top speeds of the crane, elsewhere generous physical bounds far outside normal operation
    (values are clipped to them). The table is :data:`crane_env.envs.contract.OBSERVATION`.

    | Index | Name | Description | Unit | Bounds |
    |---|---|---|---|---|
    | 0–3 | `slew`, `telescope`, `luff`, `winch` | joints φ (wrapped to [−π, π)), r, θ, ρ | rad, m, rad, m | joint low … joint high |
    | 4–7 | `slew_rate`, `telescope_rate`, `luff_rate`, `winch_rate` | joint velocities | rad/s, m/s, rad/s, m/s | -max speed … max speed |
    | 8–11 | `slew_error`, `telescope_error`, `luff_error`, `winch_error` | joint pose minus target pose (φ wrapped) | rad, m, rad, m | -joint span … joint span |
    | 12–14 | `com_error_x`, `com_error_y`, `com_error_z` | load centre of mass C minus target | m | ±100 |
    | 15–17 | `com_velocity_x`, `com_velocity_y`, `com_velocity_z` | velocity of C | m/s | ±50 |
    | 18–19 | `sway_x`, `sway_y` | sway in the x–z and y–z planes: atan(ξ/−ζ), atan(η/−ζ) of the rope P − Ω | rad | ±1.5708 |
    | 20–21 | `sway_rate_x`, `sway_rate_y` | their rates | rad/s | ±100 |
    | 22–24 | `body_z_x`, `body_z_y`, `body_z_z` | the box's body z axis in the world (its tilt) | - | ±1 |
    | 25–27 | `body_x_x`, `body_x_y`, `body_x_z` | the box's body x axis in the world (its heading) | - | ±1 |
    | 28–30 | `omega_x`, `omega_y`, `omega_z` | angular velocity of the box | rad/s | ±100 |
    | 31–36 | `load_mass`, `load_length`, `load_width`, `load_height`, `load_attach_height`, `load_drag_coefficient` | the load's nominal parameters (rigging plan, load cell): mass, edges a, b, c, attachment h, C_D | kg, m, m, m, m, - | 0 … load high |
    | 37–40 | `previous_slew`, `previous_telescope`, `previous_luff`, `previous_winch` | the last clipped action (what the action-change term compares with) | - | ±1 |
    | 41 | `time_left` | fraction of the episode left, 1 → 0 | - | 0 … 1 |
    | 42–43 | `anemometer_x`, `anemometer_y` | anemometer at the boom tip: horizontal wind, tip motion removed | m/s | ±100 |

    ## Rewards

    Per step, the sum of the terms below, each ``<= 0``, with ``d`` the distance of C to the target
    (m), ``s`` the sway angle (rad), ``ṡ`` the rope's swing rate (rad/s) and ``a`` the clipped action;
    the precision well makes the last decimetre matter (``precision_scale`` 0.25 m), and the failure
    term makes ending an episode early never beat enduring it. Hanging still at the target scores 0;
    the paper's start, 15 m away, scores about −2.5 per step. ``reward_weights`` overrides weights by
    name; ``info["reward_terms"]`` holds the terms by name (:data:`crane_env.envs.contract.REWARD_TERMS`).

    | Term | Formula | Default weight | The weight is |
    |---|---|---|---|
    | `position` | −w·d | 0.1 | per m of distance d of C to the target |
    | `sway` | −w·s² | 2 | per rad² of sway angle s |
    | `sway_rate` | −w·ṡ² | 1 | per (rad/s)² of the rope's swing rate ṡ |
    | `action_change` | −w·‖a − a_prev‖² | 0.01 | per squared change of the clipped normalised action |
    | `failure` | −w·(steps left) | 5 | per step an episode's failure cuts off (0 without failure) |
    | `precision` | −w·(1 − exp(−(d/precision_scale)²)) | 1 | depth of a well a few decimetres wide at the target |

    ## Starting State

    The load hangs at rest straight below the boom tip, upright, joints at rest. ``scenario="paper"``:
    the paper's start pose (φ, r, θ, ρ) = (0, 10 m, 60°, 5 m) and, as target, where the load hangs at
    rest below the end pose of the paper's work cycle (3.51 rad, 13.51 m, 19.78°, 10.265 m).
    ``scenario="pick_and_place"`` (formerly ``"random"``): start and target poses uniform in
    φ ∈ [−π, π), r ∈ [8, 20] m, θ ∈ [15°, 75°], ρ ∈ [2, 15] m, with the box at least 0.5 m clear of
    the ground, the target redrawn until the task's bound T* is at most 45 s. ``info["time_bound"]``
    is T* (s, :mod:`crane_env.envs.time_bound`). The four tracks of docs/model.md §9 are registered ids
    over this class (:data:`crane_env.envs.tracks.TRACKS`): ``CraneWind-v0`` (paper),
    ``CraneWindPickPlace-v0``, ``CraneWindNoisy-v0`` (realistic sensors) and ``CraneWindStorm-v0``;
    ``CraneWindMixture-v0`` draws one of the four per episode (:mod:`crane_env.envs.mixture`), the
    training distribution of a controller for all of them.

    All randomness comes from ``np_random``: a reset draws the load (with ``randomize_load``), the
    poses, the mean wind and three 64-bit seeds, of the turbulence, the gust and the sensor-noise
    streams that the compiled step advances every period (:mod:`crane_env.physics.wind`). The same
    seed gives bitwise the same wind and readings whatever the actions, and the same trajectory for
    the same actions.

    ## Episode End

    Terminated on failure, named in ``info["failure"]`` (:mod:`crane_env.physics.failures`):
    ``"sway"`` (sway above ``max_sway``, 30°), ``"ground"`` (a corner of the box at or below z = 0),
    ``"slack_rope"`` (negative tension), ``"sway_limit"`` (beyond the model's 85°), ``"non_finite"``
    (a NaN or infinite state; it costs what any failure costs). Truncated after ``max_episode_steps``
    (900 steps, 90 s): one length, however it is given, ``gymnasium.make(..., max_episode_steps=N)``,
    ``gymnasium.make_vec(..., max_episode_steps=N)`` or ``CraneWindEnv(max_episode_steps=N)``.

    ## Arguments

    ```python
    gymnasium.make("CraneWind-v0", scenario="paper", wind_speed=(0.0, 20.0), wind_direction=None,
                   turbulence_intensity=0.14, gusts=True, relative_wind=True, effective_area="variable",
                   randomize_load=False, load=None, crane=None, observe_wind=True, render_mode=None)
    ```

    * ``wind_speed``: mean speed (m/s), a value or a (low, high) range drawn uniformly per episode.
    * ``wind_direction``: direction the wind blows toward (rad from +x); None draws it uniformly.
    * ``turbulence_intensity``, ``gusts``: IEC turbulence and extreme operating gusts (docs/model.md §4).
    * ``relative_wind``: drag on the air speed relative to the load (True, damps) or on the wind alone.
    * ``effective_area``: ``"variable"`` (exact projected area) or ``"fixed"`` (upright box, mean wind).
    * ``randomize_load``: mass 2–12 t, edges 2–5 × 1–2 × 1–2 m, C_D 0.8–1.3, attached at the top face.
    * ``load``, ``crane``: :class:`~crane_env.LoadParams`, :class:`~crane_env.CraneParams`.
    * ``observe_wind``: include the anemometer in the observation.
    * ``sensors``: None (the true state), ``"realistic"`` or a
      :class:`~crane_env.envs.sensors.SensorParams` (encoders, rope-angle sensor, anemometer, dead time).
    * ``max_sway``: the sway (rad) above which the episode fails (30°).
    * ``render_mode``: ``"rgb_array"`` or ``"human"`` (pygame).
    * ``reward_weights``: override terms of the reward (keys ``position``, ``precision``,
      ``precision_scale``, ``sway``, ``sway_rate``, ``action_change``, ``failure``); ``wind``: a :class:`~crane_env.physics.wind.WindParams` template (length
      scales, gust rate and size, height profile); ``max_episode_steps`` (900); ``substeps`` (1: Dormand–Prince 5 steps per control period).
    * ``action_curve``: the command the drives follow for an action a (clipped to [−1, 1]):
      ``"linear"`` (the default: a) or ``"cubic"`` (a³, fine resolution near standing still, for
      learning: a hold needs commands within about 0.001 of zero). The previous action observed and
      the action-change term are of the command, so a curved env is exactly the linear env driven
      by an agent that applies the curve itself (:func:`crane_env.envs.task.curve_commands`).
    * ``start_pose``: (φ rad, r m, θ rad, ρ m), the episode's start instead of the scenario's, the
      load at rest below the tip; the target, the wind and the load are drawn as usual and T* is the
      new start's. ``start_fraction`` α ∈ [0, 1]: the start α of the way from the episode's target
      pose to the scenario's own start, joint by joint (0: at rest at the target, the hold; 1: the
      task itself), on every scenario, for curricula (:func:`crane_env.envs.episode.moved_start`).
      A pose outside the joint limits, or hanging the box (the tallest a random load can be) into
      the ground, is refused with ``ValueError`` naming ``start_pose``.

    ``reset(seed=..., options=...)``: ``options`` may override ``scenario``, ``wind_speed``,
    ``wind_direction``, ``turbulence_intensity``, ``gusts``, ``start_pose`` and ``start_fraction``
    for that episode. A refused option changes nothing (the generator does not move).

    ## Version History

    * v0: the current version. A change to the spaces, the dynamics or the default reward is a new
      id version (docs/environment.md, *Versioning*); the changes it kept are listed in CHANGELOG.md.
    """

    # gymnasium declares metadata as a plain attribute, not a ClassVar
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}  # noqa: RUF012

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        self.options = EnvOptions.create(**kwargs)
        #: One name per observation entry (:data:`~crane_env.envs.contract.OBSERVATION`).
        self.observation_names: tuple[str, ...] = self.options.observation_names
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode: expected one of {self.metadata['render_modes']} or None, got {render_mode!r}"
            )
        self.render_mode = render_mode
        self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self.observation_space = observation_space_for(self.options)
        self._config = self.options.config_array()
        self._obs = np.zeros(self.options.observation_size, dtype=np.float32)
        self._info = np.zeros(task.INFO_LEN)
        self._scratch = np.zeros(task.SCRATCH_LEN)
        self._action = np.zeros(4)
        self._streams = np.zeros(
            task.N_STREAMS, dtype=np.uint64
        )  # the wind's streams, advanced by the kernel
        self._episode: Episode | None = None
        # (observation, terminated, truncated, info) of an episode that has ended, until the next reset
        self._ended: tuple[np.ndarray, bool, bool, dict[str, Any]] | None = None
        self._renderer: CraneRenderer | None = None

    @property
    def episode(self) -> Episode:
        """What the last reset drew (load, poses, target, wind); raises before the first reset."""
        if self._episode is None:
            raise RuntimeError("call reset() first")
        return self._episode

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        # everything is validated before anything changes
        episode_options = self.options.with_reset_options(options)
        super().reset(seed=check_seed(seed))
        self._episode = draw_episode(self.np_random, episode_options)
        ep = self._episode
        self._streams[:] = ep.streams
        # an invalid initial state (a strong updraft can slacken the rope at t = 0) is not an error:
        # info["failure"] names it and the first step ends the episode with it
        task.reset_one(
            ep.state, ep.episode, self._streams, self._config, self._obs, self._info, self._scratch
        )
        self._ended = None
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), info_from_buffer(self._info)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        ep = self.episode
        if self._ended is not None:
            # as Gymnasium's classic-control envs do: warn, and leave the ended episode as it is
            gym.logger.warn(
                "step() called after the episode ended (terminated or truncated); call reset(). "
                "The state is left unchanged and the reward is 0."
            )
            obs, terminated, truncated, info = self._ended
            return obs.copy(), 0.0, terminated, truncated, copy.deepcopy(info)
        if (
            type(action) is np.ndarray and action.shape == (4,) and action.dtype.kind in "fiu"
        ):  # the usual case
            self._action[:] = action
        else:
            self._action[:] = check_action(action)
        reward, code = task.step_one(
            ep.state,
            ep.episode,
            self._streams,
            self._config,
            self._action,
            self._obs,
            self._info,
            self._scratch,
        )
        if code == task.BAD_ACTION:
            raise ValueError(f"action: must be finite, got {np.asarray(action).tolist()}")
        terminated = code != 0
        truncated = not terminated and int(ep.state[task.S_STEP]) >= self.options.max_episode_steps
        info = info_from_buffer(self._info)
        if terminated or truncated:
            self._ended = (self._obs.copy(), terminated, truncated, copy.deepcopy(info))
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), float(reward), terminated, truncated, info

    # gymnasium annotates render() with an unbound type variable; this one returns RGB frames
    def render(self) -> np.ndarray | None:  # type: ignore[override]
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self._renderer is None:
            self._renderer = CraneRenderer(
                render_mode=self.render_mode, fps=self.metadata["render_fps"], crane=self.options.crane_params
            )
        return self._renderer.render(render_frame(self._info, self.episode, self.options))

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # the renderer holds pygame fonts, surfaces and maybe a window, none of which pickle: a pickled
    # (or deep-copied) env leaves it behind, and the copy's first render() builds its own
    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)


# gymnasium.make reads the creator's metadata to check render modes
make_for_gymnasium.metadata = CraneWindEnv.metadata  # type: ignore[attr-defined]
