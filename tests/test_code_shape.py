"""The shape of the code: no function of the package is longer than 80 lines, except the numba
kernels, where a call across the hot loop is what a split would add."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LIMIT = 80  # lines, docstring included


def _long_functions() -> list[str]:
    found = []
    for path in sorted([*ROOT.glob("crane_env/**/*.py"), *ROOT.glob("agents/**/*.py"), ROOT / "train.py"]):
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            compiled = any("njit" in ast.unparse(d) for d in node.decorator_list)
            length = node.end_lineno - node.lineno + 1  # type: ignore[operator]
            if length > LIMIT and not compiled:
                found.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({length} lines)")
    return found


def test_no_function_outside_the_numba_kernels_is_longer_than_80_lines() -> None:
    assert _long_functions() == []
