"""A gain-scheduled LQR anti-sway controller with integral action, wind feed-forward and a Kalman filter.

Block diagram (per horizontal world axis x, y; the winch keeps C's height on the reference)::

    target ─► point_time_bound ─► ZV-shaped joint reference ─► (tip, reference pendulum, a_ref)
                                                                     │
    anemometer ─► drag d = ½ρC_D A|W|W/m ─► static offset s_ss = (ρ+h)·d/g;  its 10 s mean ─► K's weights
                                                                     ▼
    observation ─► [Kalman filter, noisy track] ─► z = (C − C_ref, Ċ − Ċ_ref, a − a_ref, ȧ − ȧ_ref,
                                                       e − e_ref, ė − ė_ref, ∫(C − C_ref))
                                                   ─► u = a_ref − K(ρ, load, b)·z
    u ─► tip velocity v + u·dt ─► joints (slew tangential; radial split telescope/luff by reach) ─► drives

``a`` is the attachment's offset from the tip (the rope), ``e`` C's offset from the attachment (the
box rocking on it); the reference's and the wind's offsets ``s_ref + s_ss`` of C from the tip are
split between them as in the quasi-static hang, ``e = h·a/ρ``. The gain is the LQR of the
rope-and-box double pendulum (:func:`~agents.classical.lqr_model.rocking_lqr_gain`), so the feedback also
damps the rocking; ``rocking=None`` gives the earlier design on the slow mode alone, acting on
``s = a + e`` (``load_agent("lqr_pendulum")``), whose loop leaves the rocking undamped.

What it uses (by name, :data:`crane_env.envs.contract.OBSERVATION`): ``joints``, ``joint_rates``,
``joint_errors`` (the target pose, hence the target point), ``com_error`` and ``com_velocity`` (C;
on the noisy track only ``com_error``'s derived value and instead the rope angles ``sway``),
``body_x`` (the box's heading for its wind area; the start heading when it reads zero), ``body_z``
and ``omega`` (the box's tilt and spin: its rocking ``e``, ``ė``; not on the noisy track), ``load_*``
(the nominal load) and ``anemometer`` (without it, ``observe_wind=False``, it acts as in calm air: no
feed-forward, the calm weights, no aerodynamic damping in the gains). It reads nothing from ``info``.

What it assumes: the crane's nominal parameters (:class:`~crane_env.CraneParams`, default: limits,
speeds, 0.5 s ramps, R0, H0); the load's slow sway mode is the rope-and-box compound pendulum's
(:func:`~agents.classical.shaping.pendulum_period`); the box hangs near upright; the wind at the load equals the
anemometer's (no shear). The noisy track is recognised by its observation (``body_z`` and
``com_velocity`` read zero): then the controller assumes the sensors of :mod:`crane_env.envs.sensors`
— rope angles 0.1 s late with σ 0.2°, encoders σ 1 mrad / 1 mm, the anemometer averaged — and 0.1 s of
actuator dead time. It then estimates the joints with a model of the drives (velocity commands
followed at ``v_max/0.5 s``, one period late) corrected by the encoders, and C's offset from the tip
and its rate per axis with a Kalman filter on the rope-and-box double pendulum
(:func:`~agents.classical.lqr_model.observer_model`: the rope's offset, which the sensor reads one period
late, the box rocking on its attachment, which it cannot see, and an unexplained force), and predicts
to the period in which the command acts (a Smith predictor) before applying the LQR. The rocking
mode's inertia per world axis depends on the box's heading, and light boxes turn about the rope in
strong wind. On the noisy track, which does not observe the box's axes, the filter runs under two
headings, the start heading and a quarter turn from it (the two axes' inertias swapped), and the
estimate and the gains take the heading whose innovations are the likelier over the last few seconds
(``heading_filter``, :attr:`LQRAgent.quarter_turn`). On the other tracks the start heading (body axes
along the world's) is kept.
Why the double pendulum: the rope angle's rate is dominated by the box's fast rocking, which moves
C little; a simple-pendulum filter feeds it back as C's velocity and the loop excites that mode
(``tests/test_classical.py::test_observer_tracks_c_on_the_noisy_track``: 0.025 m and 0.49 of C's
rate with the box's per-axis inertia, 0.037 m and 0.77 with one mean inertia).

The controller is the compiled kernel (:class:`~agents.classical.lqr_kernel.BatchedLQR`); this
class is that kernel for one episode at a time, as the env is over its compiled step. The design —
the settings (:class:`~agents.classical.lqr_model.LQRConfig`, the presets), the models and the
reference plan — is :mod:`agents.classical.lqr_model`.

Tuned on the selection seeds 1000–1999 only.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from crane_env.envs.contract import OBSERVATION, OBSERVATION_NO_WIND

from .lqr_kernel import BatchedLQR
from .lqr_model import FAST_CLOCK, LQR_PRESETS, MAX_CLOCK_RATE, LQRConfig

__all__ = ["FAST_CLOCK", "LQR_PRESETS", "MAX_CLOCK_RATE", "LQRAgent", "LQRConfig"]


class LQRAgent:
    """Gain-scheduled LQR with integral action, wind feed-forward and a Kalman filter (module
    docstring): the compiled :class:`~agents.classical.lqr_kernel.BatchedLQR` of one controller.

    Args:
        config: the settings (:class:`~agents.classical.lqr_model.LQRConfig`; the presets
            :data:`~agents.classical.lqr_model.LQR_PRESETS`, :meth:`from_preset`).
    """

    name: str = "lqr"

    def __init__(self, config: LQRConfig | None = None) -> None:
        config = LQR_PRESETS["lqr"] if config is None else config
        if not isinstance(config, LQRConfig):
            raise ValueError(f"config: expected an LQRConfig, got {config!r}")
        self.config = config
        self.kernel = BatchedLQR(config, 1)

    @classmethod
    def from_preset(cls, name: str) -> LQRAgent:
        """The shipped design ``name`` (a key of :data:`LQR_PRESETS`), named so; ValueError otherwise."""
        if name not in LQR_PRESETS:
            raise ValueError(f"name: expected one of {sorted(LQR_PRESETS)}, got {name!r}")
        agent = cls(LQR_PRESETS[name])
        agent.name = name
        return agent

    def batched(self, num_envs: int) -> BatchedLQR:
        """The batch form (:func:`agents.base.batch_agent`): the kernel of ``num_envs`` controllers of
        this config, each as this agent from its reset."""
        return BatchedLQR(self.config, num_envs)

    def reset(self) -> None:
        """Forget the episode (the next observation is a new episode's first)."""
        self.kernel.reset()

    @property
    def clock_rate(self) -> float:
        """How fast the reference runs (reference steps per control step, -): 1 follows the plan in
        real time; a policy above the controller may set it every step before :meth:`act`
        (:class:`agents.learning.residual.ResidualVecEnv` with ``clock``). It stays until set again;
        ``reset`` sets it back to the config's ``clock_rate``. A rate outside (0, 2] raises ValueError."""
        return float(self.kernel.clock_rate[0])

    @clock_rate.setter
    def clock_rate(self, rate: float) -> None:
        self.kernel.set_clock_rate(float(rate))

    @property
    def base_clock_rate(self) -> float:
        """The config's ``clock_rate`` (-): what :meth:`reset` restores, and the rate a scheduler
        above the controller (:class:`agents.learning.clock_schedule.ClockScheduleEnv`) varies about."""
        return float(self.config.clock_rate)

    @property
    def observer_state(self) -> dict[str, np.ndarray] | None:
        """The noisy-track filter's last estimate, per world axis (x, y), predicted to the period in
        which the last command acts (``dead_time_steps`` ahead), for logs and diagnostics:
        ``rope_offset`` a (m, the attachment from the tip), ``box_offset`` e (m, C from the
        attachment), their rates (m/s) and ``unexplained_force`` d (m/s²). None on the other tracks
        and before the first step."""
        if not (self.kernel.started[0] and self.kernel.noisy[0]):
            return None
        x = self.kernel.state.estimate[0]
        names = ("rope_offset", "rope_offset_rate", "box_offset", "box_offset_rate", "unexplained_force")
        return {name: x[i].copy() for i, name in enumerate(names)}

    @property
    def quarter_turn(self) -> bool | None:
        """The noisy-track filter's heading hypothesis in use: True if the box is taken to be turned
        a quarter turn (±90°, mod 180°) from its start heading, False if near it; None on the other
        tracks and without ``heading_filter``."""
        heading_filter = self.config.heading_filter and self.config.per_axis
        if not (heading_filter and self.kernel.started[0] and self.kernel.noisy[0]):
            return None
        return bool(self.kernel.quarter_turn[0])

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The commands for this step (float32 (4,) in [−1, 1]) from the observation alone (``info``
        is not read).

        The observation is the full one (:data:`~crane_env.envs.contract.OBSERVATION`) or the one
        without the anemometer (``observe_wind=False``,
        :data:`~crane_env.envs.contract.OBSERVATION_NO_WIND`), read as calm air: no wind feed-forward,
        no aerodynamic damping in the gains, the calm weights. Any other shape raises ValueError (and
        changes nothing)."""
        obs = np.asarray(obs, dtype=np.float64)
        if obs.shape not in ((OBSERVATION.size,), (OBSERVATION_NO_WIND.size,)):
            raise ValueError(
                f"obs: expected the observation of {OBSERVATION.size} entries, or {OBSERVATION_NO_WIND.size} "
                f"without the anemometer (observe_wind=False), got shape {obs.shape}"
            )
        return self.kernel.act(obs[None])[0]

    def given(self, command: np.ndarray) -> None:
        """Tell the noisy-track filter that the drives were given ``command`` (normalised, (4,)) this
        step instead of the controller's own (another controller drove); nothing off the noisy track."""
        self.kernel.given(0, command)
