"""Measure hover on ``QuadCone-v0`` (and ``QuadCone-v1``: ``--suite``) by the project's one evaluation protocol
(EVALUATION.md).

For each requested mode, every controller flies the episodes with reset seeds 1000, 1001, ... (100 by
default) of ``QuadCone-v0`` in that mode with its defaults, all at once: one sub-env per episode of the
native vector env (``gym.make_vec(..., vectorization_mode="vector_entry_point")``, autoreset disabled,
sub-env i reset with its own seed), the controller called once per step on the stacked observations. A
sub-env reset with seed s flies bitwise the episode of ``gym.make("QuadCone-v0", mode=mode)`` reset with
seed s, and the PPO policy is evaluated row by row (`rowwise_linear`), so that every episode and metric is
bitwise the one of the one-env-at-a-time loop (`evaluate_mode(..., batched=False)`, kept as the reference;
``tests/test_batched_eval.py``):

- ``ppo``: the trained policy ``models/<mode>/model.zip`` or ``--model MODE=PATH`` (deterministic
  actions), its observations normalised with the statistics saved with it, found by the naming rule of
  ``quadcone_gym.artifacts`` (``vecnormalize.pkl`` beside ``model.zip``, ``best_vecnormalize.pkl``
  beside ``best_model.zip``, ``<prefix>_vecnormalize_<steps>_steps.pkl`` beside a checkpoint
  ``<prefix>_<steps>_steps.zip``). Missing statistics are a usage error naming the file;
  ``--no-normalization`` evaluates on raw observations on purpose. A policy whose observation or action
  space differs from the env's is refused with both shapes named.
- ``open_loop``: the paper's open-loop inputs, ``env.unwrapped.open_loop_action()`` at every step
  (eq. 28-29 while the rotors are healthy, eq. 30-33 once they have failed),
- ``zero``: the zero action.

Per episode: ``return`` (sum of the env's reward), ``survived`` (reached the time limit without
termination), ``success`` (survived, and ``info["distance"]`` at reset and after every step never
above 0.5 m), ``pos_rms`` (RMS of those distances, m) and ``max_tilt`` (largest angle between body Z
and world Z over the reset and every step, deg; ``cos tilt = obs[14]``, the (3, 3) entry of the
row-major rotation matrix at obs[6:15]).

Writes ``results.json`` (rows and per-episode records), ``results.md`` (the table) and
``trajectories_<mode>.png`` into ``--out`` (default ``docs/results/``), and ``--report`` when given, each
atomically (a temporary file renamed into place), and prints the table.

``--suite`` runs the robustness suite instead (EVALUATION.md, "Robustness rows"): ``QuadCone-v1``, every
fault pattern of ``quadcone_gym.scenarios.PATTERNS`` (none; single, opposite, adjacent, triple and all four
rotor motors, at the first step or mid-flight) under every condition of ``scenarios.CONDITIONS`` (v1's
defaults; each realism part alone at the upper bound of its training range; all at once; 1.5x beyond;
ideal motors), for the controllers ``robust`` (``models/robust/model.zip``), ``v0_rotor_loss``
(``models/rotor_loss/model.zip`` on v0's observation layout) and ``open_loop``; then ``--sweeps`` of the
lag, the sensor noise and the model error over v1's defaults, each to the first value where success falls
below 50 %. Same episodes, seeds and success rule; the policies' layers run as plain matrix products over
the 100 episodes of a row (``PPOPolicy(rowwise=False)``), so a row is reproduced by its own command. Writes
``results.json``, ``results.md`` (every row with its command), ``summary.md``, ``targets.md`` and
``sweeps.png`` into ``--out`` (default ``docs/robust_policy/``); ``--readme`` refills the blocks of
``README.md`` and ``docs/robust_policy.md`` that quote them. ``--first-seed`` other than 1000 is for
choosing a training configuration on other seeds, never for reported numbers.

Example::

    python train/evaluate.py                      # all modes, all controllers, 100 episodes
    python train/evaluate.py --suite --readme     # the robustness suite, README and docs refilled
    python train/evaluate.py --modes rotor_loss --controllers ppo --episodes 10
    python train/evaluate.py --modes rotor_loss --controllers ppo \
        --model rotor_loss=runs/quickstart/model/checkpoints/ppo_rotor_loss_229376_steps.zip
"""

from quadcone_gym.evaluation.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
