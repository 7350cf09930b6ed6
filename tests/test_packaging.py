"""What a new user installs: one pygame, rl-zoo3 with the training, a complete citation. (The wheel
installed in a fresh venv with the quick start run is ``benchmarks/fresh_install.py``: minutes.)"""

from __future__ import annotations

import re
from datetime import date
from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")  # Python 3.11 on

ROOT = Path(__file__).resolve().parents[1]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def _names(requirements: list[str]) -> set[str]:
    return {re.split(r"[\[<>=!~; ]", r, maxsplit=1)[0].lower().replace("_", "-") for r in requirements}


def test_no_extra_installs_both_pygames() -> None:
    # stable-baselines3[extra] requires pygame-ce; pygame and pygame-ce both own the `pygame` import
    for extra, requirements in PROJECT["optional-dependencies"].items():
        assert "pygame" not in _names(requirements), extra


def test_the_train_extra_has_what_the_readme_runs_after_installing_it() -> None:
    train = _names(PROJECT["optional-dependencies"]["train"])
    assert {"stable-baselines3", "torch", "rl-zoo3", "pygame-ce"} <= train


def test_the_citation_is_complete() -> None:
    text = (ROOT / "CITATION.cff").read_text()
    released = re.search(r'^date-released: "(\d{4}-\d{2}-\d{2})"$', text, flags=re.MULTILINE)
    assert released is not None and date.fromisoformat(released.group(1))
    assert re.search(rf"^version: {re.escape(PROJECT['version'])}$", text, flags=re.MULTILINE)


def test_the_readme_stays_short_and_starts_in_a_venv() -> None:
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 250
    assert "python -m venv .venv && . .venv/bin/activate" in readme
