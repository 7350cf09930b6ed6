"""agents.scale.sweep: the sweep file, the trial's train.py command line, and the smoke sweep on Ray Tune
interrupted after its first trial and resumed without redoing it."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from agents.learning.training import HYPERPARAMS
from agents.scale.sweep import load_sweep, train_argv

ROOT = Path(__file__).resolve().parent.parent

SMOKE = ROOT / "sweeps" / "smoke.yml"


def _write(tmp_path: Path, spec: dict) -> Path:
    path = tmp_path / "sweep.yml"
    path.write_text(yaml.safe_dump(spec))
    return path


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"search": "bayes"}, "search"),
        ({"parameters": {"seed": [0]}}, "parameters"),
        ({"parameters": {"algo": ["a2c"]}}, "algo"),
        ({"parameters": {"algo": ["ppo"], "seed": []}}, "seed"),
        ({"parameters": {"algo": ["ppo"], "learning_rate": {"uniform": [1e-4, 1e-3]}}}, "learning_rate"),
        ({"train": {"steps": 10}}, "train"),
        ({"train": {"config": {"ppo": "agents/learning/hyperparams/nope.yml"}}}, "config"),
        ({"benchmark": {"episodes": 1, "conditions": "steady"}}, "benchmark"),
        ({"num_samples": 0}, "num_samples"),
        ({"colour": "red"}, "colour"),
        ({"train": 5}, "train: expected a mapping"),
        ({"train": {"timesteps": -5}}, "timesteps: expected an integer >= 1"),
        ({"train": {"n_envs": "two"}}, "n_envs"),
        ({"train": {"overrides": {"sac": 3}}}, "overrides"),
        ({"benchmark": {"episodes": 0}}, "episodes"),
        ({"max_concurrent": -1}, "max_concurrent"),
    ],
)
def test_bad_sweep_files_raise_naming_the_key(tmp_path: Path, change: dict, field: str) -> None:
    spec = yaml.safe_load(SMOKE.read_text())
    spec.update(change)
    with pytest.raises(ValueError, match=field):
        load_sweep(_write(tmp_path, spec))


def test_trial_parameters_become_train_py_options() -> None:
    spec = load_sweep(SMOKE)
    params = {
        "algo": "sac",
        "seed": 3,
        "wind_speed": [0.0, 10.0],
        "randomize_load": True,
        "gamma": 0.99,
        "_train": spec["train"],
        "_benchmark": spec["benchmark"],
    }
    argv = train_argv(params, Path("/tmp/run"))
    assert "--no-progress" in argv
    argv.remove("--no-progress")
    opts = dict(zip(argv[::2], argv[1::2]))
    assert opts["--algo"] == "sac" and opts["--seed"] == "3" and opts["--timesteps"] == "512"
    assert opts["--config"] == str(HYPERPARAMS / "sac.yml")  # the package's file, absolute
    override = json.loads(opts["--override"])
    assert (
        override["env_kwargs"]
        == override["eval_env_kwargs"]
        == {"wind_speed": [0.0, 10.0], "randomize_load": True}
    )
    assert (
        override["gamma"] == 0.99 and override["learning_starts"] == 100
    )  # a parameter and the per-algo override


def _sweep(out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "agents.scale.sweep", "--config", str(SMOKE), "--out", str(out), *extra],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "RAY_DEDUP_LOGS": "0"},
        # not inherited as ignored; only signal.signal runs between fork and exec
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # noqa: PLW1509
    )


def _finished_trials(experiment: Path) -> list[Path]:
    return [p.parent for p in experiment.glob("run_trial_*/result.json") if p.stat().st_size > 0]


def test_smoke_sweep_interrupted_then_resumed(capsys, tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    experiment = out / "smoke"
    proc = _sweep(out)
    deadline = time.time() + 600  # a guard against a hang, generous: other tests run beside this one
    while not _finished_trials(experiment) and proc.poll() is None and time.time() < deadline:
        time.sleep(0.5)
    first = _finished_trials(experiment)
    assert len(first) == 1, proc.communicate()[0][-3000:] if proc.poll() is not None else "no trial finished"
    proc.send_signal(signal.SIGINT)  # Tune stops gracefully and saves its state
    log, _ = proc.communicate(timeout=300)
    assert proc.returncode != 0, log[-3000:]  # the sweep is not complete
    stamp = (first[0] / "run" / "run.json").stat().st_mtime_ns

    # without --resume an existing experiment is refused (a usage error: main(argv) here, as in
    # _usage_error, rather than a third interpreter importing Ray)
    assert "--resume" in _usage_error(capsys, ["--config", str(SMOKE), "--out", str(out)])

    resumed = _sweep(out, "--resume")
    log, _ = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, log[-3000:]
    assert (first[0] / "run" / "run.json").stat().st_mtime_ns == stamp  # the finished trial was not redone
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert sorted(r["algo"] for r in rows) == ["ppo", "sac"] and all(r["status"] == "done" for r in rows)
    for r in rows:
        assert (
            not Path(r["best_checkpoint"]).is_absolute()
            and (out / r["best_checkpoint"]).exists()
            and 0.0 <= float(r["success_rate"]) <= 1.0
        )
        assert float(r["median_final_error"]) > 0 and r["wind_speed"] == "0-20"
    assert "| ppo | 0-20 |" in (out / "summary.md").read_text()
    assert (out / "sweep.png").stat().st_size > 10_000


def test_random_search_space(tmp_path: Path) -> None:
    from ray.tune.search.sample import Categorical, Float, Integer

    from agents.scale.sweep import param_space

    spec = yaml.safe_load(SMOKE.read_text())
    spec.update(
        search="random",
        num_samples=4,
        parameters={
            "algo": ["ppo", "sac"],
            "seed": {"randint": [0, 100]},
            "learning_rate": {"loguniform": [1e-5, 1e-3]},
            "gamma": {"uniform": [0.98, 0.999]},
        },
    )
    space = param_space(load_sweep(_write(tmp_path, spec)))
    assert isinstance(space["algo"], Categorical) and space["algo"].categories == ["ppo", "sac"]
    assert isinstance(space["seed"], Integer) and (space["seed"].lower, space["seed"].upper) == (0, 100)
    assert isinstance(space["learning_rate"], Float) and space["learning_rate"].lower == 1e-5
    assert isinstance(space["gamma"], Float) and space["gamma"].upper == 0.999
    assert space["_train"]["timesteps"] == 512  # the fixed part rides along


# --- usage errors and failed trials ------------------------------------------------------------------
def _usage_error(capsys, argv: list[str]) -> str:
    from agents.scale.sweep import main

    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert ": error: " in last
    return last


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("name: x\nparameters: {algo: [ppo]\n", "malformed YAML at line"),
        ("parameters: {algo: [ppo]}\ntrain: 5\n", "train: expected a mapping, got 5"),
        ("parameters: {algo: [ppo]}\ntrain: {timesteps: -5}\n", "train: timesteps: expected an integer >= 1"),
    ],
)
def test_sweep_usage_errors_are_one_line(capsys, tmp_path: Path, text: str, expected: str) -> None:
    path = tmp_path / "sweep.yml"
    path.write_text(text)
    last = _usage_error(capsys, ["--config", str(path), "--out", str(tmp_path / "out")])
    assert expected in last, last
    assert not (tmp_path / "out").exists()


def test_sweep_refuses_an_unwritable_out_before_any_trial(capsys) -> None:
    last = _usage_error(capsys, ["--config", str(SMOKE), "--out", "/dev/null/x"])
    assert "--out: cannot write to /dev/null/x" in last


def test_a_trial_that_fails_says_why() -> None:
    from agents.scale.sweep import train_trial

    with pytest.raises(RuntimeError, match=r"exited with 2: .*--seed must be >= 0"):
        train_trial(["--seed", "-1", "--out", "/tmp/never-written", "--no-progress"])


def test_results_csv_gives_the_reason_of_a_failed_trial(tmp_path: Path) -> None:
    """A trial whose training refuses its options fails in Ray; results.csv says why."""
    spec = yaml.safe_load(SMOKE.read_text())
    spec.update(name="failing", parameters={"algo": ["ppo"], "learning_rate": ["fast"]})
    out = tmp_path / "sweep"
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "agents.scale.sweep",
            "--config",
            str(_write(tmp_path, spec)),
            "--out",
            str(out),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert res.returncode == 1, res.stdout[-3000:] + res.stderr[-3000:]
    with open(out / "results.csv") as f:
        (row,) = list(csv.DictReader(f))
    assert row["status"] == "error"
    assert "learning_rate: expected a number or 'lin_<number>', got 'fast'" in row["error"], row["error"]
    assert "\n" not in row["error"]
