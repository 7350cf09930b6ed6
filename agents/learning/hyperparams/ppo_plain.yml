# The shipped `ppo_plain` (agents/models/ppo_plain): plain PPO, no controller inside, trained from scratch
# on the paper track's reward with training-only aids (docs/studies/plain-stages.md), each in its module:
# - the cubic action curve (env option action_curve: v = a³), so that standing still is easy;
# - saturating features of the errors appended to the observation (tanh(e / s), s = 0.05 and 0.5 m,
#   agents/learning/observation_features.py);
# - potential-based progress shaping and a bonus of 0.5 a step inside the 0.10 m circle
#   (agents/learning/progress_shaping.py, agents/learning/circle_bonus.py);
# - a staged start curriculum at its frontier: every episode starts at rest at the target until 15 %
#   of the run, the starts reach the paper's start by 70 %, 10 % of the episodes are the paper move
#   throughout (agents/learning/start_curriculum.py, the env's start_fraction option);
# - the policy's log-std annealed from -1 to -2.5 (agents/learning/log_std_schedule.py).
# The agent applies the curve and the features itself (run.json), so it acts on the default env. The
# schedules follow the wall-time budget of --max-minutes. rl-zoo3's layout, one block per env id:
#   python train.py --config ppo_plain.yml --env CraneWind-v0 --seed 7 --max-minutes 45 --out runs/ppo_plain \
#       --eval-freq 100000000 --checkpoint-freq 1000000
#   python -m agents.learning.select_checkpoint runs/ppo_plain --out agents/models/ppo_plain \
#       --tracks paper --episodes 20 --seed 1000 --against lqr_fast,zero
#   python -m rl_zoo3.train --algo ppo --env CraneWind-v0 --gym-packages crane_env \
#       --conf-file agents/learning/hyperparams/ppo_plain.yml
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
