"""Stochastic wind: statistics of long runs, the gust shape, reproducibility, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_env.physics import wind
from crane_env.physics.prng import seed_streams
from crane_env.physics.wind import (
    N_STREAMS,
    WIND_PARAMS,
    WIND_STATE,
    WIND_STATE_SIZE,
    WS_GUST_AMP,
    WS_GUST_START,
    WindParams,
    gust_profile,
    height_factor,
    pack_wind,
    sample_wind_series,
    turbulence_sigmas,
    turbulence_time_scales,
    wind_advance,
    wind_parameters,
    wind_series,
    wind_start,
)

DT = 0.1
# deepest dip of the IEC gust per unit V_g: 0.37·max sin(3πx)(1 − cos 2πx), at x = 0.23406
DIP = 0.37 * 0.7244860247099319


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
    # a dip of 0.268·V_g 2.46 s in (and, symmetric, before the end)
    first = g[: len(t) // 2]
    assert first.min() == pytest.approx(-DIP * 4.0, rel=1e-4) and t[np.argmin(first)] == pytest.approx(
        2.46, abs=0.01
    )
    assert g[0] == pytest.approx(0.0, abs=1e-12) and g[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.all(gust_profile(np.array([-1.0, 11.0]), 4.0, 10.5) == 0)

    # in a run: the gusts-on minus the gusts-off series of the same streams is the gusts alone (the
    # turbulence is the same draw), V_g = 2·σ_u exactly
    params = WindParams(mean_speed=10.0, gust_rate=0.05, gust_factor=(2.0, 2.0))
    v_g = 2.0 * turbulence_sigmas(params)[0]
    on, off = _with_and_without_gusts(params, 20_000, seed=3)
    excess = on[:, 0] - off[:, 0]  # direction 0: along x
    np.testing.assert_array_equal(on[:, 1:], off[:, 1:])  # gusts are along-wind only
    assert excess.max() == pytest.approx(0.74 * v_g, rel=1e-3)
    active = excess != 0
    starts = np.flatnonzero(active[1:] & ~active[:-1]) + 1
    ends = np.flatnonzero(active[:-1] & ~active[1:]) + 1
    # Poisson arrivals at 0.05/s, with each gust's 10.5 s dead time: rate 1/(20 + 10.5) per s
    expected = 2000.0 / (1 / 0.05 + 10.5)
    assert abs(len(starts) - expected) < 4 * math.sqrt(expected)
    # every gust lasts T = 10.5 s, peaks at 0.74·V_g and dips to 0.268·V_g (sampled every 0.1 s)
    for s0, s1 in zip(starts, ends[ends > starts[0]]):
        assert abs((s1 - s0) * DT - 10.5) <= DT + 1e-9
        assert excess[s0:s1].max() == pytest.approx(0.74 * v_g, rel=2e-3)
        assert excess[s0:s1].min() == pytest.approx(-DIP * v_g, rel=2e-3)


def _with_and_without_gusts(params: WindParams, n_steps: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The series of ``params`` and of the same wind with gusts off, from the same streams."""
    streams = seed_streams(np.random.default_rng(seed), N_STREAMS)
    no_gusts = WindParams(**{**params.__dict__, "gusts": False})
    on = wind_series(wind_parameters(params, DT), streams.copy(), n_steps)
    return on, wind_series(wind_parameters(no_gusts, DT), streams.copy(), n_steps)


def _drawn_gusts(params: WindParams, n: int, seed: int) -> np.ndarray:
    """V_g (m/s) of the first ``n`` gusts the process schedules (the kernel's own draws)."""
    wp = wind_parameters(params, DT)
    streams = seed_streams(np.random.default_rng(seed), N_STREAMS)
    ws = np.zeros(WIND_STATE_SIZE)
    wind_start(wp, ws, streams)
    out = np.empty(n)
    for i in range(n):
        out[i] = ws[WS_GUST_AMP]
        wind_advance(wp, ws, streams, ws[WS_GUST_START] + params.gust_duration + 1e-6)  # the next gust
    return out


@pytest.mark.parametrize("intensity", [0.14, 1.0])
def test_calm_air_stays_calm_with_gusts_on(intensity: float) -> None:
    """At U = 0 the wind is exactly zero: the gusts vanish with the (tapered) turbulence."""
    params = WindParams(mean_speed=0.0, turbulence_intensity=intensity, gust_rate=0.2)
    assert np.all(_drawn_gusts(params, 200, seed=4) == 0)
    series = sample_wind_series(np.random.default_rng(4), params, 100_000, DT)  # 10 000 s, ~650 gusts
    assert np.all(series == 0)


@pytest.mark.parametrize("mean_speed", [0.5, 1.0, 1.5])
@pytest.mark.parametrize(
    ("intensity", "factor"),
    [(0.0, None), (0.14, None), (0.3, None), (0.5, (3.3, 3.3)), (1.0, None)],  # None: the default
)
def test_the_gust_dip_never_reverses_the_mean_wind(
    mean_speed: float, intensity: float, factor: tuple[float, float] | None
) -> None:
    """Mean plus gust stays >= 0 in light air, even where σ_u·factor asks for a gust whose dip (0.268·V_g)
    would exceed U: V_g is then limited to U / 0.268, so the dip just reaches calm."""
    params = WindParams(mean_speed=mean_speed, turbulence_intensity=intensity, gust_rate=0.2)
    if factor is not None:
        params = WindParams(**{**params.__dict__, "gust_factor": factor})
    on, off = _with_and_without_gusts(params, 50_000, seed=6)  # 5 000 s, ~300 gusts
    gust = on[:, 0] - off[:, 0]  # direction 0: along x
    assert np.all(mean_speed + gust >= 0)
    if intensity == 0:  # turbulence off: no gusts either, the wind is the steady mean
        assert np.all(on == off) and np.all(on[:, 0] == mean_speed)
        return
    assert gust.max() > 0.5 * mean_speed  # there are gusts
    # every drawn gust, through its whole shape
    v_g = _drawn_gusts(params, 300, seed=6)
    assert v_g.max() <= mean_speed / DIP * (1 + 1e-12)
    tau = np.linspace(0.0, params.gust_duration, 10_501)
    for v in np.unique(v_g):
        assert np.all(mean_speed + gust_profile(tau, v, params.gust_duration) >= 0)
    capped = params.gust_factor[0] * turbulence_sigmas(params)[0] * DIP > mean_speed
    if capped:  # the limit is not over-cautious: the dip reaches calm
        assert np.all(v_g == pytest.approx(mean_speed / DIP, rel=1e-12))
        assert (mean_speed + gust).min() < 0.01 * mean_speed


def test_gust_size_scales_with_sigma_u() -> None:
    """V_g / σ_u is uniform on gust_factor (default 1.1–3.3, the top IEC's 3.3·σ_1): the same draws at
    every mean speed and intensity, so gusts grow with the turbulence and the mean wind."""
    n = 4000
    ratios = []
    for u, i in [(0.8, 0.14), (3.0, 0.14), (10.0, 0.14), (20.0, 0.14), (10.0, 0.25)]:
        params = WindParams(mean_speed=u, turbulence_intensity=i)
        sigma_u = turbulence_sigmas(params)[0]
        ratios.append(_drawn_gusts(params, n, seed=9) / sigma_u)
    for r in ratios[1:]:
        np.testing.assert_allclose(r, ratios[0], rtol=1e-12)
    r = ratios[0]
    assert r.min() >= 1.1 and r.max() <= 3.3
    assert r.min() < 1.11 and r.max() > 3.29
    assert abs(r.mean() - 2.2) < 4 * (2.2 / math.sqrt(12)) / math.sqrt(n)
    assert abs(np.mean(r < 1.1 + 0.25 * 2.2) - 0.25) < 4 * math.sqrt(0.25 * 0.75 / n)
    # at 10 m/s and I = 0.14 (σ_u = 1.83 m/s) this is V_g ≈ 2.0–6.1 m/s
    assert _drawn_gusts(WindParams(), n, seed=9).max() == pytest.approx(3.3 * 0.14 * 13.1, rel=1e-3)


def test_pack_wind_takes_the_gust_range_in_multiples_of_sigma_u() -> None:
    """The caller's positional contract (envs/episode.py): gust_low, gust_high are multiples of σ_u;
    the packed range is in m/s, limited to U / 0.268."""
    p = WindParams(mean_speed=12.0, mean_direction=0.3, gust_factor=(1.5, 2.5))
    lu, lv, lw = p.length_scales
    packed = pack_wind(12.0, 0.3, 0.14, lu, lv, lw, p.gust_rate, 1.5, 2.5, p.gust_duration, DT)
    np.testing.assert_array_equal(packed, wind_parameters(p, DT))
    sigma_u = turbulence_sigmas(p)[0]
    assert packed[WIND_PARAMS.index("gust_low")] == pytest.approx(1.5 * sigma_u)
    assert packed[WIND_PARAMS.index("gust_high")] == pytest.approx(2.5 * sigma_u)
    assert wind.gust_range(p) == (
        packed[WIND_PARAMS.index("gust_low")],
        packed[WIND_PARAMS.index("gust_high")],
    )
    light = pack_wind(0.5, 0.0, 1.0, lu, lv, lw, p.gust_rate, 1.5, 2.5, p.gust_duration, DT)
    assert (
        light[WIND_PARAMS.index("gust_low")]
        == light[WIND_PARAMS.index("gust_high")]
        == pytest.approx(0.5 / DIP)
    )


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
        ({"gust_factor": (5.0, 2.0)}, "gust_factor"),
        ({"gust_factor": (-1.0, 2.0)}, "gust_factor"),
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
