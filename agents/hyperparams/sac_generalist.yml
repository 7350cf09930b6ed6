# SAC for every track at once (issue #12): episodes drawn from all four tracks (CraneWindMixture-v0),
# as a residual policy on the closed-loop LQR (agents/lqr.py), whose action it corrects by up to 0.2.
# rl-zoo3 layout and keys only (see ppo_generalist.yml). The entropy coefficient starts at 0.05, not
# SAC's 1: the LQR's action is the baseline, and wide early exploration only shakes the load.
CraneWindMixture-v0:
  policy: MlpPolicy
  n_envs: 16
  n_timesteps: 2000000
  vec_env_wrapper:
    - agents.residual.ResidualVecEnv: {reference: lqr, scale: 0.2}
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 3.0e-4
  buffer_size: 500000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 4
  ent_coef: auto_0.05
  policy_kwargs:
    net_arch: [256, 256]
