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
    "ou_series",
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


def turbulence_sigmas(params: WindParams) -> np.ndarray:
    """Standard deviations (σ_u, σ_v, σ_w) of the turbulence (m/s)."""
    taper = min(1.0, params.mean_speed / 1.0)
    sigma_u = params.turbulence_intensity * (0.75 * params.mean_speed + 5.6) * taper
    return sigma_u * np.array([1.0, 0.8, 0.5])


def turbulence_time_scales(params: WindParams) -> np.ndarray:
    """Correlation times (τ_u, τ_v, τ_w) = L / max(U, 1 m/s) of the turbulence (s)."""
    return np.asarray(params.length_scales, dtype=float) / max(params.mean_speed, 1.0)


@njit(cache=True)
def ou_series(x0: np.ndarray, eps: np.ndarray, decay: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Exact Ornstein–Uhlenbeck steps: ``x[0] = x0``, ``x[k+1] = decay·x[k] + scale·eps[k]`` per column."""
    n, m = eps.shape
    out = np.empty((n, m))
    for j in range(m):
        out[0, j] = x0[j]
    for k in range(n - 1):
        for j in range(m):
            out[k + 1, j] = decay[j] * out[k, j] + scale[j] * eps[k, j]
    return out


def gust_profile(tau: np.ndarray, amplitude: float, duration: float) -> np.ndarray:
    """IEC extreme operating gust, added to the along-wind speed (m/s); zero outside [0, duration]."""
    tau = np.asarray(tau, dtype=float)
    x = np.clip(tau / duration, 0.0, 1.0)
    shape = -0.37 * amplitude * np.sin(3 * np.pi * x) * (1 - np.cos(2 * np.pi * x))
    return np.where((tau >= 0) & (tau <= duration), shape, 0.0)


@njit(cache=True)
def height_factor(z: float, reference_height: float, shear_exponent: float) -> float:
    """Power-law profile factor ``(z / z_ref)^α``; heights below 0.5 m count as 0.5 m."""
    if shear_exponent == 0.0:
        return 1.0
    return (max(z, 0.5) / reference_height) ** shear_exponent


def sample_wind_series(rng: np.random.Generator, params: WindParams, n_steps: int, dt: float) -> np.ndarray:
    """Draw an episode's wind at the reference height, one value per control period.

    Every call makes the same number of draws from ``rng`` whatever the parameters, in a fixed
    order, so episodes stay reproducible and aligned across configurations.

    Args:
        rng: the generator (the env's ``np_random``).
        params: the wind parameters.
        n_steps: number of values (periods) to draw.
        dt: control period (s).

    Returns:
        (n_steps, 3) wind velocity in the world frame (m/s); row k holds over ``[k·dt, (k+1)·dt)``.
    """
    if n_steps < 1:
        raise ValueError(f"n_steps: must be >= 1, got {n_steps}")
    x0 = rng.standard_normal(3)
    eps = rng.standard_normal((n_steps, 3))
    duration = n_steps * dt
    n_gusts = int(math.ceil(duration * max(params.gust_rate, 1e-12) * 3 + 5)) if params.gusts else 0
    gaps = rng.exponential(1.0, size=n_gusts)  # unit-rate gaps, scaled below
    unit_amps = rng.random(n_gusts)

    sigma = turbulence_sigmas(params)
    decay = np.exp(-dt / turbulence_time_scales(params))
    turb = ou_series(sigma * x0, eps, decay, sigma * np.sqrt(1.0 - decay**2))

    t = np.arange(n_steps) * dt
    along = params.mean_speed + turb[:, 0]
    if params.gusts and params.gust_rate > 0:
        lo, hi = params.gust_amplitude
        start = 0.0
        for gap, unit in zip(gaps, unit_amps):
            start += gap / params.gust_rate
            if start >= duration:
                break
            along = along + gust_profile(t - start, lo + (hi - lo) * unit, params.gust_duration)
            start += params.gust_duration  # gusts do not overlap
    c, s = math.cos(params.mean_direction), math.sin(params.mean_direction)
    out = np.empty((n_steps, 3))
    out[:, 0] = along * c - turb[:, 1] * s
    out[:, 1] = along * s + turb[:, 1] * c
    out[:, 2] = turb[:, 2]
    return out
