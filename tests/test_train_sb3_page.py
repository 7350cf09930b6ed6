"""docs/train-sb3.md: its code block runs as written (with fewer training steps), and the agent it
builds from an SB3 model goes through the benchmark."""

from __future__ import annotations

import re
from pathlib import Path

PAGE = Path(__file__).resolve().parents[1] / "docs" / "train-sb3.md"


def test_the_pages_training_and_evaluation_run() -> None:
    (block,) = re.findall(r"```python\n(.*?)```", PAGE.read_text(), flags=re.DOTALL)
    assert "model.learn(200_000)" in block
    namespace: dict = {}
    exec(compile(block.replace("model.learn(200_000)", "model.learn(2_048)"), str(PAGE), "exec"), namespace)  # noqa: S102
    result = namespace["result"]
    assert result.name == "my_ppo" and result.kind == "plain" and len(result.records) == 10
    assert (
        "| my_ppo | plain | " in result.leaderboard and "| lqr_fast | classical | 5/5" in result.leaderboard
    )
    assert result.successes("paper") == 0  # the page's claim for a briefly trained plain policy
