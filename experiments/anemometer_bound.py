"""How much of the noisy track's anemometer lag a filter could undo: a bound, computed, not simulated.

The noisy track's anemometer (docs/model.md §9, :mod:`crane_env.envs.sensors`) reads the mean of the
tip's wind over the last 1 s (10 control periods) plus white noise σ 0.5 m/s. The LQR feeds the
reading forward as if it were the wind now (``agents/classical/lqr.py``). Each horizontal turbulence component
is an Ornstein–Uhlenbeck process (docs/model.md §4: σ_u = I·(0.75·U + 5.6), σ_v = 0.8·σ_u, τ_k = L_k/U),
so the best any filter can do with the readings alone is the steady-state Kalman filter on the
process's last ``window`` values with the reading as their mean plus noise. This script prints, per
mean speed and component, the RMS error of the current wind:

* ``lag``: the 1 s mean against the wind now, without noise;
* ``reading``: the reading as the LQR uses it (lag and noise);
* ``filtered``: the Kalman filter's, the least any linear estimate from the readings can reach (for
  a Gaussian process, the least of any estimate).

Gusts (smooth, 10.5 s long) are left out: a filter could extrapolate them, but they are rare (one a
minute on average). No episode is run and no seed is drawn.

    python experiments/anemometer_bound.py [--speeds 5,10,15,20,25]
"""

from __future__ import annotations

import math
import sys
from typing import NamedTuple

import numpy as np
import scipy.linalg

from agents.cli_errors import CliParser
from crane_env.envs.sensors import SensorParams
from crane_env.physics.params import CraneParams
from crane_env.physics.wind import WindParams, turbulence_sigmas, turbulence_time_scales

__all__ = ["AnemometerErrors", "anemometer_errors", "main"]


class AnemometerErrors(NamedTuple):
    """RMS errors (m/s) of the current wind component from the anemometer (module docstring)."""

    lag: float
    reading: float
    filtered: float


def _ou_model(sigma: float, tau: float, window: int, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, Q, H) of the OU process's last ``window`` values (newest first) and the reading's mean."""
    decay = math.exp(-dt / tau)
    a = np.zeros((window, window))
    a[0, 0] = decay
    a[1:, :-1] = np.eye(window - 1)
    q = np.zeros((window, window))
    q[0, 0] = sigma * sigma * (1.0 - decay * decay)
    h = np.full((1, window), 1.0 / window)
    return a, q, h


def anemometer_errors(sigma: float, tau: float, window: int, noise: float, dt: float) -> AnemometerErrors:
    """The RMS errors of the current value of an OU process (σ ``sigma`` m/s, time scale ``tau`` s)
    read as its mean over the last ``window`` periods of ``dt`` s plus white noise σ ``noise`` m/s."""
    if not (sigma > 0 and tau > 0 and window >= 1 and noise >= 0 and dt > 0):
        raise ValueError(
            f"anemometer_errors: expected sigma, tau, dt > 0, window >= 1, noise >= 0, got "
            f"{sigma!r}, {tau!r}, {window!r}, {noise!r}, {dt!r}"
        )
    a, q, h = _ou_model(sigma, tau, window, dt)
    # the stationary covariance of the last `window` values, and the error w_now − reading's mean
    lags = np.arange(window)
    cov = sigma * sigma * math.exp(-dt / tau) ** np.abs(lags[:, None] - lags[None, :])
    now_minus_mean = -h[0].copy()
    now_minus_mean[0] += 1.0
    lag_var = float(now_minus_mean @ cov @ now_minus_mean)
    r = max(noise * noise, 1e-12)  # a floor: the Riccati equation needs r > 0
    prior = scipy.linalg.solve_discrete_are(a.T, h.T, q + 1e-12 * np.eye(window), np.array([[r]]))
    gain = prior @ h.T / float((h @ prior @ h.T)[0, 0] + r)
    posterior = prior - gain @ h @ prior
    return AnemometerErrors(
        lag=math.sqrt(max(lag_var, 0.0)),
        reading=math.sqrt(max(lag_var, 0.0) + noise * noise),
        filtered=math.sqrt(max(float(posterior[0, 0]), 0.0)),
    )


def main(argv: list[str] | None = None) -> int:
    parser = CliParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--speeds", default="5,10,15,20,25", help="mean wind speeds (m/s), comma-separated")
    args = parser.parse_args(argv)
    try:
        speeds = [float(v) for v in args.speeds.split(",")]
    except ValueError:
        parser.error(f"--speeds: expected comma-separated numbers, got {args.speeds!r}")
    if not speeds or not all(math.isfinite(u) and u > 0 for u in speeds):
        parser.error(f"--speeds: expected mean speeds > 0, got {args.speeds!r}")
    dt = CraneParams().control_period
    sensors = SensorParams()
    _, window, _ = sensors.steps(dt)
    print(
        f"The anemometer's error of the wind now: {window} periods' mean + σ {sensors.anemometer_sigma} m/s "
        "(RMS, m/s)\n"
    )
    print("| U | component | σ | τ | lag | reading | filtered | filtered / reading |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for speed in speeds:
        wind = WindParams(mean_speed=speed)
        sigmas, taus = turbulence_sigmas(wind), turbulence_time_scales(wind)
        for k, name in enumerate(("along (u)", "across (v)")):
            e = anemometer_errors(float(sigmas[k]), float(taus[k]), window, sensors.anemometer_sigma, dt)
            print(
                f"| {speed:g} m/s | {name} | {sigmas[k]:.2f} m/s | {taus[k]:.2f} s | {e.lag:.2f} "
                f"| {e.reading:.2f} | {e.filtered:.2f} | {e.filtered / e.reading:.2f} |"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
