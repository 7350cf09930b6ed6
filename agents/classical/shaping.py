"""Classical anti-sway input shaping (ZV, ZVD) of the paper's work cycle.

An input shaper convolves a command with a short train of impulses whose times and amplitudes cancel
the residual vibration of one mode: ZV (zero vibration) puts two impulses half a damped period apart,
ZVD (zero vibration and derivative) three, which also flattens the residual against a wrong period.
The amplitudes sum to one, so a shaped command reaches the same final value and (for a fixed shaper)
the same displacement as the unshaped one, later by the shaper's duration (T_d/2 or T_d).

:class:`ShapedReplayAgent` plays :class:`agents.classical.replay.ReplayAgent`'s commands through a causal,
online shaper tuned to the load's sway period at the current rope length. Only the model's linear
sway period enters (:func:`pendulum_period`); no state feedback, no knowledge of the wind.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from crane_env import CraneParams, LoadParams

from ..base import batched_copies, check_action, observed_load, observed_rope_length
from .replay import ReplayAgent

__all__ = [
    "SHAPER_KINDS",
    "SHAPER_PLANE",
    "OnlineShaper",
    "ShapedReplayAgent",
    "pendulum_period",
    "shaper_impulses",
    "zv_impulses",
    "zvd_impulses",
]

#: The shapers :func:`shaper_impulses` and the agent know.
SHAPER_KINDS = ("zv", "zvd")

#: The sway plane whose period tunes the agent's shaper. The radial plane's box inertia (about body y)
#: gives 5.025 s at the start pose, the tangential one 4.952 s (1.5 % apart, docs/model.md §2); three of the
#: cycle's four moves (telescope, luff, and the rope's own length change) act in the radial plane, and
#: a ZV shaper 1.5 % off its mode still leaves only ~2 % of the residual, so one period serves all joints.
SHAPER_PLANE = "radial"


def _check_period_and_damping(period: float, damping: float) -> None:
    if not (
        isinstance(period, (int, float, np.floating, np.integer)) and math.isfinite(period) and period > 0
    ):
        raise ValueError(f"period: must be a finite number > 0 (s), got {period!r}")
    if not (isinstance(damping, (int, float, np.floating, np.integer)) and 0.0 <= damping < 1.0):
        raise ValueError(f"damping: must lie in [0, 1), got {damping!r}")


def _damped_half_period_and_ratio(period: float, damping: float) -> tuple[float, float]:
    """Half the damped period T_d/2 (s) and the decay ratio K over it for the undamped ``period``."""
    _check_period_and_damping(period, damping)
    root = math.sqrt(1.0 - damping * damping)
    half = 0.5 * period / root  # T_d = T_n / √(1 − ζ²)
    k = math.exp(-damping * math.pi / root)  # amplitude ratio of the free response over T_d/2
    return half, k


def zv_impulses(period: float, damping: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The two-impulse zero-vibration (ZV) shaper.

    Args:
        period: undamped natural period T_n = 2π/ω_n of the mode to cancel (s), > 0.
        damping: its damping ratio ζ, in [0, 1).

    Returns:
        ``(times, amplitudes)``: times (s) ``[0, T_d/2]`` with ``T_d = T_n/√(1 − ζ²)``, and amplitudes
        ``[1, K]/(1 + K)`` with ``K = exp(−ζπ/√(1 − ζ²))``; non-negative, summing to 1.
    """
    half, k = _damped_half_period_and_ratio(period, damping)
    return np.array([0.0, half]), np.array([1.0, k]) / (1.0 + k)


def zvd_impulses(period: float, damping: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The three-impulse zero-vibration-and-derivative (ZVD) shaper: ZV convolved with itself.

    Args:
        period: undamped natural period T_n of the mode to cancel (s), > 0.
        damping: its damping ratio ζ, in [0, 1).

    Returns:
        ``(times, amplitudes)``: times (s) ``[0, T_d/2, T_d]`` and amplitudes ``[1, 2K, K²]/(1 + K)²``
        (``K`` as in :func:`zv_impulses`); non-negative, summing to 1.
    """
    half, k = _damped_half_period_and_ratio(period, damping)
    return np.array([0.0, half, 2.0 * half]), np.array([1.0, 2.0 * k, k * k]) / (1.0 + k) ** 2


def shaper_impulses(kind: str, period: float, damping: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``zv_impulses`` or ``zvd_impulses`` by name (``kind`` in :data:`SHAPER_KINDS`)."""
    if kind == "zv":
        return zv_impulses(period, damping)
    if kind == "zvd":
        return zvd_impulses(period, damping)
    raise ValueError(f"kind: expected one of {SHAPER_KINDS}, got {kind!r}")


def pendulum_period(
    rope_length: float, load: LoadParams, gravity: float = 9.81, plane: str = "radial"
) -> float:
    """Period (s) of the load's sway mode on a rope of length ``rope_length`` (linearised, at rest).

    The rope (length L = ρ) and the rigid box (mass m, attached a distance h above its centre of mass,
    moment of inertia J about the body axis normal to the swing plane) form a compound double
    pendulum. In the rope angle α and the box angle β:

        M = [[m L², m L h], [m L h, m h² + J]],   K = diag(m g L, m g h),   (K − ω² M) x = 0.

    Of its two modes this returns the one the boom-tip motion excites: the one with the larger
    effective modal mass for a horizontal motion of the suspension point. With a realistic attachment
    offset that is the slow (first) mode — 5.025 s radial, 4.952 s tangential for the defaults
    (ρ = 5 m, h = 1 m, docs/model.md §2) — and for h → 0 it tends to the simple pendulum 2π√(L/g) (at h = 0
    exactly the box merely spins freely). Picking by effective mass rather than "the slower one"
    matters only for h below about J/(m L) (0.27 m for the default box at 5 m), where the slow mode is
    the box rocking on its attachment and the rope barely moves.

    Args:
        rope_length: L = ρ (m), > 0.
        load: the box (mass, edges, attachment offset h).
        gravity: g (m/s²), > 0.
        plane: ``"radial"`` (boom-radial plane, rotation about body y: J = Jyy) or ``"tangential"``
            (J = Jxx), for the box in its upright start heading.
    """
    if not (
        isinstance(rope_length, (int, float, np.floating, np.integer))
        and math.isfinite(rope_length)
        and rope_length > 0
    ):
        raise ValueError(f"rope_length: must be a finite number > 0 (m), got {rope_length!r}")
    if not (
        isinstance(gravity, (int, float, np.floating, np.integer)) and math.isfinite(gravity) and gravity > 0
    ):
        raise ValueError(f"gravity: must be a finite number > 0 (m/s²), got {gravity!r}")
    if plane not in ("radial", "tangential"):
        raise ValueError(f"plane: expected 'radial' or 'tangential', got {plane!r}")
    jxx, jyy, _ = load.inertia
    inertia = float(jyy if plane == "radial" else jxx)
    return compound_period(
        float(load.mass), float(rope_length), float(load.attach_height), float(gravity), inertia
    )


@njit(cache=True)
def compound_period(
    mass: float, rope_length: float, attach_height: float, gravity: float, inertia: float
) -> float:
    """:func:`pendulum_period` of the arguments checked, compiled so that the LQR's kernel schedules
    on the same period: mass m (kg), rope length L (m), attachment offset h (m), gravity g (m/s²) and
    the box's moment of inertia J (kg·m²) about the axis normal to the swing plane; the period in s."""
    m, L, h, g = mass, rope_length, attach_height, gravity
    if h == 0.0:
        return 2.0 * math.pi * math.sqrt(L / g)
    j = inertia
    m11, m12, m22 = m * L * L, m * L * h, m * h * h + j
    k11, k22 = m * g * L, m * g * h
    # det(K − λ M) = 0 with λ = ω²: a λ² − b λ + c = 0; a = det M = m L² J > 0, both roots real, > 0
    a = m11 * m22 - m12 * m12
    b = k11 * m22 + k22 * m11
    c = k11 * k22
    root = math.sqrt(max(b * b - 4.0 * a * c, 0.0))
    lam_slow = 2.0 * c / (b + root)  # the cancellation-free form of (b − root)/(2a)
    lam_fast = (b + root) / (2.0 * a)
    # participation of each mode in a suspension-point motion: forcing vector (m L, m h) in (α, β)
    best_period, best_mass = math.nan, -1.0
    for lam in (lam_slow, lam_fast):
        # the mode shape from the second row of (K − λ M) x = 0; never zero for h > 0 and λ > 0
        x1, x2 = k22 - lam * m22, lam * m12
        gen_mass = m11 * x1 * x1 + 2.0 * m12 * x1 * x2 + m22 * x2 * x2
        eff_mass = (m * L * x1 + m * h * x2) ** 2 / gen_mass
        if eff_mass > best_mass:
            best_period, best_mass = 2.0 * math.pi / math.sqrt(lam), eff_mass
    return best_period


class OnlineShaper:
    """A causal input shaper over a stream of command vectors, retunable every step.

    Step ``k`` returns ``Σ_i A_i · u[k − round(t_i/dt)]`` (a command before the first one counts as
    zero), where ``(t_i, A_i)`` are the shaper's impulses for the period passed at that step. With a
    constant period this is exactly the discrete convolution with the impulse train. When the period
    changes while a delayed command is non-zero, a command sample is repeated (period grows) or skipped
    (period shrinks) for that impulse, so the shaped command's integral — the joint's displacement —
    differs from the unshaped one by ``A_i · u · dt`` per such step; the final value is still exact.

    Args:
        kind: ``"zv"`` or ``"zvd"``.
        control_period: dt (s), > 0; the impulse times are rounded to it.
        damping: damping ratio ζ of the mode, in [0, 1).
    """

    def __init__(self, kind: str, control_period: float, damping: float = 0.0) -> None:
        if kind not in SHAPER_KINDS:
            raise ValueError(f"kind: expected one of {SHAPER_KINDS}, got {kind!r}")
        if not (math.isfinite(control_period) and control_period > 0):
            raise ValueError(f"control_period: must be a finite number > 0 (s), got {control_period!r}")
        _check_period_and_damping(1.0, damping)
        self.kind = kind
        self.control_period = float(control_period)
        self.damping = float(damping)
        self._history: list[np.ndarray] = []

    def reset(self) -> None:
        """Forget all past commands."""
        self._history.clear()

    def delays_and_amplitudes(self, period: float) -> tuple[np.ndarray, np.ndarray]:
        """The impulse delays (whole control periods) and amplitudes for a mode of ``period`` (s)."""
        times, amps = shaper_impulses(self.kind, period, self.damping)
        # round half up (not Python's half-to-even) so equal periods always give equal delays
        return np.floor(times / self.control_period + 0.5).astype(np.int64), amps

    def step(self, command: np.ndarray, period: float) -> np.ndarray:
        """Append the unshaped ``command`` (any shape, float) and return the shaped one (float64).

        Args:
            command: this step's unshaped command.
            period: the mode's undamped period (s) to shape for at this step.
        """
        self._history.append(np.array(command, dtype=np.float64))
        k = len(self._history) - 1
        delays, amps = self.delays_and_amplitudes(period)
        out = np.zeros_like(self._history[-1])
        for d, a in zip(delays, amps):
            if k - d >= 0:  # zero before the start: the crane was at rest
                out += a * self._history[k - d]
        return out


class ShapedReplayAgent:
    """The paper's cycle (:class:`~agents.classical.replay.ReplayAgent`'s commands), ZV- or ZVD-shaped online.

    Every joint's velocity command goes through one causal :class:`OnlineShaper`, retuned each step to
    the sway period (:func:`pendulum_period`, :data:`SHAPER_PLANE`, undamped) of the observed load
    (``load_*``) at the observed rope length (``winch``), so the shaper follows the winch as it pays out. Shaping the
    *velocity* command of a rate-limited drive is standard practice for cranes: each step of the shaped
    command becomes a short acceleration pulse of the drive (a step of size a ramps in a·0.5 s), and
    since the steps are T_d/2 ≈ 2.5 s apart the pulses never overlap and the suspension acceleration is
    (nearly) the shaped pulse train. Not exactly: the rate limit is nonlinear, a smaller step's pulse is
    shorter and centred earlier. ZV's two equal halves are shifted alike (no effect); ZVD's ¼–½–¼ put
    its middle pulse ~0.06 s late, which leaves ~4 % of the residual on a linear pendulum instead of
    ~0 (``tests/test_shaping.py``). The impulse times are also rounded to the 0.1 s control period
    (0.5 % of the 5 s period: ~1 % residual for ZV).

    The shaped cycle ends later than the unshaped one by the shaper's duration (T_d/2 for ZV, T_d for
    ZVD, at the rope length then: ~3.4 s / ~6.8 s after the winch stops at 10.27 m); the agent keeps
    emitting the shaped tail after the 80 s of commands, and zero once it has run out.

    Displacement: a fixed shaper moves every joint exactly as far as the unshaped command (Σ A_i = 1).
    Tracking ρ changes the delays while the winch (and the end of the luff) is still being shaped, which
    stretches those shaped pulses (see :class:`OnlineShaper`): in the paper cycle the winch pays out
    more rope than the replay and the luff ends slightly off (see the tests for the measured amounts);
    slew and telescope, shaped while ρ is constant, end exactly on the replay's pose.

    Args:
        kind: ``"zv"`` or ``"zvd"`` (also the agent's ``name``).
        load: the load the environment carries (its sway period tunes the shaper); default box otherwise.
        crane: the crane (control period, start rope length, g); default parameters otherwise.
    """

    def __init__(
        self, kind: str = "zv", load: LoadParams | None = None, crane: CraneParams | None = None
    ) -> None:
        if kind not in SHAPER_KINDS:
            raise ValueError(f"kind: expected one of {SHAPER_KINDS}, got {kind!r}")
        self.name = kind
        self.kind = kind
        self.load = load or LoadParams()
        self.crane = crane or CraneParams()
        # the unshaped source: the replay agent itself, fed step by step, so the shaper never looks ahead
        self._source = ReplayAgent(self.crane)
        self._shaper = OnlineShaper(kind, self.crane.control_period)
        self.reset()

    batched = batched_copies  # the batch form: N copies, one per row (agents.base)

    def reset(self) -> None:
        self._source.reset()
        self._shaper.reset()

    def period(self, rope_length: float) -> float:
        """The sway period (s) the shaper is tuned to at ``rope_length`` (m)."""
        return pendulum_period(rope_length, self.load, self.crane.gravity, SHAPER_PLANE)

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Reads the observation's ``winch`` (ρ) and ``load_*`` entries; ``info`` is not used."""
        self.load = observed_load(obs)
        unshaped = self._source.act(obs, info)
        return check_action(self._shaper.step(unshaped, self.period(observed_rope_length(obs))))
