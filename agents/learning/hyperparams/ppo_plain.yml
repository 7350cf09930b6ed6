# The shipped `ppo_plain` (agents/models/ppo_plain): plain PPO (no reference controller) for every track
# at once (episodes drawn from all four tracks), reported beside the clock schedules, win or lose.
# rl-zoo3's layout; a file of its own because rl-zoo3 holds one block per environment id and ppo.yml's
# CraneWindMixture-v0 block is the shipped `ppo_residual`:
#   python -m rl_zoo3.train --algo ppo --env CraneWindMixture-v0 --gym-packages crane_env \
#       --conf-file agents/learning/hyperparams/ppo_plain.yml
#   python train.py --algo ppo --config ppo_plain.yml --env CraneWindMixture-v0
CraneWindMixture-v0:
  policy: MlpPolicy
  n_envs: 16
  n_timesteps: 20000000
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.995}
  n_steps: 512
  batch_size: 2048
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [256, 256], vf: [256, 256]}
    log_std_init: -1.0

