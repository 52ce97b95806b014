"""The benchmark: the project's tasks trained by PPO, SAC, TD3 (stable-baselines3), TQC and RecurrentPPO
(sb3-contrib) over several training seeds, and compared by EVALUATION.md's "Comparing algorithms".

A cell is one algorithm on one task with one training seed (``quadcone_gym.benchmark.cells``: the tasks
``v0_rotor_loss`` and ``v1_hover``, their env-step budgets, the seeds 0, 100, 200, 300, 400). Each trains with
``train/hyperparams/benchmark/<algo>_<task>.yml`` (rl-zoo3's format: ``rl_zoo3.train --algo <algo> --env
<env id> --conf-file <file>`` trains it too), evaluates its policy on development seeds at ten points of its
budget (the learning curve), then flies the final policy on the protocol's seeds 1000-1099: the task's rows and
the robustness suite's defaults, all and all_x1.5 columns. Its record goes to
``<results>/cells/<task>/<algo>_seed<seed>.json``; its checkpoints and final policy stay under ``<runs>``.

It is resumable: a cell with a record is skipped; an interrupted or killed cell continues from its latest
checkpoint (taken at each curve point, with the replay buffer of an off-policy algorithm). The suite can so be
spread over several runs of the same command. At the end the records are aggregated (``aggregate.json``: per
task and algorithm the interquartile mean of each figure with its 95 % stratified bootstrap confidence interval,
rliable's, beside every seed's figure) and ``docs/benchmark.md`` is written from the JSON files alone, with the
curves.

Examples::

    python train/benchmark.py                                    # the whole suite, or what is left of it
    python train/benchmark.py --cells 'sac/*/*' '*/v0_rotor_loss/0'   # a part of it
    python train/benchmark.py --list                             # each cell's state
    python train/benchmark.py --report --readme                  # the report (and the README's quote) only

Needs the ``benchmark`` extra: ``pip install -e ".[benchmark]"``.
"""

from quadcone_gym.benchmark.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
