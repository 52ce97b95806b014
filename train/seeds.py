"""Training reliability: one configuration trained with several training seeds, each policy measured by the
protocol at QuadCone-v1's defaults, one row per fault pattern.

Each seed is trained by ``train/train.py --hyperparams HP --full-budget --seed S`` (``--timesteps N`` for a
reduced budget) into ``<runs>/seed_<S>``, unless that directory already holds a finished run of HP's current
hyperparameters and that budget (an interrupted one of them is resumed, any other run there is replaced with
``--overwrite``), and is then measured by ``train/evaluate.py --suite --conditions defaults
--sweeps none --controllers robust``. The table gives each seed's success per fault pattern, the median and the
worst seed, and names the seed of the committed policy: its seed (from ``--committed``'s ``training.json``,
when that records a finished run of HP's hyperparameters at the full budget) is not trained again, its own run
is measured. Runs one after another: nothing else should run meanwhile when the wall times are to be quoted.

Example::

    python train/seeds.py --seeds 0 100 200 --doc docs/robust_policy.md
"""

from quadcone_gym.training.reliability import main

if __name__ == "__main__":
    raise SystemExit(main(doc=__doc__))
