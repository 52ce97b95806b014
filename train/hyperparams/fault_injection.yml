# PPO hyperparameters for QuadCone-v0, mode "fault_injection" (rl-zoo3 style, one entry per env id).
# n_timesteps is the full budget used for the committed model; train.py runs --timesteps (default
# 20000) unless --full-budget is given.
QuadCone-v0:
  env_kwargs:
    mode: fault_injection
  n_envs: 16
  n_timesteps: 5000000
  policy: MlpPolicy
  n_steps: 512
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
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh)"
