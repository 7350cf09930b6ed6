# A per-step settle-time residual for SAC on the mixture (docs/studies/settle-time-residuals.md), not shipped:
# discount 0.998, learning rate 3e-4, entropy tuned from 0.01; its success fell from 81 % to 30-45 % within 1 M steps.
#   python train.py --algo sac --config experiments/hyperparams/sac_settle_residual_gamma998.yml --env CraneWindMixture-v0
CraneWindMixture-v0:
  policy: MlpPolicy
  n_envs: 16
  n_timesteps: 20000000
  vec_env_wrapper:
    - agents.learning.residual.ResidualVecEnv: {reference: lqr_fast, scale: 0.1, clock: 0.3}
    - agents.learning.settle_reward.SettleTimeRewardVecEnv: {failure_penalty: 100.0}
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.998}
  learning_rate: 3.0e-4
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.998
  train_freq: 4
  gradient_steps: 1
  ent_coef: auto_0.01
  policy_kwargs:
    net_arch: [128, 128]
