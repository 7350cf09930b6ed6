"""The fuzz campaign (issue #13): millions of vector-env steps over random valid configurations and
hostile actions, counting everything that is not a clean step.

Every ``--redraw`` env-steps a new configuration is drawn at random (scenario, wind speed or range,
direction, turbulence 0–1, gusts, relative wind, effective area, random or drawn loads, sensors,
reward weights, wind templates, substeps, max_sway, episode lengths from 1 step to 900, autoreset
mode) and a :class:`~crane_env.envs.crane_wind_vector.CraneWindVectorEnv` of ``--num-envs``
sub-environments is built from it; a configuration that validation refuses (a ``ValueError`` at
construction, naming the field) is counted by field. The sub-environments are then driven by actions
that change kind every few dozen steps: uniform in [−1, 1], bang-bang ±1, out of range (±5), sudden
reversals, float32 extremes; now and then a NaN action (it must raise ``ValueError`` and change
nothing) and an explicit reset with random reset options.

Counted: env-steps, episodes, resets, early ends by failure name, refused configurations by field,
and what must stay 0: exceptions other than the documented ones (the first traceback of each kind is
printed), non-finite or out-of-bounds observations, non-finite rewards, NaN actions that were not
refused or changed the state, and non-finite info values except after a ``"non_finite"`` end (shown
by failure). The campaign is deterministic for a seed.

    python benchmarks/fuzz_env.py --budget 2000000 [--seed 0] [--num-envs 64] [--redraw 20000] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

try:
    import crane_env
except ImportError:  # run from a checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    import crane_env

from crane_env import LoadParams
from crane_env.envs.crane_wind_vector import CraneWindVectorEnv
from crane_env.envs.episode import DEFAULT_REWARD_WEIGHTS
from crane_env.envs.sensors import SensorParams
from crane_env.physics.wind import WindParams

ACTION_KINDS = ("uniform", "bang_bang", "out_of_range", "reversals", "extreme")
_BIG = float(np.finfo(np.float32).max)
#: info keys that are not measurements
_NOT_NUMBERS = {"failure", "final_obs", "final_info"}


def _pick(rng: np.random.Generator, options: list[Any]) -> Any:
    return options[int(rng.integers(len(options)))]


def draw_config(rng: np.random.Generator) -> dict[str, Any]:
    """Keyword arguments of a random configuration (valid field by field; validation may still refuse
    a combination, such as a load too tall to hang clear of the ground in the paper scenario)."""
    kw: dict[str, Any] = {}
    kw["scenario"] = _pick(rng, ["paper", "pick_and_place", "random"])
    if rng.random() < 0.5:
        kw["wind_speed"] = float(rng.uniform(0, 60))
    else:
        kw["wind_speed"] = tuple(sorted(rng.uniform(0, 60, 2).tolist()))
    kw["wind_direction"] = None if rng.random() < 0.5 else float(rng.uniform(-20, 20))
    kw["turbulence_intensity"] = float(_pick(rng, [0.0, 1.0, rng.uniform(0, 1), rng.uniform(0, 0.3)]))
    kw["gusts"] = bool(rng.random() < 0.5)
    kw["relative_wind"] = bool(rng.random() < 0.5)
    kw["effective_area"] = _pick(rng, ["variable", "fixed"])
    kw["randomize_load"] = bool(rng.random() < 0.5)
    if rng.random() < 0.6:
        height = float(rng.uniform(0.2, 6.0))
        kw["load"] = LoadParams(
            mass=float(np.exp(rng.uniform(np.log(20.0), np.log(50_000.0)))),
            length=float(rng.uniform(0.2, 8.0)),
            width=float(rng.uniform(0.2, 6.0)),
            height=height,
            drag_coefficient=float(rng.uniform(0, 3)),
            attach_height=float(rng.uniform(0, 1)) * height / 2,
        )
    kw["observe_wind"] = bool(rng.random() < 0.5)
    u = rng.random()  # episode lengths: a few of 1-2 steps, some short, most long
    kw["max_episode_steps"] = int(
        rng.integers(1, 3) if u < 0.1 else rng.integers(3, 60) if u < 0.4 else rng.integers(60, 901)
    )
    kw["max_sway"] = float(rng.uniform(0.01, math.pi / 2 - 0.01))
    if rng.random() < 0.5:
        keys = rng.choice(sorted(DEFAULT_REWARD_WEIGHTS), size=int(rng.integers(1, 5)), replace=False)
        kw["reward_weights"] = {
            str(k): float(rng.uniform(1e-3 if k == "precision_scale" else 0.0, 50.0)) for k in keys
        }
    if rng.random() < 0.4:
        lo = float(rng.uniform(0, 4))
        kw["wind"] = WindParams(
            length_scales=(
                float(rng.uniform(1, 300)),
                float(rng.uniform(1, 100)),
                float(rng.uniform(0.5, 30)),
            ),
            gust_rate=float(rng.uniform(0, 1)),
            gust_factor=(lo, lo + float(rng.uniform(0, 3))),
            gust_duration=float(rng.uniform(0.5, 30)),
            reference_height=float(rng.uniform(1, 50)),
            shear_exponent=float(rng.uniform(0, 0.5)),
        )
    kw["substeps"] = int(rng.integers(1, 4))
    sensors = _pick(rng, ["none", "realistic", "custom"])
    if sensors == "realistic":
        kw["sensors"] = "realistic"
    elif sensors == "custom":
        kw["sensors"] = SensorParams(
            joint_angle_sigma=float(rng.uniform(0, 0.05)),
            joint_length_sigma=float(rng.uniform(0, 0.05)),
            rope_angle_sigma=float(rng.uniform(0, 0.1)),
            rope_angle_latency=0.1 * int(rng.integers(0, 11)),
            anemometer_sigma=float(rng.uniform(0, 5)),
            anemometer_window=0.1 * int(rng.integers(1, 21)),
            dead_time=0.1 * int(rng.integers(0, 11)),
        )
    return kw


def draw_reset_options(rng: np.random.Generator) -> dict[str, Any]:
    options: dict[str, Any] = {}
    if rng.random() < 0.3:
        options["scenario"] = _pick(rng, ["paper", "pick_and_place"])
    if rng.random() < 0.5:
        options["wind_speed"] = float(rng.uniform(0, 60))
    if rng.random() < 0.3:
        options["turbulence_intensity"] = float(rng.uniform(0, 1))
    if rng.random() < 0.3:
        options["gusts"] = bool(rng.random() < 0.5)
    return options


def actions(kind: str, rng: np.random.Generator, n: int, num_envs: int) -> np.ndarray:
    """``n`` batches of actions (n, num_envs, 4) of one kind."""
    size = (n, num_envs, 4)
    if kind == "uniform":
        return rng.uniform(-1, 1, size)
    if kind == "bang_bang":
        return rng.choice([-1.0, 1.0], size)
    if kind == "out_of_range":
        return rng.uniform(-5, 5, size)
    if kind == "reversals":  # full command one way, then at once the other, every few steps
        period = int(rng.integers(1, 8))
        sign = np.where((np.arange(n) // period) % 2 == 0, 1.0, -1.0)
        return sign[:, None, None] * rng.choice([-1.0, 1.0], (1, num_envs, 4))
    return rng.choice([-_BIG, _BIG, -1e6, 1e6, 0.0, -1.0, 1.0], size)


def _bad_rows(d: dict[str, Any], n: int) -> np.ndarray:
    """Rows (sub-environments) of a batched info dict with a non-finite measurement."""
    bad = np.zeros(n, dtype=bool)
    for key, value in d.items():
        if key in _NOT_NUMBERS or key.startswith("_"):
            continue
        if isinstance(value, dict):
            bad |= _bad_rows(value, n)
        else:
            v = np.asarray(value, dtype=np.float64).reshape(n, -1)
            bad |= ~np.isfinite(v).all(axis=1)
    return bad


class Campaign:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.rng = np.random.default_rng(args.seed)
        self.counts: Counter[str] = Counter()
        self.failures: Counter[str] = Counter()
        self.refused: Counter[str] = Counter()
        self.exceptions: Counter[str] = Counter()
        self.tracebacks: dict[str, str] = {}
        self.nan_info: Counter[str] = Counter()

    def exception(self, where: str, exc: BaseException) -> None:
        key = f"{where}: {type(exc).__name__}: {str(exc).splitlines()[0][:120] if str(exc) else ''}"
        self.exceptions[key] += 1
        if key not in self.tracebacks:
            self.tracebacks[key] = "".join(traceback.format_exception(exc))

    def build(self, kw: dict[str, Any], mode: AutoresetMode) -> CraneWindVectorEnv | None:
        self.counts["configurations"] += 1
        try:
            return CraneWindVectorEnv(self.args.num_envs, autoreset_mode=mode, **kw)
        except ValueError as e:  # documented: validation refuses this combination, naming the field
            self.refused[str(e).split(":")[0]] += 1
        except Exception as e:  # noqa: BLE001  (any other is a defect: counted, with its traceback)
            self.exception("construction", e)
        return None

    def check_step(
        self,
        venv: CraneWindVectorEnv,
        obs: np.ndarray,
        rewards: np.ndarray,
        terminated: np.ndarray,
        truncated: np.ndarray,
        infos: dict[str, Any],
        same_step: bool,
        ends_invalid_start: np.ndarray,
    ) -> None:
        """Count what this step returned; ``ends_invalid_start`` marks the sub-environments whose step
        ended an invalid initial state (a KNOWN DEFECT returns an uninitialised row there, counted apart)."""
        n = venv.num_envs
        space = venv.single_observation_space
        done = terminated | truncated
        # observations: what the step returns, and for SAME_STEP also each finished episode's last one
        rows = [(obs, ends_invalid_start & ~done if same_step else ends_invalid_start)]
        if same_step and done.any():
            idx = np.flatnonzero(done)
            rows.append((np.stack([infos["final_obs"][i] for i in idx]), ends_invalid_start[idx]))
        for o, known in rows:
            finite = np.isfinite(o).all(axis=1)
            inside = (o >= space.low).all(axis=1) & (o <= space.high).all(axis=1)
            self.counts["observations"] += len(o)
            self.counts["non-finite observations"] += int((~finite & ~known).sum())
            self.counts["out-of-bounds observations"] += int((finite & ~inside & ~known).sum())
            self.counts["bad observations ending an invalid start"] += int((~(finite & inside) & known).sum())
        self.counts["non-finite rewards"] += int((~np.isfinite(rewards)).sum())
        # the info of the step just taken: top level (NEXT_STEP) or final_info (SAME_STEP's finished)
        step_info = infos
        names = np.asarray(infos["failure"], dtype=object)
        if same_step and done.any():
            final = infos["final_info"]
            names = np.where(done, np.asarray(final["failure"], dtype=object), names)
            bad = np.where(done, _bad_rows(final, n), _bad_rows(infos, n))
        else:
            bad = _bad_rows(step_info, n)
        for i in np.flatnonzero(bad):
            self.nan_info[
                f"{names[i]} (ending an invalid start)" if ends_invalid_start[i] else str(names[i])
            ] += 1
        for i in np.flatnonzero(terminated):
            if names[i] is None:
                self.counts["early ends without a name"] += 1
            else:
                self.failures[str(names[i])] += 1
        self.counts["episodes"] += int(done.sum())
        self.counts["truncated"] += int(truncated.sum())

    def run_configuration(self, venv: CraneWindVectorEnv, steps: int, bar: Any) -> None:
        rng, n = self.rng, venv.num_envs
        same_step = venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
        _, infos = venv.reset(seed=int(rng.integers(2**31)))
        self.counts["resets"] += n
        needs_reset = np.zeros(n, dtype=bool)
        # episodes whose initial state is invalid, and whether their first step is still to come
        invalid = np.array([f is not None for f in infos["failure"]])
        fresh = np.ones(n, dtype=bool)
        done_steps = 0
        while done_steps < steps:
            kind = _pick(rng, list(ACTION_KINDS))
            batch = actions(kind, rng, int(rng.integers(5, 60)), n)
            for action in batch:
                if rng.random() < 0.005:  # a NaN action: refused, and nothing changes
                    probe = action.copy()
                    probe[int(rng.integers(n)), int(rng.integers(4))] = np.nan
                    states = venv._states.copy()
                    try:
                        venv.step(probe)
                        self.counts["NaN actions not refused"] += 1
                    except ValueError:
                        self.counts["NaN actions refused"] += 1
                    if not np.array_equal(venv._states, states, equal_nan=True):
                        self.counts["NaN actions that changed the state"] += 1
                if rng.random() < 0.002:  # an explicit reset with random reset options
                    _, infos = venv.reset(seed=int(rng.integers(2**31)), options=draw_reset_options(rng))
                    self.counts["resets"] += n
                    needs_reset[:] = False
                    invalid = np.array([f is not None for f in infos["failure"]])
                    fresh[:] = True
                obs, rewards, terminated, truncated, infos = venv.step(action)
                self.counts["env-steps"] += n
                ends_invalid = fresh & invalid & ~needs_reset
                self.check_step(venv, obs, rewards, terminated, truncated, infos, same_step, ends_invalid)
                done = terminated | truncated
                # the sub-environments reset by this step start a new episode: its first info is here
                started = done if same_step else needs_reset
                self.counts["resets"] += int(started.sum())
                fresh = started.copy()
                invalid = np.where(started, [f is not None for f in infos["failure"]], invalid)
                if not same_step:
                    needs_reset = done.copy()
                done_steps += n
                bar.update(n)
                if done_steps >= steps:
                    break

    def run(self) -> None:
        from tqdm import tqdm

        args, rng = self.args, self.rng
        with tqdm(total=args.budget, unit="step", unit_scale=True, mininterval=2.0) as bar:
            while self.counts["env-steps"] < args.budget:
                kw = draw_config(rng)
                mode = AutoresetMode.SAME_STEP if rng.random() < 0.5 else AutoresetMode.NEXT_STEP
                venv = self.build(kw, mode)
                if venv is None:
                    continue
                steps = min(args.redraw, args.budget - self.counts["env-steps"])
                try:
                    self.run_configuration(venv, steps, bar)
                except Exception as e:  # noqa: BLE001  (anything here is a defect: counted, go on)
                    self.exception("run", e)
                finally:
                    venv.close()

    def report(self) -> dict[str, Any]:
        c = self.counts
        return {
            "command": " ".join([Path(sys.argv[0]).as_posix(), *sys.argv[1:]]),
            "seed": self.args.seed,
            "num_envs": self.args.num_envs,
            "env_steps": c["env-steps"],
            "episodes": c["episodes"],
            "resets": c["resets"],
            "configurations": c["configurations"],
            "refused_configurations": dict(self.refused.most_common()),
            "early_ends": dict(self.failures.most_common()),
            "truncated": c["truncated"],
            "nan_actions_refused": c["NaN actions refused"],
            # what must be 0
            "undocumented_exceptions": dict(self.exceptions.most_common()),
            "non_finite_observations": c["non-finite observations"],
            "out_of_bounds_observations": c["out-of-bounds observations"],
            "non_finite_rewards": c["non-finite rewards"],
            "early_ends_without_a_name": c["early ends without a name"],
            "nan_actions_not_refused": c["NaN actions not refused"],
            "nan_actions_that_changed_the_state": c["NaN actions that changed the state"],
            "non_finite_info_by_failure": dict(self.nan_info.most_common()),
            # KNOWN DEFECT (tests/test_fuzz.py::test_vector_invalid_start_observation)
            "bad_observations_ending_an_invalid_start": c["bad observations ending an invalid start"],
        }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--budget", type=int, required=True, help="env-steps to run in all")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--redraw", type=int, default=20_000, help="env-steps per configuration")
    parser.add_argument("--json", type=Path, help="also write the counts here")
    args = parser.parse_args(argv)
    if args.budget < 1 or args.num_envs < 1 or args.redraw < 1 or args.seed < 0:
        parser.error("--budget, --num-envs and --redraw must be >= 1 and --seed >= 0")
    campaign = Campaign(args)
    t0 = time.perf_counter()
    campaign.run()
    elapsed = time.perf_counter() - t0
    report = campaign.report()
    report["seconds"] = round(elapsed, 1)
    print(f"crane_env {getattr(crane_env, '__version__', '?')}, {elapsed:.0f} s")
    for key, value in report.items():
        print(f"{key}: {value}")
    for key, tb in campaign.tracebacks.items():
        print(f"\nfirst traceback of {key}:\n{tb}")
    if args.json:
        args.json.write_text(json.dumps(report, indent=2) + "\n")
    clean = not (
        report["undocumented_exceptions"]
        or report["non_finite_observations"]
        or report["out_of_bounds_observations"]
        or report["non_finite_rewards"]
        or report["early_ends_without_a_name"]
        or report["nan_actions_not_refused"]
        or report["nan_actions_that_changed_the_state"]
    )
    return 0 if clean else 1


if __name__ == "__main__":
    sys.exit(main())
