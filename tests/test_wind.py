"""Stochastic wind: statistics of long runs, the gust shape, reproducibility, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_env.physics import wind
from crane_env.physics.wind import (
    WIND_PARAMS,
    WIND_STATE,
    WindParams,
    gust_profile,
    height_factor,
    sample_wind_series,
    turbulence_sigmas,
    turbulence_time_scales,
    wind_parameters,
)

DT = 0.1


def _components(series: np.ndarray, direction: float) -> np.ndarray:
    """Along-wind, cross-wind and vertical components of a world-frame series."""
    c, s = math.cos(direction), math.sin(direction)
    return np.column_stack(
        (series[:, 0] * c + series[:, 1] * s, -series[:, 0] * s + series[:, 1] * c, series[:, 2])
    )


def _acf(x: np.ndarray, lag: int) -> float:
    x = x - x.mean()
    return float(np.dot(x[:-lag], x[lag:]) / np.dot(x, x))


@pytest.fixture(scope="module")
def long_run() -> tuple[WindParams, np.ndarray]:
    params = WindParams(mean_speed=12.0, mean_direction=0.7, gusts=False)
    series = sample_wind_series(np.random.default_rng(1), params, 400_000, DT)  # 40 000 s
    return params, _components(series, params.mean_direction)


def test_iec_sigmas_and_time_scales() -> None:
    p = WindParams(mean_speed=12.0, turbulence_intensity=0.14)
    np.testing.assert_allclose(turbulence_sigmas(p), 0.14 * (0.75 * 12 + 5.6) * np.array([1, 0.8, 0.5]))
    np.testing.assert_allclose(turbulence_time_scales(p), np.array([57, 19, 4.6]) / 12)
    assert np.all(turbulence_sigmas(WindParams(mean_speed=0.0)) == 0)  # calm air is calm


def test_mean_and_standard_deviations(long_run) -> None:
    params, comp = long_run
    sigma = turbulence_sigmas(params)
    tau = turbulence_time_scales(params)
    n_eff = len(comp) * DT / (2 * tau)  # independent samples of an OU process
    assert abs(comp[:, 0].mean() - params.mean_speed) < 4 * sigma[0] / math.sqrt(n_eff[0])
    assert abs(comp[:, 1].mean()) < 4 * sigma[1] / math.sqrt(n_eff[1])
    np.testing.assert_allclose(comp.std(axis=0), sigma, rtol=0.05)


def test_autocorrelation_times(long_run) -> None:
    params, comp = long_run
    for j, tau in enumerate(turbulence_time_scales(params)):
        lag = max(1, round(tau / DT))
        # the exact discretisation keeps ρ(lag·Δt) = exp(−lag·Δt/τ)
        assert _acf(comp[:, j], lag) == pytest.approx(math.exp(-lag * DT / tau), abs=0.03)


def test_direction_fluctuates_with_the_cross_wind(long_run) -> None:
    params, comp = long_run
    direction = np.arctan2(comp[:, 1], comp[:, 0])  # relative to the mean direction
    sigma = turbulence_sigmas(params)
    assert abs(direction.mean()) < 0.01
    assert direction.std() == pytest.approx(sigma[1] / params.mean_speed, rel=0.1)


def test_gust_shape() -> None:
    """One gust on a steady wind is exactly the IEC extreme operating gust: a dip, then +0.74·V_g."""
    t = np.linspace(0, 10.5, 1051)
    g = gust_profile(t, 4.0, 10.5)
    assert g.max() == pytest.approx(0.74 * 4.0, rel=1e-6) and t[np.argmax(g)] == pytest.approx(5.25)
    assert g[: len(t) // 2].min() < -0.2 * 4.0  # a dip before the peak (and, symmetric, after it)
    assert g[0] == pytest.approx(0.0, abs=1e-12) and g[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.all(gust_profile(np.array([-1.0, 11.0]), 4.0, 10.5) == 0)

    params = WindParams(mean_speed=10.0, turbulence_intensity=0.0, gust_rate=0.05, gust_amplitude=(3.0, 3.0))
    series = sample_wind_series(np.random.default_rng(3), params, 20_000, DT)
    excess = series[:, 0] - 10.0  # direction 0: along x
    assert np.abs(series[:, 1:]).max() == 0.0
    assert excess.max() == pytest.approx(0.74 * 3.0, rel=1e-3)
    active = excess != 0
    starts = np.flatnonzero(active[1:] & ~active[:-1]) + 1
    ends = np.flatnonzero(active[:-1] & ~active[1:]) + 1
    # Poisson arrivals at 0.05/s, with each gust's 10.5 s dead time: rate 1/(20 + 10.5) per s
    expected = 2000.0 / (1 / 0.05 + 10.5)
    assert abs(len(starts) - expected) < 4 * math.sqrt(expected)
    # every gust lasts T = 10.5 s and peaks at 0.74·V_g (sampled every 0.1 s)
    for s0, s1 in zip(starts, ends[ends > starts[0]]):
        assert abs((s1 - s0) * DT - 10.5) <= DT + 1e-9
        assert excess[s0:s1].max() == pytest.approx(0.74 * 3.0, rel=2e-3)


def test_reproducible_and_seed_dependent() -> None:
    p = WindParams(mean_speed=15.0)
    a = sample_wind_series(np.random.default_rng(7), p, 900, DT)
    b = sample_wind_series(np.random.default_rng(7), p, 900, DT)
    c = sample_wind_series(np.random.default_rng(8), p, 900, DT)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    # the number of draws does not depend on the parameters: the generator ends in the same place
    r1, r2 = np.random.default_rng(7), np.random.default_rng(7)
    sample_wind_series(r1, p, 900, DT)
    sample_wind_series(r2, WindParams(mean_speed=3.0, turbulence_intensity=0.0), 900, DT)
    assert r1.random() == r2.random()


def test_height_profile() -> None:
    assert height_factor(5.0, 10.0, 0.0) == 1.0
    assert height_factor(20.0, 10.0, 0.2) == pytest.approx(2**0.2)
    assert height_factor(-3.0, 10.0, 0.2) == height_factor(0.5, 10.0, 0.2)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mean_speed": -1.0}, "mean_speed"),
        ({"turbulence_intensity": -0.1}, "turbulence_intensity"),
        ({"length_scales": (57.0, 0.0, 4.6)}, "length_scales"),
        ({"gust_rate": float("nan")}, "gust_rate"),
        ({"gust_amplitude": (5.0, 2.0)}, "gust_amplitude"),
        ({"gust_duration": 0.0}, "gust_duration"),
        ({"reference_height": 0.0}, "reference_height"),
        ({"shear_exponent": -0.2}, "shear_exponent"),
    ],
)
def test_bad_wind_params(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=f"^{field}"):
        WindParams(**kwargs)


def test_layouts_are_contiguous_and_the_offsets_derive_from_them() -> None:
    """The packed parameters and the state are Layout tables laid end to end; the WP_* and WS_*
    offsets the kernels compile in are theirs, and pack_wind fills the parameters where they say."""
    for layout in (WIND_PARAMS, WIND_STATE):
        end = 0
        for field in layout:
            assert layout.offset(field.name) == end
            end += field.width
        assert layout.size == end
    assert wind.WIND_PARAMS_SIZE == WIND_PARAMS.size == 17
    assert wind.WIND_STATE_SIZE == WIND_STATE.size == 5
    offsets = {
        "WP_MEAN": "mean_speed",
        "WP_COS": "cos_direction",
        "WP_SIN": "sin_direction",
        "WP_SIGMA": "sigma",
        "WP_DECAY": "decay",
        "WP_SCALE": "scale",
        "WP_GUST_RATE": "gust_rate",
        "WP_GUST_LOW": "gust_low",
        "WP_GUST_HIGH": "gust_high",
        "WP_GUST_DURATION": "gust_duration",
        "WP_DT": "dt",
    }
    for constant, name in offsets.items():
        assert getattr(wind, constant) == WIND_PARAMS.offset(name)
    for constant, name in {
        "WS_TURB": "turbulence",
        "WS_GUST_START": "gust_start",
        "WS_GUST_AMP": "gust_amplitude",
    }.items():
        assert getattr(wind, constant) == WIND_STATE.offset(name)

    params = WindParams(mean_speed=12.0, mean_direction=0.7)
    wp = wind_parameters(params, DT)
    assert wp.shape == (WIND_PARAMS.size,)
    assert wp[WIND_PARAMS.offset("mean_speed")] == 12.0
    assert wp[WIND_PARAMS.index("sin_direction")] == pytest.approx(math.sin(0.7))
    np.testing.assert_allclose(wp[WIND_PARAMS.slice("sigma")], turbulence_sigmas(params))
    assert wp[WIND_PARAMS.index("dt")] == DT
