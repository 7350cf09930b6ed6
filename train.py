"""Train an anti-sway controller on CraneWind-v0 with Stable-Baselines3 (PPO or SAC).

    python train.py --algo ppo --timesteps 300000 --n-envs 16 --seed 0 --out runs/ppo0
    python train.py --algo sac --config agents/learning/hyperparams/sac.yml --out runs/sac0 --resume
    python train.py --algo ppo --env CraneWindMixture-v0 --out runs/ppo_schedule   # the shipped ppo_residual's config

Without arguments it runs a short PPO training (300 000 steps on the paper track, ppo.yml's
CraneWind-v0 block, a few minutes on 2 cores), then a table of it against lqr_fast and zero commands
on selection seeds and the next commands (agents.learning.run_report).

A thin command line over :func:`agents.learning.training.main`, which holds the training itself (options,
hyperparameters, environments, checkpoints, --resume, evaluation) and also runs as
``python -m agents.learning.training`` from an installed package.
"""

from agents.learning.training import main

if __name__ == "__main__":
    raise SystemExit(main())
