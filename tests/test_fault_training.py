"""Faults in training runs: --resume keeps the evaluation history and the best model, survives truncated
checkpoints (falling back to the newest one that loads) and a kill mid-save; usage errors of the command
lines are one line and exit status 2, before any work."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from inprocess import run_main

ROOT = Path(__file__).resolve().parent.parent
SMALL = ["--n-envs", "2", "--seed", "1", "--eval-episodes", "1", "--no-progress"]


def _train(*args: str, wrapper: str | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    """``python -m agents.learning.training ARGS``, run as ``main(ARGS)`` in this process (tests/inprocess.py:
    the same files, messages and exit status, without a fresh interpreter's imports); with a ``wrapper``
    (a script around agents.learning.training.main that kills itself), in a subprocess."""
    if wrapper is None:
        from agents.learning.training import main

        return run_main(main, [*args, *SMALL], cwd=ROOT)
    return subprocess.run(
        [sys.executable, "-c", wrapper, *args, *SMALL],
        check=False,
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory) -> Path:
    """512 PPO steps: evaluations at 256 and 512, checkpoints at 256 and 512."""
    out = tmp_path_factory.mktemp("ppo") / "run"
    res = _train("--timesteps", "512", "--out", str(out), "--eval-freq", "256", "--checkpoint-freq", "256")
    assert res.returncode == 0, res.stderr[-3000:]
    return out


@pytest.fixture(scope="module")
def sac_config(tmp_path_factory) -> Path:
    hp = yaml.safe_load((ROOT / "agents/learning/hyperparams/sac.yml").read_text())
    hp["CraneWind-v0"].update(learning_starts=50, buffer_size=5_000, batch_size=32)
    path = tmp_path_factory.mktemp("cfg") / "sac.yml"
    path.write_text(yaml.safe_dump(hp))
    return path


SAC_OPTS = ["--algo", "sac", "--eval-freq", "100000", "--checkpoint-freq", "100"]


@pytest.fixture(scope="module")
def sac_run(tmp_path_factory, sac_config: Path) -> Path:
    """300 SAC steps, checkpoints (model, VecNormalize, replay buffer) at 100, 200 and 300."""
    out = tmp_path_factory.mktemp("sac") / "run"
    res = _train("--config", str(sac_config), "--timesteps", "300", "--out", str(out), *SAC_OPTS)
    assert res.returncode == 0, res.stderr[-3000:]
    return out


def _copy(run: Path, tmp_path: Path) -> Path:
    out = tmp_path / "run"
    shutil.copytree(run, out)
    return out


def _resume_ppo(out: Path, steps: int) -> subprocess.CompletedProcess:
    opts = ["--eval-freq", "256", "--checkpoint-freq", "256", "--resume"]
    return _train("--timesteps", str(steps), "--out", str(out), *opts)


# --- item 2: the evaluation history and the best model survive --resume ---------------------------------
@pytest.mark.parametrize("earlier", ["unbeatable", "poor"])
def test_resume_appends_to_the_evaluations_and_keeps_a_better_best_model(
    ppo_run: Path, tmp_path: Path, earlier: str
) -> None:
    out = _copy(ppo_run, tmp_path)
    with np.load(out / "evaluations.npz") as d:
        before = {k: d[k] for k in d.files}
    assert list(before["timesteps"]) == [256, 512]
    # set the earlier scores so that the resumed evaluations surely lose (or surely win)
    before["results"][:] = 1e6 if earlier == "unbeatable" else -1e9
    np.savez(out / "evaluations.npz", **before)
    best = (out / "best_model.zip").read_bytes()

    res = _resume_ppo(out, 1024)
    assert res.returncode == 0, res.stderr[-3000:]
    with np.load(out / "evaluations.npz") as d:
        assert list(d["timesteps"]) == [256, 512, 768, 1024]  # appended, not restarted
        np.testing.assert_array_equal(d["results"][:2], before["results"])
        np.testing.assert_array_equal(d["ep_lengths"][:2], before["ep_lengths"])
        assert np.all(d["results"][2:] < 1e5)
    if earlier == "unbeatable":
        assert (out / "best_model.zip").read_bytes() == best  # not replaced by a worse model
    else:
        assert (out / "best_model.zip").read_bytes() != best  # a better mean does replace it


@pytest.mark.parametrize(
    ("damage", "expected"),
    [
        ("timesteps longer", "3 timesteps but results has 2 rows"),
        ("results 1-D", "results has shape (2,), expected (2, episodes): one row per evaluation"),
    ],
)
def test_resume_refuses_a_damaged_evaluation_history_in_one_line(
    ppo_run: Path, tmp_path: Path, damage: str, expected: str
) -> None:
    """An evaluations.npz whose arrays do not fit together is refused, naming what is wrong, before any
    learning; nothing in the run folder changes."""
    out = _copy(ppo_run, tmp_path)
    with np.load(out / "evaluations.npz") as d:
        arrays = {k: d[k] for k in d.files}
    if damage == "timesteps longer":
        arrays["timesteps"] = np.append(arrays["timesteps"], 768)
    else:
        arrays["results"] = arrays["results"][:, 0]
    np.savez(out / "evaluations.npz", **arrays)
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    res = _resume_ppo(out, 1024)
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr[-3000:]
    last = res.stderr.strip().splitlines()[-1]
    assert f"error: --resume: {out / 'evaluations.npz'} is damaged: {expected}" in last, last
    assert "differs" not in res.stderr
    assert {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


# --- item 3: truncated checkpoints, a kill mid-save --------------------------------------------------
@pytest.mark.parametrize("broken", ["rl_model_512_steps.zip", "rl_model_vecnormalize_512_steps.pkl"])
def test_resume_falls_back_past_a_truncated_checkpoint(ppo_run: Path, tmp_path: Path, broken: str) -> None:
    out = _copy(ppo_run, tmp_path)
    _truncate(out / "checkpoints" / broken)
    res = _resume_ppo(out, 768)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "resuming from rl_model_256_steps.zip at 256 steps" in res.stdout
    assert "skipped the newer rl_model_512_steps.zip" in res.stdout
    assert f"skipping checkpoint rl_model_512_steps.zip: {broken} does not load" in res.stderr
    assert (out / "final_model.zip").exists()


def test_sac_resume_falls_back_past_a_truncated_replay_buffer(
    sac_run: Path, tmp_path: Path, sac_config: Path
) -> None:
    out = _copy(sac_run, tmp_path)
    _truncate(out / "checkpoints" / "rl_model_replay_buffer_300_steps.pkl")
    res = _train("--config", str(sac_config), "--timesteps", "400", "--out", str(out), *SAC_OPTS, "--resume")
    assert res.returncode == 0, res.stderr[-3000:]
    assert "resuming from rl_model_200_steps.zip at 200 steps" in res.stdout
    assert "rl_model_replay_buffer_300_steps.pkl does not load" in res.stderr


def test_resume_refuses_when_no_checkpoint_loads(ppo_run: Path, tmp_path: Path) -> None:
    out = _copy(ppo_run, tmp_path)
    for zip_ in (out / "checkpoints").glob("rl_model_*_steps.zip"):
        _truncate(zip_)
    res = _resume_ppo(out, 768)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "--resume: none of the 2 checkpoints" in res.stderr.strip().splitlines()[-1]


#: agents.learning.training.main, killed by SIGKILL halfway through writing its second replay buffer checkpoint.
KILLED_MID_SAVE = """
import os, pickle, signal, sys
from stable_baselines3.common.buffers import ReplayBuffer
from agents.learning.training import main

real_dump, calls = pickle.dump, []

def dump(obj, file, *args, **kwargs):
    if isinstance(obj, ReplayBuffer):
        calls.append(obj)
        if len(calls) == 2:
            data = pickle.dumps(obj, *args, **kwargs)
            file.write(data[: len(data) // 2])
            file.flush()
            os.kill(os.getpid(), signal.SIGKILL)
    return real_dump(obj, file, *args, **kwargs)

pickle.dump = dump
sys.exit(main(sys.argv[1:]))
"""


def test_sigkill_while_saving_a_checkpoint_then_resume(tmp_path: Path, sac_config: Path) -> None:
    out = tmp_path / "killed"
    cfg = ["--config", str(sac_config), "--out", str(out), *SAC_OPTS]
    res = _train("--timesteps", "1000", *cfg, wrapper=KILLED_MID_SAVE)
    assert res.returncode == -9, res.stderr[-3000:]  # SIGKILL: no handler ran
    res = _train("--timesteps", "300", *cfg, "--resume")
    assert res.returncode == 0, res.stderr[-3000:]
    assert "resuming from rl_model_100_steps.zip at 100 steps" in res.stdout
    assert not list(out.rglob("*.tmp"))  # the partial file is gone


# --- item 8: usage errors of the command lines ----------------------------------------------------------
def _usage_error(capsys, main, argv: list[str]) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert ": error: " in last
    return last


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--config", "/nonexistent.yml"], "/nonexistent.yml does not exist"),
        (["--config", "{bad}"], "malformed YAML at line"),
        (["--env", "CraneWindStorm-v0"], "--env: "),  # ppo.yml has no block for the storm track
        (["--env", "Pendulum-v1"], "--env: invalid choice"),
        (["--seed", "-1"], "--seed must be >= 0"),
        (["--out", "{file}"], "exists and is not a folder"),
        (["--out", "/dev/null/x"], "--out: cannot write to /dev/null/x"),
        (["--override", '{"foo": 1}'], "--override: 'foo' is not a hyperparameter of PPO"),
        (["--override", "[1]"], "expected a JSON object"),
        (["--override", '{"learning_rate": "fast"}'], "learning_rate: expected a number"),
        (["--override", '{"env_kwargs": {"wind_sped": 3}}'], "wind_sped"),
    ],
)
def test_train_usage_errors_are_one_line(capsys, tmp_path: Path, argv: list[str], expected: str) -> None:
    from agents.learning.training import main

    bad = tmp_path / "bad.yml"
    bad.write_text("CraneWind-v0:\n  n_envs: [2\n  policy: MlpPolicy\n")
    existing = tmp_path / "file"
    existing.write_text("")
    argv = [a.replace("{bad}", str(bad)).replace("{file}", str(existing)) for a in argv]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "run")]
    last = _usage_error(capsys, main, [*argv, "--timesteps", "10", "--no-progress"])
    assert expected in last, last
    assert not (tmp_path / "run" / "run.json").exists()  # nothing ran


def test_train_usage_error_in_a_subprocess_has_no_traceback(tmp_path: Path) -> None:
    res = subprocess.run(
        [sys.executable, "-m", "agents.learning.training", "--seed", "-5", "--out", str(tmp_path / "run")],
        check=False,
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.strip().splitlines()[-1].endswith("error: --seed must be >= 0 and < 2**31, got -5")


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--agents", "replay", "--seed", "-1"], "--seed: expected an integer >= 0"),
        (["--agents", "replay", "--out", "/dev/null/x"], "--out: cannot write to /dev/null/x"),
        (["--agents", "replay,dqn"], "cannot load 'dqn'"),
    ],
)
def test_benchmark_usage_errors_come_before_the_episodes(
    capsys, monkeypatch, argv: list[str], expected: str
) -> None:
    from agents.benchmark import cli, runner

    def run(*args, **kwargs):
        raise AssertionError("the episodes ran before the usage error")

    monkeypatch.setattr(runner, "run", run)
    last = _usage_error(capsys, cli.main, [*argv, "--episodes", "1", "--no-plots", "--no-progress"])
    assert expected in last, last


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("# a README without a leaderboard\n", "no leaderboard markers"),
        ("{end}\n{begin}\n", "its leaderboard markers are in the wrong order"),
    ],
)
def test_benchmark_readme_without_its_markers_is_refused_before_the_episodes(
    capsys, monkeypatch, tmp_path: Path, text: str, expected: str
) -> None:
    from agents.benchmark import cli, runner
    from agents.benchmark.report import LEADERBOARD_BEGIN, LEADERBOARD_END

    def run(*args, **kwargs):
        raise AssertionError("the episodes ran before the usage error")

    monkeypatch.setattr(runner, "run", run)
    readme = tmp_path / "README.md"
    readme.write_text(text.format(begin=LEADERBOARD_BEGIN, end=LEADERBOARD_END))
    before = readme.read_text()
    argv = ["--agents", "replay", "--readme", str(readme), "--out", str(tmp_path / "out")]
    last = _usage_error(capsys, cli.main, [*argv, "--episodes", "1", "--no-plots", "--no-progress"])
    assert f"--readme: {readme}: {expected}" in last, last
    assert readme.read_text() == before


# --- select_checkpoint on damaged runs ------------------------------------------------------------------
@pytest.fixture(scope="module")
def untrained_run(tmp_path_factory) -> Path:
    """A run folder as train.py leaves it, with untrained PPO models (no learning: only the files
    matter): run.json, checkpoints at 100 and 200 steps, the final model at 300."""
    import json

    import gymnasium as gym
    from stable_baselines3 import PPO

    import crane_env  # noqa: F401  (registers the env)

    run = tmp_path_factory.mktemp("untrained") / "run"
    (run / "checkpoints").mkdir(parents=True)
    env = gym.make("CraneWind-v0")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0, device="cpu")
    for path in (run / "checkpoints/rl_model_100_steps.zip", run / "checkpoints/rl_model_200_steps.zip"):
        model.save(path)
    model.save(run / "final_model.zip")
    names = list(env.unwrapped.observation_names)  # type: ignore[attr-defined]
    meta = {"algo": "ppo", "hyperparams": {}, "observation_names": names, "final_timesteps": 300}
    (run / "run.json").write_text(json.dumps(meta))
    return run


def _no_episodes(monkeypatch) -> None:
    from agents.learning import select_checkpoint

    def run(*args, **kwargs):
        raise AssertionError("the episodes ran before the usage error")

    monkeypatch.setattr(select_checkpoint, "run_benchmark", run)


@pytest.mark.parametrize(
    ("damage", "extra", "expected"),
    [
        ("no run.json", [], "run.json: missing"),
        ("run.json not JSON", [], "run.json: not valid JSON (line 1, column 2"),
        ("run.json a list", [], "run.json: expected a JSON object, got list"),
        ("every candidate truncated", [], "none of the 3 candidates loads"),
        ("none", ["--out", "/dev/null/x"], "--out: cannot write to /dev/null/x"),
        ("none", ["--against", "lqr,dqn"], "--against: cannot load 'dqn'"),
        ("no such folder", [], "no such folder"),
    ],
)
def test_select_checkpoint_refuses_a_damaged_run_in_one_line_before_the_episodes(
    capsys, monkeypatch, untrained_run: Path, tmp_path: Path, damage: str, extra: list[str], expected: str
) -> None:
    from agents.learning.select_checkpoint import main as select

    _no_episodes(monkeypatch)
    run = _copy(untrained_run, tmp_path)
    if damage == "no run.json":
        (run / "run.json").unlink()
    elif damage == "run.json not JSON":
        (run / "run.json").write_text("{algo: ppo")
    elif damage == "run.json a list":
        (run / "run.json").write_text("[1, 2]")
    elif damage == "every candidate truncated":
        for zip_ in [*run.glob("checkpoints/*.zip"), run / "final_model.zip"]:
            _truncate(zip_)
    elif damage == "no such folder":
        run = tmp_path / "nowhere"
    out = ["--out", str(tmp_path / "shipped")] if "--out" not in extra else []
    last = _usage_error(capsys, select, [str(run), *out, *extra, "--episodes", "1", "--tracks", "paper"])
    assert expected in last, last
    assert not (tmp_path / "shipped" / "selection.json").exists()


def test_select_checkpoint_skips_a_truncated_checkpoint_and_a_misnamed_one_with_a_note(
    capsys, untrained_run: Path, tmp_path: Path
) -> None:
    import json

    from agents.learning.select_checkpoint import main as select

    run = _copy(untrained_run, tmp_path)
    _truncate(run / "checkpoints/rl_model_200_steps.zip")
    shutil.copy(run / "checkpoints/rl_model_100_steps.zip", run / "checkpoints/rl_model_final_steps.zip")
    shipped = tmp_path / "shipped"
    argv = [str(run), "--out", str(shipped), "--episodes", "1", "--tracks", "paper", "--workers", "1"]
    assert select(argv) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert "skipping rl_model_200_steps.zip:" in err and "not a readable SB3 model zip" in err
    assert "rl_model_final_steps.zip: not a checkpoint's name" in err
    selection = json.loads((shipped / "selection.json").read_text())
    scored = [Path(s["model"]).name for s in selection["scores"]]
    assert scored == ["rl_model_100_steps.zip", "final_model.zip"]
    assert [Path(s["model"]).name for s in selection["skipped"]] == ["rl_model_200_steps.zip"]
    assert (shipped / "best_model.zip").is_file()
