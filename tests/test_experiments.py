"""The design studies in experiments/: each script answers its question on selection seeds only (it
refuses evaluation seeds), prints one table row per variant, and its helpers compute what they say."""

from __future__ import annotations

import importlib.util
import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from inprocess import run_main, script_main

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"


def _script(path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """``python path ARGS``, run as the script's ``main(ARGS)`` in this process (tests/inprocess.py): the
    same table on stdout and the same exit status, without a fresh interpreter's imports."""
    return run_main(script_main(path), args)


def test_the_lqr_variants_script_reports_the_filter_and_the_rocking() -> None:
    """experiments/lqr_variants.py runs on selection seeds and reports, per track and variant, the
    strict metrics, the noisy-track filter's error (a number there, none on a true-state track), the
    box's tilt and the mean env return; evaluation seeds are refused."""
    script = EXPERIMENTS / "lqr_variants.py"
    args = ["--episodes", "1", "--seed", "1001", "--workers", "1"]
    res = _script(script, *args, "--tracks", "pick_and_place,noisy", "--variants", "lqr")
    assert res.returncode == 0, res.stderr[-2000:]
    rows = {line.split(" | ")[0].strip("| "): line for line in res.stdout.splitlines() if "| lqr |" in line}
    assert set(rows) == {"pick_and_place", "noisy"}
    assert re.search(r"\d\.\d{3} m", rows["noisy"].split(" | ")[6])  # the filter's error, won or lost
    assert rows["pick_and_place"].split(" | ")[6] == "– / –"  # no filter on the true state
    assert "°" in rows["noisy"].split(" | ")[7]
    assert re.fullmatch(r"-\d+ \|", rows["noisy"].split(" | ")[8])  # the mean env return
    refused = _script(script, *args[:-4], "--seed", "5")
    assert refused.returncode == 2 and "selection seeds" in refused.stderr


def test_the_clock_oracle_takes_each_episodes_best_rate() -> None:
    """The headroom of a once-per-episode clock schedule: per episode, the rate with the best schedule
    reward (the lower rate on a tie, whatever the rows' order)."""
    sys.path.insert(0, str(EXPERIMENTS))
    try:
        from clock_headroom import oracle
    finally:
        sys.path.pop(0)
    rows = [
        {"track": "t", "seed": 1, "rate": 1.0, "reward": -30.0},
        {"track": "t", "seed": 1, "rate": 1.2, "reward": -25.0},
        {"track": "t", "seed": 1, "rate": 1.4, "reward": -90.0},
        {"track": "t", "seed": 2, "rate": 1.2, "reward": -20.0},
        {"track": "t", "seed": 2, "rate": 1.0, "reward": -20.0},
        {"track": "u", "seed": 1, "rate": 1.4, "reward": -10.0},
    ]
    for order in (rows, rows[::-1]):
        best = {(r["track"], r["seed"]): r["rate"] for r in oracle(order)}
        assert best == {("t", 1): 1.2, ("t", 2): 1.0, ("u", 1): 1.4}


def test_the_clock_headroom_script_reports_every_rate_and_the_oracle() -> None:
    """experiments/clock_headroom.py runs the LQR at each rate on selection seeds; the oracle's mean
    schedule reward is at least every constant rate's, and its rates count the episodes."""
    script = EXPERIMENTS / "clock_headroom.py"
    args = ["--episodes", "2", "--seed", "1001", "--workers", "1"]
    res = _script(script, *args, "--tracks", "paper", "--rates", "1.0,1.3")
    assert res.returncode == 0, res.stderr[-2000:]
    row = next(line for line in res.stdout.splitlines() if line.startswith("| paper |"))
    cells = [c.strip() for c in row.strip("|").split(" | ")]
    assert len(cells) == 5, cells  # track, two rates, the oracle, its rates
    rewards = [float(c.split(" · ")[2].removesuffix(" s")) for c in cells[1:4]]
    assert rewards[2] >= max(rewards[:2]), rewards
    counts = re.fullmatch(r"1: (\d), 1\.3: (\d)", cells[4])
    assert counts is not None and int(counts[1]) + int(counts[2]) == 2, cells[4]
    bad = _script(script, *args, "--rates", "1.0,3")
    assert bad.returncode == 2 and "--rates" in bad.stderr
    refused = _script(script, *args[:-4], "--seed", "5")
    assert refused.returncode == 2 and "selection seeds" in refused.stderr


@pytest.mark.parametrize(
    ("script", "extra", "rows"),
    [
        (
            "lqr_sensors.py",
            ["--seed", "1004"],  # an episode the realistic track loses, so the recovery column counts one
            [
                "realistic",
                "no_noise",
                "exact_anemometer",
                "no_delay",
                "no_noise_no_delay",
                "no_noise_sharp",
                "exact_sharp",
                "pick_and_place",
                "pick_and_place_heading_5",
                "pick_and_place_heading_45",
                "pick_and_place_heading_90",
                "pick_and_place_start_heading",
            ],
        ),
        ("lqr_headroom.py", ["--tracks", "paper"], ["shipped (0.9, 0.8)", "speed 1.0, ramp 0.8"]),
    ],
)
def test_the_lqr_design_scripts_report_a_row_per_variant(
    script: str, extra: list[str], rows: list[str]
) -> None:
    """experiments/lqr_sensors.py and lqr_headroom.py run on selection seeds, print one table row per
    variant with its success count (lqr_sensors.py also its wins among the realistic track's losses),
    and refuse evaluation seeds."""
    path = EXPERIMENTS / script
    args = ["--episodes", "1", "--workers", "1"]
    res = _script(path, *args, "--seed", "1001", *extra)
    assert res.returncode == 0, res.stderr[-2000:]
    realistic_lost = 1 - int("| realistic | 1/1 " in res.stdout)
    for name in rows:
        line = next((x for x in res.stdout.splitlines() if x.startswith(f"| {name} |")), None)
        assert line is not None, (name, res.stdout)
        assert re.search(r"\| [01]/1 ", line), line
        if script == "lqr_sensors.py":  # a variant's wins among the realistic track's losses
            (successes, _), (won, lost) = (map(int, f) for f in re.findall(r"\| (\d+)/(\d+) ", line)[:2])
            assert lost == realistic_lost and won <= lost, line
            assert won == (successes if lost else 0), line
    if script == "lqr_sensors.py":  # seed 1004 is lost on the realistic track: its wind is reported
        assert re.search(r"realistic's 1 lost: mean wind speed U (\d+\.\d)–\1 m/s", res.stdout), res.stdout
    refused = _script(path, *args, *extra, "--seed", "5")
    assert refused.returncode == 2 and "selection seeds" in refused.stderr


def test_lqr_sensors_runs_the_chosen_variants_beside_realistic() -> None:
    """``--variants`` runs the named variants and always ``realistic`` (the recovery column counts its
    losses), in the table's order; an unknown name is refused, naming the option."""
    path = EXPERIMENTS / "lqr_sensors.py"
    args = ["--episodes", "1", "--workers", "1", "--seed", "1004"]
    res = _script(path, *args, "--variants", "exact_sharp")
    assert res.returncode == 0, res.stderr[-2000:]
    rows = [x.split(" | ")[0][2:] for x in res.stdout.splitlines() if x.startswith("| ") and "/1 |" in x]
    assert rows == ["realistic", "exact_sharp"], res.stdout
    bad = _script(path, *args, "--variants", "exact,sharp")
    assert bad.returncode == 2 and "--variants" in bad.stderr


def _anemometer_bound() -> Any:
    path = EXPERIMENTS / "anemometer_bound.py"
    spec = importlib.util.spec_from_file_location("anemometer_bound", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["anemometer_bound"] = module
    spec.loader.exec_module(module)
    return module


def test_anemometer_bound_against_a_simulated_ou_process() -> None:
    """The lag and reading errors equal those of a simulated OU process read through a 10-period mean
    plus noise, and the Kalman bound lies just below the best linear regression of the wind now on
    the last 40 readings (an estimate a filter can reach, fitted on one half, scored on the other)."""
    bound = _anemometer_bound()
    sigma, tau, window, noise, dt = 2.4, 3.0, 10, 0.5, 0.1
    errors = bound.anemometer_errors(sigma, tau, window, noise, dt)
    rng = np.random.default_rng(7)
    n, decay = 400_000, math.exp(-dt / tau)
    shocks = rng.standard_normal(n) * sigma * math.sqrt(1 - decay * decay)
    w = np.empty(n)
    w[0] = sigma * rng.standard_normal()
    for i in range(1, n):
        w[i] = decay * w[i - 1] + shocks[i]
    mean = np.convolve(w, np.ones(window) / window)[:n][window:]
    now = w[window:]
    reading = mean + noise * rng.standard_normal(mean.size)
    assert np.std(now - mean) == pytest.approx(errors.lag, rel=0.02)
    assert np.std(now - reading) == pytest.approx(errors.reading, rel=0.02)
    m = 40
    past = np.lib.stride_tricks.sliding_window_view(reading, m)  # readings t−m+1 … t
    target = now[m - 1 :]
    half = target.size // 2
    coef, *_ = np.linalg.lstsq(past[:half], target[:half], rcond=None)
    regression = float(np.std(past[half:] @ coef - target[half:]))
    assert errors.filtered <= regression * 1.01
    assert errors.filtered >= regression * 0.95
    assert errors.filtered < errors.reading


def test_anemometer_bound_limits_and_refusals() -> None:
    """Without averaging and noise the wind now is read exactly; bad arguments are refused."""
    bound = _anemometer_bound()
    exact = bound.anemometer_errors(2.0, 3.0, 1, 0.0, 0.1)
    assert exact.lag == 0.0 and exact.reading == 0.0 and exact.filtered < 1e-4
    with pytest.raises(ValueError, match="anemometer_errors"):
        bound.anemometer_errors(2.0, 3.0, 0, 0.5, 0.1)
    res = _script(Path(bound.__file__), "--speeds", "10,20")
    assert res.returncode == 0, res.stderr[-2000:]
    assert sum(line.startswith(("| 10 m/s |", "| 20 m/s |")) for line in res.stdout.splitlines()) == 4
    bad = _script(Path(bound.__file__), "--speeds", "-1")
    assert bad.returncode == 2 and "--speeds" in bad.stderr


def test_lqr_sensors_rounds_only_the_heading() -> None:
    """The heading variants change the observation's ``body_x`` alone: its yaw rounded to the step (0:
    the start heading), every other entry the true state's, on a box that turns in strong wind."""
    import gymnasium as gym

    import crane_env  # noqa: F401
    from crane_env.envs.contract import OBSERVATION

    path = EXPERIMENTS / "lqr_sensors.py"
    spec = importlib.util.spec_from_file_location("lqr_sensors", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    body_x = OBSERVATION.slice("body_x")
    for step in (45.0, 0.0):
        true_env = gym.make("CraneWindPickPlace-v0")
        rounded = module._RoundedHeading(gym.make("CraneWindPickPlace-v0"), step)
        obs_true, _ = true_env.reset(seed=1005)
        obs, _ = rounded.reset(seed=1005)
        yaws = []
        for _ in range(300):
            action = np.array([0.3, 0.0, 0.0, 0.0])
            obs_true, *_ = true_env.step(action)
            obs, *_ = rounded.step(action)
            rest = np.ones(obs.size, dtype=bool)
            rest[body_x] = False
            assert np.array_equal(obs[rest], obs_true[rest])
            yaw = math.degrees(math.atan2(obs[body_x][1], obs[body_x][0]))
            assert obs[body_x][2] == 0.0
            assert (yaw == 0.0) if step == 0.0 else (abs(yaw / step - round(yaw / step)) < 1e-9)
            yaws.append(math.degrees(math.atan2(obs_true[body_x][1], obs_true[body_x][0])))
        assert np.ptp(yaws) > 1.0  # the true heading did move


def test_the_start_distance_script_scores_the_moved_starts() -> None:
    """experiments/plain_start_distance.py scores an agent from the target (α = 0) and from the paper's
    start (α = 1) with the strict metrics, on selection seeds only: the LQR holds from the target."""
    script = EXPERIMENTS / "plain_start_distance.py"
    args = ["lqr", "--episodes", "1", "--seed", "1003"]
    res = _script(script, *args, "--alphas", "0")
    assert res.returncode == 0, res.stderr[-2000:]
    row = next(line for line in res.stdout.splitlines() if line.startswith("| 0 |"))
    assert row.split(" | ")[1] == "1/1"
    refused = _script(script, *args[:-2], "--seed", "5")
    assert refused.returncode == 2 and "selection seeds" in refused.stderr
    bad = _script(script, *args, "--alphas", "1.5")
    assert bad.returncode == 2 and "--alphas" in bad.stderr


def test_residual_clock_reads_the_rate_the_policy_sets_and_refuses_other_agents() -> None:
    """The shipped ppo_residual (a clocked residual on lqr_fast) over its first 0.5 s: a row per track, each rate
    within the clock's authority around 1.1 and the a₅ it stands for; an agent without a clock: exit 2."""
    res = _script(EXPERIMENTS / "residual_clock.py", *["ppo_residual", "--episodes", "1", "--seconds", "0.5"])
    assert res.returncode == 0, res.stderr[-2000:]
    rows = [line.split(" | ") for line in res.stdout.splitlines() if line.startswith("| ppo_residual |")]
    assert [r[1] for r in rows] == ["paper", "pick_and_place", "noisy", "storm"]
    for r in rows:
        rate, a5 = float(r[2]), float(r[3].rstrip(" |"))
        assert 0.8 - 1e-9 <= rate <= 1.4 + 1e-9 and rate == pytest.approx(1.1 + 0.3 * a5, abs=2e-3)
    refused = _script(EXPERIMENTS / "residual_clock.py", *["lqr", "--episodes", "1"])
    assert refused.returncode == 2 and "not a clocked residual" in refused.stderr
    assert (
        _script(EXPERIMENTS / "residual_clock.py", *["ppo_residual", "--seed", "0"]).returncode == 2
    )  # evaluation seeds
