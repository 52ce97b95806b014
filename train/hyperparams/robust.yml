# PPO hyperparameters of the robust policy models/robust (rl-zoo3 style): QuadCone-v1 with its defaults
# (every fault pattern, at the start or mid-flight; motor lag, sensor noise, model randomisation, gusts),
# one policy for all of them. The vec_env_wrapper (read by train.py and by rl-zoo3) subtracts
# weight * mean |a(t) - a(t-1)| from the training reward, so that the motor commands do not switch from step
# to step. The callback is a curriculum within v1's training ranges: from 1M steps on, the motor lag is drawn
# from the upper part of v1's range (30-50 ms instead of 10-50 ms), which raised the lag the policy tolerates
# beyond the range. n_timesteps: 2M, chosen on development reset seeds (20000-20019, never the protocol's
# 1000-1099) among the checkpoints of a 3M run: past 2M the policy tolerates less lag again
# (docs/robust_policy.md, "Lag curriculum and budget").
QuadCone-v1:
  env_kwargs:
    mode: fault_injection
  vec_env_wrapper:
    - quadcone_gym.sb3.ActionRatePenalty:
        weight: 0.5
  callback:
    - quadcone_gym.sb3.Curriculum:
        phases:
          - from_step: 1000000
            env_kwargs:
              motor_tau_range: [0.03, 0.05]
  n_envs: 32
  n_timesteps: 2000000
  policy: MlpPolicy
  n_steps: 512
  batch_size: 4096
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  n_epochs: 10
  max_grad_norm: 0.5
  vf_coef: 0.5
  normalize: true
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh)"
