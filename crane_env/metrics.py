"""Benchmark metrics v2 (strict), docs/model.md §8, on one episode's samples: pure numpy, no environment.

The inputs are what each step's ``info`` holds, sampled every control step from the reset on:
``info["time"]`` (s), ``info["load_com"]`` (C, m, world frame, z up), ``info["sway_angle"]`` (rad),
``info["target"]`` (m), the episode's first ``info["failure"]`` and ``info["time_bound"]`` (T*, s).

Sample conventions (every metric below follows them):

* The samples are instants ``time[k]`` (the env's are ``k · 0.1 s``, the reset at t = 0 included); a
  metric "over an interval" is over the samples inside it, never interpolated between them.
* The **end** of the episode is the last sample, ``t_end = time[-1]``. Without a failure it is the
  scheduled end T_end (``episode_end``; the two must agree); a failed episode ended early, at its
  failure, so ``t_end < T_end`` is allowed then.
* The **last ``hold`` s** are the samples from the last one at or before ``t_end − hold`` to the end,
  both included: the shortest run of samples at the end that spans at least ``hold`` s. When the
  spacing divides ``hold`` that is the samples with ``time ≥ t_end − hold`` (for a 90 s episode at
  0.1 s: 80.0, 80.1, …, 90.0 s, 101 samples); when it does not, it starts just before ``t_end − hold``
  (at 0.3 s: 79.8, 80.1, …, 90.0 s, 35 samples, 10.2 s), never after it, for the samples after it span
  less than ``hold``. An episode shorter than ``hold`` gives all of it.
* Time comparisons allow :data:`TIME_EPS` (1e-6 s), far below the 0.1 s step, so the rounding of
  ``k · 0.1`` can neither drop a sample from a window nor turn a 10.0 s hold into 9.9999… s.
* "Within" a radius is ``|C − target| ≤ radius`` (the boundary counts as within).
* Settled ⇔ no failure and ``t_s ≤ T_end − hold``; on any sample grid that is: the episode lasts at
  least ``hold`` s and every sample of the last ``hold`` s (as above) is within ``tolerance``. So a hold
  of 9.9 s (entry at 80.1 s of 90 s) is not settled and one of 10.0 s (entry at 80.0 s) is; at 0.3 s,
  an entry at 80.1 s (every sample from 80.0 s on within, but 79.8 s outside) is not settled, one at
  79.8 s is.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

__all__ = [
    "COARSE_TOLERANCE",
    "FINE_TOLERANCE",
    "HOLD",
    "TIME_EPS",
    "TOLERANCE",
    "EpisodeMetrics",
    "aggregate",
    "episode_metrics",
]

#: Settle radius of the strict (v2) metrics (m).
TOLERANCE = 0.10
#: Time C must stay within :data:`TOLERANCE` at the end of the episode to count as settled (s).
HOLD = 10.0
#: Radius of the fine precision (m).
FINE_TOLERANCE = 0.05
#: Radius of the v1 ("coarse") success (m), ``agents.benchmark.SETTLE_TOLERANCE``.
COARSE_TOLERANCE = 0.20
#: Slack on time comparisons (s); samples are ``k · 0.1 s``.
TIME_EPS = 1e-6


@dataclass(frozen=True)
class EpisodeMetrics:
    """The docs/model.md §8 (v2, strict) metrics of one episode; see :func:`episode_metrics`.

    Attributes:
        settle_time: t_s (s): the earliest sample time from which on every sample to the end is within
            ``tolerance``; NaN if the last sample is outside. Computed for failed episodes too.
        settled: no failure and ``t_s ≤ T_end − hold`` (C held within ``tolerance`` for at least
            the last ``hold`` s: every sample of the module docstring's last ``hold`` s within).
        success: the v2 success, equal to ``settled``.
        settle_excess: ``t_s − T*`` (s); NaN unless settled.
        settle_ratio: ``t_s / T*`` (1); NaN unless settled.
        final_error: |C − target| at the last sample (m) (the failure time for a failed episode).
        residual_sway: the largest sway angle over the last ``hold`` s (deg).
        residual_amplitude: the residual oscillation, the largest horizontal (x–y) distance of C from its
            mean position over the last ``hold`` s (m).
        fine_precision: the fraction (0–1) of the samples of the last ``hold`` s within ``fine_tolerance``.
        max_sway: the largest sway angle over the whole episode (deg).
        coarse_success: the v1 success (``agents.benchmark.episode_metrics``): no failure and C within
            ``coarse_tolerance`` at the last sample, however late it entered.
        failure: the episode's first failure name, or None.
        time_bound: T*, the point-task bound (s).
        episode_end: T_end, the scheduled end (s).
        end_time: the last sample's time (s): T_end without a failure, the failure time with one.
    """

    settle_time: float
    settled: bool
    success: bool
    settle_excess: float
    settle_ratio: float
    final_error: float
    residual_sway: float
    residual_amplitude: float
    fine_precision: float
    max_sway: float
    coarse_success: bool
    failure: str | None
    time_bound: float
    episode_end: float
    end_time: float

    def to_dict(self) -> dict[str, Any]:
        """The fields as a flat dict of Python scalars (NaN stays a float NaN; failure None or a str)."""
        return asdict(self)


# --------------------------------------------------------------------------------------------------
# validation


def _positive(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    out = float(value)
    if not (math.isfinite(out) and out > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return out


def _array(value: Any, name: str, shape: tuple[int | None, ...]) -> np.ndarray:
    try:
        out = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {type(value).__name__}: {exc}") from exc
    if out.ndim != len(shape) or any(n is not None and n != m for n, m in zip(shape, out.shape)):
        want = tuple("N" if n is None else n for n in shape)
        raise ValueError(f"{name} must have shape {want}, got {out.shape}".replace("'", ""))
    if not np.all(np.isfinite(out)):
        index = tuple(int(i) for i in np.argwhere(~np.isfinite(out))[0])
        raise ValueError(f"{name} must be finite, got {out[index]} at index {index}")
    return out


# --------------------------------------------------------------------------------------------------
# metrics


def episode_metrics(
    time: np.ndarray | Sequence[float],
    com: np.ndarray | Sequence[Sequence[float]],
    sway: np.ndarray | Sequence[float],
    target: np.ndarray | Sequence[float],
    failure: str | None,
    time_bound: float,
    episode_end: float | None = None,
    *,
    tolerance: float = TOLERANCE,
    hold: float = HOLD,
    fine_tolerance: float = FINE_TOLERANCE,
    coarse_tolerance: float = COARSE_TOLERANCE,
) -> EpisodeMetrics:
    """The strict (v2) metrics of one episode, docs/model.md §8; sample conventions in the module docstring.

    Args:
        time: sample times (s), shape (N,), N ≥ 1, strictly increasing: every control step from the
            reset to the last step.
        com: the load's centre of mass C at those times (m), shape (N, 3), world frame (z up).
        sway: the sway angle at those times (rad, ≥ 0: rope to downward vertical), shape (N,).
        target: the target position of C (m), shape (3,).
        failure: the episode's first failure name (``info["failure"]``), or None.
        time_bound: T*, the point-task bound (s, > 0), ``info["time_bound"]``.
        episode_end: T_end, the scheduled end (s); default ``time[-1]``. Without a failure it must equal
            ``time[-1]`` (to :data:`TIME_EPS`): the samples reach the end. With one it may be later
            (the episode ended early) but not earlier.
        tolerance: settle radius (m), 0.10.
        hold: how long C must stay within ``tolerance`` at the end, and the length of the residual
            window (s), 10.
        fine_tolerance: radius of ``fine_precision`` (m), 0.05.
        coarse_tolerance: radius of the v1 ``coarse_success`` (m), 0.20.

    Returns:
        the :class:`EpisodeMetrics`.

    Raises:
        ValueError: naming the argument, for a wrong shape, a non-finite or out-of-range value, times
            not strictly increasing, or an ``episode_end`` that disagrees with the samples.
    """
    t, c, s, goal = _samples(time, com, sway, target)
    n = t.size
    if failure is not None and not (isinstance(failure, str) and failure):
        raise ValueError(f"failure must be None or a non-empty failure name, got {failure!r}")
    bound = _positive(time_bound, "time_bound")
    tol = _positive(tolerance, "tolerance")
    hold_s = _positive(hold, "hold")
    fine = _positive(fine_tolerance, "fine_tolerance")
    coarse = _positive(coarse_tolerance, "coarse_tolerance")
    t_end = float(t[-1])
    end = _episode_end(episode_end, t_end, failure)

    distance = np.linalg.norm(c - goal, axis=1)  # m
    t_s = _settle_time(t, distance, tol)
    settled = failure is None and math.isfinite(t_s) and t_s <= end - hold_s + TIME_EPS

    # the last `hold` s: from the last sample at or before t_end - hold (the first, if the episode is
    # shorter), so that the window spans the hold even where the spacing does not divide it
    start = max(0, int(np.searchsorted(t, t_end - hold_s + TIME_EPS, side="right")) - 1)
    window = np.arange(n) >= start
    xy = c[window, :2]
    residual_amplitude = float(np.max(np.linalg.norm(xy - xy.mean(axis=0), axis=1)))

    return EpisodeMetrics(
        settle_time=t_s,
        settled=settled,
        success=settled,
        settle_excess=t_s - bound if settled else math.nan,
        settle_ratio=t_s / bound if settled else math.nan,
        final_error=float(distance[-1]),
        residual_sway=float(np.degrees(np.max(s[window]))),
        residual_amplitude=residual_amplitude,
        fine_precision=float(np.count_nonzero(distance[window] <= fine) / np.count_nonzero(window)),
        max_sway=float(np.degrees(np.max(s))),
        coarse_success=failure is None and bool(distance[-1] <= coarse),
        failure=failure,
        time_bound=bound,
        episode_end=end,
        end_time=t_end,
    )


def _samples(
    time: np.ndarray | Sequence[float],
    com: np.ndarray | Sequence[Sequence[float]],
    sway: np.ndarray | Sequence[float],
    target: np.ndarray | Sequence[float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`episode_metrics`' samples as float arrays, their shapes and values checked."""
    t = _array(time, "time", (None,))
    n = t.size
    if n == 0:
        raise ValueError("time must have at least one sample, got 0")
    if n > 1 and not np.all(np.diff(t) > 0):
        k = int(np.flatnonzero(~(np.diff(t) > 0))[0])
        raise ValueError(
            f"time must be strictly increasing, got time[{k}]={t[k]} >= time[{k + 1}]={t[k + 1]}"
        )
    c = _array(com, "com", (n, 3))
    s = _array(sway, "sway", (n,))
    if np.any(s < 0):
        raise ValueError(f"sway must be >= 0 (an angle from the vertical, rad), got min {s.min()}")
    return t, c, s, _array(target, "target", (3,))


def _settle_time(t: np.ndarray, distance: np.ndarray, tolerance: float) -> float:
    """t_s (s): the earliest sample time from which every sample to the end is within ``tolerance``
    (m) of the target; NaN if the last is not."""
    outside = np.flatnonzero(distance > tolerance)
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == t.size - 1:
        return math.nan
    return float(t[outside[-1] + 1])


def _episode_end(episode_end: float | None, t_end: float, failure: str | None) -> float:
    """T_end (s): ``episode_end`` checked against the last sample's time ``t_end``, or ``t_end``."""
    if episode_end is None:
        return t_end
    if isinstance(episode_end, bool) or not isinstance(episode_end, (int, float, np.integer, np.floating)):
        raise ValueError(f"episode_end must be a real number or None, got {episode_end!r}")
    end = float(episode_end)
    if not math.isfinite(end):
        raise ValueError(f"episode_end must be finite, got {episode_end!r}")
    if failure is None and abs(end - t_end) > TIME_EPS:
        raise ValueError(
            f"episode_end={end} s but the samples end at {t_end} s without a failure: "
            "a completed episode's samples must reach its scheduled end"
        )
    if end < t_end - TIME_EPS:
        raise ValueError(f"episode_end={end} s is before the last sample at {t_end} s")
    return end


def _median(values: Sequence[float]) -> float:
    return float(np.median(values)) if len(values) else math.nan


def aggregate(metrics: Sequence[EpisodeMetrics]) -> dict[str, Any]:
    """Summary of several episodes' :class:`EpisodeMetrics` (e.g. one agent on one condition).

    Returns:
        dict with

        * ``episodes``: the number of episodes; ``successes``: how many succeeded (v2);
        * ``success_rate``: successes / episodes (0–1); ``coarse_success_rate``: the same for the v1
          ``coarse_success``;
        * ``median_settle_excess`` (s) and ``median_settle_ratio`` (1): medians over the **successful**
          episodes only (the others have none); NaN if none succeeded;
        * ``median_final_error`` (m) and ``median_residual_amplitude`` (m): medians over **all** episodes,
          failed ones included (their values are at / before the failure): leaving them out would flatter
          an agent by dropping its worst episodes;
        * ``failures``: failure name → number of episodes that failed so, sorted by name (empty if none);
          ``failed``: their total.

    Raises:
        ValueError: if ``metrics`` is empty or holds something other than :class:`EpisodeMetrics`.
    """
    items = list(metrics)
    if not items:
        raise ValueError("metrics must hold at least one EpisodeMetrics, got none")
    for i, m in enumerate(items):
        if not isinstance(m, EpisodeMetrics):
            raise ValueError(f"metrics[{i}] must be an EpisodeMetrics, got {type(m).__name__}")
    wins = [m for m in items if m.success]
    failures = Counter(m.failure for m in items if m.failure is not None)
    return {
        "episodes": len(items),
        "successes": len(wins),
        "success_rate": len(wins) / len(items),
        "coarse_success_rate": sum(m.coarse_success for m in items) / len(items),
        "median_settle_excess": _median([m.settle_excess for m in wins]),
        "median_settle_ratio": _median([m.settle_ratio for m in wins]),
        "median_final_error": _median([m.final_error for m in items]),
        "median_residual_amplitude": _median([m.residual_amplitude for m in items]),
        "failures": dict(sorted(failures.items())),
        "failed": sum(failures.values()),
    }
