# PPO hyperparameters of a first tracking configuration, trained from scratch and not adopted (rl-zoo3
# style; docs/tracking.md, "A first policy"): QuadConeTrack-v1 with v1's
# defaults (every fault pattern, at the start or mid-flight; motor lag, sensor noise, model randomisation,
# gusts) and the reference family's defaults, plus the loop latency of the robust policy (observation delay
# 0-10 ms, actuation delay 0-20 ms) and its last four actions in the observation. The settings are the
# robust policy's (robust.yml), with the tilt's reward weight raised from the hover reward's 0.5 to 2, so
# that the vehicle translates level (the attitude reference) rather than tilting as a quadrotor must.
QuadConeTrack-v1:
  env_kwargs:
    mode: fault_injection
    action_delay_range: [0.0, 0.02]
    observation_delay_range: [0.0, 0.01]
    action_history: 4
    reward_tilt: 2.0
  vec_env_wrapper:
    - quadcone_gym.sb3.ActionRatePenalty:
        weight: 0.5
  callback:
    - quadcone_gym.sb3.Curriculum:
        phases:
          - from_step: 2000000
            env_kwargs:
              observation_delay_range: [0.005, 0.01]
              action_delay_range: [0.01, 0.02]
  n_envs: 32
  n_timesteps: 3000000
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
