# A per-step settle-time residual for SAC on the mixture (docs/studies/settle-time-residuals.md), not shipped:
# discount 0.99, learning rate 1e-4, a fixed entropy coefficient 0.001; worse than the shipped sac's from its first checkpoint.
#   python train.py --algo sac --config experiments/hyperparams/sac_settle_residual_gamma99.yml --env CraneWindMixture-v0
CraneWindMixture-v0:
  policy: MlpPolicy
  n_envs: 16
  n_timesteps: 20000000
  vec_env_wrapper:
    - agents.learning.residual.ResidualVecEnv: {reference: lqr_fast, scale: 0.1, clock: 0.3}
    - agents.learning.settle_reward.SettleTimeRewardVecEnv: {failure_penalty: 100.0}
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
  learning_rate: 1.0e-4
  buffer_size: 1000000
  learning_starts: 20000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 4
  gradient_steps: 1
  ent_coef: 0.001
  policy_kwargs:
    net_arch: [128, 128]
