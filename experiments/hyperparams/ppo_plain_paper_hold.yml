# The hold alone (issue 23 part 3, a ceiling probe, not a design to ship): can plain PPO learn to keep
# the load at the target at all? ppo_plain_paper_curriculum.yml with the curriculum frozen near the
# target: every training episode starts within 10 % of the way from the target pose to the paper's
# start (alpha_max 0.1 until 99 % of the run, no paper moves), so the task is to hold against the wind
# and to close at most ~1 m. The log-std anneals from -1 to -3 over the run.
#   python train.py --config experiments/hyperparams/ppo_plain_paper_hold.yml --seed 4200 \
#       --out runs/ppo_hold_a --max-minutes 11 --eval-freq 500000 --checkpoint-freq 1000000
CraneWind-v0:
  policy: MlpPolicy
  n_envs: 256
  n_timesteps: 20000000
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.995, clip_reward: 10.0}
  n_steps: 64
  batch_size: 4096
  n_epochs: 5
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [128, 128], vf: [128, 128]}
    log_std_init: -1.0
  callback:
    - agents.learning.log_std_schedule.LogStdSchedule: {start: -1.0, end: -3.0, begin: 0.1, finish: 0.8}
    - agents.learning.start_curriculum.StartCurriculum: {start: 0.1, begin: 0.99, finish: 1.0, task_share: 0.0, seed: 4200}
  env_kwargs:
    wind_speed: [0.0, 20.0]
  vec_env_wrapper:
    - agents.learning.progress_shaping.ProgressShapingVecEnv: {weight: 1.0, scale: 0.05}
