# Stage S1, the hold, alone: the paper stages' block (ppo_plain_paper_stages.yml) with every episode
# starting at rest at the target (start_fraction 0) and no start curriculum; the ablations change one
# aid at a time with --override (docs/studies/plain-stages.md):
#   python train.py --config experiments/hyperparams/ppo_plain_hold_stage.yml --seed 5100 \
#       --out runs/hold_recipe_s5100 --max-minutes 4 --eval-freq 100000000 --checkpoint-freq 100000000
#   ... --override '{"env_kwargs": {"action_curve": "linear"}}'                      (no action curve)
#   ... --override '{"vec_env_wrapper": [{"agents.learning.progress_shaping.ProgressShapingVecEnv":
#       {"weight": 1.0, "scale": 0.05}}, {"agents.learning.observation_features.ErrorFeatureVecEnv":
#       {"scales": [0.05, 0.5]}}]}'                                                    (no circle bonus)
CraneWind-v0:
  policy: MlpPolicy
  n_envs: 256
  n_timesteps: 40000000
  env_kwargs: {action_curve: cubic, start_fraction: 0.0}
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
