"""train.py's run folders and configs: a fresh run refuses a folder holding another run's files,
``--resume`` continues only its own run's checkpoints and refuses an evaluation history it cannot
read, and a config whose values cannot build the model, its normalisation or its callbacks is a usage
error naming the key, before any file is written."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest
from inprocess import run_main

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parent.parent
#: one rollout of 128 steps (2 sub-environments), so a run of 128 steps has no checkpoint at 256
SHORT = ["--override", json.dumps({"n_steps": 64, "batch_size": 64})]
FAST = [
    "--n-envs",
    "2",
    "--eval-freq",
    "128",
    "--eval-episodes",
    "1",
    "--checkpoint-freq",
    "128",
    "--no-progress",
]


def _train(*args: str):  # type: ignore[no-untyped-def]
    from agents.learning.training import main

    return run_main(main, [*args, *FAST], cwd=ROOT)


def _tree(folder: Path) -> dict[str, str]:
    """Every file and folder under ``folder`` with its content's hash (folders: "")."""
    if not folder.exists():
        return {}
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else ""
        for p in sorted(folder.rglob("*"))
    }


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> tuple[Path, Path]:  # type: ignore[no-untyped-def]
    """Run a (checkpoints at 128 and 256 steps) and run b (a checkpoint at 128 steps)."""
    base = tmp_path_factory.mktemp("runs")
    for name, steps in (("a", "256"), ("b", "128")):
        res = _train("--timesteps", steps, "--seed", "1", "--out", str(base / name), *SHORT)
        assert res.returncode == 0, res.stderr[-2000:]
    return base / "a", base / "b"


def test_a_fresh_run_refuses_a_folder_holding_another_runs_files(tmp_path: Path) -> None:
    out = tmp_path / "used"
    (out / "checkpoints").mkdir(parents=True)
    (out / "run.json").write_text(json.dumps({"algo": "ppo"}))
    (out / "checkpoints" / "rl_model_4096_steps.zip").write_bytes(b"another run's model")
    before = _tree(out)
    res = _train("--timesteps", "16", "--out", str(out))
    assert res.returncode == 2, res.stderr[-2000:]
    last = res.stderr.strip().splitlines()
    assert len(last) == 1 and "holds another run's files (run.json, checkpoints/rl_model_4096" in last[0]
    assert _tree(out) == before  # nothing written, nothing moved


def test_resume_continues_only_its_own_runs_checkpoints(runs: tuple[Path, Path], tmp_path: Path) -> None:
    a, b_done = runs
    b = tmp_path / "b"
    shutil.copytree(b_done, b)
    for name in ("rl_model_256_steps.zip", "rl_model_vecnormalize_256_steps.pkl"):  # a's newer one
        shutil.copy(a / "checkpoints" / name, b / "checkpoints" / name)
    res = _train("--timesteps", "256", "--seed", "1", "--out", str(b), "--resume", *SHORT)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "resuming from rl_model_128_steps.zip at 128 steps" in res.stdout, res.stdout
    assert "skipping rl_model_256_steps.zip: not saved by the run in" in res.stderr
    meta = json.loads((b / "run.json").read_text())
    assert meta["run_id"] == json.loads((b_done / "run.json").read_text())["run_id"]
    assert meta["run_id"] != json.loads((a / "run.json").read_text())["run_id"]


def test_resume_refuses_an_unreadable_evaluation_history(runs: tuple[Path, Path], tmp_path: Path) -> None:
    b = tmp_path / "b"
    shutil.copytree(runs[1], b)
    data = (b / "evaluations.npz").read_bytes()
    (b / "evaluations.npz").write_bytes(data[: len(data) // 2])  # truncated
    before = _tree(b)
    res = _train("--timesteps", "256", "--seed", "1", "--out", str(b), "--resume", *SHORT)
    assert res.returncode == 2, res.stderr[-2000:]
    assert "evaluations.npz does not load" in res.stderr.strip().splitlines()[-1]
    assert _tree(b) == before  # best_model.zip and its statistics kept


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ({"normalize": {"bogus": 1}}, "'normalize'"),
        ({"batch_size": 0}, "'batch_size'"),
        ({"policy": "FooPolicy"}, "'policy'"),
        ({"policy_kwargs": {"bogus": 1}}, "'policy_kwargs'"),
        ({"gamma": "high"}, "gamma: expected a finite number"),
        ({"normalize_advantage": "yes"}, "normalize_advantage: expected true or false"),
    ],
)
def test_a_bad_hyperparameter_value_is_one_line_before_anything_is_written(
    tmp_path: Path, override: dict, key: str
) -> None:
    out = tmp_path / "run"
    res = _train("--timesteps", "16", "--out", str(out), "--override", json.dumps(override))
    assert res.returncode == 2, res.stderr[-2000:]
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and ": error: " in lines[0] and key in lines[0], lines
    assert not out.exists()


def test_a_bad_value_in_the_config_file_names_the_key(tmp_path: Path) -> None:
    config = tmp_path / "cfg.yml"
    config.write_text("CraneWind-v0:\n  policy: MlpPolicy\n  n_steps: 64\n  normalize: {bogus: 1}\n")
    res = _train("--timesteps", "16", "--out", str(tmp_path / "run"), "--config", str(config))
    assert res.returncode == 2 and "'normalize'" in res.stderr.strip().splitlines()[-1]
    assert not (tmp_path / "run").exists()


def test_a_mixture_block_with_the_start_curriculum_is_refused_before_anything_is_written(
    tmp_path: Path,
) -> None:
    out = tmp_path / "run"
    callback = {"callback": ["agents.learning.start_curriculum.StartCurriculum"]}
    res = _train(
        "--timesteps",
        "16",
        "--env",
        "CraneWindMixture-v0",
        "--out",
        str(out),
        "--override",
        json.dumps(callback),
    )
    assert res.returncode == 2, res.stderr[-2000:]
    assert "callback: StartCurriculum: needs a track's batch" in res.stderr.strip().splitlines()[-1]
    assert not out.exists()  # no run.json, no tb/
