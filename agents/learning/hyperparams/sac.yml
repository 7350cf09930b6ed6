# SAC hyperparameters (rl-zoo3's layout: one block per environment id, rl-zoo3's keys only), read by
#   python -m rl_zoo3.train --algo sac --env <id> --gym-packages crane_env --conf-file agents/learning/hyperparams/sac.yml
#   python train.py --algo sac --env <id>            (this file is train.py's default for --algo sac)
# Both evaluate on env_kwargs (rl-zoo3's default for eval_env_kwargs, and train.py's).

# The paper track alone: the per-step residual of ppo.yml's paper block (0.1 x the first four entries
# added to the compiled lqr_fast's joint commands, clock_rate = 1.1 + 0.3 a5), trained on minus the
# settle time, as the CraneWindMixture-v0 block below; both files' blocks are residuals (the plain
# policies are ppo_plain.yml and experiments/hyperparams/).
CraneWind-v0:
  policy: MlpPolicy
  n_envs: 16
  n_timesteps: 300000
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

# The shipped `sac_residual` (agents/models/sac_residual): every track at once, the per-step residual of ppo.yml's blocks
# (0.1 x the first four entries added to the compiled lqr_fast's joint commands, clock_rate = 1.1 + 0.3 a5),
# trained on minus the settle time (agents/learning/settle_reward.py); one gradient step per 4 vector steps.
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
