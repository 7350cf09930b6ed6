"""Run a command line's ``main(argv)`` in the test's own process, as a finished subprocess would report.

A fresh ``python -m module`` pays the torch / SB3 / numba import (5-15 s) before it does anything; the
tests of a command line's behaviour (its files, its messages, its exit status) call its ``main`` here
instead, with the same argv, working directory and captured streams. The tests where the fresh
interpreter is the point (signals, an installed wheel, a usage error before any import, bitwise
reproducibility across processes) keep a real subprocess.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import subprocess
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any


def run_main(
    main: Callable[[list[str]], Any], argv: Sequence[str], cwd: Path | None = None
) -> subprocess.CompletedProcess[str]:
    """``main(argv)`` with stdout and stderr captured and ``cwd`` the working directory: its exit status
    (the return value, or a SystemExit's code: argparse's usage errors exit 2), stdout and stderr. Any
    other exception propagates (a subprocess would have exited 1 with a traceback: the test fails
    either way, here with the traceback in the report)."""
    out, err = io.StringIO(), io.StringIO()
    with (
        contextlib.chdir(cwd or Path.cwd()),
        contextlib.redirect_stdout(out),
        contextlib.redirect_stderr(err),
    ):
        try:
            code = main(list(argv))
        except SystemExit as exc:
            code = exc.code
    if code is None:
        code = 0
    elif not isinstance(code, int):  # sys.exit("message"): the message on stderr, status 1
        err.write(f"{code}\n")
        code = 1
    return subprocess.CompletedProcess(list(argv), code, out.getvalue(), err.getvalue())


def script_main(path: Path) -> Callable[[list[str]], Any]:
    """The ``main`` of the script at ``path`` (``python path ARGS`` runs ``main(ARGS)``), imported under its
    file's stem and kept in ``sys.modules``, so that worker processes can unpickle its functions."""
    name = path.stem
    module = sys.modules.get(name)
    if module is None or Path(module.__file__ or "") != path:
        spec = importlib.util.spec_from_file_location(name, path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return module.main


def argv_main(func: Callable[[], Any], prog: str) -> Callable[[list[str]], Any]:
    """A ``main(argv)`` for a command whose entry point reads ``sys.argv`` itself (as rl-zoo3's
    ``train()`` does): ``sys.argv`` is ``[prog, *argv]`` while ``func`` runs."""

    def main(argv: list[str]) -> Any:
        saved = sys.argv
        sys.argv = [prog, *argv]
        try:
            return func()
        finally:
            sys.argv = saved

    return main
