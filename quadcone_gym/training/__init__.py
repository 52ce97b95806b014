"""Training as a library: hyperparameter files to algorithm arguments (`hyperparams`) and run records
(`records`); the rule that keeps training seeds off the protocol's seeds is `quadcone_gym.protocol`'s. These
import without torch, stable-baselines3 or yaml; the trainers that need them are submodules imported only by
training code: `ppo` and `ppo_cli` (``train/train.py``), `rllib` and `rllib_eval` (``train/rllib_train.py``),
`export` (``train/export.py``), and the studies that train and then evaluate: `reliability` (``train/seeds.py``)
and `time_to_policy` (``bench/time_to_policy.py``).
"""

from __future__ import annotations

from .records import RunRecord, finished_run

__all__ = ["RunRecord", "finished_run"]
