# PPO hyperparameters for train/rllib_train.py (Ray RLlib, new API stack), for QuadCone-v0 and QuadCone-v1.
#
# training:    keyword arguments of PPOConfig.training() (RLlib's names); --hp KEY=VALUE overrides one.
# model:       fields of ray.rllib.core.rl_module.default_model_config.DefaultModelConfig, plus log_std_init
#              (the initial log-std of the Gaussian; needs free_log_std); --hp model.KEY=VALUE overrides one.
# env_runners: defaults of --num-env-runners and --envs-per-runner.
#
# The recipe of the SB3 quickstart (train/hyperparams/quickstart.yml) in RLlib's terms: one iteration collects
# 4096 env steps (2 runners x 32 sub-envs x 64 steps), then 10 epochs of minibatches of 1024; learning rate
# 1e-3, clip 0.3, 128x128 tanh networks, log-std starting at -1. No observation or reward normalisation.
# `python train/rllib_train.py --mode rotor_loss` (60 iterations, 248k env steps, seed 0; 53 s of training on
# 2 cores, ray 2.61) gave a policy with 100 % success on the protocol's seeds 1000-1099 (mean pos_rms 0.17 m).
env_runners:
  num_env_runners: 2
  envs_per_runner: 32
training:
  lr: 1.0e-3
  gamma: 0.99
  lambda_: 0.95
  train_batch_size_per_learner: 4096
  minibatch_size: 1024
  num_epochs: 10
  clip_param: 0.3
  # RLlib clips each sample's squared value error at vf_clip_param. Per-step rewards are O(1) and gamma 0.99
  # gives values up to ~100, so the default (10) would stop the critic learning at the start.
  vf_clip_param: 10000.0
  vf_loss_coeff: 0.5
  entropy_coeff: 0.0
  use_kl_loss: false
  grad_clip: 0.5
  grad_clip_by: global_norm
model:
  fcnet_hiddens: [128, 128]
  fcnet_activation: tanh
  # Separate policy and value networks (RLlib's default shares the encoder).
  vf_share_layers: false
  # A state-independent log-std, started at -1 (std 0.37) instead of RLlib's 0.
  free_log_std: true
  log_std_init: -1.0
