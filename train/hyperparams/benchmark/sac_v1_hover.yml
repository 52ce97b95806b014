# Benchmark hyperparameters (train/benchmark.py; rl-zoo3's format: python -m rl_zoo3.train --algo sac --env QuadCone-v1
# --gym-packages quadcone_gym --conf-file train/hyperparams/benchmark/sac_v1_hover.yml). Task v1_hover: the env and keywords
# below, and the task's budget of env steps for every algorithm (n_timesteps). See docs/benchmark_search.md for
# how the values were chosen, on development seeds only.
QuadCone-v1:
  env_kwargs: {}
  n_envs: 16
  n_timesteps: 500000
  policy: MlpPolicy
  learning_rate: 1.0e-3
  buffer_size: 300000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  normalize: "dict(norm_obs=True, norm_reward=False)"
  policy_kwargs: "dict(net_arch=[256, 256])"
