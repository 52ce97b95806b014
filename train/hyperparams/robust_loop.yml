# The robust policy's PPO widened to the loop block and fine-tuned on v1's drawn ranges widened by 1.25, a trial
# of docs/robust_policy.md's "Loop latency: what was tried" (run V): robust_wide_finetune.yml with
# observe_loop, so that the policy is told each episode's delays and motor time constants.
#
#   python -m quadcone_gym.training.widen models/robust/model.zip runs/loop_init125 --env-id QuadCone-v1 \
#       --env-kwargs observe_loop=true --sample-env-kwargs 'observation_delay_range=[0.0, 0.0125]' \
#       'action_delay_range=[0.0, 0.025]' 'motor_tau_range=[0.01, 0.0625]'
#   python train/train.py --hyperparams train/hyperparams/robust_loop.yml --init-model runs/loop_init125/model.zip \
#       --full-budget --seed 0 --out runs/loop125 --eval-freq 0
QuadCone-v1:
  env_kwargs:
    mode: fault_injection
    action_delay_range: [0.0, 0.025]
    observation_delay_range: [0.0, 0.0125]
    action_history: 4
    observe_loop: true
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
