"""Stochastic wind: mean wind, IEC turbulence, extreme operating gusts, height profile (MODEL.md §4).

The wind field is uniform in the horizontal and a function of time (and, optionally, height), so a
whole episode's wind can be drawn up front from one generator: :func:`sample_wind_series` returns the
wind at the reference height for every control period. The load then feels
``series[k] · height_factor(z_load)`` during period k, and an anemometer at the boom tip reads
``series[k] · height_factor(z_tip)`` — the true air velocity there, the tip's own motion removed.

Turbulence: along-wind u, cross-wind v and vertical w are Ornstein–Uhlenbeck processes stepped with
the exact discretisation ``x⁺ = e^(−Δt/τ)·x + σ·√(1 − e^(−2Δt/τ))·ε`` from a stationary start. IEC
61400-1 normal turbulence sets ``σ_u = I·(0.75·U + 5.6)``, ``σ_v = 0.8·σ_u``, ``σ_w = 0.5·σ_u`` and
``τ_k = L_k / U`` with Kaimal length scales. Gusts are IEC extreme-operating-gust events,
``u_g(τ) = −0.37·V_g·sin(3πτ/T)·(1 − cos(2πτ/T))`` for ``0 ≤ τ ≤ T``, starting at the arrivals of a
Poisson process.

Choices where the standard is silent (documented, settable): below 1 m/s mean speed the turbulence
is tapered linearly to zero (calm air is calm; the IEC formula would keep σ_u = 0.78 m/s at U = 0) and
the time scales use ``max(U, 1 m/s)``; gusts arrive at ``gust_rate`` (default one a minute) with
``V_g`` uniform in ``gust_amplitude`` (default 2–6 m/s), and do not overlap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = [
    "WindParams",
    "sample_wind_series",
    "turbulence_sigmas",
    "turbulence_time_scales",
    "gust_profile",
    "height_factor",
    "gust_speed",
    "draw_wind",
]


def _check(condition: bool, name: str, message: str) -> None:
    if not condition:
        raise ValueError(f"{name}: {message}")


@dataclass(frozen=True)
class WindParams:
    """Parameters of the stochastic wind.

    Args:
        mean_speed: U, mean speed at the reference height (m/s), >= 0.
        mean_direction: β, direction the wind blows toward (rad, from +x counter-clockwise).
        turbulence_intensity: I (-), >= 0; 0 switches turbulence off.
        length_scales: Kaimal integral length scales (L_u, L_v, L_w) (m), > 0.
        gusts: whether extreme operating gusts occur.
        gust_rate: mean number of gust starts per second (1/s), >= 0.
        gust_amplitude: (low, high) range of V_g (m/s), 0 <= low <= high.
        gust_duration: T of one gust (s), > 0.
        reference_height: height at which U and the turbulence are given (m), > 0.
        shear_exponent: α of the power-law profile ``(z / z_ref)^α`` (-); 0 (default) is uniform.
    """

    mean_speed: float = 10.0
    mean_direction: float = 0.0
    turbulence_intensity: float = 0.14
    length_scales: tuple[float, float, float] = (57.0, 19.0, 4.6)
    gusts: bool = True
    gust_rate: float = 1.0 / 60.0
    gust_amplitude: tuple[float, float] = (2.0, 6.0)
    gust_duration: float = 10.5
    reference_height: float = 10.0
    shear_exponent: float = 0.0

    def __post_init__(self) -> None:
        _check(math.isfinite(self.mean_speed) and self.mean_speed >= 0, "mean_speed", "must be a finite speed >= 0")
        _check(math.isfinite(self.mean_direction), "mean_direction", "must be finite")
        _check(
            math.isfinite(self.turbulence_intensity) and self.turbulence_intensity >= 0,
            "turbulence_intensity",
            "must be finite and >= 0",
        )
        _check(
            len(self.length_scales) == 3 and all(math.isfinite(v) and v > 0 for v in self.length_scales),
            "length_scales",
            "expected three finite lengths > 0",
        )
        _check(math.isfinite(self.gust_rate) and self.gust_rate >= 0, "gust_rate", "must be finite and >= 0")
        lo, hi = self.gust_amplitude
        _check(math.isfinite(hi) and 0 <= lo <= hi, "gust_amplitude", "expected 0 <= low <= high")
        _check(math.isfinite(self.gust_duration) and self.gust_duration > 0, "gust_duration", "must be > 0")
        _check(
            math.isfinite(self.reference_height) and self.reference_height > 0, "reference_height", "must be > 0"
        )
        _check(math.isfinite(self.shear_exponent) and self.shear_exponent >= 0, "shear_exponent", "must be >= 0")


@njit(cache=True, error_model="numpy")
def _sigma_u(mean_speed: float, intensity: float) -> float:
    """IEC normal turbulence σ_u (m/s), tapered to zero below 1 m/s."""
    return intensity * (0.75 * mean_speed + 5.6) * min(1.0, mean_speed / 1.0)


_SIGMA_RATIOS = (1.0, 0.8, 0.5)  # σ_u : σ_v : σ_w


def turbulence_sigmas(params: WindParams) -> np.ndarray:
    """Standard deviations (σ_u, σ_v, σ_w) of the turbulence (m/s)."""
    return _sigma_u(params.mean_speed, params.turbulence_intensity) * np.array(_SIGMA_RATIOS)


def turbulence_time_scales(params: WindParams) -> np.ndarray:
    """Correlation times (τ_u, τ_v, τ_w) = L / max(U, 1 m/s) of the turbulence (s)."""
    return np.asarray(params.length_scales, dtype=float) / max(params.mean_speed, 1.0)


@njit(cache=True, error_model="numpy")
def gust_speed(tau: float, amplitude: float, duration: float) -> float:
    """IEC extreme operating gust added to the along-wind speed (m/s) a time ``tau`` (s) into it;
    zero outside ``[0, duration]``."""
    if tau < 0.0 or tau > duration:
        return 0.0
    x = tau / duration
    return -0.37 * amplitude * math.sin(3.0 * math.pi * x) * (1.0 - math.cos(2.0 * math.pi * x))


@njit(cache=True, error_model="numpy")
def gust_profile(tau: np.ndarray, amplitude: float, duration: float) -> np.ndarray:
    """:func:`gust_speed` over an array of times (s)."""
    out = np.empty(tau.shape[0])
    for i in range(tau.shape[0]):
        out[i] = gust_speed(tau[i], amplitude, duration)
    return out


@njit(cache=True, error_model="numpy")
def _assemble(
    normals: np.ndarray,
    gaps: np.ndarray,
    unit_amplitudes: np.ndarray,
    mean_speed: float,
    direction: float,
    intensity: float,
    length_u: float,
    length_v: float,
    length_w: float,
    gust_rate: float,
    gust_low: float,
    gust_high: float,
    gust_duration: float,
    dt: float,
) -> np.ndarray:
    """The wind series from raw draws: exact OU steps for (u, v, w) from a stationary start, gusts on
    u at Poisson arrivals (their duration is dead time, so they never overlap), rotated to the world."""
    n = (normals.shape[0] - 3) // 3
    su = _sigma_u(mean_speed, intensity)
    sig = (su * _SIGMA_RATIOS[0], su * _SIGMA_RATIOS[1], su * _SIGMA_RATIOS[2])
    speed = max(mean_speed, 1.0)
    decay = (math.exp(-dt * speed / length_u), math.exp(-dt * speed / length_v), math.exp(-dt * speed / length_w))
    scale = (
        sig[0] * math.sqrt(1.0 - decay[0] ** 2),
        sig[1] * math.sqrt(1.0 - decay[1] ** 2),
        sig[2] * math.sqrt(1.0 - decay[2] ** 2),
    )
    u, v, w = sig[0] * normals[0], sig[1] * normals[1], sig[2] * normals[2]
    c, s = math.cos(direction), math.sin(direction)
    out = np.empty((n, 3))
    g = 0  # current gust
    start = gaps[0] / gust_rate if gust_rate > 0.0 else math.inf
    for k in range(n):
        t = k * dt
        while t > start + gust_duration:  # that gust is over: the next arrives after a gap
            g += 1
            start = start + gust_duration + gaps[g] / gust_rate if g < gaps.shape[0] else math.inf
        along = mean_speed + u
        if t >= start:
            along += gust_speed(t - start, gust_low + (gust_high - gust_low) * unit_amplitudes[g], gust_duration)
        out[k, 0] = along * c - v * s
        out[k, 1] = along * s + v * c
        out[k, 2] = w
        e = 3 + 3 * k
        u = decay[0] * u + scale[0] * normals[e]
        v = decay[1] * v + scale[1] * normals[e + 1]
        w = decay[2] * w + scale[2] * normals[e + 2]
    return out


@njit(cache=True, error_model="numpy")
def height_factor(z: float, reference_height: float, shear_exponent: float) -> float:
    """Power-law profile factor ``(z / z_ref)^α``; heights below 0.5 m count as 0.5 m."""
    if shear_exponent == 0.0:
        return 1.0
    return (max(z, 0.5) / reference_height) ** shear_exponent


def sample_wind_series(rng: np.random.Generator, params: WindParams, n_steps: int, dt: float) -> np.ndarray:
    """Draw an episode's wind at the reference height, one value per control period.

    Every call makes the same number of draws from ``rng`` whatever the speeds, turbulence and gust
    settings (only ``n_steps``, ``dt`` and ``gust_duration`` count), in a fixed order, so episodes stay
    reproducible and aligned across configurations.

    Args:
        rng: the generator (the env's ``np_random``).
        params: the wind parameters.
        n_steps: number of values (periods) to draw.
        dt: control period (s).

    Returns:
        (n_steps, 3) wind velocity in the world frame (m/s); row k holds over ``[k·dt, (k+1)·dt)``.
    """
    return draw_wind(
        rng, params, n_steps, dt, params.mean_speed, params.mean_direction, params.turbulence_intensity, params.gusts
    )


def draw_wind(
    rng: np.random.Generator,
    template: WindParams,
    n_steps: int,
    dt: float,
    mean_speed: float,
    mean_direction: float,
    turbulence_intensity: float,
    gusts: bool,
) -> np.ndarray:
    """:func:`sample_wind_series` with the episode's mean wind, turbulence and gust switch given apart
    from the template's other settings (the environments' reset path, which builds no dataclass).
    The arguments must already be valid (as :class:`WindParams` would check)."""
    if n_steps < 1:
        raise ValueError(f"n_steps: must be >= 1, got {n_steps}")
    n_gusts = int(n_steps * dt // template.gust_duration) + 2  # the most that fit without overlapping
    normals = rng.standard_normal(3 * n_steps + 3)  # stationary start, then one triple per step
    gaps = rng.exponential(1.0, size=n_gusts)  # unit-rate gaps, scaled by the gust rate
    unit_amplitudes = rng.random(n_gusts)
    lo, hi = template.gust_amplitude
    lu, lv, lw = template.length_scales
    rate = template.gust_rate if gusts else 0.0
    return _assemble(
        normals, gaps, unit_amplitudes, float(mean_speed), float(mean_direction), float(turbulence_intensity),
        lu, lv, lw, rate, lo, hi, template.gust_duration, dt,
    )
