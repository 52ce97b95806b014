# PPO hyperparameters of the quickstart (python train/quickstart.py, which trains them with 2 torch threads):
# QuadCone-v0, mode "rotor_loss". Chosen by the trials of docs/time_to_policy.md; python bench/time_to_policy.py
# measures the env steps and training time to success >= 90 % (median 122880 steps on its three training
# seeds, at most 131072); n_timesteps adds about 20 % to the slowest of them.
QuadCone-v0:
  env_kwargs:
    mode: rotor_loss
  n_envs: 64
  n_timesteps: 160000
  policy: MlpPolicy
  n_steps: 64
  batch_size: 1024
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 1.0e-3
  ent_coef: 0.0
  clip_range: 0.3
  n_epochs: 10
  max_grad_norm: 0.5
  vf_coef: 0.5
  normalize: true
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh)"
