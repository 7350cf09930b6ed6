# The first per-step settle-time residual on the mixture (docs/studies/settle-time-residuals.md), not shipped:
# learning rate 1e-4 and log-std -1; its policy drifted to a slower clock than lqr_fast's.
#   python train.py --algo ppo --config experiments/hyperparams/ppo_settle_residual_lr1e4.yml --env CraneWindMixture-v0
CraneWindMixture-v0:
  policy: MlpPolicy
  n_envs: 64
  n_timesteps: 30000000
  vec_env_wrapper:
    - agents.learning.residual.ResidualVecEnv: {reference: lqr_fast, scale: 0.1, clock: 0.3}
    - agents.learning.settle_reward.SettleTimeRewardVecEnv: {failure_penalty: 100.0}
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.998}
  n_steps: 256
  batch_size: 4096
  n_epochs: 5
  gamma: 0.998
  gae_lambda: 0.95
  learning_rate: 1.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [128, 128], vf: [128, 128]}
    log_std_init: -1.0
