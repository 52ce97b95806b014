"""Train a policy (stable-baselines3's PPO by default) on quadcone-gym's envs.

``--algo`` picks the algorithm by rl-zoo3's name: ``ppo`` (the default), ``sac``, ``td3``, ``tqc`` (sb3-contrib)
or ``ppo_lstm`` (sb3-contrib's RecurrentPPO); the YAML's keys are its arguments, as rl-zoo3 reads them
(``noise_type``/``noise_std`` for TD3's exploration noise). ``training.json`` records the ``algorithm``.

Hyperparameters come from an rl-zoo3-style YAML file (default ``train/hyperparams/<mode>.yml``): its
top-level key is the env id (``--env`` picks one when the file has several), and its ``env_kwargs`` are
the env's keyword arguments, as rl-zoo3 reads them. ``--mode M`` sets ``mode=M`` over the YAML's, and
``--env-kwargs key=value ...`` sets any keyword over both (values are YAML: ``--env-kwargs
failed_rotors=[1,3] gust_max=0.25``). The run's env id and keyword arguments are recorded in
``training.json``. As in rl-zoo3, ``vec_env_wrapper`` names VecEnvWrapper classes for the training env (e.g.
`quadcone_gym.sb3.ActionRatePenalty`) and ``callback`` callbacks for the training (e.g. the curriculum
`quadcone_gym.sb3.Curriculum`), each a class name or ``{name: {keyword: value}}``. By default the run is
short (``--timesteps 20000``) so that the whole loop (training, periodic evaluation, checkpoints,
saving) finishes in a couple of minutes; ``--full-budget`` uses the YAML ``n_timesteps`` instead, the
budget of the committed models under ``models/``.

A policy and its observation/reward normalisation statistics (when ``normalize`` is on) are one
artifact: the statistics are named from the policy file by one rule (``quadcone_gym.artifacts``),
and every file is written atomically (a temporary file renamed into place: a kill mid-write leaves the
previous file). Written to ``--out``:

- ``model.zip`` and ``vecnormalize.pkl``: the last policy and its statistics;
- ``best_model.zip`` and ``best_vecnormalize.pkl``: the policy with the best mean return on the periodic
  evaluation, saved as soon as it is found;
- ``training.json``: the run's record, kept up to date from the start: command and arguments,
  hyperparameters, step counts, wall time, ``status`` (``running``, ``interrupted`` or ``finished``),
  the latest save; for a fine-tuned model the whole chain of commands, for a resumed run each segment.

Under ``--run-dir``: ``checkpoints/<algo>_<mode>_<steps>_steps.zip`` with
``checkpoints/<algo>_<mode>_vecnormalize_<steps>_steps.pkl``, taken between rollouts (after an update) once
every ``--checkpoint-freq`` steps and at the end, and the periodic evaluation's ``eval/evaluations.npz``,
also between rollouts, once every ``--eval-freq`` steps and at the end
(`quadcone_gym.training.ppo.RolloutEvalCallback`).

PPO collects whole rollouts of ``n_steps x n_envs`` steps (an off-policy algorithm: ``train_freq x n_envs``):
the budget (``--timesteps`` or ``n_timesteps``) is rounded up to them and trained exactly, so that the
learning-rate and clip-range schedules end at the last update; ``training.json`` records ``timesteps`` as
given, ``rollout_timesteps`` and ``target_timesteps``. An off-policy run writes its replay buffer beside each
save (``<name>_replay_buffer.pkl``, the latest save's only; a finished run keeps none), and a resumed run
continues with it (the segment's ``replay_buffer``: the transitions it held).

A folder that holds a run is never written over: ``--out`` with a ``training.json``, a model or statistics (or
a ``--run-dir`` with checkpoints or an evaluation log) is refused with one line naming the run and its status;
``--resume`` continues it, ``--overwrite`` deletes its files and starts anew. Every bad argument or file is one
line with exit status 2 (``quadcone_gym._cli``).
TensorBoard logs go under ``--tensorboard-log``. Training and periodic-evaluation seeds must avoid
1000-1099, the reset seeds of the reported evaluation (`quadcone_gym.protocol`).

Interruption: SIGINT (Ctrl-C) or SIGTERM stops training at the next environment step, saves the state
after the last completed update (weights, statistics and step count; the steps collected since are
dropped) as ``model.zip`` and ``vecnormalize.pkl``, marks ``training.json`` interrupted, and exits with
128 + the signal number. A second signal stops at once, without saving. ``--resume OUT`` continues the
run whose ``--out`` is OUT from its latest save (the interrupted save, or the latest checkpoint after a
kill): weights, statistics, step counter and schedules, with the run's own settings, up to its original
budget; ``training.json`` records each segment of the chain, and the evaluation log those of the steps the
resumed run keeps.

Example::

    python train/train.py --mode rotor_loss --out runs/rotor_loss_demo
    python train/train.py --resume runs/rotor_loss_demo      # after Ctrl-C
    tensorboard --logdir runs/tensorboard

The code is the package's: `quadcone_gym.training.ppo_cli` (this command line), `quadcone_gym.training.ppo`
(the env, the callbacks, the training loop), `quadcone_gym.training.hyperparams` (the YAML file) and
`quadcone_gym.training.records` (``training.json``).
"""

from __future__ import annotations

from quadcone_gym.training.ppo_cli import main

if __name__ == "__main__":
    raise SystemExit(main())
