"""A new user's install, timed: build the wheel, install it in a fresh virtual environment and run
the README's environment quick start from a directory outside the checkout.

    python benchmarks/fresh_install.py [--extras ""] [--keep DIR]

Slow (pip resolves and installs numpy, scipy, gymnasium and numba, and the first step compiles the
numba core), so it is a script and not a pytest test: ``.ci/run`` runs it last, when pip's cache
holds the dependencies.
It prints each stage's wall time and exits 1 if a stage fails. ``--extras render`` adds an extra
(the quick start's ``render_mode="rgb_array"`` then renders; without it the block runs headless,
with ``render_mode=None``).
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def quick_start(render: bool) -> str:
    """The README's first Python block (the environment quick start), as a user would paste it."""
    block = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.DOTALL)[0]
    if not render:  # the core install has no pygame: the same block without the frame
        block = block.replace('render_mode="rgb_array"', "render_mode=None")
        block = block.replace("frame = env.render()", "frame = None")
    return block + '\nprint("quick start ok")\n'


def stage(name: str, command: list[str], cwd: Path) -> None:
    start = time.perf_counter()
    res = subprocess.run(command, cwd=cwd, capture_output=True, text=True, check=False)
    print(f"{name}: {time.perf_counter() - start:.0f} s (exit {res.returncode})", flush=True)
    if res.returncode != 0:
        print(res.stdout[-3000:], res.stderr[-3000:], sep="\n", file=sys.stderr)
        raise SystemExit(1)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--extras", default="", help="comma-separated extras to install (default none)")
    parser.add_argument("--keep", type=Path, default=None, help="work in this folder and keep it")
    args = parser.parse_args(argv)
    work = args.keep or Path(tempfile.mkdtemp(prefix="crane_fresh_"))
    work.mkdir(parents=True, exist_ok=True)
    try:
        stage(
            "build the wheel",
            [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(work), str(ROOT)],
            work,
        )
        (wheel,) = work.glob("crane_wind-*.whl")
        stage("create a venv", [sys.executable, "-m", "venv", str(work / "venv")], work)
        python = str(work / "venv" / "bin" / "python")
        target = f"{wheel}[{args.extras}]" if args.extras else str(wheel)
        stage("pip install the wheel", [python, "-m", "pip", "install", "-q", target], work)
        (work / "quick_start.py").write_text(quick_start("render" in args.extras or "video" in args.extras))
        stage("run the quick start", [python, "quick_start.py"], work)
    finally:
        if args.keep is None:
            shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
