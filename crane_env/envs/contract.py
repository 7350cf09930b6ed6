"""The task kernel's contract as data: one table per flat array, and the reward terms.

Every offset the compiled step uses (:mod:`.task`), every name the Python classes expose
(``observation_names``, the ``info`` dict, ``info["reward_terms"]``), the observation bounds and the
tables in the environment's docstring and the README are derived from the tables here. Adding an
observation entry, an info value or a reward term is one line in one table (plus, for a reward term,
its formula in :func:`.task.step_one`).

Run ``python -m crane_env.envs.contract`` to print the published markdown tables.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..physics.dynamics import AUX_SIZE, OBS_SIZE, STATE_SIZE
from ..physics.failures import failure_name, failure_names
from ..physics.integrators import DP5_SCRATCH_ROWS
from ..physics.layout import Field, Layout
from ..physics.params import JOINT_NAMES, MODEL_SIZE, CraneParams
from ..physics.wind import WIND_PARAMS_SIZE, WIND_STATE_SIZE
from .sensors import MAX_DELAY_STEPS, MAX_WINDOW_STEPS

__all__ = [
    "CONFIG",
    "EPISODE",
    "INFO",
    "INFO_MEASUREMENTS",
    "OBSERVATION",
    "OBSERVATION_NO_WIND",
    "REWARD_PARAMETERS",
    "REWARD_TERMS",
    "SCRATCH",
    "TASK_STATE",
    "RewardTerm",
    "info_dict",
    "info_table",
    "observation_bounds",
    "observation_table",
    "reward_table",
    "unbatch_info",
]

_JOINT_UNITS = ("rad", "m", "rad", "m")
_RATE_UNITS = ("rad/s", "m/s", "rad/s", "m/s")


# --- reward ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RewardTerm:
    """One term of the per-step reward.

    Args:
        name: key in ``reward_weights`` and ``info["reward_terms"]``.
        weight: default weight (>= 0).
        formula: the term, for the docs (``w`` is the weight).
        description: what the weight multiplies, with its unit.
    """

    name: str
    weight: float
    formula: str
    description: str


#: The reward terms, in ``info["reward_terms"]`` order. Each term is ``<= 0``; their sum is the reward.
REWARD_TERMS: tuple[RewardTerm, ...] = (
    RewardTerm("position", 0.1, "−w·d", "per m of distance d of C to the target"),
    RewardTerm("sway", 2.0, "−w·s²", "per rad² of sway angle s"),
    RewardTerm("sway_rate", 1.0, "−w·ṡ²", "per (rad/s)² of the rope's swing rate ṡ"),
    RewardTerm(
        "action_change", 0.01, "−w·‖a − a_prev‖²", "per squared change of the clipped normalised action"
    ),
    RewardTerm(
        "failure", 5.0, "−w·(steps left)", "per step an episode's failure cuts off (0 without failure)"
    ),
    RewardTerm(
        "precision",
        1.0,
        "−w·(1 − exp(−(d/precision_scale)²))",
        "depth of a well a few decimetres wide at the target",
    ),
)

#: Parameters of the reward that are not weights (settable through ``reward_weights`` too), with units.
REWARD_PARAMETERS: dict[str, tuple[float, str]] = {"precision_scale": (0.25, "m")}


def reward_table() -> str:
    """The reward terms as a markdown table."""
    rows = ["| Term | Formula | Default weight | The weight is |", "|---|---|---|---|"]
    rows += [f"| `{t.name}` | {t.formula} | {t.weight:g} | {t.description} |" for t in REWARD_TERMS]
    return "\n".join(rows)


# --- observation (float32) ---------------------------------------------------------------------
#: What the agent sees, SI units, world frame. Bounds given as names depend on the crane (see
#: :func:`observation_bounds`); values are clipped to the bounds, which normal operation never reaches.
OBSERVATION = Layout(
    "observation",
    [
        Field(
            "joints",
            4,
            _JOINT_UNITS,
            "joints φ (wrapped to [−π, π)), r, θ, ρ",
            JOINT_NAMES,
            "joint_low",
            "joint_high",
        ),
        Field(
            "joint_rates",
            4,
            _RATE_UNITS,
            "joint velocities",
            tuple(f"{j}_rate" for j in JOINT_NAMES),
            "-max_speed",
            "max_speed",
        ),
        Field(
            "joint_errors",
            4,
            _JOINT_UNITS,
            "joint pose minus target pose (φ wrapped)",
            tuple(f"{j}_error" for j in JOINT_NAMES),
            "-joint_span",
            "joint_span",
        ),
        Field("com_error", 3, "m", "load centre of mass C minus target", (), -100.0, 100.0),
        Field("com_velocity", 3, "m/s", "velocity of C", (), -50.0, 50.0),
        Field(
            "sway",
            2,
            "rad",
            "sway in the x–z and y–z planes: atan(ξ/−ζ), atan(η/−ζ) of the rope P − Ω",
            ("sway_x", "sway_y"),
            -math.pi / 2,
            math.pi / 2,
        ),
        Field("sway_rate", 2, "rad/s", "their rates", ("sway_rate_x", "sway_rate_y"), -100.0, 100.0),
        Field("body_z", 3, "-", "the box's body z axis in the world (its tilt)", (), -1.0, 1.0),
        Field("body_x", 3, "-", "the box's body x axis in the world (its heading)", (), -1.0, 1.0),
        Field("omega", 3, "rad/s", "angular velocity of the box", (), -100.0, 100.0),
        Field(
            "load",
            6,
            ("kg", "m", "m", "m", "m", "-"),
            "the load's nominal parameters (rigging plan, load cell): mass, edges a, b, c, attachment h, C_D",
            (
                "load_mass",
                "load_length",
                "load_width",
                "load_height",
                "load_attach_height",
                "load_drag_coefficient",
            ),
            0.0,
            "load_high",
        ),
        Field(
            "previous_action",
            4,
            "-",
            "the last clipped action (what the action-change term compares with)",
            tuple(f"previous_{j}" for j in JOINT_NAMES),
            -1.0,
            1.0,
        ),
        Field("time_left", 1, "-", "fraction of the episode left, 1 → 0", (), 0.0, 1.0),
        Field(
            "anemometer",
            2,
            "m/s",
            "anemometer at the boom tip: horizontal wind, tip motion removed",
            ("anemometer_x", "anemometer_y"),
            -100.0,
            100.0,
        ),
    ],
)
#: The observation with ``observe_wind=False``: everything before the anemometer.
OBSERVATION_NO_WIND = OBSERVATION.prefix("time_left")


def observation_bounds(crane: CraneParams, layout: Layout = OBSERVATION) -> tuple[np.ndarray, np.ndarray]:
    """Low and high bounds (float64) of every entry of ``layout`` for the given crane."""
    lim = crane.limits
    speeds = np.asarray(crane.max_speeds, dtype=float)
    span = np.concatenate(([math.pi], lim[1:, 1] - lim[1:, 0]))
    named = {
        "joint_low": np.concatenate(([-math.pi], lim[1:, 0])),
        "joint_high": np.concatenate(([math.pi], lim[1:, 1])),
        "max_speed": speeds,
        "-max_speed": -speeds,
        "joint_span": span,
        "-joint_span": -span,
        "load_high": np.array([1e6, 100.0, 100.0, 100.0, 100.0, 10.0]),  # kg, m, m, m, m, -
    }
    low, high = np.empty(layout.size), np.empty(layout.size)
    for f in layout:
        s = layout.slice(f.name)
        for out, bound in ((low, f.low), (high, f.high)):
            if isinstance(bound, str):
                out[s] = named[bound]
            elif bound is None:
                out[s] = -math.inf if out is low else math.inf
            else:
                out[s] = bound
    return low, high


# --- info (float64, SI units, world frame) -----------------------------------------------------
#: The true state after each step: for metrics and logs, not for controllers. Keys of ``info``.
INFO_MEASUREMENTS: tuple[Field, ...] = (
    Field("time", 1, "s", "time since the episode's start"),
    Field("joints", 4, _JOINT_UNITS, "joints φ (not wrapped), r, θ, ρ", JOINT_NAMES),
    Field("joint_velocities", 4, _RATE_UNITS, "joint velocities", tuple(f"{j}_rate" for j in JOINT_NAMES)),
    Field("tip", 3, "m", "boom tip Ω"),
    Field("attachment", 3, "m", "rope attachment point P"),
    Field("load_com", 3, "m", "load centre of mass C"),
    Field("load_velocity", 3, "m/s", "velocity of C"),
    Field("bryant", 3, "rad", "Bryant angles Ψ, ϑ, Φ of the load", ("psi", "vartheta", "phi")),
    Field("omega", 3, "rad/s", "angular velocity of the load"),
    Field("sway_angle", 1, "rad", "angle between the rope and the downward vertical"),
    Field("cable_tension", 1, "N", "rope tension λ"),
    Field("wind_velocity", 3, "m/s", "wind at the load during the step just taken"),
    Field("anemometer", 3, "m/s", "wind at the boom tip, as read now"),
    Field("wind_force", 3, "N", "wind force on the load"),
    Field("effective_area", 1, "m²", "projected area the wind sees"),
    Field("target", 3, "m", "where C hangs at rest below the target pose"),
    Field("position_error", 1, "m", "distance of C from the target"),
    Field("time_bound", 1, "s", "T*: the least time the joint limits allow to bring the load to the target"),
)
INFO = Layout(
    "info",
    [
        *INFO_MEASUREMENTS,
        *(Field(f"reward_{t.name}", 1, "-", f"reward term {t.name}") for t in REWARD_TERMS),
        Field("reward", 1, "-", "the step's reward, the sum of the terms"),
        Field("failure", 1, "-", "failure code (crane_env.physics.failures)"),
    ],
)
#: One past the last measurement: the kernel checks all of them for NaN.
INFO_MEASUREMENTS_END = INFO.end(INFO_MEASUREMENTS[-1].name)


# (key, offset, width) of every measurement and (term, offset) of every reward term, computed once:
# info_dict runs on every step of the single env, so it does no table lookups of its own
_INFO_FIELDS = tuple((f.name, INFO.offset(f.name), f.width) for f in INFO_MEASUREMENTS)
_INFO_SCALARS = tuple((name, i) for name, i, w in _INFO_FIELDS if w == 1)
_INFO_VECTORS = tuple((name, slice(i, i + w)) for name, i, w in _INFO_FIELDS if w > 1)
_INFO_TERMS = tuple((t.name, INFO.offset(f"reward_{t.name}")) for t in REWARD_TERMS)
_INFO_FAILURE = INFO.offset("failure")


def info_dict(buffer: np.ndarray, mask: np.ndarray | None = None, copy: bool = True) -> dict[str, Any]:
    """The ``info`` dict of one environment (``buffer`` 1-D) or of a batch (2-D, one row each).

    A single environment's scalars are Python floats and its vectors arrays; a batch's are arrays
    over the sub-environments, each with Gymnasium's ``_key`` mask (``mask``, all True by default).
    The arrays are views of one private copy of ``buffer`` (``copy=False``: of ``buffer`` itself, for a
    caller that never writes it again), so later steps never change them.
    """
    b = buffer.copy() if copy else buffer
    if b.ndim == 1:
        v = b.tolist()
        out: dict[str, Any] = {name: v[i] for name, i in _INFO_SCALARS}
        for name, sl in _INFO_VECTORS:
            out[name] = b[sl]
        out["reward_terms"] = {name: v[i] for name, i in _INFO_TERMS}
        out["failure"] = failure_name(int(v[_INFO_FAILURE]))
        return out
    m = np.ones(b.shape[0], dtype=bool) if mask is None else mask
    out = {}
    for name, i, w in _INFO_FIELDS:
        out[name] = b[:, i] if w == 1 else b[:, i : i + w]
        out["_" + name] = m
    terms: dict[str, Any] = {}
    for name, i in _INFO_TERMS:
        terms[name] = b[:, i]
        terms["_" + name] = m
    out["reward_terms"], out["_reward_terms"] = terms, m
    out["failure"], out["_failure"] = failure_names(b[:, _INFO_FAILURE]), m
    return out


def unbatch_info(infos: dict[str, Any], i: int) -> dict[str, Any]:
    """Sub-environment ``i``'s info from a batched info dict: the single environment's dict
    (floats for scalars, arrays for vectors, no ``_key`` masks)."""
    out: dict[str, Any] = {}
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        if isinstance(value, dict):
            out[key] = unbatch_info(value, i)
        elif isinstance(value, np.ndarray) and value.dtype != object and value.ndim == 1:
            out[key] = float(value[i])
        else:
            out[key] = value[i]
    return out


# --- the kernel's own arrays -------------------------------------------------------------------
#: Per-environment mutable state of the task kernel.
TASK_STATE = Layout(
    "task state",
    [
        Field("load", STATE_SIZE, "-", "the load's physics state (crane_env.physics.dynamics.STATE)"),
        Field("joints", 4, _JOINT_UNITS, "joints φ, r, θ, ρ", JOINT_NAMES),
        Field(
            "joint_velocities", 4, _RATE_UNITS, "joint velocities", tuple(f"{j}_rate" for j in JOINT_NAMES)
        ),
        Field("previous_action", 4, "-", "the last clipped action"),
        Field("step", 1, "-", "steps taken in this episode"),
        Field("load_height", 1, "m", "height of C at the last measurement (for the wind profile)"),
        Field(
            "pending_failure", 1, "-", "failure code of an invalid initial state, reported by the first step"
        ),
        # the sensors' memory (crane_env.envs.sensors; unused with perfect observation)
        Field(
            "rope_history", 2 * (MAX_DELAY_STEPS + 1), "rad", "true sway angles of the last periods, a ring"
        ),
        Field(
            "wind_history",
            2 * MAX_WINDOW_STEPS,
            "m/s",
            "true anemometer readings of the last periods, a ring",
        ),
        Field(
            "command_history", 4 * (MAX_DELAY_STEPS + 1), "-", "the last clipped commands, a ring (dead time)"
        ),
        Field("measured_joints", 4, _JOINT_UNITS, "the last encoder readings"),
        Field("measured_sway", 2, "rad", "the last rope-angle readings"),
        Field("wind_process", WIND_STATE_SIZE, "-", "the wind process (crane_env.physics.wind.WIND_STATE)"),
        Field("wind_now", 3, "m/s", "wind at the reference height over the current period"),
    ],
)
#: Per-environment constants of one episode.
EPISODE = Layout(
    "episode",
    [
        Field("model", MODEL_SIZE, "-", "the packed model (crane_env.physics.params.MODEL)"),
        Field("target", 3, "m", "target point of C"),
        Field(
            "target_pose", 4, _JOINT_UNITS, "a joint pose whose hanging load is at the target", JOINT_NAMES
        ),
        Field("time_bound", 1, "s", "T* of the task (crane_env.envs.time_bound)"),
        Field("wind", WIND_PARAMS_SIZE, "-", "the packed wind parameters (crane_env.physics.wind)"),
    ],
)
#: Settings shared by all environments of one configuration.
CONFIG = Layout(
    "config",
    [
        Field("max_speed", 4, _RATE_UNITS, "top joint speeds"),
        Field("max_acceleration", 4, "-", "joint acceleration limits (rad/s², m/s²)"),
        Field("limit_low", 4, _JOINT_UNITS, "lower joint limits"),
        Field("limit_high", 4, _JOINT_UNITS, "upper joint limits"),
        Field("control_period", 1, "s", "one step"),
        Field("substeps", 1, "-", "Dormand–Prince 5 steps per control period"),
        Field("max_steps", 1, "-", "episode length in steps"),
        Field("max_sway", 1, "rad", "sway limit, a failure above it"),
        *(Field(f"weight_{t.name}", 1, "-", t.description) for t in REWARD_TERMS),
        *(Field(k, 1, unit, "reward parameter") for k, (_, unit) in REWARD_PARAMETERS.items()),
        Field("reference_height", 1, "m", "height of the wind's reference speed"),
        Field("shear_exponent", 1, "-", "power-law exponent of the wind profile"),
        Field("observe_wind", 1, "-", "1: the anemometer is part of the observation"),
        Field("sensors", 1, "-", "1: observe through the realistic sensors (crane_env.envs.sensors)"),
        Field("joint_angle_sigma", 1, "rad", "encoder noise, slew and luff"),
        Field("joint_length_sigma", 1, "m", "encoder noise, telescope and winch"),
        Field("rope_angle_sigma", 1, "rad", "rope-angle sensor noise"),
        Field("rope_delay", 1, "-", "rope-angle sensor latency in periods"),
        Field("anemometer_sigma", 1, "m/s", "anemometer noise"),
        Field("anemometer_window", 1, "-", "anemometer moving-average window in periods"),
        Field("dead_time", 1, "-", "actuator dead time in periods"),
        Field(
            "action_curve", 1, "-", "the command's curve of the action (crane_env.envs.task.ACTION_CURVES)"
        ),
        Field("obs_low", OBSERVATION.size, "-", "observation bounds (the full observation)"),
        Field("obs_high", OBSERVATION.size, "-", "observation bounds (the full observation)"),
    ],
)
#: Per-environment workspace, so that the hot path allocates nothing.
SCRATCH = Layout(
    "scratch",
    [
        Field("stages", DP5_SCRATCH_ROWS * STATE_SIZE, "-", "integrator stages"),
        Field("aux", AUX_SIZE, "-", "right-hand-side outputs (crane_env.physics.dynamics.AUX)"),
        Field("qdd", 4, "-", "joint accelerations of the period"),
        Field("applied", 4, "-", "the commands the drives follow this period (after the dead time)"),
        Field("commands", 4, "-", "this step's commands: the action through its curve"),
        Field("readings", 4, "-", "encoder readings of this measurement"),
        Field("t_reached", 1, "s", "how far into the period the integrator got (a failure stops it early)"),
        Field("period_start", STATE_SIZE + 8, "-", "the load's state and the joints at the period's start"),
        Field("wind", 3, "m/s", "wind at the load over the period"),
        Field("measurement", OBS_SIZE, "-", "observe() output (crane_env.physics.dynamics.MEASUREMENT)"),
    ],
)


def info_table() -> str:
    """The ``info`` keys as a markdown table."""
    rows = ["| Key | Shape | Unit | Description |", "|---|---|---|---|"]
    for f in INFO_MEASUREMENTS:
        units = f.units
        unit = units[0] if len(set(units)) == 1 else ", ".join(units)
        shape = "float" if f.width == 1 else f"({f.width},)"
        rows.append(f"| `{f.name}` | {shape} | {unit} | {f.description} |")
    rows.append("| `reward_terms` | dict of float | - | the reward's terms by name (see Rewards) |")
    rows.append("| `failure` | str or None | - | why the episode ended early (see Episode End) |")
    return "\n".join(rows)


def observation_table() -> str:
    """The observation as a markdown table (index, names, description, unit, bounds)."""
    return OBSERVATION.markdown(bounds=True)


def _main() -> None:
    print("## Observation\n")
    print(observation_table())
    print("\n## Info\n")
    print(info_table())
    print("\n## Reward\n")
    print(reward_table())


if __name__ == "__main__":
    _main()
