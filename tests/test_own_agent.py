"""Your own agent on the leaderboard: ``--agents module:Class`` / ``path.py:Class``, the Python call
:func:`agents.benchmark.evaluate`, and docs/own-agent.md, whose code blocks run here as written."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from inprocess import run_main

import agents
from agents.base import BatchedCopies, batch_agent
from agents.benchmark import Evaluation, evaluate
from agents.benchmark.cli import main
from agents.registry import KINDS, REGISTRY, kind_of, load_class
from crane_env.envs.contract import OBSERVATION

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "own-agent.md"


def _python_blocks(page: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.DOTALL)


@pytest.fixture
def p_agent(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The page's p_agent.py, saved as the page says, importable from the working directory."""
    path = tmp_path / "p_agent.py"
    path.write_text(_python_blocks(PAGE)[0])
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    yield path
    sys.modules.pop("p_agent", None)


def test_the_pages_python_call_runs_as_written(p_agent: Path) -> None:
    namespace: dict = {}
    exec(compile(_python_blocks(PAGE)[1], str(PAGE), "exec"), namespace)  # noqa: S102 - the page's own code
    result = namespace["result"]
    assert isinstance(result, Evaluation) and result.name == "p_agent" and result.kind == "custom"
    assert len(result.records) == 8 and {r.agent for r in result.records} == {"p_agent", "lqr_fast"}
    assert all(r.seed >= 1000 for r in result.records)  # selection seeds, as the page says
    assert result.row.startswith("| p_agent | custom | ") and result.row in result.leaderboard
    assert "| lqr_fast | classical | 4/4" in result.leaderboard
    # the page's claim: the proportional agent reaches for the target but does not succeed
    assert result.successes("paper") == 0


def test_the_pages_batch_form_steps_copies_of_the_agent(p_agent: Path) -> None:
    namespace: dict = {}
    exec(compile(_python_blocks(PAGE)[2], str(PAGE), "exec"), namespace)  # noqa: S102 - the page's own code
    agent = namespace["PAgent"]()
    batch = batch_agent(agent, 3)
    assert isinstance(batch, BatchedCopies)
    obs = np.random.default_rng(0).normal(size=(3, OBSERVATION.size)).astype(np.float32)
    actions = batch.act(obs, np.array([True, False, True]))
    np.testing.assert_array_equal(actions[[0, 2]], [agent.act(obs[0], {}), agent.act(obs[2], {})])
    assert not actions[1].any()


def test_the_pages_command_puts_a_module_class_on_the_leaderboard(p_agent: Path) -> None:
    page = PAGE.read_text()
    command = re.search(r"```bash\n(python -m agents.benchmark .*?)```", page, flags=re.DOTALL)
    assert command is not None
    argv = command.group(1).replace("\\\n", " ").split()[3:]
    assert "p_agent:PAgent" in argv[argv.index("--agents") + 1]
    argv[argv.index("--episodes") + 1] = "2"  # the page's command, shorter
    res = run_main(main, [*argv, "--workers", "1", "--no-plots", "--no-progress"], cwd=p_agent.parent)
    assert res.returncode == 0, res.stderr[-2000:]
    board = (p_agent.parent / "results" / "p_agent" / "leaderboard.md").read_text()
    assert "| p_agent:PAgent | custom | 0/2" in board
    assert "| zero | baseline | 0/2" in board and "| lqr_fast | classical | 2/2" in board


def test_a_file_path_class_runs_in_worker_processes(p_agent: Path, tmp_path: Path) -> None:
    spec = f"{p_agent}:PAgent"
    out = tmp_path / "bench"
    argv = ["--agents", spec, "--tracks", "paper", "--episodes", "2", "--seed", "1000", "--out", str(out)]
    res = run_main(main, [*argv, "--workers", "2", "--no-plots", "--no-progress"])
    assert res.returncode == 0, res.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["kinds"] == {spec: "custom"} and summary["tracks"]["paper"][spec]["episodes"] == 2
    # the same actions as the object built here
    agent = load_class(spec)
    obs = np.zeros(OBSERVATION.size, np.float32)
    assert agent.act(obs, {}).shape == (4,)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("no_such_module_xyz:Agent", "no module named 'no_such_module_xyz'"),
        ("p_agent:Nope", "has no 'Nope'"),
        ("p_agent:JOINT_ERRORS", "is a slice, not a class"),
        ("missing.py:PAgent", "no such file"),
        ("p_agent.np", "neither one of"),
    ],
)
def test_a_bad_spec_is_one_line_and_exit_2_before_any_episode(
    p_agent: Path, tmp_path: Path, spec: str, message: str
) -> None:
    out = tmp_path / "never"
    res = run_main(
        main, ["--agents", f"zero,{spec}", "--tracks", "paper", "--episodes", "1", "--out", str(out)]
    )
    assert res.returncode == 2
    last = res.stderr.strip().splitlines()[-1]
    assert message in last and "Traceback" not in res.stderr and spec in last
    assert not (out / "results.csv").exists()


def test_evaluate_refuses_bad_arguments_naming_them() -> None:
    for kwargs, field in (
        ({"episodes": 0}, "^episodes"),
        ({"seed": -1}, "^seed"),
        ({"tracks": "moon"}, "moon"),
        ({"kind": "magic"}, "^kind"),
        ({"against": ["zero"]}, "^name"),
    ):
        with pytest.raises(ValueError, match=field):
            evaluate(agents.baselines.ZeroAgent(), **kwargs)
    with pytest.raises(ValueError, match="^agent"):
        evaluate(object())  # type: ignore[arg-type]


def test_every_registry_entry_says_what_it_is() -> None:
    assert all(e.kind in KINDS for e in REGISTRY.values())
    assert kind_of("ppo_residual") == kind_of("ppo") == "residual" and kind_of("ppo_plain") == "plain"
    assert kind_of("lqr_fast") == "classical" and kind_of("replay") == "open-loop"
    assert kind_of("zero") == "baseline"
    # a shipped run's kind comes from its run.json, by path as by name
    assert kind_of(agents.MODELS_DIR / "sac_residual") == "residual"
    assert kind_of(agents.MODELS_DIR / "ppo_plain") == "plain"


def test_the_old_name_runs_under_the_new_one_with_a_note(tmp_path: Path) -> None:
    out = tmp_path / "bench"
    argv = ["--agents", "ppo,ppo_residual", "--tracks", "paper", "--episodes", "1", "--seed", "1000"]
    res = run_main(main, [*argv, "--out", str(out), "--workers", "1", "--no-plots", "--no-progress"])
    assert res.returncode == 0, res.stderr[-2000:]
    assert "note: 'ppo' is now called 'ppo_residual'" in res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["agents"] == ["ppo_residual"] and summary["kinds"] == {"ppo_residual": "residual"}
