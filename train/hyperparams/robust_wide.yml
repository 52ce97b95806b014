# Run S of docs/robust_policy.md's "Loop latency: what was tried" as one file (run U; rl-zoo3 style): robust.yml,
# whose first 3,014,656 steps it repeats bit for bit (the committed policy's run), and a third curriculum phase
# from that step on with the ranges and the learning rate of robust_wide_finetune.yml, to 6,029,312 steps.
#
#   python train/train.py --hyperparams train/hyperparams/robust_wide.yml --full-budget --seed 0 \
#       --out runs/w_s0 --eval-freq 0
QuadCone-v1:
  env_kwargs:
    mode: fault_injection
    action_delay_range: [0.0, 0.02]
    observation_delay_range: [0.0, 0.01]
    action_history: 4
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
          - from_step: 3014656
            learning_rate: 1.0e-4
            env_kwargs:
              observation_delay_range: [0.0, 0.0125]
              action_delay_range: [0.0, 0.025]
              motor_tau_range: [0.01, 0.0625]
              randomize_mass: 0.1875
              randomize_inertia: 0.1875
              randomize_k_f: 0.1875
              randomize_k_m: 0.1875
              gust_max: 0.625
  n_envs: 32
  n_timesteps: 6029312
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
