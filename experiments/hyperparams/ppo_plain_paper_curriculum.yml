# Plain per-step PPO on the paper track with a curriculum over the task distance (issue 23 part 3):
# probe C (ppo_plain_paper_shaped_clip10.yml: the native batch of 256, log-std annealed -1 -> -3,
# potential-based progress shaping, VecNormalize's clip_reward 10) plus StartCurriculum, a design of
# another kind than the reward tweaks: training episodes start a fraction alpha of the way from the
# target pose to the paper's start (the same target), alpha uniform on [0, alpha_max], alpha_max
# from 0.1 to 1 over the first half of the run, and a quarter of the episodes the paper move itself.
# Probes A-C never held the load; here the policy meets the hold at the target from the start.
#   python train.py --config experiments/hyperparams/ppo_plain_paper_curriculum.yml --seed 4100 \
#       --out runs/ppo_curriculum_a --max-minutes 42 --eval-freq 500000 --checkpoint-freq 1000000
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
    - agents.learning.log_std_schedule.LogStdSchedule: {start: -1.0, end: -3.0, begin: 0.2, finish: 0.9}
    - agents.learning.start_curriculum.StartCurriculum: {start: 0.1, begin: 0.0, finish: 0.5, task_share: 0.25, seed: 4100}
  env_kwargs:
    wind_speed: [0.0, 20.0]
  vec_env_wrapper:
    - agents.learning.progress_shaping.ProgressShapingVecEnv: {weight: 1.0, scale: 0.05}
