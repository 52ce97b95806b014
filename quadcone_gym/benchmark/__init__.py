"""The benchmark (EVALUATION.md, "Comparing algorithms"): the project's tasks trained by several algorithms
over several training seeds, each cell (algorithm x task x seed) by one resumable run, and aggregated with
rliable's interquartile mean and stratified bootstrap confidence intervals (``train/benchmark.py``).

The modules:

- `cells`: the tasks (env id, keywords, env-step budget, the evaluation of a final policy), the algorithms,
  the training seeds, a cell's hyperparameter file (``train/hyperparams/benchmark/<algo>_<task>.yml``, in
  rl-zoo3's format) and its files;
- `runner`: trains one cell with its learning curve on development seeds, resumes an interrupted one from its
  latest checkpoint, and evaluates the final policy on the protocol's seeds (needs the ``benchmark`` extra);
- `aggregate`: the per-algorithm aggregates over seeds (rliable), written to ``aggregate.json``;
- `report`: ``docs/benchmark.md`` and its plots, regenerated from the JSON files alone;
- `cli`: the command line.
"""

from __future__ import annotations

from .cells import ALGORITHM_NAMES, SEEDS, TASKS, Cell, Task, cells, select

__all__ = ["ALGORITHM_NAMES", "SEEDS", "TASKS", "Cell", "Task", "cells", "select"]
