"""The one error path of every command line of the package and the repository's scripts.

A usage error (a bad option, an agent that does not load, a damaged input file, an output that cannot
be written) is reported as one line, ``<prog>: error: <message>``, on stderr with exit status 2, before
any work starts, so a shell script or a sweep sees the reason on the last line of stderr and nothing
half-done on disk. Every entry point builds its parser with :class:`CliParser` and checks its inputs
with the helpers below before doing anything:

>>> parser = CliParser(prog="example")
>>> _ = parser.add_argument("--seconds", type=positive_finite, default=1.0)
>>> parser.parse_args(["--seconds", "2.5"]).seconds
2.5
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from .registry import load_agent

__all__ = [
    "CliParser",
    "at_least",
    "load_agents",
    "output_file_problem",
    "output_folder_problem",
    "positive_finite",
    "usage_error",
]


class CliParser(argparse.ArgumentParser):
    """An ``argparse.ArgumentParser`` whose usage errors are one line: ``prog: error: message`` on
    stderr and exit status 2 (argparse's own also prints the usage lines first)."""

    def error(self, message: str) -> NoReturn:
        usage_error(self.prog, message)


def usage_error(prog: str | argparse.ArgumentParser, message: str) -> NoReturn:
    """Report a usage error of ``prog`` (a name or a parser) and exit with status 2. The message is
    flattened to one line, so a multi-line exception text cannot split it."""
    name = prog.prog if isinstance(prog, argparse.ArgumentParser) else prog
    flat = " ".join(str(message).split())
    print(f"{name}: error: {flat}", file=sys.stderr)
    raise SystemExit(2)


def positive_finite(text: str) -> float:
    """An argparse ``type``: a finite number > 0 (``inf``, ``nan``, 0 and negatives are usage errors)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def at_least(low: int) -> Any:
    """An argparse ``type``: an integer >= ``low``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {value}")
        return value

    parse.__name__ = f"integer >= {low}"  # argparse names the type in its message
    return parse


def load_agents(parser: argparse.ArgumentParser, names: Sequence[str], option: str) -> list[Any]:
    """Each of ``names`` loaded with :func:`agents.load_agent`, before any work; one that does not load
    is a usage error naming ``option`` and the agent."""
    loaded = []
    for name in names:
        try:
            loaded.append(load_agent(name))
        except Exception as exc:  # noqa: BLE001 - any loader error is one line naming the agent
            parser.error(f"{option}: cannot load {name!r}: {exc}")
    return loaded


def output_file_problem(path: Path) -> str | None:
    """None if a file can be written at ``path`` (its folder made if needed), else why not. Nothing is
    created: the nearest existing folder above ``path`` must be a writable folder."""
    path = Path(path)
    if path.is_dir():
        return f"{path} is a folder"
    parent = path.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        return f"{parent} is not a folder"
    if not os.access(parent, os.W_OK | os.X_OK):
        return f"{parent} is not writable"
    return None


def output_folder_problem(folder: Path) -> str | None:
    """None if files can be written into ``folder`` (made if needed), else why not. Nothing is
    created: ``folder`` must be a writable folder, or the nearest existing folder above it must be."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        return f"{folder} is not a folder"
    parent = folder
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        return f"{parent} is not a folder"
    if not os.access(parent, os.W_OK | os.X_OK):
        return f"{parent} is not writable"
    return None
