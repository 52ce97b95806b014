"""Train PPO with Ray RLlib (new API stack: EnvRunners, RLModule, Learner) on ``QuadCone-v0`` or ``QuadCone-v1``,
on a local Ray or on an existing Ray cluster, and evaluate the result by the project's protocol (EVALUATION.md).

Each EnvRunner steps one native vector env of the package (``gym.make_vec(env_id, num_envs=N,
vectorization_mode="vector_entry_point")``, `quadcone_gym.QuadConeVectorEnv`): the N sub-envs of a runner
advance in one Rust call per batch, not as N Python envs. RLlib builds it itself from
``config.env_runners(gym_env_vectorize_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT, num_envs_per_env_runner=N)``
through the env creator registered here (`make_native_vector_env`), with Gymnasium's ``NEXT_STEP``
autoreset, the mode RLlib's ``SingleAgentEnvRunner`` expects: the step after an episode ends returns the
sub-env's first observation of its next episode, its action ignored, and RLlib starts a new episode there.
The creator also gives every sub-env of every runner its own training reset seed (`TrainingSeeds`,
`quadcone_gym.protocol`), never one of the evaluation seeds 1000-1099.

The RLModule is RLlib's default PPO module (separate MLPs for the policy and the value function, a diagonal
Gaussian policy). No observation filter or other connector changes the observations, so the module sees the
env's raw observations in training and in evaluation alike; actions are clipped into [-1, 1] (not rescaled).
Hyperparameters come from ``train/rllib.yml`` (``--hyperparams``): its ``training`` section is
passed to ``PPOConfig.training()``, its ``model`` section to ``DefaultModelConfig`` except ``log_std_init``,
the initial value of the free log-std (`set_initial_log_std`); ``--hp KEY=VALUE`` (``--hp model.KEY=VALUE``)
overrides one entry, the value read as YAML.

Written to ``--out`` (default ``runs/rllib``), each directory replaced as a whole once complete:

- ``checkpoint/``: the algorithm after the last iteration (``Algorithm.save_to_path``); its policy is the
  RLModule under ``checkpoint/learner_group/learner/rl_module/default_policy``;
- ``checkpoints/iter_<NNNNNN>/``: every ``--checkpoint-every`` iterations;
- ``training.json``: command, env id and keyword arguments, hyperparameters, the Ray version, what each env
  runner steps (env class, wrappers, sub-envs, autoreset mode), per iteration the env steps, mean episode
  return and losses, the totals (env steps, wall time, env steps per second of training) and ``status``
  (``running``, ``finished``, ``interrupted``: Ctrl-C saves ``checkpoint/`` and exits with 130, or
  ``failed``);
- ``evaluation.json``: after training, the protocol's evaluation of ``checkpoint/`` on ``--eval-episodes``
  episodes (seeds 1000, 1001, ...; ``--eval-episodes 0`` skips it).

Evaluation (`RLlibPolicy`, `evaluate_checkpoint`): the RLModule restored from a checkpoint gives the
deterministic action, the mean of its Gaussian (``to_deterministic()`` of its inference action distribution)
clipped to [-1, 1], as RLlib's own EnvRunner does with ``explore=False``; the episodes are flown by
`quadcone_gym.evaluation`'s ``evaluate_batched`` (success: survived to the time limit, distance to the target at
most 0.5 m at reset and after every step). ``--evaluate DIR`` only evaluates the checkpoint in DIR (an
algorithm checkpoint, a run's ``--out``, or an RLModule directory) on the env it was trained on (``--env``,
``--mode``, ``--env-kwargs`` to choose another) and prints a table and the JSON summary.

Examples::

    python train/rllib_train.py --mode rotor_loss --iterations 60 --out runs/rllib_rotor_loss
    python train/rllib_train.py --env QuadCone-v1 --iterations 100 --num-env-runners 4 --envs-per-runner 32
    python train/rllib_train.py --env QuadCone-v1 --env-kwargs 'failed_rotors=[1,3]' gust_max=0.25 --hp lr=1e-4
    python train/rllib_train.py --evaluate runs/rllib_rotor_loss --eval-episodes 100

On a cluster (every node with this package and ``quadcone-gym[rllib]`` installed, the same versions)::

    ray start --head --port=6379                 # on the head node
    ray start --address=HEAD:6379                # on every worker node
    python train/rllib_train.py --address auto --num-env-runners 16 --envs-per-runner 64 --iterations 200

``--address`` is passed to ``ray.init(address=...)``: ``auto`` joins the cluster this node belongs to (run the
script on a node of the cluster), ``ray://HEAD:10001`` connects through Ray Client from a machine outside it
(needs ``pip install 'ray[client]'`` there). Without it a local Ray is started with this machine's CPUs.
Each env runner takes one CPU; the Learner runs in this process (``--num-learners 0``) or in that many
Learner actors. Checkpoints and records are written on the machine running this script.

The code is the package's: `quadcone_gym.training.rllib` (settings, the env runners' env, training),
`quadcone_gym.training.rllib_eval` (checkpoints and their evaluation), `quadcone_gym.training.rllib_cli` (this
command line).
"""

from __future__ import annotations

import sys

from quadcone_gym.training.rllib_cli import main

if __name__ == "__main__":
    sys.exit(main())
