# PPO hyperparameters of the tracking policy (rl-zoo3 style), trained on from the hover policy: QuadConeTrack-v1
# with v1's defaults (every fault pattern, at the start or mid-flight; motor lag, sensor noise, model
# randomisation, gusts), the reference family's defaults and the loop latency of the robust policy (observation
# delay 0-10 ms, actuation delay 0-20 ms, drawn per episode), with its last four actions in the observation.
# It starts from models/robust widened to the tracking observation (quadcone_gym.training.widen: the new
# entries' weights zero), so that it starts from a policy that already flies the task:
#
#   python -m quadcone_gym.training.widen models/robust/model.zip runs/track_init --env-id QuadConeTrack-v1
#   python train/train.py --hyperparams train/hyperparams/track.yml --init-model runs/track_init/model.zip \
#       --full-budget --seed 0 --out runs/track
#
# The tilt's reward weight is 2 instead of the hover reward's 0.5 (the attitude reference: translate level),
# and the learning rate a third of robust.yml's, for a policy that is trained on rather than from scratch.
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
  n_envs: 32
  n_timesteps: 1500000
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
