"""``python -m agents.watch``: one episode of an agent as a GIF or MP4, usage errors before any work."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from inprocess import run_main
from PIL import Image

from agents.watch import main, write_frames


def test_frames_become_an_animated_gif_at_the_given_rate(tmp_path: Path) -> None:
    frames = [np.full((8, 12, 3), v, np.uint8) for v in (0, 120, 240)]
    write_frames(frames, tmp_path / "x.gif", fps=10)
    gif = Image.open(tmp_path / "x.gif")
    assert gif.n_frames == 3 and gif.size == (12, 8) and gif.info["duration"] == 100  # ms per frame


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["lqr", "--out", "x.png"], "--out: expected a .gif or .mp4"),
        (["lqr", "--out", "x.gif", "--track", "moon"], "track: unknown 'moon'"),
        (["lqr", "--out", "x.gif", "--every", "0"], "--every"),
        (["nope", "--out", "x.gif"], "agent: cannot load 'nope'"),
        (["lqr", "--out", "/dev/null/x.gif"], "--out: cannot write"),
    ],
)
def test_usage_errors_are_one_line_and_exit_2(tmp_path: Path, argv: list[str], message: str) -> None:
    res = run_main(main, argv, cwd=tmp_path)
    assert res.returncode == 2 and message in res.stderr.strip().splitlines()[-1]
    assert "Traceback" not in res.stderr and not list(tmp_path.iterdir())


def test_an_episode_is_watched_to_its_end(tmp_path: Path) -> None:
    res = run_main(main, ["zero", "--out", str(tmp_path / "zero.gif"), "--every", "100", "--seed", "1000"])
    assert res.returncode == 0, res.stderr[-2000:]
    # 900 steps of 0.1 s: the reset's frame, every 100th step's, the last one's
    assert Image.open(tmp_path / "zero.gif").n_frames == 10 and "90.0 s simulated" in res.stdout
