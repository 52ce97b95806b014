# TQC (sb3-contrib) on the robust policy's task (rl-zoo3 style), a trial of docs/robust_policy.md's "Loop latency:
# what was tried": QuadCone-v1 with its defaults plus the loop latency drawn per episode (observation delay
# 0-10 ms, actuation delay 0-20 ms), the last four actions in the observation and the action-rate penalty, as
# robust.yml has them (no curriculum); the algorithm's hyperparameters are the benchmark's for v1 hover
# (train/hyperparams/benchmark/tqc_v1_hover.yml), with a budget of 1.5M steps.
#
#   python train/train.py --algo tqc --hyperparams train/hyperparams/robust_tqc.yml --full-budget --seed 0 \
#       --out runs/robust_tqc --checkpoint-freq 250000 --eval-freq 0
QuadCone-v1:
  env_kwargs:
    mode: fault_injection
    action_delay_range: [0.0, 0.02]
    observation_delay_range: [0.0, 0.01]
    action_history: 4
  vec_env_wrapper:
    - quadcone_gym.sb3.ActionRatePenalty:
        weight: 0.5
  n_envs: 16
  n_timesteps: 1500000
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
  top_quantiles_to_drop_per_net: 2
  normalize: "dict(norm_obs=True, norm_reward=False)"
  policy_kwargs: "dict(net_arch=[256, 256], n_critics=2, n_quantiles=25)"
