"""Drive the crane yourself: one episode in a pygame window, the four drives on the keyboard.

    python -m agents.manual                          # the paper track, selection seed 1000
    python -m agents.manual --track storm --seed 1003

Hold a key to run a drive at full speed; release it and the drive ramps to rest (the env's drives
follow a command at most at top speed / 0.5 s). ``Shift`` held runs every drive at a quarter speed,
for the last metres. The window shows the target and the load; at the end the episode's strict
metrics (docs/model.md §8) are printed, the same numbers the benchmark gives an agent on that seed.

| keys | drive | + direction |
| --- | --- | --- |
| ← / → | slew φ | → counter-clockwise |
| ↑ / ↓ | luff θ | ↓ lowers the boom |
| W / S | telescope r | W extends |
| A / Q | winch ρ | A pays out (lowers the load), Q hauls in |

``Esc`` or closing the window ends the episode early (it is then scored as it stands). The keyboard
is read through :func:`action_from_keys`, a pure function of the keys held, so a test can drive the
same loop with scripted keys. Usage errors (an unknown track) stop it with one line and exit
status 2 before a window opens. Needs pygame (the ``render`` or ``train`` extra) and a display.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from crane_env.envs.tracks import SELECTION_SEEDS, seed_range, track

from .cli_errors import CliParser
from .rollout import EpisodeSamples

__all__ = ["KEYMAP", "SLOW", "action_from_keys", "drive", "main"]

#: pygame key names (``pygame.key.name``) → (action entry, sign): slew, telescope, luff, winch.
KEYMAP: Mapping[str, tuple[int, float]] = {
    "right": (0, 1.0),
    "left": (0, -1.0),
    "w": (1, 1.0),
    "s": (1, -1.0),
    "down": (2, 1.0),
    "up": (2, -1.0),
    "a": (3, 1.0),
    "q": (3, -1.0),
}
#: The fraction of full speed with ``shift`` held.
SLOW = 0.25


def action_from_keys(held: set[str]) -> np.ndarray:
    """The normalised command (float32 (4,)) for the set of pygame key names held: each drive at
    ±1 from its keys of :data:`KEYMAP` (0 if both or neither), times :data:`SLOW` with a shift key."""
    action = np.zeros(4, dtype=np.float32)
    for name in held:
        if name in KEYMAP:
            entry, sign = KEYMAP[name]
            action[entry] += sign
    if held & {"left shift", "right shift"}:
        action *= SLOW
    return action


def drive(
    env: Any, keys: Callable[[], set[str] | None], seed: int, max_steps: int | None = None
) -> dict[str, Any]:
    """One episode of ``env`` (reset with ``seed``) driven by ``keys``: called once a step, it returns
    the key names held, or None to end the episode early (as ``max_steps`` does). Returns the
    episode's strict metrics (the fields of :class:`crane_env.metrics.EpisodeMetrics`) with ``steps``
    and ``episode_return``."""
    _, info = env.reset(seed=seed)
    samples = EpisodeSamples(info)
    total, steps = 0.0, 0
    while max_steps is None or steps < max_steps:
        held = keys()
        if held is None:
            break
        _, reward, terminated, truncated, info = env.step(action_from_keys(held))
        samples.add(info)
        total += float(reward)
        steps += 1
        if terminated or truncated:
            break
    metrics = samples.metrics(env.unwrapped.options)
    return {**vars(metrics), "steps": steps, "episode_return": total}


def _pygame_keys() -> Callable[[], set[str] | None]:
    """The keys held in the env's pygame window, read after its events (None on Esc or close)."""
    import pygame  # optional: the render extra

    def keys() -> set[str] | None:
        held: set[str] = set()
        for event in pygame.event.get():
            if event.type == pygame.QUIT or (event.type == pygame.KEYDOWN and event.key == pygame.K_ESCAPE):
                return None
        pressed = pygame.key.get_pressed()
        for name in (*KEYMAP, "left shift", "right shift"):
            if pressed[pygame.key.key_code(name)]:
                held.add(name)
        return held

    return keys


def _report(result: Mapping[str, Any]) -> str:
    def f(x: float, unit: str) -> str:
        return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.2f} {unit}"

    verdict = "success" if result["success"] else "no success"
    return (
        f"{verdict} (strict: within 0.10 m for the last 10 s, no failure); final error "
        f"{f(result['final_error'], 'm')}, settle time {f(result['settle_time'], 's')} "
        f"(T* {f(result['time_bound'], 's')}), max sway {f(result['max_sway'], '°')}, "
        f"return {result['episode_return']:.0f}, {result['steps']} steps"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = CliParser(prog="python -m agents.manual", description="Drive the crane with the keyboard.")
    parser.add_argument("--track", default="paper", help="paper, pick_and_place, noisy or storm")
    first = SELECTION_SEEDS[0]
    parser.add_argument(
        "--seed", type=int, default=first, help=f"the episode's seed (default {first}, a selection seed)"
    )
    args = parser.parse_args(argv)
    if args.seed < 0:
        parser.error(f"--seed: expected an integer >= 0, got {args.seed}")
    try:
        chosen = track(args.track)
    except ValueError as err:
        parser.error(f"--track: {err}")
    if seed_range(args.seed) == "evaluation":
        print(f"note: seed {args.seed} is an evaluation seed (0–999); practise on selection seeds")
    env = gym.make(chosen.id, render_mode="human")
    try:
        result = drive(env, _pygame_keys(), args.seed)
    finally:
        env.close()
    print(_report(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
