"""Realistic sensors (docs/model.md §9, the noisy track): what a crane can measure, with its errors.

With ``sensors=SensorParams()`` (or ``sensors="realistic"``) the observation is no longer the true
state but what these instruments report; its shape and names stay the same:

| entries | source |
| --- | --- |
| joints | encoders: the true joints plus white noise, σ 1 mrad (slew, luff) and 1 mm (telescope, winch) |
| joint rates | derived: the encoder readings' difference over one period |
| joint errors | derived: encoder readings minus the target pose |
| sway, sway rates | a rope-angle sensor at the hook: the true angles 0.1 s late, plus σ 0.2°; rates from its readings' difference |
| com_error | derived: the tip from the encoders, the rope from the rope-angle sensor, the load hanging upright below it |
| com_velocity, body axes, omega | not measurable on a crane: zero |
| load, previous action, time left | exact (the rigging plan, the controller's own command, the clock) |
| anemometer | the true reading at the tip averaged over the last 1 s, plus σ 0.5 m/s |

and the drives add 0.1 s of dead time: a command acts one period after it is given. ``info`` still
holds the true state. The noise comes from the episode's own random stream (seeded from ``np_random``
at reset like the wind's), so the same seed gives the same readings.

What the track costs a controller, measured with the shipped LQR on selection seeds
(``experiments/lqr_sensors.py``; docs/controllers.md): about half of the gap to the true state
is the box's heading, which no entry reads and which sets its wind area (a box with its narrow face
to the wind doubles its area within 15° of yaw, and light boxes turn in strong wind); the other half
is the sensors' errors and delays together, the anemometer's 1 s mean the largest
(``experiments/anemometer_bound.py``: in 10–20 m/s, where the episodes are lost, no filter of its
readings cuts the error of the wind now by more than about a tenth).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..physics.kinematics import tip_state
from ..physics.prng import normal_pair

__all__ = ["MAX_DELAY_STEPS", "MAX_WINDOW_STEPS", "SensorParams", "sensor_params"]

#: Longest rope-sensor latency and actuator dead time (control periods) the kernel's buffers hold.
MAX_DELAY_STEPS = 10
#: Longest anemometer averaging window (control periods).
MAX_WINDOW_STEPS = 20


@dataclass(frozen=True)
class SensorParams:
    """The sensors' errors (defaults: docs/model.md §9's realistic sensors).

    Args:
        joint_angle_sigma: encoder noise of slew and luff (rad), >= 0.
        joint_length_sigma: encoder noise of telescope and winch (m), >= 0.
        rope_angle_sigma: rope-angle sensor noise (rad), >= 0.
        rope_angle_latency: its latency (s), a whole number of control periods, at most 10.
        anemometer_sigma: anemometer noise (m/s), >= 0.
        anemometer_window: its moving-average window (s), 1 to 20 control periods.
        dead_time: actuator dead time (s), a whole number of control periods, at most 10.
    """

    joint_angle_sigma: float = 1e-3
    joint_length_sigma: float = 1e-3
    rope_angle_sigma: float = math.radians(0.2)
    rope_angle_latency: float = 0.1
    anemometer_sigma: float = 0.5
    anemometer_window: float = 1.0
    dead_time: float = 0.1

    def __post_init__(self) -> None:
        for name in ("joint_angle_sigma", "joint_length_sigma", "rope_angle_sigma", "anemometer_sigma"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise ValueError(f"{name}: expected a real number, got {v!r}")
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}: must be a finite standard deviation >= 0, got {v!r}")

    def steps(self, control_period: float) -> tuple[int, int, int]:
        """(rope latency, anemometer window, dead time) in control periods; ValueError if they are not
        whole periods within the buffers."""
        out = []
        for name, lo, hi in (
            ("rope_angle_latency", 0, MAX_DELAY_STEPS),
            ("anemometer_window", 1, MAX_WINDOW_STEPS),
            ("dead_time", 0, MAX_DELAY_STEPS),
        ):
            value = getattr(self, name)
            n = round(value / control_period) if math.isfinite(value) else -1
            if not (lo <= n <= hi and abs(n * control_period - value) < 1e-9):
                raise ValueError(
                    f"{name}: expected a whole number of {control_period:g} s periods, {lo} to {hi}, got {value!r}"
                )
            out.append(int(n))
        return out[0], out[1], out[2]


def sensor_params(value: object) -> SensorParams | None:
    """The ``sensors`` option: None (perfect observation), ``"realistic"`` or a :class:`SensorParams`."""
    if value is None or isinstance(value, SensorParams):
        return value
    if value == "realistic":
        return SensorParams()
    raise ValueError(f"sensors: expected None, 'realistic' or SensorParams, got {value!r}")


@njit(cache=True, error_model="numpy")
def measure_joints(
    q: np.ndarray, sigma_angle: float, sigma_length: float, streams: np.ndarray, i: int, out: np.ndarray
) -> None:
    """Encoder readings of the joints (φ, r, θ, ρ) into ``out``: two normal pairs from stream ``i``."""
    a, b = normal_pair(streams, i)
    c, d = normal_pair(streams, i)
    out[0] = q[0] + sigma_angle * a
    out[1] = q[1] + sigma_length * b
    out[2] = q[2] + sigma_angle * c
    out[3] = q[3] + sigma_length * d


@njit(cache=True, error_model="numpy")
def hanging_com_from_readings(
    q: np.ndarray, sway_x: float, sway_y: float, attach: float, r0: float, h0: float
) -> tuple[float, float, float]:
    """Where the readings put C (m): the tip from the joints, the rope of length ρ along the measured
    sway angles (tan α = s_x/−s_z, tan β = s_y/−s_z), the load upright below the attachment."""
    tip = tip_state(q[0], q[1], q[2], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, r0, h0)
    tx, ty = math.tan(sway_x), math.tan(sway_y)
    scale = q[3] / math.sqrt(1.0 + tx * tx + ty * ty)
    return tip[0] + tx * scale, tip[1] + ty * scale, tip[2] - scale - attach
