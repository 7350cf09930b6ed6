# SAC clock schedule of lqr_fast (rl-zoo3 layout), not shipped:
#   python train.py --algo sac --config experiments/hyperparams/sac_schedule.yml --env CraneWindMixture-v0
# The clock schedule shipped as `sac` until 2026-12-21 (now in docs/studies/clock-oracle.md and
# docs/studies/schedule-rates.md): every track at once, as a *clock schedule* of the closed-loop
# LQR (lqr_fast), as ppo.yml's: once per episode the policy sets clock_rate = 1.1 + 0.3·a; reward minus
# the episode's settle time t_s (s). One step is one whole episode, so the critic learns the episode's
# outcome for each rate directly, and gradient steps are cheap beside an episode.
CraneWindMixture-v0:
  policy: MlpPolicy
  n_envs: 4
  n_timesteps: 5000  # decisions (episodes)
  env_wrapper:
    - agents.learning.clock_schedule.ClockScheduleEnv: {reference: lqr_fast, clock: 0.3, period: 0}
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
  learning_rate: 3.0e-4
  buffer_size: 20000
  learning_starts: 256
  batch_size: 128
  tau: 0.005
  gamma: 0.99  # one-step episodes: no bootstrapping
  train_freq: 1
  gradient_steps: 8
  ent_coef: auto
  policy_kwargs:
    net_arch: [64, 64]
