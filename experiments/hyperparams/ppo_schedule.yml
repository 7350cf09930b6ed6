# PPO clock schedule of lqr_fast (rl-zoo3 layout), not shipped:
#   python train.py --algo ppo --config experiments/hyperparams/ppo_schedule.yml --env CraneWindMixture-v0
# The clock schedule shipped as `ppo` until 2026-12-21 (now in docs/studies/clock-oracle.md and
# docs/studies/schedule-rates.md): every track at once (episodes drawn from all four), as a *clock
# schedule* of the closed-loop LQR (lqr_fast): the policy does no joint control; once per episode, from
# the first observation, it sets how fast the LQR's reference plan runs, clock_rate = 1.1 + 0.3·a
# (agents/learning/clock_schedule.py). Its reward is minus the episode's settle time t_s (s; minus the
# episode's end if it does not settle), the quantity the strict benchmark measures, not the env's
# reward (which ranks the rates differently). One step of this env is one whole episode.
CraneWindMixture-v0:
  policy: MlpPolicy
  n_envs: 8
  n_timesteps: 5000  # decisions (episodes)
  env_wrapper:
    - agents.learning.clock_schedule.ClockScheduleEnv: {reference: lqr_fast, clock: 0.3, period: 0}
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
  n_steps: 8  # 64 episodes per update
  batch_size: 32
  n_epochs: 10
  gamma: 0.99  # one-step episodes: no bootstrapping
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [64, 64], vf: [64, 64]}
    log_std_init: -0.7
