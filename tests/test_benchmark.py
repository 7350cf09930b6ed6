"""agents.benchmark v2: tracks and the seed protocol, the runner (same episodes for every agent, the
same results on one or two cores), the written results, the leaderboard and the command line."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from inprocess import run_main

from agents.benchmark import (
    EVALUATION_SEEDS,
    SELECTION_SEEDS,
    TRACKS,
    format_leaderboard,
    resolve_tracks,
    run,
    summarise,
    write_outputs,
)
from agents.benchmark.cli import main
from agents.benchmark.report import LEADERBOARD_BEGIN, LEADERBOARD_END, update_readme
from crane_env.envs.tracks import TRAINING_SEED_BASE, seed_range, training_seed

REQUIRED_COLUMNS = {
    "track",
    "agent",
    "seed",
    "success",
    "settle_time",
    "time_bound",
    "final_error",
    "residual_amplitude",
    "failure",
}


def test_seed_ranges_stay_disjoint() -> None:
    evaluation, selection = set(EVALUATION_SEEDS), set(SELECTION_SEEDS)
    assert evaluation.isdisjoint(selection) and min(evaluation) == 0 and max(evaluation) == 999
    assert min(selection) == 1000 and max(selection) == 1999
    training = {training_seed(s, i) for s in range(20) for i in range(64)}
    assert training.isdisjoint(evaluation | selection) and min(training) == TRAINING_SEED_BASE
    assert (
        seed_range(5) == "evaluation" and seed_range(1500) == "selection" and seed_range(10**6) == "training"
    )


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--seed", "0"], "selection seeds"),  # evaluation seeds
        (["--seed", "1990", "--episodes", "20"], "selection seeds"),  # runs past 1999
        (["--episodes", "0"], "--episodes"),
    ],
)
def test_the_design_scripts_run_on_selection_seeds_only(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    from agents.benchmark.cli import selection_parser, selection_seeds

    parser = selection_parser("a design script")
    assert selection_seeds(parser, parser.parse_args([])) == range(1000, 1020)
    with pytest.raises(SystemExit) as exit_info:
        selection_seeds(parser, parser.parse_args(argv))
    assert exit_info.value.code == 2 and message in capsys.readouterr().err


def test_tracks_resolve_by_name_or_id() -> None:
    assert [t.name for t in resolve_tracks(None)] == ["paper", "pick_and_place", "noisy", "storm"]
    assert [t.name for t in resolve_tracks("storm, CraneWind-v0")] == ["storm", "paper"]
    with pytest.raises(ValueError, match="^track"):
        resolve_tracks("paper,moon")


@pytest.fixture(scope="module")
def records():  # type: ignore[no-untyped-def]
    tracks = resolve_tracks("paper,noisy")
    return run(["replay", "direct_zv"], tracks, [0, 1], workers=1, progress=False)


def test_every_agent_meets_the_same_episodes(records) -> None:  # type: ignore[no-untyped-def]
    assert len(records) == 2 * 2 * 2
    by = {(r.track, r.agent, r.seed): r for r in records}
    for track in ("paper", "noisy"):
        for seed in (0, 1):
            a, b = by[(track, "replay", seed)], by[(track, "direct_zv", seed)]
            assert a.wind_speed == b.wind_speed and a.load_mass == b.load_mass
            assert np.array_equal(a.target, b.target) and a.metrics.time_bound == b.metrics.time_bound
    # the replay never settles on the paper move: it ends 1 m off the point target
    assert not by[("paper", "replay", 0)].metrics.success
    assert by[("paper", "replay", 0)].metrics.final_error > 0.5


def test_two_processes_give_the_same_records(records) -> None:  # type: ignore[no-untyped-def]
    again = run(["replay", "direct_zv"], resolve_tracks("paper,noisy"), [0, 1], workers=2, progress=False)
    assert json.dumps([r.row() for r in again]) == json.dumps([r.row() for r in records])  # NaN-safe
    assert all(np.array_equal(a.com, b.com) for a, b in zip(again, records))


def test_written_results_and_leaderboard(records, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    summary = write_outputs(records, tmp_path, {"command": "test"})
    with open(tmp_path / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(records) and REQUIRED_COLUMNS <= set(rows[0])
    data = json.loads((tmp_path / "summary.json").read_text())
    assert data["command"] == "test" and set(data["tracks"]) == {"paper", "noisy"}
    board = format_leaderboard(summary)
    assert "| replay |" in board and "| direct_zv |" in board and "paper" in board.splitlines()[0]
    assert (tmp_path / "summary.md").read_text().startswith("# Benchmark")
    assert summarise(records)["tracks"]["paper"]["replay"]["episodes"] == 2
    # the scores: each agent's median episode return, the sum of its rewards
    scores = (tmp_path / "scores.md").read_text()
    block = scores.split("<!-- scores:paper -->")[1].split("<!-- /scores:paper -->")[0]
    replay = [r.episode_return for r in records if r.track == "paper" and r.agent == "replay"]
    assert f"| replay | – | 0/2 | {np.median(replay):.0f} |" in block
    assert "| direct_zv |" in block and "<!-- scores:noisy -->" in scores


def test_an_agent_given_twice_runs_once_as_a_track_given_twice_does(tmp_path: Path) -> None:
    twice = run(["replay", "replay"], resolve_tracks("paper,paper"), [0, 1], workers=1, progress=False)
    assert [(r.track, r.agent, r.seed) for r in twice] == [("paper", "replay", 0), ("paper", "replay", 1)]
    out = tmp_path / "bench"
    argv = ["--agents", "replay, replay", "--tracks", "paper,paper", "--episodes", "2", "--out", str(out)]
    assert main([*argv, "--workers", "1", "--no-plots", "--no-progress"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["agents"] == ["replay"] and summary["tracks"] == {"paper": summary["tracks"]["paper"]}
    assert summary["tracks"]["paper"]["replay"]["episodes"] == 2
    assert "0/2" in (out / "leaderboard.md").read_text()  # two seeds, two episodes (the replay fails)


def test_readme_leaderboard_is_replaced_between_its_markers(tmp_path: Path) -> None:
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{LEADERBOARD_BEGIN}\nold table\n{LEADERBOARD_END}\nrest\n")
    update_readme(readme, "| new |", "python -m agents.benchmark x")
    text = readme.read_text()
    assert "old table" not in text and "| new |" in text and text.endswith("rest\n")
    readme.write_text("no markers")
    with pytest.raises(ValueError, match="markers"):
        update_readme(readme, "| new |", "cmd")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--agents", "replay", "--seed", "-1"], "--seed"),
        (["--agents", "replay", "--episodes", "0"], "--episodes"),
        (["--agents", "replay", "--tracks", "moon"], "track"),
        (["--agents", "dqn"], "--agents"),
        (["--agents", "replay", "--out", "/dev/null/x"], "--out"),
    ],
)
def test_usage_errors_stop_before_any_episode(argv: list[str], message: str, capsys) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_the_command_line_end_to_end(tmp_path: Path) -> None:
    readme = tmp_path / "README.md"
    readme.write_text(f"{LEADERBOARD_BEGIN}\n{LEADERBOARD_END}\n")
    out = tmp_path / "bench"
    res = run_main(  # `python -m agents.benchmark ARGS` is main(ARGS): run here (tests/inprocess.py)
        main,
        [
            "--tracks",
            "paper,storm",
            "--agents",
            "replay,direct_zv",
            "--episodes",
            "2",
            "--out",
            str(out),
            "--workers",
            "2",
            "--no-progress",
            "--readme",
            str(readme),
            "--figures",
            str(tmp_path / "figs"),
        ],
    )
    assert res.returncode == 0, res.stderr[-2000:]
    for name in ("results.csv", "summary.json", "summary.md", "leaderboard.md", "paper.png", "storm.png"):
        assert (out / name).is_file(), name
    assert "| direct_zv |" in readme.read_text() and "--readme" in readme.read_text()
    figures = ["paper.png", "scores.md", "storm.png", "summary.md"]
    assert sorted(f.name for f in (tmp_path / "figs").iterdir()) == figures
    assert "4 episodes" not in res.stdout and "8 episodes" in res.stdout


def test_all_four_tracks_are_known() -> None:
    assert [t.id for t in TRACKS] == [
        "CraneWind-v0",
        "CraneWindPickPlace-v0",
        "CraneWindNoisy-v0",
        "CraneWindStorm-v0",
    ]
