"""A gain-scheduled LQR anti-sway controller with integral action, wind feed-forward and a Kalman filter.

Block diagram (per horizontal world axis x, y; the winch keeps C's height on the reference)::

    target ─► point_time_bound ─► ZV-shaped joint reference ─► (tip, reference pendulum, a_ref)
                                                                     │
    anemometer ─► low-pass ─► drag d = ½ρC_D A|W|W/m ─► static offset s_ss = (ρ+h)·d/g
                                                                     ▼
    observation ─► [Kalman filter, noisy track] ─► z = (C − C_ref, Ċ − Ċ_ref, s − s_ref − s_ss,
                                                       ṡ − ṡ_ref, ∫(C − C_ref)) ─► u = a_ref − K(ρ, b)·z
    u ─► tip velocity v + u·dt ─► joints (slew tangential; radial split telescope/luff by reach) ─► drives

What it uses (by name, :data:`crane_env.envs.contract.OBSERVATION`): ``joints``, ``joint_rates``,
``joint_errors`` (the target pose, hence the target point), ``com_error`` and ``com_velocity`` (C;
on the noisy track only ``com_error``'s derived value and instead the rope angles ``sway``),
``body_x`` (the box's heading for its wind area; the start heading when it reads zero), ``load_*`` (the
nominal load) and ``anemometer``. It reads nothing from ``info``.

What it assumes: the crane's nominal parameters (:class:`~crane_env.CraneParams`, default: limits,
speeds, 0.5 s ramps, R0, H0); the load's slow sway mode is the rope-and-box compound pendulum's
(:func:`~agents.shaping.pendulum_period`); the box hangs near upright; the wind at the load equals the
anemometer's (no shear). The noisy track is recognised by its observation (``body_z`` and
``com_velocity`` read zero): then the controller assumes the sensors of :mod:`crane_env.envs.sensors`
— rope angles 0.1 s late with σ 0.2°, encoders σ 1 mrad / 1 mm, the anemometer averaged — and 0.1 s of
actuator dead time. It then estimates the joints with a model of the drives (velocity commands
followed at ``v_max/0.5 s``, one period late) corrected by the encoders, estimates the sway offset
and rate per axis with a Kalman filter on the equivalent pendulum whose measurement is one period
old, and predicts one period ahead (a Smith predictor) before applying the LQR.

Tuned on the selection seeds 1000–1999 only.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from crane_env import CraneParams, LoadParams
from crane_env.envs.contract import OBSERVATION
from crane_env.physics.kinematics import tip_state
from crane_env.physics.rotation import wrap_angle

from .base import check_action, observed_load
from .classical_model import DEFAULT_WEIGHTS, LQRWeights, ReferencePlan, lqr_gain, plan_reference, sway_omega2

__all__ = ["LQRAgent"]

_JOINTS = OBSERVATION.slice("joints")
_RATES = OBSERVATION.slice("joint_rates")
_JERR = OBSERVATION.slice("joint_errors")
_COM_ERR = OBSERVATION.slice("com_error")
_COM_VEL = OBSERVATION.slice("com_velocity")
_SWAY = OBSERVATION.slice("sway")
_BODY_Z = OBSERVATION.slice("body_z")
_BODY_X = OBSERVATION.slice("body_x")
_WIND = OBSERVATION.slice("anemometer")


class LQRAgent:
    """Gain-scheduled LQR with integral action, wind feed-forward and a Kalman filter (module docstring).

    Args:
        crane: the crane's nominal parameters.
        weights: the LQR weights (:class:`~agents.classical_model.LQRWeights`).
        wind_time_constant: low-pass of the anemometer before the feed-forward (s).
        null_gain: pull of the telescope/luff redundancy toward the reference pose (1/s).
        height_gain: winch feedback on C's height error (1/s).
        integral_limit: anti-windup bound of ∫c (m·s).
        speed_margin, accel_margin: fractions of the drive limits the reference uses.
    """

    name: str = "lqr"

    def __init__(
        self,
        crane: CraneParams | None = None,
        weights: LQRWeights = DEFAULT_WEIGHTS,
        wind_time_constant: float = 0.3,
        null_gain: float = 0.3,
        height_gain: float = 0.6,
        integral_limit: float = 1.0,
        speed_margin: float = 0.9,
        accel_margin: float = 0.8,
    ) -> None:
        self.crane = crane or CraneParams()
        self.weights = weights
        self.wind_time_constant = wind_time_constant
        self.null_gain = null_gain
        self.height_gain = height_gain
        self.integral_limit = integral_limit
        self.speed_margin = speed_margin
        self.accel_margin = accel_margin
        self._vmax = np.asarray(self.crane.max_speeds, dtype=float)
        self._amax = np.asarray(self.crane.max_accelerations, dtype=float)
        self.reset()

    # --- episode state -----------------------------------------------------------------------
    def reset(self) -> None:
        self._plan: ReferencePlan | None = None
        self._k = 0
        self._phi = 0.0
        self._integral = np.zeros(2)
        self._wind = np.zeros(2)
        self._noisy = False
        self._load = LoadParams()
        # noisy track: drive model and Kalman filter
        self._q = np.zeros(4)
        self._qd = np.zeros(4)
        self._pending = np.zeros(4)  # the command given last step (acts this period)
        self._kf_x = np.zeros((2, 2))  # per axis (s, ṡ), at one period ago
        self._kf_p = np.tile(np.diag([1e-2, 1e-2]), (2, 1, 1))
        self._acc_hist: list[np.ndarray] = []  # horizontal tip acceleration per period

    # --- helpers -----------------------------------------------------------------------------
    def _tip(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray | None = None) -> np.ndarray:
        a = np.zeros(3) if qdd is None else qdd
        c = self.crane
        state: tuple[float, ...] = tip_state(
            q[0], q[1], q[2], qd[0], qd[1], qd[2], a[0], a[1], a[2], c.boom_foot_offset, c.boom_foot_height
        )
        return np.array(state)

    def _drive(
        self, q: np.ndarray, qd: np.ndarray, command: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One period of the drives: (q, q̇, q̈) after following the normalised ``command``."""
        dt = self.crane.control_period
        dv = np.clip(command * self._vmax - qd, -self._amax * dt, self._amax * dt)
        qdd = dv / dt
        return q + (qd + 0.5 * dv) * dt, qd + dv, qdd

    def _area(self, wind: np.ndarray, heading: np.ndarray) -> float:
        """Projected area (m²) of the upright box for the horizontal wind ``wind``."""
        speed = float(np.hypot(*wind))
        if speed < 1e-6:
            return 0.0
        w = wind / speed
        ex = heading / max(float(np.hypot(*heading)), 1e-9)
        ey = np.array([-ex[1], ex[0]])
        ld = self._load
        return float(ld.length * ld.height * abs(ey @ w) + ld.width * ld.height * abs(ex @ w))

    # --- the controller ----------------------------------------------------------------------
    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The commands for this step from the observation alone (``info`` is not read)."""
        obs = np.asarray(obs, dtype=np.float64)
        crane, dt, g = self.crane, self.crane.control_period, self.crane.gravity
        joints = obs[_JOINTS].copy()
        if self._plan is None:
            self._start(obs)
        assert self._plan is not None
        plan = self._plan
        # unwrap the slew
        self._phi = self._phi + wrap_angle(joints[0] - self._phi)
        joints[0] = self._phi
        load = self._load
        # wind feed-forward: low-pass of the anemometer
        alpha = dt / (self.wind_time_constant + dt)
        self._wind += alpha * (obs[_WIND] - self._wind)
        heading = (
            obs[_BODY_X][:2] if not self._noisy and np.any(obs[_BODY_X][:2] != 0) else np.array([1.0, 0.0])
        )
        area = self._area(self._wind, heading)
        speed = float(np.hypot(*self._wind))
        drag = 0.5 * crane.air_density * load.drag_coefficient * area * speed * self._wind / load.mass
        damping = 1.5 * crane.air_density * load.drag_coefficient * area * speed / load.mass

        if self._noisy:
            q, qd, s, sd = self._estimate(obs, joints, drag)
            k = self._k + 1  # the command acts one period from now: plan for then
        else:
            q, qd = joints, obs[_RATES].copy()
            tip = self._tip(q, qd)
            com = obs[_COM_ERR] + plan.target
            s = com[:2] - tip[:2]
            sd = obs[_COM_VEL][:2] - tip[3:5]
            k = self._k
        self._k += 1
        i, i1 = plan.at(k), plan.at(k + 1)
        tip = self._tip(q, qd)
        rho = max(q[3], crane.winch_limits[0])
        omega2 = sway_omega2(rho, load, g)
        s_ss = (rho + load.attach_height) * drag / g
        com_xy = tip[:2] + s
        c = com_xy - plan.com[i, :2]
        cd = tip[3:5] + sd - (plan.tip_velocity[i, :2] + plan.sway_rate[i])
        ds = s - plan.sway[i] - s_ss
        dsd = sd - plan.sway_rate[i]
        if k >= plan.end:
            self._integral = np.clip(self._integral + c * dt, -self.integral_limit, self.integral_limit)
        gain = lqr_gain(omega2, damping, dt, self.weights)
        u = np.array([-gain @ np.array([c[a], cd[a], ds[a], dsd[a], self._integral[a]]) for a in range(2)])
        accel = plan.tip_acceleration[i] + u
        v_des = tip[3:5] + accel * dt
        com_z = float(obs[_COM_ERR][2] + plan.target[2])
        command = self._joint_command(q, tip, v_des, plan, i, i1, com_z=com_z)
        if self._noisy:
            self._pending = command
        return check_action(command)

    def _joint_command(
        self,
        q: np.ndarray,
        tip: np.ndarray,
        v_des: np.ndarray,
        plan: ReferencePlan,
        i: int,
        i1: int,
        com_z: float,
    ) -> np.ndarray:
        """Normalised joint commands that give the tip the horizontal velocity ``v_des`` (m/s)."""
        crane = self.crane
        phi, r, th = q[0], q[1], q[2]
        cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th)
        radius = r * st - crane.boom_foot_offset
        v_rad = v_des[0] * cf + v_des[1] * sf
        v_tan = -v_des[0] * sf + v_des[1] * cf
        qd_ref = plan.qd[i1]
        dphi = v_tan / radius
        delta = v_rad - (qd_ref[1] * st + r * ct * qd_ref[2])
        w_r, w_t = self._vmax[1] * st, self._vmax[2] * r * ct
        share = w_r / (w_r + w_t)
        dr = qd_ref[1] + share * delta / st
        dth = qd_ref[2] + (1.0 - share) * delta / (r * ct)
        # the redundancy: pull (r, θ) toward the reference along the null space of the radial speed
        n = np.array([r * ct, -st])
        e = np.array([plan.q[i1, 1] - r, plan.q[i1, 2] - th])
        nu = self.null_gain * float(n @ e) / float(n @ n)
        dr += nu * n[0]
        dth += nu * n[1]
        # winch: C's height on the reference
        dz_tip = dr * ct - r * st * dth
        dz_ref = plan.tip_velocity[i1, 2]
        ez = com_z - plan.com[i, 2]
        drho = qd_ref[3] + (dz_tip - dz_ref) + self.height_gain * ez
        return np.array([dphi, dr, dth, drho]) / self._vmax

    def _start(self, obs: np.ndarray) -> None:
        """Plan the episode from its first observation."""
        crane = self.crane
        self._load = observed_load(obs)
        joints = obs[_JOINTS].astype(float)
        pose = joints - obs[_JERR]
        tip = self._tip(pose, np.zeros(4))
        target = np.array([tip[0], tip[1], tip[2] - pose[3] - self._load.attach_height])
        self._noisy = not np.any(obs[_BODY_Z]) and not np.any(obs[_COM_VEL])
        self._phi = float(joints[0])
        self._q, self._qd = joints.copy(), np.zeros(4)
        self._wind = obs[_WIND].astype(float).copy()
        self._plan = plan_reference(joints, target, self._load, crane, self.speed_margin, self.accel_margin)
        if self._noisy:
            s0 = self._rope_offset(obs, joints[3])
            for a in range(2):
                self._kf_x[a] = (s0[a], 0.0)

    def _rope_offset(self, obs: np.ndarray, rho: float) -> np.ndarray:
        """C's horizontal offset from the tip (m) from the rope angles, box aligned with the rope."""
        tx, ty = math.tan(obs[_SWAY][0]), math.tan(obs[_SWAY][1])
        scale = (rho + self._load.attach_height) / math.sqrt(1.0 + tx * tx + ty * ty)
        return np.array([tx * scale, ty * scale])

    def _estimate(
        self, obs: np.ndarray, joints: np.ndarray, drag: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Noisy track: joints, rates, sway offset and rate predicted one period ahead."""
        crane, dt = self.crane, self.crane.control_period
        load = self._load
        # joints: drive model (advanced last step) corrected toward the encoders
        innovation = joints - self._q
        self._q = self._q + 0.15 * innovation
        self._qd = self._qd + 0.02 * innovation / dt
        q_prev = self._q.copy()
        # the period now under way follows the command given last step
        q1, qd1, qdd = self._drive(self._q, self._qd, self._pending)
        acc_now = self._tip(self._q, self._qd, qdd)[6:8]
        self._acc_hist.append(acc_now)
        # Kalman filter on the state one period ago (the rope angle is 0.1 s late)
        rho = max(q_prev[3], crane.winch_limits[0])
        w2 = sway_omega2(rho, load, crane.gravity)
        w = math.sqrt(w2)
        cw, sw = math.cos(w * dt), math.sin(w * dt)
        phi_m = np.array([[cw, sw / w], [-w * sw, cw]])
        gam = np.array([(1.0 - cw) / w2, sw / w])
        s_ss = (rho + load.attach_height) * drag / crane.gravity
        y = self._rope_offset(obs, rho)
        r_meas = ((rho + load.attach_height) * math.radians(0.2)) ** 2
        q_proc = np.diag([1e-6, 4e-4])
        acc_old = self._acc_hist[-3] if len(self._acc_hist) >= 3 else np.zeros(2)
        acc_mid = self._acc_hist[-2] if len(self._acc_hist) >= 2 else np.zeros(2)
        s_out, sd_out = np.zeros(2), np.zeros(2)
        for a in range(2):
            # disturbance as input: the pendulum's equilibrium at the static wind offset
            x = phi_m @ self._kf_x[a] + gam * (w2 * s_ss[a] - acc_old[a])
            p = phi_m @ self._kf_p[a] @ phi_m.T + q_proc
            gain = p[:, 0] / (p[0, 0] + r_meas)
            x = x + gain * (y[a] - x[0])
            p = p - np.outer(gain, p[0, :])
            self._kf_x[a], self._kf_p[a] = x, p
            # to now (the last period's acceleration), then one period ahead (this one's)
            x = phi_m @ x + gam * (w2 * s_ss[a] - acc_mid[a])
            x = phi_m @ x + gam * (w2 * s_ss[a] - acc_now[a])
            s_out[a], sd_out[a] = x
        self._q, self._qd = q1, qd1
        return q1.copy(), qd1.copy(), s_out, sd_out
