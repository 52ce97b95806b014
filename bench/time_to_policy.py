"""Time to a policy: env steps and training wall time until the quickstart's PPO flies the protocol.

    python bench/time_to_policy.py [--seeds 0 100 200] [--timesteps N] [--hyperparams FILE] [--readme]

For each training seed, trains the quickstart configuration (``train/hyperparams/quickstart.yml``, built the
way ``train/train.py`` builds it: the same vector env, normalisation, seeds and torch threads) and, every
``--eval-every`` env steps (at the first update boundary at or after each multiple), pauses the clock and
evaluates the current policy with its current statistics on ``--eval-episodes`` protocol seeds (1000,
1001, ..., docs/EVALUATION.md's success rule, `train/evaluate.py`'s batched evaluation). The crossing is
the first evaluation with success >= ``--threshold``; the report gives its env steps and training wall
time (evaluations excluded) per seed and their median, PPO's training throughput (steps/s over the
training wall time) and, from the same run, the env-only throughput (steps over the time spent inside
the vector env's step). Writes ``bench/time_to_policy.json`` and ``bench/time_to_policy.md`` (``--out``)
and, with ``--readme``, refills the README block that quotes the Markdown.
"""

from quadcone_gym.training.time_to_policy import main

if __name__ == "__main__":
    raise SystemExit(main(doc=__doc__))
