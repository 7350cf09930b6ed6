# Plain PPO for the paper track's stages (the hold, the calm move, the paper move), a design study
# (docs/studies/plain-stages.md), not a shipped model: no controller inside, trained from scratch on
# the env's reward with four training-only aids, each in its module:
# - the cubic action curve (env option action_curve: v = a³), so that standing still is easy;
# - saturating features of the errors appended to the observation (tanh(e / s), s = 0.05 and 0.5):
#   centimetres resolved after VecNormalize (agents/learning/observation_features.py);
# - potential-based progress shaping and a bonus of 0.5 a step inside the 0.10 m circle
#   (agents/learning/progress_shaping.py, agents/learning/circle_bonus.py): a reason to reject the wind;
# - a staged start curriculum: every episode starts at rest at the target until 15 % of the run, the
#   starts reach the paper's start by 70 %, 10 % of the episodes are the paper move throughout
#   (agents/learning/start_curriculum.py, the env's start_fraction option).
# The agent applies the curve and the features itself (run.json), so it acts on the tracks' default env.
#   python train.py --config experiments/hyperparams/ppo_plain_paper_stages.yml --seed 7 --max-minutes 25 \
#       --out runs/ppo_plain_paper_s7 --eval-freq 1000000 --eval-episodes 10 --checkpoint-freq 1000000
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
    - agents.learning.start_curriculum.StartCurriculum: {start: 0.0, begin: 0.15, finish: 0.7, task_share: 0.1}
