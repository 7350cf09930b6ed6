# The plain PPO for every track at once (episodes drawn from all four tracks), shipped as ppo_plain
# until 2026-12-21 (0 of 100 strict on every track): the block moved here unchanged when the paper
# track's staged plain PPO replaced it.
#   python train.py --algo ppo --config experiments/hyperparams/ppo_plain_generalist.yml --env CraneWindMixture-v0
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

