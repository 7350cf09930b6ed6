# PPO hyperparameters (rl-zoo3's layout: one block per environment id, rl-zoo3's keys only), read by
#   python -m rl_zoo3.train --algo ppo --env <id> --gym-packages crane_env --conf-file agents/learning/hyperparams/ppo.yml
#   python train.py --algo ppo --env <id>            (this file is train.py's default for --algo ppo)
# Both evaluate on env_kwargs (rl-zoo3's default for eval_env_kwargs, and train.py's).

# The quick start (`python train.py` with no arguments): a per-step residual on the paper track, a few
# minutes on 2 cores. At every control step the policy adds 0.1 x its first four entries to the compiled
# lqr_fast's joint commands and sets the LQR's clock with its fifth, clock_rate = 1.1 + 0.3 a5
# (agents/learning/residual.py). It is trained on minus the settle time t_s, paid at every step
# (agents/learning/settle_reward.py); evaluation and the benchmark see the env's own reward and metrics.
CraneWind-v0:
  policy: MlpPolicy
  n_envs: 32
  n_timesteps: 300000
  vec_env_wrapper:
    - agents.learning.residual.ResidualVecEnv: {reference: lqr_fast, scale: 0.1, clock: 0.3}
    - agents.learning.settle_reward.SettleTimeRewardVecEnv: {failure_penalty: 100.0}
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.998}
  n_steps: 256
  batch_size: 2048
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

# The shipped `ppo_residual` (agents/models/ppo_residual): every track at once (episodes drawn from all four), the same
# per-step residual on lqr_fast as above, 64 environments, a smaller learning rate and exploration
# noise (log-std -2): at 1e-4 and -1 the mixture's policy drifted slower than lqr_fast
# (docs/studies/settle-time-residuals.md).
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
  learning_rate: 3.0e-5
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [128, 128], vf: [128, 128]}
    log_std_init: -2.0
