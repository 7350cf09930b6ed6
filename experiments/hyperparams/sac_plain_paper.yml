# Plain per-step SAC on the paper track (issue 23 part 3), the off-policy design beside the plain PPO
# probes (ppo_plain_paper_*.yml): no controller inside, on the native batch (one numba call a step
# for all sub-environments). Rewards normalised (a failure's raw charge, up to -4500 in one step,
# wrecks the critic: see sac_generalist.yml), and potential-based progress shaping as in
# ppo_plain_paper_shaped_clip10.yml (training only). The gradient steps are the cost, not the env:
# on the loaded 2-core machine one took ~37 ms on one torch thread at [256, 256] and ~20 ms at
# [64, 64] (benchmarks/bench_sac_update.py, docs/studies/plain-rl-ceiling.md), so 32 sub-environments
# share 2 gradient steps per batch step (one per 16 transitions) and the networks are [128, 128].
#   python train.py --algo sac --config experiments/hyperparams/sac_plain_paper.yml --seed 4000 \
#       --out runs/sac_plain_a --max-minutes 40 --eval-freq 100000 --checkpoint-freq 400000
CraneWind-v0:
  policy: MlpPolicy
  n_envs: 32
  n_timesteps: 20000000
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.995}
  learning_rate: 3.0e-4
  buffer_size: 1000000
  learning_starts: 20000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 2
  ent_coef: auto
  policy_kwargs:
    net_arch: [128, 128]
  env_kwargs:
    wind_speed: [0.0, 20.0]
  vec_env_wrapper:
    - agents.learning.progress_shaping.ProgressShapingVecEnv: {weight: 1.0, scale: 0.05}
