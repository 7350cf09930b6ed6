"""The anti-sway task over the physics core: one control step, observation, reward, termination.

Everything here is a numba function over flat arrays, so the single environment, the native vector
environment and any user loop run the *same* compiled step (a batch of one is the single env). The
arrays' layouts are the tables of :mod:`.contract`; the offsets below are derived from them (numba
compiles module-level ints in as constants, so naming them costs nothing).

Per-environment arrays:

* ``state`` (:data:`~.contract.TASK_STATE`, mutable): the load's physics state, joints, joint
  velocities, previous action, step count, last height of the load's centre, the wind process and
  its value for the current period;
* ``episode`` (:data:`~.contract.EPISODE`, constant over an episode): packed model, target point,
  target joint pose, packed wind parameters;
* ``streams`` (``N_STREAMS``, uint64): the random streams of the episode's wind process, seeded at reset;
* ``scratch`` (:data:`~.contract.SCRATCH`): workspace, so the hot path allocates nothing.

Shared ``config`` (:data:`~.contract.CONFIG`): drive limits, control period, sub-steps, episode
length, sway limit, reward weights, wind profile, whether the anemometer is observed, bounds.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..physics.actuators import joints_at, plan_joint
from ..physics.dynamics import (
    AUX_AREA,
    AUX_FORCE,
    AUX_SIZE,
    AUX_TENSION,
    OBS_ATTACH,
    OBS_BRYANT,
    OBS_CABLE,
    OBS_COM,
    OBS_ROT,
    OBS_SIZE,
    OBS_SWAY,
    OBS_TIP,
    OBS_VEL_C,
    STATE_SIZE,
    Y_OMEGA,
    observe,
    rhs,
)
from ..physics.failures import FAIL_GROUND, FAIL_NONE, FAIL_NONFINITE, FAIL_SLACK, FAIL_SWAY
from ..physics.integrators import DP5_SCRATCH_ROWS, dp5_period, dp5_slack_event
from ..physics.params import M_ATTACH, M_CD, M_H0, M_LEN_A, M_LEN_B, M_LEN_C, M_MASS, M_R0, MODEL_SIZE
from ..physics.prng import normal_pair
from ..physics.rotation import wrap_angle
from ..physics.wind import N_STREAMS as N_WIND_STREAMS
from ..physics.wind import (
    WIND_PARAMS_SIZE,
    WIND_STATE_SIZE,
    height_factor,
    wind_advance,
    wind_at,
    wind_start,
)
from .contract import (
    CONFIG,
    EPISODE,
    INFO,
    INFO_MEASUREMENTS_END,
    OBSERVATION,
    OBSERVATION_NO_WIND,
    SCRATCH,
    TASK_STATE,
)
from .sensors import (
    MAX_DELAY_STEPS,
    MAX_WINDOW_STEPS,
    hanging_com_from_readings,
    measure_joints,
)

# --- state -------------------------------------------------------------------------------------
S_Y = TASK_STATE.offset("load")
S_Q = TASK_STATE.offset("joints")
S_QD = TASK_STATE.offset("joint_velocities")
S_PREV_ACTION = TASK_STATE.offset("previous_action")
S_STEP = TASK_STATE.offset("step")
S_Z_LOAD = TASK_STATE.offset("load_height")
S_PENDING = TASK_STATE.offset("pending_failure")
S_ROPE_HIST = TASK_STATE.offset("rope_history")
S_WIND_HIST = TASK_STATE.offset("wind_history")
S_CMD_HIST = TASK_STATE.offset("command_history")
S_MEAS_Q = TASK_STATE.offset("measured_joints")
S_MEAS_SWAY = TASK_STATE.offset("measured_sway")
S_WIND_PROC = TASK_STATE.offset("wind_process")
S_WIND_NOW = TASK_STATE.offset("wind_now")
STATE_LEN = TASK_STATE.size
# step_one saves and restores these three as one block
assert S_Q == S_Y + STATE_SIZE and S_QD == S_Q + 4

# --- episode -----------------------------------------------------------------------------------
E_MODEL = EPISODE.offset("model")
E_TARGET = EPISODE.offset("target")
E_TARGET_POSE = EPISODE.offset("target_pose")
E_TIME_BOUND = EPISODE.offset("time_bound")
E_WIND = EPISODE.offset("wind")
EPISODE_LEN = EPISODE.size

# --- config ------------------------------------------------------------------------------------
C_MAX_SPEED = CONFIG.offset("max_speed")
C_MAX_ACC = CONFIG.offset("max_acceleration")
C_LIM_LO = CONFIG.offset("limit_low")
C_LIM_HI = CONFIG.offset("limit_high")
C_DT = CONFIG.offset("control_period")
C_N_SUB = CONFIG.offset("substeps")
C_MAX_STEPS = CONFIG.offset("max_steps")
C_MAX_SWAY = CONFIG.offset("max_sway")
C_W_POSITION = CONFIG.offset("weight_position")
C_W_SWAY = CONFIG.offset("weight_sway")
C_W_SWAY_RATE = CONFIG.offset("weight_sway_rate")
C_W_ACTION = CONFIG.offset("weight_action_change")
C_W_FAILURE = CONFIG.offset("weight_failure")
C_W_PRECISION = CONFIG.offset("weight_precision")
C_PRECISION_SCALE = CONFIG.offset("precision_scale")
C_Z_REF = CONFIG.offset("reference_height")
C_SHEAR = CONFIG.offset("shear_exponent")
C_OBSERVE_WIND = CONFIG.offset("observe_wind")
C_SENSORS = CONFIG.offset("sensors")
C_SIG_ANGLE = CONFIG.offset("joint_angle_sigma")
C_SIG_LENGTH = CONFIG.offset("joint_length_sigma")
C_SIG_ROPE = CONFIG.offset("rope_angle_sigma")
C_ROPE_DELAY = CONFIG.offset("rope_delay")
C_SIG_ANEMO = CONFIG.offset("anemometer_sigma")
C_ANEMO_WINDOW = CONFIG.offset("anemometer_window")
C_DEAD_TIME = CONFIG.offset("dead_time")
C_ACTION_CURVE = CONFIG.offset("action_curve")
C_OBS_LOW = CONFIG.offset("obs_low")
C_OBS_HIGH = CONFIG.offset("obs_high")
CONFIG_LEN = CONFIG.size

# --- info buffer (float64, SI units, world frame) ------------------------------------------------
I_TIME = INFO.offset("time")
I_JOINTS = INFO.offset("joints")
I_JOINT_VEL = INFO.offset("joint_velocities")
I_TIP = INFO.offset("tip")
I_ATTACH = INFO.offset("attachment")
I_COM = INFO.offset("load_com")
I_VEL_C = INFO.offset("load_velocity")
I_BRYANT = INFO.offset("bryant")
I_OMEGA = INFO.offset("omega")
I_SWAY = INFO.offset("sway_angle")
I_TENSION = INFO.offset("cable_tension")
I_WIND = INFO.offset("wind_velocity")
I_ANEMOMETER = INFO.offset("anemometer")
I_FORCE = INFO.offset("wind_force")
I_AREA = INFO.offset("effective_area")
I_TARGET = INFO.offset("target")
I_POS_ERR = INFO.offset("position_error")
I_TIME_BOUND = INFO.offset("time_bound")
I_MEASURED_END = INFO_MEASUREMENTS_END
I_R_POSITION = INFO.offset("reward_position")
I_R_SWAY = INFO.offset("reward_sway")
I_R_SWAY_RATE = INFO.offset("reward_sway_rate")
I_R_ACTION = INFO.offset("reward_action_change")
I_R_FAILURE = INFO.offset("reward_failure")
I_R_PRECISION = INFO.offset("reward_precision")
I_REWARD = INFO.offset("reward")
I_FAILURE = INFO.offset("failure")
INFO_LEN = INFO.size

# --- observation (float32) ---------------------------------------------------------------------
O_JOINTS = OBSERVATION.offset("joints")
O_JOINT_VEL = OBSERVATION.offset("joint_rates")
O_JOINT_ERR = OBSERVATION.offset("joint_errors")
O_POS_ERR = OBSERVATION.offset("com_error")
O_VEL = OBSERVATION.offset("com_velocity")
O_SWAY = OBSERVATION.offset("sway")
O_SWAY_RATE = OBSERVATION.offset("sway_rate")
O_BODY_Z = OBSERVATION.offset("body_z")
O_BODY_X = OBSERVATION.offset("body_x")
O_OMEGA = OBSERVATION.offset("omega")
O_LOAD = OBSERVATION.offset("load")
O_PREV_ACTION = OBSERVATION.offset("previous_action")
O_TIME_LEFT = OBSERVATION.offset("time_left")
O_ANEMOMETER = OBSERVATION.offset("anemometer")
OBS_DIM_NO_WIND = OBSERVATION_NO_WIND.size
OBS_DIM = OBSERVATION.size

BAD_ACTION = -1  # step_one's code for a non-finite action (nothing was changed)

#: The action's curves, by their code in ``config``: the normalised command the drives follow is
#: ``curve(clip(a, -1, 1))``. ``"cubic"`` (v = a³) gives a policy fine resolution near standing still:
#: a hold needs commands within about 0.001 of zero, which a = 0.1 meets.
ACTION_CURVES = ("linear", "cubic")
CURVE_LINEAR, CURVE_CUBIC = 0, 1

# random streams of an episode: the wind's two, then the sensors' noise
STREAM_SENSORS = N_WIND_STREAMS
N_STREAMS = N_WIND_STREAMS + 1
_ROPE_RING = MAX_DELAY_STEPS + 1

# --- scratch -----------------------------------------------------------------------------------
_K = SCRATCH.offset("stages")
_AUX = SCRATCH.offset("aux")
_QDD = SCRATCH.offset("qdd")
_APPLIED = SCRATCH.offset("applied")
_COMMANDS = SCRATCH.offset("commands")
_READINGS = SCRATCH.offset("readings")
_T_REACHED = SCRATCH.offset("t_reached")
_START = SCRATCH.offset("period_start")
_WIND = SCRATCH.offset("wind")
_PHYS = SCRATCH.offset("measurement")
SCRATCH_LEN = SCRATCH.size


@njit(cache=True, error_model="numpy")
def _measure(
    state: np.ndarray,
    episode: np.ndarray,
    config: np.ndarray,
    qdd: np.ndarray,
    wind_load: np.ndarray,
    obs: np.ndarray,
    info: np.ndarray,
    scratch: np.ndarray,
    streams: np.ndarray,
    aux_ready: bool,
) -> int:
    """Fill ``obs`` and the measurement part of ``info`` for the current state; return a failure code.

    ``qdd`` and ``wind_load`` are the joint accelerations and wind of the period that just ended (their
    left limits give the tension and the drag at this instant). ``aux_ready``: the integrator left
    exactly those in the aux scratch (its last stage is at this state), so they are not recomputed.
    """
    y = state[S_Y : S_Y + STATE_SIZE]
    q = state[S_Q : S_Q + 4]
    qd = state[S_QD : S_QD + 4]
    model = episode[E_MODEL : E_MODEL + MODEL_SIZE]
    phys = scratch[_PHYS : _PHYS + OBS_SIZE]
    aux = scratch[_AUX : _AUX + AUX_SIZE]
    observe(y, q, qd, model, phys)
    if not aux_ready:
        rhs(0.0, y, q, qd, qdd, wind_load, model, scratch[_K : _K + STATE_SIZE], aux)
    rot = phys[OBS_ROT : OBS_ROT + 9]  # row by row: rot[3 * i + j] = R_ij

    step = int(state[S_STEP])
    max_steps = int(config[C_MAX_STEPS])
    info[I_TIME] = step * config[C_DT]
    for i in range(4):
        info[I_JOINTS + i] = q[i]
        info[I_JOINT_VEL + i] = qd[i]
    for i in range(3):
        info[I_TIP + i] = phys[OBS_TIP + i]
        info[I_ATTACH + i] = phys[OBS_ATTACH + i]
        info[I_COM + i] = phys[OBS_COM + i]
        info[I_VEL_C + i] = phys[OBS_VEL_C + i]
        info[I_BRYANT + i] = phys[OBS_BRYANT + i]
        info[I_OMEGA + i] = y[Y_OMEGA + i]
        info[I_WIND + i] = wind_load[i]
        info[I_FORCE + i] = aux[AUX_FORCE + i]
        info[I_TARGET + i] = episode[E_TARGET + i]
    info[I_SWAY] = phys[OBS_SWAY]
    info[I_TENSION] = aux[AUX_TENSION]
    info[I_AREA] = aux[AUX_AREA]
    dx = phys[OBS_COM] - episode[E_TARGET]
    dy = phys[OBS_COM + 1] - episode[E_TARGET + 1]
    dz = phys[OBS_COM + 2] - episode[E_TARGET + 2]
    info[I_POS_ERR] = math.sqrt(dx * dx + dy * dy + dz * dz)
    info[I_TIME_BOUND] = episode[E_TIME_BOUND]
    state[S_Z_LOAD] = phys[OBS_COM + 2]
    # the anemometer reads the air at the tip now (the current period's wind)
    f_tip = height_factor(phys[OBS_TIP + 2], config[C_Z_REF], config[C_SHEAR])
    for i in range(3):
        info[I_ANEMOMETER + i] = state[S_WIND_NOW + i] * f_tip

    # sway angles in the x-z and y-z planes and their rates
    sx, sy, sz = phys[OBS_CABLE], phys[OBS_CABLE + 1], phys[OBS_CABLE + 2]
    dsx, dsy, dsz = phys[OBS_CABLE + 3], phys[OBS_CABLE + 4], phys[OBS_CABLE + 5]
    dxz = sx * sx + sz * sz
    dyz = sy * sy + sz * sz
    # atan rather than the dearer atan2: the rope hangs below the tip, −s_z > 0 by construction
    obs[O_SWAY] = math.atan(sx / -sz)
    obs[O_SWAY + 1] = math.atan(sy / -sz)
    obs[O_SWAY_RATE] = (-dsx * sz + sx * dsz) / dxz
    obs[O_SWAY_RATE + 1] = (-dsy * sz + sy * dsz) / dyz
    for i in range(4):
        obs[O_JOINTS + i] = q[i]
        obs[O_JOINT_VEL + i] = qd[i]
        obs[O_JOINT_ERR + i] = q[i] - episode[E_TARGET_POSE + i]
    obs[O_JOINTS] = wrap_angle(q[0])
    obs[O_JOINT_ERR] = wrap_angle(q[0] - episode[E_TARGET_POSE])
    obs[O_POS_ERR] = dx
    obs[O_POS_ERR + 1] = dy
    obs[O_POS_ERR + 2] = dz
    for i in range(3):
        obs[O_VEL + i] = phys[OBS_VEL_C + i]
        obs[O_BODY_Z + i] = rot[3 * i + 2]
        obs[O_BODY_X + i] = rot[3 * i]
        obs[O_OMEGA + i] = y[Y_OMEGA + i]
    obs[O_LOAD] = model[M_MASS]
    obs[O_LOAD + 1] = model[M_LEN_A]
    obs[O_LOAD + 2] = model[M_LEN_B]
    obs[O_LOAD + 3] = model[M_LEN_C]
    obs[O_LOAD + 4] = model[M_ATTACH]
    obs[O_LOAD + 5] = model[M_CD]
    for i in range(4):  # the action that led here (step_one overwrites it after this step's)
        obs[O_PREV_ACTION + i] = state[S_PREV_ACTION + i]
    obs[O_TIME_LEFT] = (max_steps - step) / max_steps
    if config[C_OBSERVE_WIND] > 0.5:
        obs[O_ANEMOMETER] = info[I_ANEMOMETER]
        obs[O_ANEMOMETER + 1] = info[I_ANEMOMETER + 1]
    if config[C_SENSORS] > 0.5:
        _sense(state, episode, config, streams, obs, info, scratch, step)

    # termination by the task
    # x · 0 is NaN exactly when x is NaN or ±inf, so one branch-free sum checks every value
    poison = 0.0
    for i in range(obs.shape[0]):
        x = obs[i]
        poison += x * 0.0
        # keep the observation inside its space (bounds far beyond normal operation); plain compares
        # are cheaper than min/max, which also handle NaN (left alone here: it ends the episode)
        if x > config[C_OBS_HIGH + i]:
            obs[i] = config[C_OBS_HIGH + i]
        elif x < config[C_OBS_LOW + i]:
            obs[i] = config[C_OBS_LOW + i]
    for i in range(I_MEASURED_END):  # the measurements (the reward terms come later)
        poison += info[i] * 0.0
    if poison != 0.0:
        return FAIL_NONFINITE
    if info[I_TENSION] < 0.0:
        return FAIL_SLACK
    if info[I_SWAY] > config[C_MAX_SWAY]:
        return FAIL_SWAY
    # lowest corner of the box: C_z minus the half-extents projected on the vertical
    a, b, c = model[M_LEN_A], model[M_LEN_B], model[M_LEN_C]
    lowest = phys[OBS_COM + 2] - 0.5 * (abs(rot[6]) * a + abs(rot[7]) * b + abs(rot[8]) * c)
    if lowest <= 0.0:
        return FAIL_GROUND
    return FAIL_NONE


@njit(cache=True, error_model="numpy")
def _sense(
    state: np.ndarray,
    episode: np.ndarray,
    config: np.ndarray,
    streams: np.ndarray,
    obs: np.ndarray,
    info: np.ndarray,
    scratch: np.ndarray,
    step: int,
) -> None:
    """Replace the true observation by what the realistic sensors read (:mod:`.sensors`); step 0
    fills their memories with the present, so nothing is read from before the episode."""
    dt = config[C_DT]
    first = step == 0
    # the memories: true rope angles and anemometer readings, as rings indexed by the step
    for j in range(_ROPE_RING if first else 1):
        s = j if first else step % _ROPE_RING
        state[S_ROPE_HIST + 2 * s] = obs[O_SWAY]
        state[S_ROPE_HIST + 2 * s + 1] = obs[O_SWAY + 1]
    for j in range(MAX_WINDOW_STEPS if first else 1):
        s = j if first else step % MAX_WINDOW_STEPS
        state[S_WIND_HIST + 2 * s] = info[I_ANEMOMETER]
        state[S_WIND_HIST + 2 * s + 1] = info[I_ANEMOMETER + 1]
    # encoders, the rope-angle sensor (late by its latency), the anemometer: four normal pairs a step
    q = state[S_Q : S_Q + 4]
    readings = scratch[_READINGS : _READINGS + 4]
    measure_joints(q, config[C_SIG_ANGLE], config[C_SIG_LENGTH], streams, STREAM_SENSORS, readings)
    rope_x, rope_y = normal_pair(streams, STREAM_SENSORS)
    wind_x, wind_y = normal_pair(streams, STREAM_SENSORS)
    late = (step - int(config[C_ROPE_DELAY])) % _ROPE_RING
    sway_x = state[S_ROPE_HIST + 2 * late] + config[C_SIG_ROPE] * rope_x
    sway_y = state[S_ROPE_HIST + 2 * late + 1] + config[C_SIG_ROPE] * rope_y
    if first:  # no earlier readings: the derived rates start at zero
        for i in range(4):
            state[S_MEAS_Q + i] = readings[i]
        state[S_MEAS_SWAY] = sway_x
        state[S_MEAS_SWAY + 1] = sway_y
    for i in range(4):
        obs[O_JOINTS + i] = readings[i]
        obs[O_JOINT_VEL + i] = (readings[i] - state[S_MEAS_Q + i]) / dt
        obs[O_JOINT_ERR + i] = readings[i] - episode[E_TARGET_POSE + i]
        state[S_MEAS_Q + i] = readings[i]
    obs[O_JOINTS] = wrap_angle(readings[0])
    obs[O_JOINT_ERR] = wrap_angle(readings[0] - episode[E_TARGET_POSE])
    obs[O_SWAY] = sway_x
    obs[O_SWAY + 1] = sway_y
    obs[O_SWAY_RATE] = (sway_x - state[S_MEAS_SWAY]) / dt
    obs[O_SWAY_RATE + 1] = (sway_y - state[S_MEAS_SWAY + 1]) / dt
    state[S_MEAS_SWAY] = sway_x
    state[S_MEAS_SWAY + 1] = sway_y
    # C where the readings place it (the load upright below the attachment)
    model = episode[E_MODEL : E_MODEL + MODEL_SIZE]
    cx, cy, cz = hanging_com_from_readings(
        readings, sway_x, sway_y, model[M_ATTACH], model[M_R0], model[M_H0]
    )
    obs[O_POS_ERR] = cx - episode[E_TARGET]
    obs[O_POS_ERR + 1] = cy - episode[E_TARGET + 1]
    obs[O_POS_ERR + 2] = cz - episode[E_TARGET + 2]
    for i in range(3):  # what a crane cannot measure
        obs[O_VEL + i] = 0.0
        obs[O_BODY_Z + i] = 0.0
        obs[O_BODY_X + i] = 0.0
        obs[O_OMEGA + i] = 0.0
    if config[C_OBSERVE_WIND] > 0.5:
        window = int(config[C_ANEMO_WINDOW])
        ax = 0.0
        ay = 0.0
        for j in range(window):
            s = (step - j) % MAX_WINDOW_STEPS
            ax += state[S_WIND_HIST + 2 * s]
            ay += state[S_WIND_HIST + 2 * s + 1]
        obs[O_ANEMOMETER] = ax / window + config[C_SIG_ANEMO] * wind_x
        obs[O_ANEMOMETER + 1] = ay / window + config[C_SIG_ANEMO] * wind_y


@njit(cache=True, error_model="numpy")
def reset_one(
    state: np.ndarray,
    episode: np.ndarray,
    streams: np.ndarray,
    config: np.ndarray,
    obs: np.ndarray,
    info: np.ndarray,
    scratch: np.ndarray,
) -> int:
    """Observation and info at the start of an episode (``state`` already holds the initial state).

    Returns a failure code. Non-zero means the initial state itself is invalid (a strong updraft can
    slacken the rope at t = 0, for example): the episode still starts, with the failure in ``info``,
    and its first step ends it with that failure and the full failure charge, without integrating.
    """
    qdd = scratch[_QDD : _QDD + 4]
    wind_load = scratch[_WIND : _WIND + 3]
    for i in range(4):
        qdd[i] = 0.0
        state[S_PREV_ACTION + i] = 0.0
    state[S_STEP] = 0.0
    model = episode[E_MODEL : E_MODEL + MODEL_SIZE]
    # the load's height for the wind profile at t = 0: below the tip by the rope and the offset
    phys = scratch[_PHYS : _PHYS + OBS_SIZE]
    observe(state[S_Y : S_Y + STATE_SIZE], state[S_Q : S_Q + 4], state[S_QD : S_QD + 4], model, phys)
    wp = episode[E_WIND : E_WIND + WIND_PARAMS_SIZE]
    wind_start(wp, state[S_WIND_PROC : S_WIND_PROC + WIND_STATE_SIZE], streams)
    w = wind_at(wp, state[S_WIND_PROC : S_WIND_PROC + WIND_STATE_SIZE], 0.0)
    f = height_factor(phys[OBS_COM + 2], config[C_Z_REF], config[C_SHEAR])
    for i in range(3):
        state[S_WIND_NOW + i] = w[i]
        wind_load[i] = w[i] * f
    for i in range(4 * _ROPE_RING):  # no commands before the first: the dead time starts at rest
        state[S_CMD_HIST + i] = 0.0
    code = _measure(state, episode, config, qdd, wind_load, obs, info, scratch, streams, False)
    for i in range(I_R_POSITION, I_REWARD + 1):
        info[i] = 0.0
    info[I_FAILURE] = code
    state[S_PENDING] = code
    if code != FAIL_NONE:
        for i in range(obs.shape[0]):  # never hand a non-finite observation to the agent
            if not math.isfinite(obs[i]):
                obs[i] = 0.0
    return code


@njit(cache=True, error_model="numpy")
def curve_commands(action: np.ndarray, curve: int, out: np.ndarray) -> None:
    """The normalised commands (-) of ``action`` (its last axis the four joints; clipped to [−1, 1])
    through the curve with code ``curve`` (:data:`ACTION_CURVES`), into ``out`` of the same shape.
    The one statement of the curves: the env's step and an agent trained on a curve both use it."""
    flat, dest = action.reshape(-1), out.reshape(-1)
    for i in range(flat.shape[0]):
        a = min(1.0, max(-1.0, flat[i]))
        dest[i] = a * a * a if curve == CURVE_CUBIC else a


@njit(cache=True, error_model="numpy")
def step_one(
    state: np.ndarray,
    episode: np.ndarray,
    streams: np.ndarray,
    config: np.ndarray,
    action: np.ndarray,
    obs: np.ndarray,
    info: np.ndarray,
    scratch: np.ndarray,
) -> tuple[float, int]:
    """Advance one control period under ``action`` (4 normalised commands, clipped to [−1, 1]).

    Returns ``(reward, code)``: code 0 is a normal step, > 0 a failure (``physics.failures``) that ends the
    episode, ``BAD_ACTION`` (−1) a non-finite action, in which case nothing at all was changed.
    """
    for i in range(4):
        if not math.isfinite(action[i]):
            return 0.0, BAD_ACTION
    pending = int(state[S_PENDING])
    if pending != FAIL_NONE:  # the initial state was invalid: end here, charged like any failure
        state[S_PENDING] = 0.0
        # the state has not moved: measure it again, so the observation and info are the reset's
        # (the vector env hands the kernel fresh, uninitialised buffers every step)
        _measure(
            state,
            episode,
            config,
            scratch[_QDD : _QDD + 4],
            scratch[_WIND : _WIND + 3],
            obs,
            info,
            scratch,
            streams,
            False,
        )
        for i in range(obs.shape[0]):
            if not math.isfinite(obs[i]):
                obs[i] = 0.0
        state[S_STEP] += 1.0
        for i in range(I_R_POSITION, I_REWARD + 1):
            info[i] = 0.0
        r_fail = -config[C_W_FAILURE] * (config[C_MAX_STEPS] - state[S_STEP])
        info[I_R_FAILURE] = r_fail
        info[I_REWARD] = r_fail
        info[I_FAILURE] = pending
        return r_fail, pending
    y = state[S_Y : S_Y + STATE_SIZE]
    q = state[S_Q : S_Q + 4]
    qd = state[S_QD : S_QD + 4]
    model = episode[E_MODEL : E_MODEL + MODEL_SIZE]
    qdd = scratch[_QDD : _QDD + 4]
    wind_load = scratch[_WIND : _WIND + 3]
    dt = config[C_DT]
    step = int(state[S_STEP])
    commands = action  # linear: the action is the command (plan_joint clips it)
    if int(config[C_ACTION_CURVE]) != CURVE_LINEAR:
        commands = scratch[_COMMANDS : _COMMANDS + 4]
        curve_commands(action, int(config[C_ACTION_CURVE]), commands)
    applied = commands  # the drives follow the command at once, unless there is dead time
    dead = int(config[C_DEAD_TIME])
    if dead > 0:  # the drives follow the command given `dead` periods ago (sensors track)
        applied = scratch[_APPLIED : _APPLIED + 4]
        now, then = step % _ROPE_RING, (step - dead) % _ROPE_RING
        for i in range(4):
            state[S_CMD_HIST + 4 * now + i] = min(1.0, max(-1.0, commands[i]))
            applied[i] = state[S_CMD_HIST + 4 * then + i]

    for i in range(4):  # scalars: no arrays cross the call in the hot path
        qdd[i] = plan_joint(
            q[i],
            qd[i],
            applied[i],
            config[C_MAX_SPEED + i],
            config[C_MAX_ACC + i],
            config[C_LIM_LO + i],
            config[C_LIM_HI + i],
            dt,
        )
    f = height_factor(state[S_Z_LOAD], config[C_Z_REF], config[C_SHEAR])
    for i in range(3):
        wind_load[i] = state[S_WIND_NOW + i] * f
    k = scratch[_K : _K + DP5_SCRATCH_ROWS * STATE_SIZE].reshape((DP5_SCRATCH_ROWS, STATE_SIZE))
    for i in range(STATE_SIZE + 8):  # the period's start (load state, joints, rates), for a failure
        scratch[_START + i] = state[S_Y + i]
    code = dp5_period(
        y,
        q,
        qd,
        qdd,
        wind_load,
        model,
        dt,
        int(config[C_N_SUB]),
        k,
        scratch[_AUX : _AUX + AUX_SIZE],
        scratch[_T_REACHED : _T_REACHED + 1],
    )
    t_end = dt
    if code != FAIL_NONE:  # the integrator stopped early: the joints go as far as the load's state
        t_end = scratch[_T_REACHED]
        if code == FAIL_SLACK:  # and a slack rope is located inside the step, not at its end
            t_end = dp5_slack_event(
                y,
                t_end,
                q,
                qd,
                qdd,
                wind_load,
                model,
                dt,
                int(config[C_N_SUB]),
                k,
                scratch[_AUX : _AUX + AUX_SIZE],
            )
    joints_at(t_end, q, qd, qdd, q, qd)
    state[S_STEP] = step + 1
    # the wind of the next period: drawn now, from the episode's streams, whatever happened above
    wp = episode[E_WIND : E_WIND + WIND_PARAMS_SIZE]
    ws = state[S_WIND_PROC : S_WIND_PROC + WIND_STATE_SIZE]
    wind_advance(wp, ws, streams, (step + 1) * dt)
    w = wind_at(wp, ws, (step + 1) * dt)
    for i in range(3):
        state[S_WIND_NOW + i] = w[i]
    # after a failure the integrator may have stopped before its last stage
    measured = _measure(
        state,
        episode,
        config,
        qdd,
        wind_load,
        obs,
        info,
        scratch,
        streams,
        code == FAIL_NONE or code == FAIL_SLACK,
    )
    if code == FAIL_NONE:
        code = measured
    elif measured == FAIL_NONFINITE:
        # the failing step left the load where the model no longer holds (past the rope's reach at a
        # sway_limit, or diverged): report the period's start, the last state inside the model, so
        # that info stays finite; the failure keeps its name
        for i in range(STATE_SIZE + 8):
            state[S_Y + i] = scratch[_START + i]
        _measure(state, episode, config, qdd, wind_load, obs, info, scratch, streams, False)

    # reward: position error (m), sway (rad), rope swing rate (rad/s), action change
    phys = scratch[_PHYS : _PHYS + OBS_SIZE]  # _measure left the cable vector and its rate there
    sx, sy, sz = phys[OBS_CABLE], phys[OBS_CABLE + 1], phys[OBS_CABLE + 2]
    dsx, dsy, dsz = phys[OBS_CABLE + 3], phys[OBS_CABLE + 4], phys[OBS_CABLE + 5]
    cx = sy * dsz - sz * dsy
    cy = sz * dsx - sx * dsz
    cz = sx * dsy - sy * dsx
    swing_rate = math.sqrt(cx * cx + cy * cy + cz * cz) / (q[3] * q[3])
    change = 0.0
    for i in range(4):  # the commands, so that a curve is the same as an agent applying it itself
        a = min(1.0, max(-1.0, commands[i]))
        d = a - state[S_PREV_ACTION + i]
        change += d * d
        state[S_PREV_ACTION + i] = a
        obs[O_PREV_ACTION + i] = a
    r_pos = -config[C_W_POSITION] * info[I_POS_ERR]
    r_sway = -config[C_W_SWAY] * info[I_SWAY] * info[I_SWAY]
    r_rate = -config[C_W_SWAY_RATE] * swing_rate * swing_rate
    r_act = -config[C_W_ACTION] * change
    # a well a few decimetres wide around the target: the linear term alone barely cares about the
    # last decimetre, which is what placing a load is about
    scaled = info[I_POS_ERR] / config[C_PRECISION_SCALE]
    r_prec = -config[C_W_PRECISION] * (1.0 - math.exp(-scaled * scaled))
    if not math.isfinite(r_pos + r_sway + r_rate + r_act + r_prec):
        # a non-finite state is a failure like any other: it ends the episode and costs the steps it
        # cuts off; the terms it made meaningless count as 0
        if code == FAIL_NONE:
            code = FAIL_NONFINITE
        r_pos = r_pos if math.isfinite(r_pos) else 0.0
        r_sway = r_sway if math.isfinite(r_sway) else 0.0
        r_rate = r_rate if math.isfinite(r_rate) else 0.0
        r_act = r_act if math.isfinite(r_act) else 0.0
        r_prec = r_prec if math.isfinite(r_prec) else 0.0
    # failing must never pay: charge every step the failure cuts off at the failure weight
    r_fail = -config[C_W_FAILURE] * (config[C_MAX_STEPS] - state[S_STEP]) if code > 0 else 0.0
    reward = r_pos + r_sway + r_rate + r_act + r_fail + r_prec
    info[I_R_POSITION] = r_pos
    info[I_R_SWAY] = r_sway
    info[I_R_SWAY_RATE] = r_rate
    info[I_R_ACTION] = r_act
    info[I_R_FAILURE] = r_fail
    info[I_R_PRECISION] = r_prec
    info[I_REWARD] = reward
    info[I_FAILURE] = code
    if code != FAIL_NONE:
        # a non-finite state must never reach the agent: report the zero observation instead
        for i in range(obs.shape[0]):
            if not math.isfinite(obs[i]):
                obs[i] = 0.0
    return reward, code


# The batch drivers: environment ``i`` steps on row ``track_of[i]`` of ``configs``, the table of its
# tracks' configs; one track (crane_env.envs.crane_wind_vector) is a table of one row, all rows 0, so
# the single track and the mixture (crane_env.envs.mixture_vector) share them. Serial and parallel are
# two functions on purpose: compiling one Python function twice (with and without parallel=True)
# would share one numba cache entry, and a cached parallel build could be loaded for the serial one.
@njit(cache=True, error_model="numpy")
def reset_batch(
    indices: np.ndarray,
    states: np.ndarray,
    episodes: np.ndarray,
    streams: np.ndarray,
    configs: np.ndarray,
    track_of: np.ndarray,
    obs: np.ndarray,
    infos: np.ndarray,
    scratch: np.ndarray,
    codes: np.ndarray,
) -> None:
    """:func:`reset_one` for the environments ``indices`` of a batch (one call for all of them), each on
    its config row ``track_of[i]`` of ``configs``."""
    for j in range(indices.shape[0]):
        i = indices[j]
        codes[j] = reset_one(
            states[i], episodes[i], streams[i], configs[track_of[i]], obs[i], infos[i], scratch[i]
        )


@njit(cache=True, error_model="numpy")
def step_batch(
    states: np.ndarray,
    episodes: np.ndarray,
    streams: np.ndarray,
    configs: np.ndarray,
    track_of: np.ndarray,
    actions: np.ndarray,
    obs: np.ndarray,
    infos: np.ndarray,
    scratch: np.ndarray,
    rewards: np.ndarray,
    codes: np.ndarray,
) -> None:
    """:func:`step_one` over a batch, serially (the vector env's default: threads wait on each other on
    shared cores), each environment on its config row ``track_of[i]`` of ``configs``."""
    for i in range(states.shape[0]):
        rewards[i], codes[i] = step_one(
            states[i], episodes[i], streams[i], configs[track_of[i]], actions[i], obs[i], infos[i], scratch[i]
        )


@njit(cache=True, parallel=True, error_model="numpy")
def step_batch_parallel(
    states: np.ndarray,
    episodes: np.ndarray,
    streams: np.ndarray,
    configs: np.ndarray,
    track_of: np.ndarray,
    actions: np.ndarray,
    obs: np.ndarray,
    infos: np.ndarray,
    scratch: np.ndarray,
    rewards: np.ndarray,
    codes: np.ndarray,
) -> None:
    """:func:`step_batch` over numba's threads."""
    for i in prange(states.shape[0]):
        rewards[i], codes[i] = step_one(
            states[i], episodes[i], streams[i], configs[track_of[i]], actions[i], obs[i], infos[i], scratch[i]
        )


__all__ = [
    "BAD_ACTION",
    "CONFIG_LEN",
    "EPISODE_LEN",
    "INFO_LEN",
    "N_STREAMS",
    "OBS_DIM",
    "OBS_DIM_NO_WIND",
    "SCRATCH_LEN",
    "STATE_LEN",
    "reset_batch",
    "reset_one",
    "step_batch",
    "step_batch_parallel",
    "step_one",
]
