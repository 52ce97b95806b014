# PPO hyperparameters of the landing policy (rl-zoo3 style), trained on from the hover policy: QuadConeLand-v1
# with v1's defaults (every fault pattern, at the start or mid-flight; motor lag, sensor noise, model
# randomisation) and the loop latency of the robust policy (observation delay 0-10 ms, actuation delay 0-20 ms,
# drawn per episode), with its last four actions in the observation. Two changes to v1's defaults meet the
# misses of docs/landing.md: four gusts in the first 8 s of each episode instead of two in 10 s (gusts of the
# same strength and duration, so that more touchdowns meet one), and no touchdown bonus for a touchdown that
# does not land (touchdown_miss_bonus 0). It starts from models/robust widened to the landing observation
# (quadcone_gym.training.widen: the new entries' weights zero), which follows the descent reference as it
# holds a hover target:
#
#   python -m quadcone_gym.training.widen models/robust/model.zip runs/land_init --env-id QuadConeLand-v1
#   python train/train.py --hyperparams train/hyperparams/land.yml --init-model runs/land_init/model.zip \
#       --full-budget --seed 1 --out runs/land --torch-threads 1
#
# The learning rate is a third of robust.yml's, for a policy that is trained on rather than from scratch. The
# 6M steps took 1629 s on this machine (2-core CPU, 1 torch thread, a second training of the same file beside
# it throughout); with the hover policy's 27.4 min, 54.6 min in all.
QuadConeLand-v1:
  env_kwargs:
    mode: fault_injection
    action_delay_range: [0.0, 0.02]
    observation_delay_range: [0.0, 0.01]
    action_history: 4
    touchdown_miss_bonus: 0.0
    gusts: 4
    disturbance_horizon: 8.0
  vec_env_wrapper:
    - quadcone_gym.sb3.ActionRatePenalty:
        weight: 0.5
  n_envs: 32
  n_timesteps: 6000000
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
