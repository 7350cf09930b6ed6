"""The reference reads as documentation, not a lab notebook: no commit hashes and no issue numbers
(which no reader can open) in the README, the docs pages or the packages' docstrings."""

from __future__ import annotations

import ast
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: a hexadecimal word of 7-40 characters with a letter and a digit in it: what git prints for a commit
COMMIT_HASH = re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b")
#: "issue 23", "issues #12", or a bare "#12"
ISSUE_NUMBER = re.compile(r"\bissues? #?\d+\b|(?<![\w&/])#\d+\b", re.IGNORECASE)


def _tracked(*patterns: str) -> list[Path]:
    out = subprocess.run(["git", "ls-files", *patterns], cwd=ROOT, capture_output=True, text=True, check=True)
    return [ROOT / line for line in out.stdout.split()]


def _docstrings(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text())
    nodes = [
        tree,
        *(n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))),
    ]
    out = []
    for node in nodes:
        doc = ast.get_docstring(node, clean=False)
        if doc:
            out.append((getattr(node, "lineno", 1), doc))
    return out


def _texts() -> list[tuple[str, str]]:
    texts = [
        (str(p.relative_to(ROOT)), p.read_text()) for p in _tracked("README.md", "docs/*.md", "docs/**/*.md")
    ]
    for path in _tracked("crane_env/*.py", "agents/*.py", "train.py"):
        texts += [(f"{path.relative_to(ROOT)}:{line}", doc) for line, doc in _docstrings(path)]
    return texts


@pytest.mark.parametrize(("pattern", "what"), [(COMMIT_HASH, "commit hash"), (ISSUE_NUMBER, "issue number")])
def test_no_page_or_docstring_cites_what_a_reader_cannot_open(pattern: re.Pattern[str], what: str) -> None:
    found = [f"{where}: {m.group(0)!r}" for where, text in _texts() for m in pattern.finditer(text)]
    assert not found, f"{what}s: {found}"


def test_the_patterns_catch_what_they_are_for() -> None:
    assert COMMIT_HASH.search("measured at commit a4f0003 on") and not COMMIT_HASH.search("seed 1000000")
    assert not COMMIT_HASH.search("a decade of feedback")  # hexadecimal letters but no digit
    assert ISSUE_NUMBER.search("the targets of issue 25") and ISSUE_NUMBER.search("generalists (#12)")
    assert not ISSUE_NUMBER.search("docs/model.md §8, [link](page.md#threads), &#8212;")
