# Plain PPO for the paper move by stages, the frontier curriculum (docs/studies/plain-stages.md): the
# block of ppo_plain_paper_stages.yml with the start curriculum's draw at its frontier (spread 0):
# every non-task episode starts at α_max, so once α_max reaches 1 (70 % of the run) the batch is the
# paper move itself, while the staged block's uniform draw on [0, α_max] kept the mean start halfway.
#   python train.py --config experiments/hyperparams/ppo_plain_paper_frontier.yml --seed 7 --max-minutes 20 \
#       --out runs/frontier_s7 --eval-freq 100000000 --checkpoint-freq 1000000
#   python -m agents.learning.select_checkpoint runs/frontier_s7 --out runs/ship_frontier_s7 \
#       --tracks paper --episodes 20 --seed 1000 --workers 2 --against lqr_fast,zero
CraneWind-v0:
  policy: MlpPolicy
  n_envs: 256
  n_timesteps: 40000000
  env_kwargs: {action_curve: cubic}
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.995}
  n_steps: 64
  batch_size: 512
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
  vec_env_wrapper:
    - agents.learning.progress_shaping.ProgressShapingVecEnv: {weight: 1.0, scale: 0.05}
    - agents.learning.circle_bonus.CircleBonusVecEnv: {bonus: 0.5, radius: 0.1}
    - agents.learning.observation_features.ErrorFeatureVecEnv: {scales: [0.05, 0.5]}
  callback:
    - agents.learning.log_std_schedule.LogStdSchedule: {start: -1.0, end: -2.5, begin: 0.2, finish: 0.9}
    - agents.learning.start_curriculum.StartCurriculum: {start: 0.0, begin: 0.15, finish: 0.7, task_share: 0.1, spread: 0.0}
