# Benchmark hyperparameters (train/benchmark.py; rl-zoo3's format: python -m rl_zoo3.train --algo ppo_lstm --env QuadCone-v1
# --gym-packages quadcone_gym --conf-file train/hyperparams/benchmark/ppo_lstm_v1_hover.yml). Task v1_hover: the env and keywords
# below, and the task's budget of env steps for every algorithm (n_timesteps). See docs/benchmark_search.md for
# how the values were chosen, on development seeds only.
QuadCone-v1:
  env_kwargs: {}
  n_envs: 32
  n_timesteps: 500000
  policy: MlpLstmPolicy
  n_steps: 128
  batch_size: 1024
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  n_epochs: 10
  max_grad_norm: 0.5
  vf_coef: 0.5
  normalize: true
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[128], vf=[128]), lstm_hidden_size=64, activation_fn=nn.Tanh)"
