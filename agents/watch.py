"""Watch an agent: one episode rendered to a video or an animated GIF.

    python -m agents.watch lqr_fast --out lqr_fast.gif                 # Pillow (the train extra)
    python -m agents.watch runs/ppo_quick --out ppo_quick.mp4 --track paper --seed 1000   # the video extra

The agent is anything :func:`agents.load_agent` takes (a registry name, a run folder, an rl-zoo3 log
folder, ``module:Class``). The episode is ``gymnasium.make(track, render_mode="rgb_array")`` reset
with ``--seed`` (default 1000, a selection seed); every ``--every``-th 0.1 s step is a frame, played
at the env's ``render_fps`` divided by ``--every`` (real time). Usage errors (an agent that does not
load, an unknown track, an output that is neither ``.gif`` nor ``.mp4`` or cannot be written) stop
it with one line and exit status 2 before the episode runs.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Sequence
from pathlib import Path

import gymnasium as gym
import numpy as np

from .benchmark.tracks import track
from .cli_errors import CliParser, output_folder_problem
from .registry import load_agent

__all__ = ["main", "record_episode", "write_frames"]


def record_episode(
    agent_spec: str, track_name: str, seed: int, every: int = 1
) -> tuple[list[np.ndarray], int, int]:
    """The rgb frames (uint8 (H, W, 3)) of one episode of ``agent_spec`` on ``track_name``, every
    ``every``-th step from the reset and the last; the env's ``render_fps`` (frames per simulated
    second); the steps the episode took."""
    agent = load_agent(agent_spec)
    env = gym.make(track(track_name).id, render_mode="rgb_array")
    try:
        obs, info = env.reset(seed=seed)
        agent.reset()
        frames: list[np.ndarray] = [np.asarray(env.render())]
        step = 0
        for step in range(1, 100_000):
            obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
            if step % every == 0 or terminated or truncated:
                frames.append(np.asarray(env.render()))
            if terminated or truncated:
                break
        return frames, int(env.metadata["render_fps"]), step
    finally:
        env.close()


def write_frames(frames: Sequence[np.ndarray], path: Path, fps: float) -> None:
    """``frames`` as an animated GIF (Pillow) or an MP4 (moviepy, the video extra) at ``fps``."""
    if path.suffix == ".gif":
        from PIL import Image

        images = [Image.fromarray(np.asarray(f)) for f in frames]
        # a GIF's frame time is in centiseconds: round to one the format holds
        duration = max(2, round(100 / fps)) * 10
        images[0].save(
            path, save_all=True, append_images=images[1:], duration=duration, loop=0, optimize=True
        )
        return
    from moviepy import ImageSequenceClip

    ImageSequenceClip([np.asarray(f) for f in frames], fps=fps).write_videofile(str(path), logger=None)


def main(argv: Sequence[str] | None = None) -> int:
    parser = CliParser(prog="python -m agents.watch", description=__doc__.split("\n\n")[0])
    parser.add_argument("agent", help="a registry name, a run folder, an rl-zoo3 log folder or module:Class")
    parser.add_argument("--out", type=Path, required=True, help="the .gif or .mp4 to write")
    parser.add_argument("--track", default="paper", help="the track (default paper)")
    parser.add_argument("--seed", type=int, default=1000, help="the reset seed (default 1000)")
    parser.add_argument("--every", type=int, default=1, help="a frame every N steps of 0.1 s (default 1)")
    args = parser.parse_args(argv)
    if args.out.suffix not in (".gif", ".mp4"):
        parser.error(f"--out: expected a .gif or .mp4 file, got {args.out}")
    if args.out.suffix == ".mp4" and importlib.util.find_spec("moviepy") is None:
        parser.error(
            '--out: an .mp4 needs moviepy (pip install "crane-wind[video]"); a .gif needs only Pillow'
        )
    if args.seed < 0:
        parser.error(f"--seed: expected an integer >= 0, got {args.seed}")
    if args.every < 1:
        parser.error(f"--every: expected an integer >= 1, got {args.every}")
    try:
        track(args.track)
    except ValueError as exc:
        parser.error(str(exc))
    if problem := output_folder_problem(args.out.parent):
        parser.error(f"--out: cannot write to {args.out.parent}: {problem}")
    try:
        load_agent(args.agent)
    except Exception as exc:  # noqa: BLE001 - any loader error becomes one line naming the agent
        parser.error(f"agent: cannot load {args.agent!r}: {' '.join(str(exc).split())}")
    frames, fps, steps = record_episode(args.agent, args.track, args.seed, args.every)
    write_frames(frames, args.out, fps / args.every)
    print(f"{len(frames)} frames ({steps / fps:.1f} s simulated) -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
