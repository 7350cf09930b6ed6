"""What does a distilled policy need where it falls short of ``lqr_fast``: memory of past observations?

``mlp_distilled`` (``agents/learning/distill.py``) sees one observation. On the noisy track ``lqr_fast``
acts through a Kalman filter: it integrates the delayed, noisy sensors over many steps, which one
observation cannot hold. This study trains the same imitation (the same demonstrations, loss, network
widths and optimiser, :func:`agents.learning.distill.fit`) on one track, with the network fed the last
``k`` observations stacked (newest first; an episode's first observation repeated before it), for
each ``k`` of ``--stack`` and each training seed of ``--seeds``, and scores each on selection seeds
of that track beside ``lqr_fast``: strict success, median final error.

    python experiments/distill_memory.py --track noisy --stack 1,4,8 --train-seeds 1000000,1000001

Selection seeds only (1000–1999); the demonstrations are drawn on training seeds (≥ 1 000 000).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from torch import nn

import crane_env  # noqa: F401  (registers the tracks)
from agents import load_agent
from agents.base import batch_agent
from agents.benchmark import EpisodeRecord
from agents.benchmark.batched import run_batched
from agents.benchmark.cli import selection_parser, selection_seeds, selection_tracks
from agents.learning.distill import TRAINING_SEED, Demonstrations, DistillConfig, collect, fit
from crane_env.metrics import aggregate


def stacked(observations: np.ndarray, starts: np.ndarray, k: int, start: bool = False) -> np.ndarray:
    """(T, N, k·D (+ 4)): at each step the last ``k`` observations of its episode, newest first (before
    an episode's first observation, that one repeated), and with ``start`` the joints of the episode's
    first observation (the pose ``lqr_fast`` planned its reference from), as :class:`StackedPolicy`
    sees them."""
    steps, n, d = observations.shape
    out = np.empty((steps, n, k * d + 4 * start), dtype=np.float32)
    policy = StackedPolicy(None, 0.0, 1.0, k, n, start)
    for t in range(steps):
        policy.reset(starts[t])
        out[t] = policy.features(observations[t])
    return out


class StackedPolicy:
    """N copies of an MLP on the last ``k`` observations (and with ``start`` the episode's first joints):
    a batch agent of the benchmark's batched path."""

    def __init__(
        self, net: nn.Module | None, mean: Any, std: Any, k: int, num_envs: int, start: bool = False
    ) -> None:
        self.net, self.mean, self.std, self.k, self.start = net, mean, std, k, start
        self.num_envs = num_envs
        self.history: np.ndarray | None = None
        self.first = np.zeros((num_envs, 4), dtype=np.float32)
        self.fresh = np.ones(num_envs, dtype=bool)

    def reset(self, mask: np.ndarray | None = None) -> None:
        self.fresh[np.ones(self.num_envs, dtype=bool) if mask is None else mask] = True

    def features(self, obs: np.ndarray) -> np.ndarray:
        """The network's raw input for this step's observations (N, D), the history advanced."""
        obs = np.asarray(obs, dtype=np.float32)
        if self.history is None or len(self.history) != len(obs):
            self.history = np.repeat(obs[:, None], self.k, axis=1)
        h = self.history
        h[:, 1:] = h[:, :-1].copy()
        h[:, 0] = obs
        h[self.fresh] = obs[self.fresh][:, None]
        self.first[self.fresh] = obs[self.fresh, :4]
        self.fresh[:] = False
        x = h.reshape(len(obs), -1)
        return np.concatenate((x, self.first), 1) if self.start else x

    def act(self, obs: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        assert self.net is not None
        x = np.clip((self.features(obs) - self.mean) / self.std, -10.0, 10.0)
        with torch.no_grad():
            out = self.net(torch.as_tensor(x, dtype=torch.float32)).numpy()
        out = np.clip(out, -1.0, 1.0)
        if active is not None:
            out[~np.asarray(active, dtype=bool)] = 0.0
        return out


def train_variant(
    demos: Demonstrations, k: int, start: bool, config: DistillConfig, num_envs: int
) -> tuple[StackedPolicy, float]:
    """An MLP of ``config.net_arch`` (Tanh, as PPO's MlpPolicy) on ``k`` stacked observations (and with
    ``start`` the episode's first joints), fitted to the labels; the policy (for a batch of
    ``num_envs`` episodes) and the fit's wall time (s)."""
    began = time.perf_counter()
    torch.manual_seed(config.seed)
    x_raw = stacked(demos.observations, demos.starts, k, start)
    x_raw = x_raw.reshape(-1, x_raw.shape[-1])
    mean, std = x_raw.mean(0), np.sqrt(x_raw.var(0) + 1e-8)  # VecNormalize's statistics and epsilon
    x = torch.as_tensor(np.clip((x_raw - mean) / std, -10.0, 10.0), dtype=torch.float32)
    y = torch.as_tensor(demos.labels.reshape(-1, 4), dtype=torch.float32)
    layers: list[nn.Module] = []
    width = x.shape[1]
    for w in config.net_arch:
        layers += [nn.Linear(width, w), nn.Tanh()]
        width = w
    net = nn.Sequential(*layers, nn.Linear(width, 4))
    fit(net, list(net.parameters()), x, y, config)
    net.eval()
    return StackedPolicy(net, mean, std, k, num_envs, start), time.perf_counter() - began


def score(records: Sequence[EpisodeRecord]) -> str:
    """strict success and median final error of a list of episode records."""
    s = aggregate([r.metrics for r in records])
    return f"{s['successes']}/{s['episodes']} | {s['median_final_error']:.3f} m"


def main(argv: list[str] | None = None) -> int:
    parser = selection_parser(__doc__.splitlines()[0], episodes=20)
    parser.add_argument("--track", default="noisy", help="the track (default noisy)")
    parser.add_argument(
        "--stack",
        default="1,4",
        help="variants, comma-separated: k observations stacked, or k+start with the episode's first "
        "joints too (default 1,4)",
    )
    parser.add_argument(
        "--train-seeds",
        default=f"{TRAINING_SEED},{TRAINING_SEED + 1}",
        help="training seeds, comma-separated",
    )
    parser.add_argument(
        "--num-envs", type=int, default=128, help="demonstration sub-environments (default 128)"
    )
    parser.add_argument("--steps", type=int, default=1800, help="control steps each (default 1800)")
    parser.add_argument("--epochs", type=int, default=6, help="passes over the data (default 6)")
    args = parser.parse_args(argv)
    seeds = list(selection_seeds(parser, args))
    (track,) = selection_tracks(parser, args.track)
    try:
        stacks = [(int(v.removesuffix("+start")), v.endswith("+start")) for v in args.stack.split(",")]
        train_seeds = [int(s) for s in args.train_seeds.split(",")]
        configs = [
            DistillConfig(
                num_envs=args.num_envs, steps=args.steps, epochs=args.epochs, seed=s, tracks=(track.name,)
            )
            for s in train_seeds
        ]
    except ValueError as err:
        parser.error(str(err))
    if any(k < 1 for k, _ in stacks):
        parser.error(f"--stack: expected integers >= 1, got {args.stack}")
    torch.set_num_threads(1)
    reference = batch_agent(load_agent("lqr_fast"), len(seeds))
    assert reference is not None
    rows = [
        f"| lqr_fast | - | {score(run_batched(track.id, reference, seeds, track=track.name, agent_name='lqr_fast'))} | - |"
    ]
    for config in configs:
        demos = collect(config)
        print(f"seed {config.seed}: {demos.samples} samples in {demos.wall_time_s:.0f} s", flush=True)
        for k, start in stacks:
            policy, wall = train_variant(demos, k, start, config, len(seeds))
            label = f"{k} observations" + (" + the start's joints" if start else "")
            records = run_batched(track.id, policy, seeds, track=track.name, agent_name=label)
            rows.append(f"| {label} | {config.seed} | {score(records)} | {wall:.0f} s |")
            print(rows[-1], flush=True)
    print(f"\n{track.name}, selection seeds {seeds[0]}-{seeds[-1]}\n")
    print("| policy | training seed | strict success | median final error | fit wall time |")
    print("| --- | --- | --- | --- | --- |")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
