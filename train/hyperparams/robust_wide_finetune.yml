# The robust policy's PPO fine-tuned on v1's drawn ranges widened by 1.25 (rl-zoo3 style), a trial of
# docs/robust_policy.md's "Loop latency: what was tried" (run S): motor lag 10-62.5 ms, mass, inertia, k_f and
# k_m within ±18.75 %, gusts up to 0.625·m·g, observation delay 0-12.5 ms and actuation delay 0-25 ms, v1's
# sensor noise; robust.yml's action history, action-rate penalty and algorithm, no curriculum, a third of its
# learning rate, 3M more steps. The suite's x1.5 conditions stay beyond these ranges.
#
#   python train/train.py --hyperparams train/hyperparams/robust_wide_finetune.yml \
#       --init-model models/robust/model.zip --full-budget --seed 0 --out runs/wide125 --eval-freq 0
QuadCone-v1:
  env_kwargs:
    mode: fault_injection
    action_delay_range: [0.0, 0.025]
    observation_delay_range: [0.0, 0.0125]
    action_history: 4
    motor_tau_range: [0.01, 0.0625]
    randomize_mass: 0.1875
    randomize_inertia: 0.1875
    randomize_k_f: 0.1875
    randomize_k_m: 0.1875
    gust_max: 0.625
  vec_env_wrapper:
    - quadcone_gym.sb3.ActionRatePenalty:
        weight: 0.5
  n_envs: 32
  n_timesteps: 3000000
  policy: MlpPolicy
  n_steps: 512
  batch_size: 4096
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 1.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  n_epochs: 10
  max_grad_norm: 0.5
  vf_coef: 0.5
  normalize: true
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh)"
