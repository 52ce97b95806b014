"""Training as a library: hyperparameter files to algorithm arguments (`hyperparams`), run records
(`records`), and the rule that keeps training seeds off the protocol's (`seeds`). These import without torch,
stable-baselines3 or yaml; the trainers that need them are submodules imported only by training code:
`ppo` and `ppo_cli` (``train/train.py``), `rllib` and `rllib_eval` (``train/rllib_train.py``), `export`
(``train/export.py``).
"""

from __future__ import annotations

from .records import RunRecord, finished_run
from .seeds import check_seed_range, curriculum_seed, runner_seeds, segment_seed

__all__ = ["RunRecord", "check_seed_range", "curriculum_seed", "finished_run", "runner_seeds", "segment_seed"]
