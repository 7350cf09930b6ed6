"""The command lines' one error path (agents/cli_errors.py): every entry point's usage error is one
line on stderr with exit status 2, before any work, including the cases of select_checkpoint,
learning_curve and the experiment scripts that used to run on, or end in a traceback."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from inprocess import run_main, script_main

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parent.parent
EXPERIMENTS = ROOT / "experiments"
SELECTION = ROOT / "agents" / "models" / "ppo_residual" / "selection.json"


def _one_line_error(res: Any) -> str:
    assert res.returncode == 2, (res.returncode, res.stderr[-2000:])
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and ": error: " in lines[0], lines
    assert "Traceback" not in res.stderr
    return lines[0]


def _mains() -> dict[str, Any]:
    from agents.benchmark.cli import main as benchmark
    from agents.benchmark.stages import main as stages
    from agents.learning.distill import main as distill
    from agents.learning.learning_curve import main as learning_curve
    from agents.learning.select_checkpoint import main as select_checkpoint
    from agents.learning.training import main as train
    from agents.scale.sweep import main as sweep

    found = {
        "train": train,
        "benchmark": benchmark,
        "select_checkpoint": select_checkpoint,
        "learning_curve": learning_curve,
        "sweep": sweep,
        "stages": stages,
        "distill": distill,
    }
    for script in sorted(EXPERIMENTS.glob("*.py")):
        found[f"experiments/{script.name}"] = script_main(script)
    return found


@pytest.mark.parametrize("name", sorted(_mains()))
def test_every_entry_point_reports_a_usage_error_in_one_line(name: str) -> None:
    _one_line_error(run_main(_mains()[name], ["--no-such-option"], cwd=ROOT))


@pytest.mark.parametrize(("option", "value"), [("--last", "-1"), ("--workers", "0")])
def test_select_checkpoint_refuses_counts_out_of_range(tmp_path: Path, option: str, value: str) -> None:
    from agents.learning.select_checkpoint import main

    line = _one_line_error(run_main(main, [str(tmp_path), "--out", str(tmp_path / "o"), option, value]))
    assert f"argument {option}: expected an integer >= " in line, line


def _selection(**changes: Any) -> dict[str, Any]:
    data = json.loads(SELECTION.read_text())
    for key, value in changes.items():
        if value is None:
            data.pop(key)
        else:
            data[key] = value
    return data


@pytest.mark.parametrize(
    ("data", "problem"),
    [
        (_selection(scores=[]), "'scores' is not a non-empty list"),
        (_selection(scores=[{"steps": 1}]), "scores[0] has no number 'success_rate'"),
        (_selection(tracks=None), "'tracks' is not a non-empty list"),
        (_selection(scores={"steps": 1}), "'scores' is not a non-empty list"),
        (_selection(best={"steps": 1, "success_rate": 0.5}), "'best' has no number"),
        (_selection(against=[{"agent": "lqr"}]), "against[0] has no number 'success_rate'"),
    ],
)
def test_learning_curve_refuses_a_damaged_selection(tmp_path: Path, data: Any, problem: str) -> None:
    from agents.learning.learning_curve import main

    path = tmp_path / "selection.json"
    path.write_text(json.dumps(data))
    out = tmp_path / "curve.png"
    line = _one_line_error(run_main(main, ["--selection", str(path), "--out", str(out)]))
    assert problem in line, line
    assert not out.exists()


def test_learning_curve_refuses_an_out_it_cannot_write(tmp_path: Path) -> None:
    from agents.learning.learning_curve import main

    line = _one_line_error(run_main(main, ["--selection", str(SELECTION), "--out", "/dev/null/curve.png"]))
    assert "--out: cannot write /dev/null/curve.png" in line


def test_learning_curve_refuses_a_truncated_evaluation_history(tmp_path: Path) -> None:
    import numpy as np

    from agents.learning.learning_curve import main

    run = tmp_path / "run"
    run.mkdir()
    np.savez(
        run / "evaluations.npz", timesteps=np.arange(3), results=np.ones((3, 2)), ep_lengths=np.ones((3, 2))
    )
    data = (run / "evaluations.npz").read_bytes()
    (run / "evaluations.npz").write_bytes(data[: len(data) // 2])
    line = _one_line_error(run_main(main, [str(run), "--out", str(tmp_path / "c.png")]))
    assert "evaluations.npz does not load" in line
    assert not (tmp_path / "c.png").exists()


@pytest.mark.parametrize("seconds", ["inf", "nan", "0", "-3"])
def test_residual_clock_refuses_seconds_that_are_not_a_finite_duration(seconds: str) -> None:
    res = run_main(script_main(EXPERIMENTS / "residual_clock.py"), ["ppo", "--seconds", seconds], cwd=ROOT)
    assert "argument --seconds: expected a " in _one_line_error(res)


@pytest.mark.parametrize("script", ["residual_clock.py", "plain_start_distance.py", "schedule_rates.py"])
def test_an_unknown_agent_is_refused_before_any_output(script: str) -> None:
    res = run_main(script_main(EXPERIMENTS / script), ["no_such_agent"], cwd=ROOT)
    assert "cannot load 'no_such_agent'" in _one_line_error(res)
    assert res.stdout == ""
