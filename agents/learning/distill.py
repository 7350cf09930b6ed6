"""Behaviour cloning of the compiled ``lqr_fast`` into a plain PPO ``MlpPolicy``: ``mlp_distilled``.

    python -m agents.learning.distill --out agents/models/mlp_distilled      # the shipped model
    python -m agents.learning.distill --num-envs 8 --steps 50 --epochs 1 --out /tmp/tiny   # seconds

What it answers: can a feed-forward network on the env's own observation, of the class, loader and
action handling of the shipped ``ppo_plain``, do the task at all? If it can, a plain RL policy that
does worse has an RL problem (exploration, credit assignment), not a plumbing one.

Read top to bottom:

1. :func:`collect`, the demonstrations, DART-style: N sub-environments of the native
   ``CraneWindMixture-v0`` (every track, drawn per episode), on training seeds (≥ 1 000 000), driven
   by the compiled LQR (:class:`~agents.classical.lqr_kernel.BatchedLQR`, ``lqr_fast``). The crane
   executes the LQR's action plus white Gaussian noise of a standard deviation σ drawn per episode
   from U(0, ``sigma_max``), clipped to [−1, 1]; the label is the LQR's clean action, clipped as the
   env clips it. So the states are the ones the LQR visits when it is pushed off its path, and the
   label says how it comes back. (The LQR's noisy-track filter is told its own clean command, as in
   the residuals' training: the executed noise is, to it, one more disturbance.)
2. :func:`train`: an SB3 PPO ``MlpPolicy`` built exactly as ``ppo_plain``'s (256-256 Tanh trunks,
   ``log_std_init`` −1), the observation statistics of the demonstrations as its VecNormalize
   statistics, and the actor's mean (the deterministic action, clipped to the action space) fitted to
   the labels by mean squared error, Adam with a cosine-decayed step size. The critic and the
   log-std are left as built: nothing here is RL.
3. :func:`save`: ``best_model.zip`` + ``best_model_vecnormalize.pkl`` + ``run.json`` (the command,
   the samples, the wall times and the data seeds), the layout of a ``train.py`` run, so
   :func:`agents.load_agent` loads it through :class:`~agents.learning.sb3_agent.SB3Agent` and the
   batched benchmark runs it as :mod:`.compiled_policy`, as ``ppo_plain``.

Threads: torch and the env's kernel on one thread each (``--num-threads``; the machine is shared).
A usage error (a bad option, an --out that is a file) is one line on stderr and exit status 2, before
any work.
"""

from __future__ import annotations

import json
import math
import shlex
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium.vector import AutoresetMode
from stable_baselines3 import PPO
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecNormalize

from crane_env.envs.mixture import ALL_TRACKS
from crane_env.envs.mixture_vector import TrackMixtureVectorEnv
from crane_env.envs.sb3 import CraneWindSB3VecEnv

from ..classical.lqr import LQR_PRESETS
from ..classical.lqr_kernel import BatchedLQR
from ..cli_errors import CliParser

__all__ = [
    "TRAINING_SEED",
    "Demonstrations",
    "DistillConfig",
    "collect",
    "fit",
    "fit_normalizer",
    "main",
    "save",
    "train",
]

#: The first training seed (the project's training seeds start at 1 000 000).
TRAINING_SEED = 1_000_000
#: The expert: the compiled LQR preset, and its name in the registry.
EXPERT = "lqr_fast"


@dataclass(frozen=True)
class DistillConfig:
    """The distillation's settings (:func:`main`'s options).

    Attributes:
        num_envs: sub-environments of the native mixture collected at once (≥ 1).
        steps: control steps each sub-environment runs (0.1 s each; an episode is at most 900).
        sigma_max: the executed noise's standard deviation is drawn per episode from U(0, sigma_max) (-,
            in action units, ≥ 0).
        seed: sub-environment ``i`` is reset with seed ``seed + i``; the noise generator with ``seed``
            (≥ 1 000 000: training seeds).
        epochs: passes over the demonstrations (≥ 1).
        batch_size: samples per gradient step (≥ 1).
        learning_rate: Adam's initial step size, decayed to 1 % of it on a cosine (> 0).
        net_arch: the policy's and the critic's hidden layers (``ppo_plain``'s: 256-256).
        num_threads: torch's threads (≥ 1).
        tracks: the mixture's tracks, drawn with equal probability per episode (default: all four).
    """

    num_envs: int = 256
    steps: int = 2700
    sigma_max: float = 0.2
    seed: int = TRAINING_SEED
    epochs: int = 12
    batch_size: int = 1024
    learning_rate: float = 1e-3
    net_arch: tuple[int, ...] = (256, 256)
    num_threads: int = 1
    tracks: tuple[str, ...] = ALL_TRACKS

    def __post_init__(self) -> None:
        for name in ("num_envs", "steps", "epochs", "batch_size", "num_threads"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"{name}: expected an integer >= 1, got {value!r}")
        if not (math.isfinite(self.sigma_max) and self.sigma_max >= 0):
            raise ValueError(f"sigma_max: expected a finite number >= 0, got {self.sigma_max!r}")
        if not (isinstance(self.seed, int) and self.seed >= TRAINING_SEED):
            raise ValueError(f"seed: expected a training seed >= {TRAINING_SEED}, got {self.seed!r}")
        if not (math.isfinite(self.learning_rate) and self.learning_rate > 0):
            raise ValueError(f"learning_rate: expected a finite number > 0, got {self.learning_rate!r}")
        if not (self.net_arch and all(isinstance(w, int) and w >= 1 for w in self.net_arch)):
            raise ValueError(f"net_arch: expected layer widths >= 1, got {self.net_arch!r}")


@dataclass
class Demonstrations:
    """What :func:`collect` recorded, step by step (T steps of N sub-environments).

    Attributes:
        observations (T, N, D) float32: what the LQR and the policy see.
        labels (T, N, 4) float32: the LQR's clean action, clipped to [−1, 1] (the training target).
        executed (T, N, 4) float64: what the crane was commanded (the label plus the noise, clipped).
        starts (T, N) bool: the observation is an episode's first (the LQR was reset before it).
        sigma (T, N) float64: the executed noise's standard deviation in that step's episode (-).
        episodes: the episodes that ended within the T steps.
        tracks: episodes begun per track.
        wall_time_s: the collection's wall time (s).
    """

    observations: np.ndarray
    labels: np.ndarray
    executed: np.ndarray
    starts: np.ndarray
    sigma: np.ndarray
    episodes: int
    tracks: dict[str, int] = field(default_factory=dict)
    wall_time_s: float = 0.0

    @property
    def samples(self) -> int:
        """The number of (observation, label) pairs."""
        return int(self.labels.shape[0] * self.labels.shape[1])


def collect(config: DistillConfig) -> Demonstrations:
    """The demonstrations of the compiled ``lqr_fast`` under executed-action noise (module docstring, 1)."""
    start = time.perf_counter()
    n, steps = config.num_envs, config.steps
    env = TrackMixtureVectorEnv(
        n, tracks=config.tracks, autoreset_mode=AutoresetMode.SAME_STEP, num_threads=1
    )
    expert = BatchedLQR(LQR_PRESETS[EXPERT], n)
    rng = np.random.default_rng(config.seed)
    obs, _ = env.reset(seed=[config.seed + i for i in range(n)])
    size = obs.shape[1]
    observations = np.empty((steps, n, size), dtype=np.float32)
    labels = np.empty((steps, n, 4), dtype=np.float32)
    executed = np.empty((steps, n, 4))
    starts = np.zeros((steps, n), dtype=bool)
    sigmas = np.empty((steps, n))
    sigma = rng.uniform(0.0, config.sigma_max, n)
    started = np.ones(n, dtype=bool)
    tracks: dict[str, int] = {}
    episodes = 0
    for t in range(steps):
        for name in np.asarray(env.tracks, dtype=object)[started]:
            tracks[str(name)] = tracks.get(str(name), 0) + 1
        label = expert.act(obs)  # clipped to [-1, 1], as the env clips
        noise = sigma[:, None] * rng.standard_normal((n, 4))
        action = np.clip(label.astype(np.float64) + noise, -1.0, 1.0)
        observations[t], labels[t], executed[t], starts[t], sigmas[t] = obs, label, action, started, sigma
        obs, _, terminated, truncated, _ = env.step(action)
        started = np.asarray(terminated | truncated, dtype=bool)
        if started.any():  # SAME_STEP: obs is already the new episode's first
            expert.reset(started)
            sigma = np.where(started, rng.uniform(0.0, config.sigma_max, n), sigma)
            episodes += int(started.sum())
    env.close()
    return Demonstrations(
        observations, labels, executed, starts, sigmas, episodes, tracks, time.perf_counter() - start
    )


def fit_normalizer(observations: np.ndarray) -> RunningMeanStd:
    """The observation statistics VecNormalize keeps, of the demonstrations ((S, D))."""
    rms = RunningMeanStd(shape=(observations.shape[1],))
    rms.update(observations.astype(np.float64))
    return rms


def _make_model(config: DistillConfig) -> tuple[PPO, VecNormalize]:
    """A PPO MlpPolicy as ``ppo_plain``'s, on a one-env mixture behind VecNormalize (for its spaces and
    statistics; it is never stepped)."""
    venv = VecNormalize(
        CraneWindSB3VecEnv(num_envs=1, env_id="CraneWindMixture-v0", num_threads=1),
        norm_obs=True,
        norm_reward=True,
        gamma=0.995,
    )
    arch = list(config.net_arch)
    policy_kwargs = {"net_arch": {"pi": arch, "vf": arch}, "log_std_init": -1.0}
    model = PPO("MlpPolicy", venv, policy_kwargs=policy_kwargs, seed=config.seed, device="cpu", verbose=0)
    return model, venv


def fit(
    forward: Callable[[torch.Tensor], torch.Tensor],
    parameters: list[torch.nn.Parameter],
    x: torch.Tensor,
    y: torch.Tensor,
    config: DistillConfig,
) -> list[float]:
    """Fit ``forward(x)`` to the labels ``y`` by mean squared error over ``parameters`` (Adam,
    ``config.learning_rate`` cosine-decayed to 1 % of it, ``config.epochs`` shuffled passes of
    ``config.batch_size``; the shuffles seeded by ``config.seed``): the mean loss of every epoch
    (action units²). Shared by :func:`train` and the design studies' variants."""
    start = time.perf_counter()
    optimizer = torch.optim.Adam(parameters, lr=config.learning_rate)
    batches = math.ceil(len(x) / config.batch_size)
    total = config.epochs * batches
    schedule = torch.optim.lr_scheduler.LambdaLR(
        optimizer, lambda k: 0.01 + 0.99 * 0.5 * (1 + math.cos(math.pi * min(k / total, 1.0)))
    )
    generator = torch.Generator().manual_seed(config.seed)
    losses: list[float] = []
    for _ in range(config.epochs):
        order = torch.randperm(len(x), generator=generator)
        summed = 0.0
        for b in range(batches):
            idx = order[b * config.batch_size : (b + 1) * config.batch_size]
            loss = torch.mean((forward(x[idx]) - y[idx]) ** 2)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            schedule.step()
            summed += float(loss.detach()) * len(idx)
        losses.append(summed / len(x))
        print(f"epoch {len(losses)}: mse {losses[-1]:.3g} ({time.perf_counter() - start:.0f} s)", flush=True)
    return losses


def train(config: DistillConfig, demos: Demonstrations) -> tuple[PPO, VecNormalize, dict[str, Any]]:
    """The PPO model whose actor mean is fitted to the labels, its VecNormalize, and the fit's record
    (module docstring, 2): per epoch the mean squared error (action units²), and the wall time (s)."""
    start = time.perf_counter()
    torch.set_num_threads(config.num_threads)
    torch.manual_seed(config.seed)
    model, venv = _make_model(config)
    x_raw = demos.observations.reshape(-1, demos.observations.shape[-1])
    venv.obs_rms = fit_normalizer(x_raw)  # type: ignore[assignment]  # a Box observation: one RunningMeanStd
    x = torch.as_tensor(venv.normalize_obs(x_raw), dtype=torch.float32)
    y = torch.as_tensor(demos.labels.reshape(-1, 4), dtype=torch.float32)
    policy = model.policy
    actor = [*policy.pi_features_extractor.parameters(), *policy.mlp_extractor.policy_net.parameters()]
    actor += list(policy.action_net.parameters())

    def mean_action(batch: torch.Tensor) -> torch.Tensor:
        # the Gaussian's mean: PPO's deterministic action before the clip to the action space
        features = policy.extract_features(batch, policy.pi_features_extractor)
        return policy.action_net(policy.mlp_extractor.forward_actor(features))  # type: ignore[arg-type]  # one extractor shared: a tensor

    policy.train()
    losses = fit(mean_action, actor, x, y, config)
    policy.eval()
    return model, venv, {"mse_per_epoch": losses, "wall_time_s": time.perf_counter() - start}


def save(
    out: Path,
    config: DistillConfig,
    demos: Demonstrations,
    model: PPO,
    venv: VecNormalize,
    fit: dict[str, Any],
    command: str,
) -> None:
    """The run folder (module docstring, 3): ``best_model.zip``, ``best_model_vecnormalize.pkl``, ``run.json``."""
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "best_model.zip")
    venv.save(str(out / "best_model_vecnormalize.pkl"))
    arch = list(config.net_arch)
    meta = {
        "algo": "ppo",
        "hyperparams": {
            "policy": "MlpPolicy",
            "normalize": {"norm_obs": True, "norm_reward": True, "gamma": 0.995},
            "policy_kwargs": {"net_arch": {"pi": arch, "vf": arch}, "log_std_init": -1.0},
            "env_id": "CraneWindMixture-v0",
        },
        "residual": None,
        "observation_names": list(venv.get_attr("observation_names")[0]),
        "distillation": {
            "expert": EXPERT,
            "method": "behaviour cloning on noise-injected rollouts (DART-style): executed = "
            "clip(label + N(0, sigma^2)), sigma ~ U(0, sigma_max) per episode; label = the expert's clean "
            "action clipped to [-1, 1]; the actor mean fitted by mean squared error",
            "config": {**asdict(config), "net_arch": arch, "tracks": list(config.tracks)},
            "episodes_begun_per_track": demos.tracks,
            "episodes_ended": demos.episodes,
            "samples": demos.samples,
            "data_seeds": [config.seed, config.seed + config.num_envs - 1],
            "noise_seed": config.seed,
            "collection_wall_time_s": round(demos.wall_time_s, 1),
            "training_wall_time_s": round(fit["wall_time_s"], 1),
            "mse_per_epoch": [float(f"{v:.4g}") for v in fit["mse_per_epoch"]],
        },
        "command": command,
        "final_timesteps": demos.samples,  # the env-steps of the demonstrations (no RL steps)
        "wall_time_s": round(demos.wall_time_s + fit["wall_time_s"], 1),
    }
    (out / "run.json").write_text(json.dumps(meta, indent=2) + "\n")


def _parser() -> CliParser:
    d = DistillConfig()
    p = CliParser(
        prog="python -m agents.learning.distill",
        description="Distil the compiled lqr_fast into a PPO MlpPolicy (behaviour cloning, noise injection).",
    )
    p.add_argument("--out", type=Path, required=True, help="the run folder to write")
    p.add_argument(
        "--num-envs", type=int, default=d.num_envs, help=f"sub-environments (default {d.num_envs})"
    )
    p.add_argument("--steps", type=int, default=d.steps, help=f"control steps each (default {d.steps})")
    p.add_argument(
        "--sigma-max", type=float, default=d.sigma_max, help=f"noise σ ~ U(0, this) (default {d.sigma_max})"
    )
    p.add_argument("--seed", type=int, default=d.seed, help=f"first training seed (default {d.seed})")
    p.add_argument("--epochs", type=int, default=d.epochs, help=f"passes over the data (default {d.epochs})")
    p.add_argument("--batch-size", type=int, default=d.batch_size, help=f"(default {d.batch_size})")
    p.add_argument(
        "--learning-rate", type=float, default=d.learning_rate, help=f"(default {d.learning_rate})"
    )
    p.add_argument("--num-threads", type=int, default=d.num_threads, help="torch threads (default 1)")
    return p


def main(argv: list[str] | None = None) -> int:
    """The command line (module docstring); 2 and one line on stderr for a usage error, before any work."""
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        config = DistillConfig(
            num_envs=args.num_envs,
            steps=args.steps,
            sigma_max=args.sigma_max,
            seed=args.seed,
            epochs=args.epochs,
            batch_size=args.batch_size,
            learning_rate=args.learning_rate,
            num_threads=args.num_threads,
        )
    except ValueError as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")
    if args.out.exists() and not args.out.is_dir():
        parser.exit(2, f"{parser.prog}: error: --out: {args.out} exists and is not a folder\n")
    # as train.py's runs record theirs: the command after the interpreter
    command = shlex.join(["-m", "agents.learning.distill", *(sys.argv[1:] if argv is None else argv)])
    demos = collect(config)
    print(f"collected {demos.samples} samples, {demos.episodes} episodes ended, in {demos.wall_time_s:.1f} s")
    model, venv, fit = train(config, demos)
    print(
        f"trained {config.epochs} epochs in {fit['wall_time_s']:.1f} s, final mse {fit['mse_per_epoch'][-1]:.3g}"
    )
    save(args.out, config, demos, model, venv, fit, command)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
