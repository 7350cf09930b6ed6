"""Benchmark of CraneWind-v0 agents on the paper scenario (MODEL.md §8).

Every agent runs the paper's task (``scenario="paper"``: the paper's start pose, target = where the
load hangs at rest below the end pose of the paper's cycle) under the **same** wind draws::

    python -m agents.benchmark --agents replay,zv,zvd,ppo,sac --episodes 20 --seed 0 --out results/

Conditions (:data:`CONDITIONS`):

* ``steady_x_0``, ``steady_x_10``, ``steady_x_20``, ``steady_y_0``, ``steady_y_10``, ``steady_y_20``:
  steady wind of 0, 10 or 20 m/s blowing toward +x (``wind_direction=0``) or +y (π/2), no turbulence,
  no gusts. The environment is then deterministic (as are the agents, by the interface), so these run
  ``--steady-episodes`` episodes (default 1; seeds ``seed + i``) — more would repeat the same numbers.
  ``steady_x_0`` and ``steady_y_0`` are the same calm episode, kept under both names so each group
  has its full 0/10/20 m/s row.
* ``stochastic``: mean speed uniform in 0–20 m/s, uniform direction, IEC turbulence (I = 0.14) and
  extreme operating gusts; ``--episodes`` episodes with ``env.reset(seed=seed + i)``, so every agent
  meets exactly the same wind in episode i.

Metrics per episode (on the 0.1 s samples, the reset at t = 0 included; :func:`episode_metrics`):

* final error (m): |C − target| at the last sample (the episode's end; the failure time if it failed);
* residual sway (deg): the largest sway angle over the last 10 s of the recording (t ≥ t_end − 10 s);
* residual amplitude (m): the largest horizontal (x–y) distance of C from its mean over the same window;
* settle time (s): the time of the first sample from which on C stays within 0.2 m of the target up to
  the end of the episode. **Not settled → NaN**: if the last sample is outside 0.2 m, or the episode
  ended early by a failure (it did not stay to the end). NaN settle times are left out of the settle
  time's mean/median/IQR (the table says how many settled) and count against the success rate;
* max sway (deg): the largest sway angle over the whole episode;
* success: settled and ``info["failure"]`` was None at every step.

Aggregates per agent × condition (:func:`summarise`): mean, standard deviation (population, ddof = 0),
median and quartiles of each metric over its finite values, and the success rate.

The bound (:func:`minimum_time_bound`): the least time in which the joint speed and acceleration limits
let the boom go from the start pose to the target pose, sway ignored — per joint the time-optimal
rest-to-rest trapezoid (or triangle) for its distance with ``v_max`` and ``a_max = v_max / ramp``,
joints moving simultaneously, so the maximum over the joints. The slew is unlimited, so its distance
is taken the short way round (wrapped to [0, π]). This is a continuous-time bound: the environment's
0.1 s control period can only add to it.

Outputs in ``--out``: ``results.csv`` (one row per episode), ``summary.json``, ``summary.md`` and,
unless ``--no-plots``, ``sway.png``, ``path.png`` and ``settle_time.png``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from crane_env.envs.crane_wind import CraneWindEnv

from .base import Agent

__all__ = [
    "CONDITIONS",
    "Bound",
    "Condition",
    "EpisodeResult",
    "episode_metrics",
    "evaluate",
    "final_error",
    "format_markdown",
    "load_agents",
    "main",
    "make_plots",
    "max_sway",
    "minimum_time_bound",
    "paper_bound",
    "residual_amplitude",
    "residual_sway",
    "residual_window",
    "rest_to_rest_time",
    "run_episode",
    "settle_time",
    "summarise",
    "write_outputs",
]

#: C counts as settled within this distance of the target (m).
SETTLE_TOLERANCE = 0.2
#: Length of the residual window at the end of an episode (s).
RESIDUAL_WINDOW = 10.0
#: Metrics aggregated per agent × condition, with their units.
METRICS: dict[str, str] = {
    "final_error": "m",
    "residual_sway": "deg",
    "residual_amplitude": "m",
    "settle_time": "s",
    "max_sway": "deg",
}
_EPS_T = 1e-6  # s; tolerance on sample times (they are step · 0.1 s)


# --------------------------------------------------------------------------------------------------
# conditions


@dataclass(frozen=True)
class Condition:
    """One wind condition of the benchmark.

    Attributes:
        name: identifier (``steady_x_20``, ``stochastic``, ...).
        group: ``steady_x``, ``steady_y`` or ``stochastic`` (one markdown table each).
        label: human-readable description.
        options: the ``env.reset(options=...)`` overrides of this condition.
        stochastic: whether episodes differ by seed (run ``--episodes`` of them) or are deterministic.
    """

    name: str
    group: str
    label: str
    options: Mapping[str, Any]
    stochastic: bool


def _paper_conditions() -> dict[str, Condition]:
    out: dict[str, Condition] = {}
    for axis, direction in (("x", 0.0), ("y", math.pi / 2)):
        for speed in (0, 10, 20):
            name = f"steady_{axis}_{speed}"
            out[name] = Condition(
                name=name,
                group=f"steady_{axis}",
                label=f"steady {speed} m/s along {axis}",
                options={
                    "wind_speed": float(speed),
                    "wind_direction": direction,
                    "turbulence_intensity": 0.0,
                    "gusts": False,
                },
                stochastic=False,
            )
    out["stochastic"] = Condition(
        name="stochastic",
        group="stochastic",
        label="stochastic: 0-20 m/s, random direction, turbulence 0.14, gusts",
        options={
            "wind_speed": (0.0, 20.0),
            "wind_direction": None,
            "turbulence_intensity": 0.14,
            "gusts": True,
        },
        stochastic=True,
    )
    return out


#: The benchmark's conditions by name, in table order.
CONDITIONS: dict[str, Condition] = _paper_conditions()
_GROUPS = {"steady": [n for n in CONDITIONS if n.startswith("steady_")]} | {
    g: [n for n, c in CONDITIONS.items() if c.group == g] for g in ("steady_x", "steady_y")
}


def resolve_conditions(spec: str | Iterable[str | Condition] | None) -> list[Condition]:
    """Conditions from names (a comma list or an iterable; ``steady``, ``steady_x``, ``steady_y`` name
    groups) or :class:`Condition` objects; None gives all. Raises ValueError on an unknown name."""
    if spec is None:
        return list(CONDITIONS.values())
    items = [s.strip() for s in spec.split(",")] if isinstance(spec, str) else list(spec)
    out: list[Condition] = []
    for item in items:
        if isinstance(item, Condition):
            chosen = [item]
        elif item in CONDITIONS:
            chosen = [CONDITIONS[item]]
        elif item in _GROUPS:
            chosen = [CONDITIONS[n] for n in _GROUPS[item]]
        elif item == "":
            continue
        else:
            known = ", ".join([*CONDITIONS, *_GROUPS])
            raise ValueError(f"unknown condition {item!r}; known conditions and groups: {known}")
        out.extend(c for c in chosen if c.name not in {o.name for o in out})
    if not out:
        raise ValueError("no conditions given")
    return out


# --------------------------------------------------------------------------------------------------
# metrics on a trajectory


def settle_time(t: np.ndarray, distance: np.ndarray, tolerance: float = SETTLE_TOLERANCE) -> float:
    """The time (s) of the first sample from which on ``distance`` stays ≤ ``tolerance`` to the end.

    Args:
        t: sample times (s), increasing.
        distance: |C − target| at those times (m).
        tolerance: settle radius (m).

    Returns:
        ``t[k]`` for the smallest k with ``distance[k:] <= tolerance``; NaN if the last sample is
        outside (never settled).
    """
    t = np.asarray(t, dtype=float)
    d = np.asarray(distance, dtype=float)
    if d.size == 0:
        return math.nan
    outside = np.flatnonzero(~(d <= tolerance))  # NaN distances count as outside
    if outside.size == 0:
        return float(t[0])
    last = int(outside[-1])
    return math.nan if last == d.size - 1 else float(t[last + 1])


def residual_window(t: np.ndarray, window: float = RESIDUAL_WINDOW) -> np.ndarray:
    """Boolean mask of the samples in the last ``window`` seconds (t ≥ t_end − window, t_end included)."""
    t = np.asarray(t, dtype=float)
    return t >= t[-1] - window - _EPS_T


def residual_sway(t: np.ndarray, sway: np.ndarray, window: float = RESIDUAL_WINDOW) -> float:
    """The largest sway angle over the last ``window`` s (deg), from sway angles in rad."""
    return float(np.degrees(np.max(np.asarray(sway, dtype=float)[residual_window(t, window)])))


def residual_amplitude(t: np.ndarray, com: np.ndarray, window: float = RESIDUAL_WINDOW) -> float:
    """The largest horizontal distance (m) of C from its mean over the last ``window`` s.

    Args:
        t: sample times (s).
        com: positions of C (m), shape (N, 3) or (N, 2); only x and y are used.
    """
    xy = np.asarray(com, dtype=float)[residual_window(t, window), :2]
    return float(np.max(np.linalg.norm(xy - xy.mean(axis=0), axis=1)))


def final_error(com: np.ndarray, target: np.ndarray) -> float:
    """|C − target| at the last sample (m)."""
    return float(np.linalg.norm(np.asarray(com, dtype=float)[-1] - np.asarray(target, dtype=float)))


def max_sway(sway: np.ndarray) -> float:
    """The largest sway angle of the whole episode (deg), from sway angles in rad."""
    return float(np.degrees(np.max(np.asarray(sway, dtype=float))))


def episode_metrics(
    t: np.ndarray,
    com: np.ndarray,
    sway: np.ndarray,
    target: np.ndarray,
    failure: str | None = None,
    tolerance: float = SETTLE_TOLERANCE,
    window: float = RESIDUAL_WINDOW,
) -> dict[str, Any]:
    """All MODEL.md §8 metrics of one trajectory.

    Args:
        t: sample times (s); com: C (m), (N, 3); sway: sway angle (rad), (N,); target: (3,) (m).
        failure: the failure that ended the episode, or None.
        tolerance: settle radius (m); window: residual window (s).

    Returns:
        dict with ``final_error`` (m), ``residual_sway`` (deg), ``residual_amplitude`` (m),
        ``settle_time`` (s, NaN if not settled or failed), ``max_sway`` (deg), ``settled``, ``success``.
    """
    com = np.asarray(com, dtype=float)
    distance = np.linalg.norm(com - np.asarray(target, dtype=float), axis=1)
    settle = settle_time(t, distance, tolerance) if failure is None else math.nan
    settled = bool(np.isfinite(settle))
    return {
        "final_error": final_error(com, target),
        "residual_sway": residual_sway(t, sway, window),
        "residual_amplitude": residual_amplitude(t, com, window),
        "settle_time": settle,
        "max_sway": max_sway(sway),
        "settled": settled,
        "success": settled and failure is None,
    }


# --------------------------------------------------------------------------------------------------
# the minimum-time bound


def rest_to_rest_time(distance: float, v_max: float, a_max: float) -> float:
    """Least time (s) to move ``distance`` from rest to rest with |v| ≤ v_max and |a| ≤ a_max.

    Trapezoid ``d / v_max + v_max / a_max`` when top speed is reached (d ≥ v_max² / a_max), else the
    triangle ``2 √(d / a_max)``.
    """
    d = abs(float(distance))
    if not (v_max > 0 and a_max > 0):
        raise ValueError(f"v_max and a_max must be > 0, got {v_max!r}, {a_max!r}")
    if d >= v_max * v_max / a_max:
        return d / v_max + v_max / a_max
    return 2.0 * math.sqrt(d / a_max)


@dataclass(frozen=True)
class Bound:
    """The minimum-time bound of one move.

    Attributes:
        time: the bound (s), the largest of ``joint_times``.
        joint_times: per joint (slew, telescope, luff, winch) rest-to-rest time (s).
        distances: per joint distance (rad, m, rad, m); the slew's the short way round if wrapped.
        limiting_joints: the joints whose time equals the bound (to 1 ms).
        start_pose, target_pose: the poses (φ rad, r m, θ rad, ρ m).
    """

    time: float
    joint_times: tuple[float, float, float, float]
    distances: tuple[float, float, float, float]
    limiting_joints: tuple[str, ...]
    start_pose: tuple[float, float, float, float]
    target_pose: tuple[float, float, float, float]

    def as_dict(self) -> dict[str, Any]:
        from crane_env import JOINT_NAMES

        return {
            "time_s": self.time,
            "limiting_joints": list(self.limiting_joints),
            "joints": {
                name: {"distance": d, "time_s": tj, "start": s, "target": g}
                for name, d, tj, s, g in zip(
                    JOINT_NAMES, self.distances, self.joint_times, self.start_pose, self.target_pose
                )
            },
        }


def minimum_time_bound(
    start_pose: Sequence[float] | np.ndarray,
    target_pose: Sequence[float] | np.ndarray,
    max_speeds: Sequence[float] | np.ndarray,
    max_accelerations: Sequence[float] | np.ndarray,
    wrap_slew: bool = True,
) -> Bound:
    """The least time (s) in which the joints can go from ``start_pose`` to ``target_pose`` at rest.

    Args:
        start_pose, target_pose: (φ rad, r m, θ rad, ρ m).
        max_speeds: top speeds (rad/s, m/s, rad/s, m/s); max_accelerations: (rad/s², m/s², ...).
        wrap_slew: take the slew the short way round (φ is unlimited, so the poses φ and φ ± 2π agree).
    """
    from crane_env import JOINT_NAMES

    q0 = np.asarray(start_pose, dtype=float)
    q1 = np.asarray(target_pose, dtype=float)
    dist = np.abs(q1 - q0)
    if wrap_slew:
        dist[0] = abs((q1[0] - q0[0] + math.pi) % (2 * math.pi) - math.pi)
    times = tuple(rest_to_rest_time(d, v, a) for d, v, a in zip(dist, max_speeds, max_accelerations))
    total = max(times)
    limiting = tuple(n for n, tj in zip(JOINT_NAMES, times) if tj >= total - 1e-3)
    return Bound(
        float(total),
        tuple(float(x) for x in times),  # type: ignore[arg-type]
        tuple(float(x) for x in dist),  # type: ignore[arg-type]
        limiting,
        tuple(float(x) for x in q0),  # type: ignore[arg-type]
        tuple(float(x) for x in q1),  # type: ignore[arg-type]
    )


def paper_bound(env_kwargs: Mapping[str, Any] | None = None, wrap_slew: bool = True) -> Bound:
    """:func:`minimum_time_bound` of the paper scenario, with the poses and limits from the env."""
    import gymnasium as gym

    import crane_env  # noqa: F401  (registers CraneWind-v0)

    kwargs = {"scenario": "paper", **dict(env_kwargs or {})}
    env = gym.make("CraneWind-v0", **kwargs)
    try:
        env.reset(seed=0)
        base = env.unwrapped
        assert isinstance(base, CraneWindEnv)
        ep = base.episode
        crane = base.options.crane_params
        return minimum_time_bound(
            ep.start_pose, ep.target_pose, crane.max_speeds, crane.max_accelerations, wrap_slew
        )
    finally:
        env.close()


# --------------------------------------------------------------------------------------------------
# episodes


@dataclass
class EpisodeResult:
    """One agent's episode: identification, metrics (MODEL.md §8) and the time series for the plots.

    Attributes:
        agent, condition, episode, seed: which run (``env.reset(seed=seed)``).
        wind_speed (m/s), wind_direction (rad, blowing toward): the mean wind the episode drew.
        final_error (m), residual_sway (deg), residual_amplitude (m), settle_time (s; NaN: not
        settled), max_sway (deg), settled, success: see :func:`episode_metrics`.
        failure: the failure name (``"sway"``, ``"ground"``, ...) or None.
        steps: control steps taken; duration: simulated time at the end (s); episode_return: sum of rewards.
        time (s, (N,)), com (m, (N, 3)), sway (rad, (N,)), target (m, (3,)): samples from the reset on.
    """

    agent: str
    condition: str
    episode: int
    seed: int
    wind_speed: float
    wind_direction: float
    final_error: float
    residual_sway: float
    residual_amplitude: float
    settle_time: float
    max_sway: float
    settled: bool
    failure: str | None
    success: bool
    steps: int
    duration: float
    episode_return: float
    time: np.ndarray = field(repr=False)
    com: np.ndarray = field(repr=False)
    sway: np.ndarray = field(repr=False)
    target: np.ndarray = field(repr=False)

    #: columns of ``results.csv``
    CSV_FIELDS = (
        "agent", "condition", "episode", "seed", "wind_speed", "wind_direction",
        "final_error", "residual_sway", "residual_amplitude", "settle_time", "max_sway",
        "settled", "failure", "success", "steps", "duration", "episode_return",
    )  # fmt: skip

    def row(self) -> dict[str, Any]:
        """The CSV row (scalars only; failure "" when None, settle_time "" when NaN)."""
        out: dict[str, Any] = {}
        for k in self.CSV_FIELDS:
            v = getattr(self, k)
            if k == "failure":
                v = v or ""
            elif isinstance(v, float) and not math.isfinite(v):
                v = ""
            out[k] = v
        return out


def run_episode(
    env: Any,
    agent: Agent,
    seed: int,
    options: Mapping[str, Any] | None = None,
    *,
    agent_name: str | None = None,
    condition: str = "",
    episode: int = 0,
) -> EpisodeResult:
    """Run one episode of ``agent`` in ``env`` from ``env.reset(seed=seed, options=options)``.

    The agent is reset first and then called ``agent.act(obs, info)`` every step with the previous
    step's (or the reset's) observation and info, until the episode terminates or is truncated.

    Args:
        env: a CraneWind-v0 environment (``gym.make`` or the bare class).
        agent: the controller.
        seed: the reset seed (the same seed and options give the same wind).
        options: the condition's reset overrides (wind speed, direction, turbulence, gusts).
        agent_name, condition, episode: labels stored in the result.
    """
    obs, info = env.reset(seed=int(seed), options=dict(options) if options else None)
    agent.reset()
    ep = env.unwrapped.episode
    times = [info["time"]]
    coms = [info["load_com"]]
    sways = [info["sway_angle"]]
    target = np.asarray(info["target"], dtype=float).copy()
    failure = info["failure"]
    total = 0.0
    steps = 0
    while True:
        action = agent.act(obs, info)
        obs, reward, terminated, truncated, info = env.step(action)
        steps += 1
        total += float(reward)
        times.append(info["time"])
        coms.append(info["load_com"])
        sways.append(info["sway_angle"])
        if failure is None and info["failure"] is not None:
            failure = info["failure"]
        if terminated or truncated:
            break
    t = np.asarray(times, dtype=float)
    com = np.asarray(coms, dtype=float)
    sway = np.asarray(sways, dtype=float)
    m = episode_metrics(t, com, sway, target, failure)
    return EpisodeResult(
        agent=agent_name or str(getattr(agent, "name", type(agent).__name__)),
        condition=condition,
        episode=int(episode),
        seed=int(seed),
        wind_speed=float(ep.wind_speed),
        wind_direction=float(ep.wind_direction),
        final_error=m["final_error"],
        residual_sway=m["residual_sway"],
        residual_amplitude=m["residual_amplitude"],
        settle_time=m["settle_time"],
        max_sway=m["max_sway"],
        settled=m["settled"],
        failure=failure,
        success=m["success"],
        steps=steps,
        duration=float(t[-1]),
        episode_return=total,
        time=t,
        com=com,
        sway=sway,
        target=target,
    )


def _as_agent(name: str, obj: Any) -> Agent:
    """An agent object from an agent or a zero-argument factory returning one."""
    if isinstance(obj, type) or (callable(obj) and not (hasattr(obj, "act") and hasattr(obj, "reset"))):
        obj = obj()
    if not (callable(getattr(obj, "act", None)) and callable(getattr(obj, "reset", None))):
        raise TypeError(
            f"agent {name!r}: expected an object with reset() and act(obs, info), got {type(obj).__name__}"
        )
    return obj


def evaluate(
    agents: Mapping[str, Agent | Callable[[], Agent]],
    conditions: str | Iterable[str | Condition] | None = None,
    episodes: int = 20,
    seed: int = 0,
    *,
    steady_episodes: int = 1,
    env_kwargs: Mapping[str, Any] | None = None,
    progress: bool = True,
) -> list[EpisodeResult]:
    """Run every agent on every condition with the same seeds.

    Args:
        agents: label → agent, or label → zero-argument factory of one (called once).
        conditions: names, groups or :class:`Condition` objects (None: all of :data:`CONDITIONS`).
        episodes: episodes per stochastic condition, seeds ``seed + i``.
        seed: the first seed.
        steady_episodes: episodes per deterministic (steady-wind) condition, seeds ``seed + i``.
        env_kwargs: extra ``gym.make`` arguments (``scenario`` is always ``"paper"``).
        progress: show a tqdm bar over episodes.

    Returns:
        the results, ordered by condition, episode, then agent.
    """
    import gymnasium as gym

    import crane_env  # noqa: F401  (registers CraneWind-v0)

    if not agents:
        raise ValueError("no agents given")
    if episodes < 1 or steady_episodes < 1:
        raise ValueError(f"episodes and steady_episodes must be >= 1, got {episodes}, {steady_episodes}")
    resolved = {name: _as_agent(name, a) for name, a in agents.items()}
    conds = resolve_conditions(conditions)
    plan = [(c, i) for c in conds for i in range(episodes if c.stochastic else steady_episodes)]
    kwargs = {**dict(env_kwargs or {}), "scenario": "paper"}
    env = gym.make("CraneWind-v0", **kwargs)
    bar = _progress(len(plan) * len(resolved), enabled=progress)
    results: list[EpisodeResult] = []
    try:
        for cond, i in plan:
            for name, agent in resolved.items():
                bar.set_postfix_str(f"{name} / {cond.name}", refresh=False)
                results.append(
                    run_episode(
                        env, agent, seed + i, cond.options, agent_name=name, condition=cond.name, episode=i
                    )
                )
                bar.update(1)
    finally:
        bar.close()
        env.close()
    return results


class _NoBar:
    def set_postfix_str(self, *args: Any, **kwargs: Any) -> None: ...
    def update(self, n: int = 1) -> None: ...
    def close(self) -> None: ...


def _progress(total: int, enabled: bool) -> Any:
    if not enabled:
        return _NoBar()
    try:
        from tqdm.auto import tqdm
    except ImportError:  # tqdm is in the plot/test extras only
        return _NoBar()
    return tqdm(total=total, desc="episodes", unit="ep", dynamic_ncols=True)


# --------------------------------------------------------------------------------------------------
# aggregation


def _stats(values: Sequence[float]) -> dict[str, Any]:
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {
            "n": 0,
            "mean": math.nan,
            "std": math.nan,
            "median": math.nan,
            "q25": math.nan,
            "q75": math.nan,
        }
    q25, med, q75 = np.percentile(x, [25, 50, 75])
    return {
        "n": int(x.size),
        "mean": float(x.mean()),
        "std": float(x.std()),
        "median": float(med),
        "q25": float(q25),
        "q75": float(q75),
    }


def summarise(
    results: Sequence[EpisodeResult],
    bound: Bound | None = None,
    config: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Aggregate per agent × condition.

    Returns:
        ``{"agents": [...], "conditions": [{name, group, label, options, stochastic}, ...],
        "bound": Bound.as_dict() or None, "config": {...}, "settle_tolerance_m", "residual_window_s",
        "table": {condition: {agent: {"episodes", "successes", "success_rate", "settled", "failures":
        {name: count}, "<metric>": {n, mean, std, median, q25, q75}}}}}``; statistics over the finite
        values (the settle time over the settled episodes), NaN where there are none.
    """
    agents = list(dict.fromkeys(r.agent for r in results))
    cond_names = list(dict.fromkeys(r.condition for r in results))
    table: dict[str, dict[str, Any]] = {}
    for c in cond_names:
        table[c] = {}
        for a in agents:
            rs = [r for r in results if r.agent == a and r.condition == c]
            if not rs:
                continue
            failures: dict[str, int] = {}
            for r in rs:
                if r.failure is not None:
                    failures[r.failure] = failures.get(r.failure, 0) + 1
            entry: dict[str, Any] = {
                "episodes": len(rs),
                "successes": sum(r.success for r in rs),
                "success_rate": sum(r.success for r in rs) / len(rs),
                "settled": sum(r.settled for r in rs),
                "failures": failures,
                "mean_wind_speed": float(np.mean([r.wind_speed for r in rs])),
            }
            for metric in METRICS:
                entry[metric] = _stats([getattr(r, metric) for r in rs])
            table[c][a] = entry

    def cond_info(name: str) -> dict[str, Any]:
        c = CONDITIONS.get(name)
        if c is None:
            return {"name": name, "group": name, "label": name, "options": None, "stochastic": None}
        return {
            "name": c.name,
            "group": c.group,
            "label": c.label,
            "options": dict(c.options),
            "stochastic": c.stochastic,
        }

    return {
        "agents": agents,
        "conditions": [cond_info(c) for c in cond_names],
        "bound": bound.as_dict() if bound is not None else None,
        "settle_tolerance_m": SETTLE_TOLERANCE,
        "residual_window_s": RESIDUAL_WINDOW,
        "config": dict(config or {}),
        "table": table,
    }


def _fmt(x: float, digits: int = 2) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def _fmt_settle(s: dict[str, Any], episodes: int) -> str:
    if s["n"] == 0:
        return f"not settled (0/{episodes})"
    text = _fmt(s["median"], 1)
    return text if s["n"] == episodes else f"{text} ({s['n']}/{episodes} settled)"


def _fmt_failures(f: dict[str, int]) -> str:
    return ", ".join(f"{k} ×{v}" for k, v in sorted(f.items())) or "none"


def format_markdown(summary: Mapping[str, Any]) -> str:
    """The ``summary.md`` text: the bound, the main (stochastic) table, the steady-wind tables and the
    full per-condition statistics."""
    table = summary["table"]
    conds = summary["conditions"]
    agents = summary["agents"]
    cfg = summary.get("config", {})
    lines: list[str] = ["# Benchmark: paper scenario (MODEL.md §8)", ""]
    if cfg:
        lines += [
            (
                f"Seed {cfg.get('seed')}, {cfg.get('episodes')} stochastic episodes (seeds seed + i, "
                f"the same for every agent), {cfg.get('steady_episodes')} per steady condition "
                f"(deterministic). Settled: C within {summary['settle_tolerance_m']} m of the target "
                "from then on to the end; residual metrics over the last "
                f"{summary['residual_window_s']:g} s; "
                "success: settled and no failure."
            ),
            "",
        ]
    bound = summary.get("bound")
    if bound:
        joints = ", ".join(
            f"{n} {j['distance']:.4g} → {j['time_s']:.2f} s" for n, j in bound["joints"].items()
        )
        lines += [
            (
                f"**Minimum-time bound: {bound['time_s']:.2f} s** — the least time the joint speed and "
                "acceleration limits allow to reach the target pose, sway ignored (per joint rest-to-rest "
                "trapezoid, joints simultaneous; slew the short way round). "
                f"Per joint: {joints}; limiting: {', '.join(bound['limiting_joints'])}."
            ),
            "",
        ]

    stoch = [c for c in conds if c["group"] == "stochastic"]
    for c in stoch:
        rows = table[c["name"]]
        n_ep = max(e["episodes"] for e in rows.values())
        lines += [f"## Main table: {c['label']} ({n_ep} episodes)", ""]
        lines += [
            (
                "| agent | success rate | median settle time (s) | median residual oscillation (m) "
                "| median final error (m) | median max sway (deg) | failures |"
            ),
            "| --- | ---: | ---: | ---: | ---: | ---: | --- |",
        ]
        for a in agents:
            e = rows.get(a)
            if e is None:
                continue
            lines.append(
                f"| {a} | {e['success_rate']:.0%} ({e['successes']}/{e['episodes']}) "
                f"| {_fmt_settle(e['settle_time'], e['episodes'])} "
                f"| {_fmt(e['residual_amplitude']['median'], 3)} "
                f"| {_fmt(e['final_error']['median'], 3)} | {_fmt(e['max_sway']['median'], 1)} "
                f"| {_fmt_failures(e['failures'])} |"
            )
        lines.append("")

    groups = list(dict.fromkeys(c["group"] for c in conds if c["group"] != "stochastic"))
    for g in groups:
        gconds = [c for c in conds if c["group"] == g]
        axis = g.rsplit("_", 1)[-1]
        lines += [f"## Steady wind along {axis} (no turbulence, no gusts)", ""]
        lines += [
            (
                "| agent | wind (m/s) | success | settle time (s) | final error (m) "
                "| residual oscillation (m) | residual sway (deg) | max sway (deg) | failures |"
            ),
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
        ]
        for a in agents:
            for c in gconds:
                e = table[c["name"]].get(a)
                if e is None:
                    continue
                speed = c["options"]["wind_speed"] if c.get("options") else "?"
                lines.append(
                    f"| {a} | {speed:g} | {e['successes']}/{e['episodes']} "
                    f"| {_fmt_settle(e['settle_time'], e['episodes'])} "
                    f"| {_fmt(e['final_error']['median'], 3)} | {_fmt(e['residual_amplitude']['median'], 3)} "
                    f"| {_fmt(e['residual_sway']['median'], 2)} | {_fmt(e['max_sway']['median'], 1)} "
                    f"| {_fmt_failures(e['failures'])} |"
                )
        lines.append("")

    lines += [
        "## All statistics",
        "",
        "mean ± std (median) over the episodes; settle time over the settled ones.",
        "",
    ]
    head = " | ".join(f"{m.replace('_', ' ')} ({u})" for m, u in METRICS.items())
    for c in conds:
        rows = table[c["name"]]
        lines += [
            f"### {c['label']}",
            "",
            f"| agent | episodes | success | {head} |",
            "| --- | ---: | ---: |" + " ---: |" * len(METRICS),
        ]
        for a in agents:
            e = rows.get(a)
            if e is None:
                continue
            cells = []
            for m in METRICS:
                s = e[m]
                text = f"{s['mean']:.3g} ± {s['std']:.2g} ({s['median']:.3g})"
                cells.append("—" if s["n"] == 0 else text)
            lines.append(f"| {a} | {e['episodes']} | {e['success_rate']:.0%} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    return obj


def write_outputs(
    results: Sequence[EpisodeResult],
    summary: Mapping[str, Any],
    out: str | os.PathLike[str],
    plots: bool = True,
) -> list[Path]:
    """Write ``results.csv``, ``summary.json`` (NaN → null), ``summary.md`` and the plots into ``out``.

    Returns:
        the paths written.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "results.csv", out / "summary.json", out / "summary.md"]
    with open(paths[0], "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(EpisodeResult.CSV_FIELDS))
        writer.writeheader()
        for r in results:
            writer.writerow(r.row())
    paths[1].write_text(json.dumps(_jsonable(dict(summary)), indent=2) + "\n")
    paths[2].write_text(format_markdown(summary) + "\n")
    if plots:
        paths += make_plots(results, summary, out)
    return paths


# --------------------------------------------------------------------------------------------------
# plots


def _representative(results: Sequence[EpisodeResult], condition: str) -> int | None:
    """Episode index of ``condition`` whose drawn mean wind speed is closest to the median one."""
    first = results[0].agent if results else None
    rs = [r for r in results if r.condition == condition and r.agent == first]
    if not rs:
        return None
    speeds = np.array([r.wind_speed for r in rs])
    return rs[int(np.argmin(np.abs(speeds - np.median(speeds))))].episode


def _panels(results: Sequence[EpisodeResult]) -> list[tuple[str, int, str]]:
    panels = []
    k = _representative(results, "stochastic")
    if k is not None:
        r = next(r for r in results if r.condition == "stochastic" and r.episode == k)
        title = (
            f"stochastic episode {k} (seed {r.seed}): "
            f"{r.wind_speed:.1f} m/s toward {math.degrees(r.wind_direction):.0f}°"
        )
        panels.append(("stochastic", k, title))
    if any(r.condition == "steady_x_20" for r in results):
        panels.append(("steady_x_20", 0, "steady 20 m/s along x"))
    return panels


def make_plots(
    results: Sequence[EpisodeResult], summary: Mapping[str, Any], out: str | os.PathLike[str]
) -> list[Path]:
    """``sway.png`` (sway angle over time per agent), ``path.png`` (C on the x–y plane, target marked)
    for the representative stochastic episode and the 20 m/s along-x case, and ``settle_time.png``
    (median settle time with IQR bars per agent and condition, the bound as a line)."""
    from matplotlib.figure import Figure  # the Agg canvas, no pyplot state
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    out = Path(out)
    agents = list(summary["agents"])
    colors = {a: f"C{i % 10}" for i, a in enumerate(agents)}
    written: list[Path] = []
    panels = _panels(results)
    bound = summary.get("bound")

    if panels:
        fig = Figure(figsize=(10, 3.4 * len(panels)), layout="constrained")
        axes = fig.subplots(len(panels), 1, squeeze=False)[:, 0]
        for ax, (cond, k, title) in zip(axes, panels):
            t_end = 0.0
            for a in agents:
                r = next(
                    (r for r in results if r.agent == a and r.condition == cond and r.episode == k), None
                )
                if r is None:
                    continue
                t_end = max(t_end, float(r.time[-1]))
                label = a + (f" ({r.failure})" if r.failure else "")
                ax.plot(r.time, np.degrees(r.sway), color=colors[a], lw=1.2, label=label)
            ax.axvspan(max(0.0, t_end - RESIDUAL_WINDOW), t_end, color="0.9", zorder=0, label="last 10 s")
            if bound:
                ax.axvline(bound["time_s"], color="k", ls=":", lw=1, label=f"bound {bound['time_s']:.1f} s")
            ax.set(title=title, xlabel="time (s)", ylabel="sway angle (deg)", xlim=(0, None), ylim=(0, None))
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8, ncols=2, loc="upper right")
        written.append(out / "sway.png")
        fig.savefig(written[-1], dpi=110)

        fig = Figure(figsize=(6.2 * len(panels), 6), layout="constrained")
        axes = fig.subplots(1, len(panels), squeeze=False)[0]
        for ax, (cond, k, title) in zip(axes, panels):
            target = None
            for a in agents:
                r = next(
                    (r for r in results if r.agent == a and r.condition == cond and r.episode == k), None
                )
                if r is None:
                    continue
                target = r.target
                ax.plot(r.com[:, 0], r.com[:, 1], color=colors[a], lw=1.2, label=a)
                ax.plot(r.com[-1, 0], r.com[-1, 1], "o", color=colors[a], ms=4)
            if target is not None:
                start = next(r for r in results if r.condition == cond and r.episode == k).com[0]
                ax.plot(*start[:2], "s", color="k", ms=6, label="start")
                ax.plot(*target[:2], "*", color="k", ms=14, label="target")
                ang = np.linspace(0, 2 * np.pi, 100)
                circle = target[:2, None] + SETTLE_TOLERANCE * np.vstack((np.cos(ang), np.sin(ang)))
                ax.plot(*circle, "k-", lw=0.8, label=f"{SETTLE_TOLERANCE} m")
            ax.set(title=title, xlabel="x (m)", ylabel="y (m)", aspect="equal")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8, loc="upper left")
            if target is not None:  # zoom on the target: the last 10 s and the settle circle
                ins = ax.inset_axes([0.6, 0.03, 0.38, 0.38])
                for a in agents:
                    r = next(
                        (r for r in results if r.agent == a and r.condition == cond and r.episode == k), None
                    )
                    if r is not None:
                        ins.plot(r.com[:, 0], r.com[:, 1], color=colors[a], lw=0.6, alpha=0.4)
                        last = residual_window(r.time)
                        ins.plot(r.com[last, 0], r.com[last, 1], color=colors[a], lw=1.2)
                ins.plot(*target[:2], "k+", ms=8)
                ins.plot(
                    target[0] + SETTLE_TOLERANCE * np.cos(ang),
                    target[1] + SETTLE_TOLERANCE * np.sin(ang),
                    "k-",
                    lw=0.8,
                )
                half = 1.5
                ins.set(
                    xlim=(target[0] - half, target[0] + half),
                    ylim=(target[1] - half, target[1] + half),
                    aspect="equal",
                )
                ins.set_title(f"target ±{half:g} m, last {RESIDUAL_WINDOW:g} s bold", fontsize=7)
                ins.tick_params(labelsize=6)
        written.append(out / "path.png")
        fig.savefig(written[-1], dpi=110)

    table = summary["table"]
    conds = [c["name"] for c in summary["conditions"]]
    if conds and agents:
        fig = Figure(
            figsize=(min(16.0, max(7.0, 2.5 + len(conds) * (0.6 + 0.3 * len(agents)))), 4.5),
            layout="constrained",
        )
        ax = fig.subplots()
        width = 0.8 / len(agents)
        x = np.arange(len(conds))
        handles: list[Any] = []
        for j, a in enumerate(agents):
            xs = x - 0.4 + width * (j + 0.5)
            for xi, c in zip(xs, conds):
                e = table[c].get(a)
                if e is None:
                    continue
                s = e["settle_time"]
                if s["n"] == 0:
                    ax.text(
                        xi,
                        1.0,
                        "not settled",
                        rotation=90,
                        ha="center",
                        va="bottom",
                        fontsize=7,
                        color=colors[a],
                    )
                    continue
                err = [[s["median"] - s["q25"]], [s["q75"] - s["median"]]]
                ax.bar(xi, s["median"], width * 0.9, color=colors[a], yerr=err, capsize=3)
            handles.append(Patch(color=colors[a], label=a))
        if bound:
            ax.axhline(bound["time_s"], color="k", ls=":", lw=1)
            handles.append(Line2D([], [], color="k", ls=":", lw=1, label=f"bound {bound['time_s']:.1f} s"))
        ax.set_xlim(-0.6, len(conds) - 0.4)
        ax.set_xticks(
            x,
            [
                c.replace("steady_", "").replace("_", " ") + (" m/s" if c.startswith("steady") else "")
                for c in conds
            ],
        )
        ax.set(
            ylabel="settle time (s): median, IQR",
            ylim=(0, 92),
            title=f"settle time (C within {SETTLE_TOLERANCE} m to the end)",
        )
        ax.grid(axis="y", alpha=0.3)
        ax.legend(handles=handles, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        written.append(out / "settle_time.png")
        fig.savefig(written[-1], dpi=110)
    return written


# --------------------------------------------------------------------------------------------------
# agents and CLI


def _label(spec: str, taken: set[str]) -> str:
    base = spec.rstrip("/" + os.sep) or spec
    label, k = base, 2
    while label in taken:
        label, k = f"{base}#{k}", k + 1
    return label


def load_agents(specs: str | Sequence[str]) -> dict[str, Agent]:
    """Agents by name or model path via ``agents.load_agent``: label (the spec as given) → agent.

    If ``agents.load_agent`` does not exist (yet), only ``"replay"`` is available (:class:`ReplayAgent`).
    Raises ValueError naming the agent that cannot be loaded.
    """
    names = [s.strip() for s in specs.split(",")] if isinstance(specs, str) else [s.strip() for s in specs]
    names = [n for n in names if n]
    if not names:
        raise ValueError("no agents given")
    from agents import load_agent  # imported here: agents imports this module

    out: dict[str, Agent] = {}
    for spec in names:
        try:
            agent: Any = load_agent(spec)
        except Exception as exc:  # report any loader error with the agent's name
            raise ValueError(f"cannot load agent {spec!r}: {type(exc).__name__}: {exc}") from exc
        out[_label(spec, set(out))] = _as_agent(spec, agent)
    return out


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m agents.benchmark",
        description="Benchmark CraneWind-v0 agents on the paper scenario under the same wind (MODEL.md §8).",
    )
    parser.add_argument(
        "--agents", default="replay", help="comma list of agent names or model paths (default: replay)"
    )
    parser.add_argument(
        "--episodes", type=int, default=20, help="episodes of the stochastic condition (default 20)"
    )
    parser.add_argument(
        "--steady-episodes",
        type=int,
        default=1,
        help="episodes per steady condition; they are deterministic (default 1)",
    )
    parser.add_argument("--seed", type=int, default=0, help="first seed; episode i uses seed + i (default 0)")
    parser.add_argument("--out", default="results", help="output directory (default results/)")
    parser.add_argument(
        "--conditions",
        default=None,
        help=f"comma subset of {', '.join(CONDITIONS)} (groups: steady, steady_x, steady_y); default all",
    )
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """The command line; returns the exit status (argument and agent errors exit 2 with a message)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.episodes < 1 or args.steady_episodes < 1:
        parser.error("--episodes and --steady-episodes must be >= 1")
    if not 0 <= args.seed < 2**31:
        parser.error(f"--seed must be >= 0 and < 2**31, got {args.seed}")
    try:
        conditions = resolve_conditions(args.conditions)
        agents = load_agents(args.agents)
    except ValueError as exc:
        parser.error(" ".join(str(exc).split()))  # one line
    out = Path(args.out)
    try:  # the outputs must be writable before the episodes run
        if out.exists() and not out.is_dir():
            raise NotADirectoryError(20, "exists and is not a folder")
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        parser.error(f"--out: cannot write to {out}: {err.strerror or err}")
    bound = paper_bound()
    print(
        f"minimum-time bound (joint limits, sway ignored): {bound.time:.2f} s; per joint "
        + ", ".join(f"{t:.2f}" for t in bound.joint_times)
        + f" s (slew, telescope, luff, winch); limiting: {', '.join(bound.limiting_joints)}"
    )
    results = evaluate(
        agents,
        conditions,
        args.episodes,
        args.seed,
        steady_episodes=args.steady_episodes,
        progress=not args.no_progress,
    )
    config = {
        "agents": args.agents,
        "episodes": args.episodes,
        "steady_episodes": args.steady_episodes,
        "seed": args.seed,
        "conditions": [c.name for c in conditions],
    }
    summary = summarise(results, bound, config)
    paths = write_outputs(results, summary, args.out, plots=not args.no_plots)
    text = format_markdown(summary)
    main_part = text.split("## All statistics")[0]
    print(main_part.rstrip())
    print("\nwrote " + ", ".join(str(p) for p in paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
