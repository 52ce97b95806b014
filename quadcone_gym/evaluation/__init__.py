"""Evaluation as a library: the project's one evaluation protocol (docs/EVALUATION.md) for any policy.

Evaluate a policy::

    import numpy as np
    from quadcone_gym.evaluation import evaluate

    result = evaluate("models/rotor_loss/model.zip", mode="rotor_loss")   # seeds 1000-1099
    result.summary["success_rate"], result.episodes[0].pos_rms

    zero = evaluate(lambda obs: np.zeros((len(obs), 8)), "QuadCone-v1", seeds=range(1000, 1010))

`evaluate` (`runner`) flies one episode per reset seed of ``gym.make(env_id, **env_kwargs)``, all at once in
one native vector env, and returns an `Evaluation`: the per-episode `Episode` records and their aggregates
(`summarize`). A policy is anything with ``batch(obs (K, n), envs) -> actions (K, 8)`` (the `Policy`
protocol), a plain callable obs -> action, or a policy file; the adapters (`policies`): `PPOPolicy` (a
saved stable-baselines3 PPO model with its statistics), `SB3Policy` (any stable-baselines3 or sb3-contrib
model in memory), `OnnxPolicy` (a ``train/export.py`` file), `OpenLoopPolicy`,
`ZeroPolicy`, `CallablePolicy`.

The protocol's seeds and success rule are `quadcone_gym.protocol`'s (each once), handed on here. The modules:
`policies`, `runner` (also the
mode-based `evaluate_mode` and `evaluate_batched` of ``train/evaluate.py``), `report` (tables, plots, the
README refill), `suite` (the robustness suite), `cli` (``train/evaluate.py``), `video` (``train/record.py``).
Importing it needs neither torch, stable-baselines3, onnxruntime nor matplotlib: the adapters and plots that
use them import them when they run.
"""

from __future__ import annotations

from ..protocol import (
    ENV_ID,
    FIRST_DEVELOPMENT_SEED,
    FIRST_SEED,
    N_EPISODES,
    PROTOCOL_SEEDS,
    SUCCESS_DISTANCE,
    development_seeds,
    is_success,
    overlaps_protocol,
    protocol_seeds,
    seed_span,
)
from .policies import (
    CallablePolicy,
    OnnxPolicy,
    OpenLoopPolicy,
    Policy,
    PPOPolicy,
    SB3Policy,
    ZeroPolicy,
    as_policy,
    load_policy,
    open_loop_policy,
    rowwise_linear,
    vecnormalize_path,
    zero_policy,
)
from .runner import (
    COS_TILT_INDEX,
    Episode,
    Evaluation,
    Trace,
    evaluate,
    evaluate_batched,
    evaluate_mode,
    run_episode,
    state_tilt_deg,
    summarize,
    tilt_deg,
)

__all__ = [
    "COS_TILT_INDEX",
    "ENV_ID",
    "FIRST_DEVELOPMENT_SEED",
    "FIRST_SEED",
    "N_EPISODES",
    "PROTOCOL_SEEDS",
    "SUCCESS_DISTANCE",
    "CallablePolicy",
    "Episode",
    "Evaluation",
    "OnnxPolicy",
    "OpenLoopPolicy",
    "PPOPolicy",
    "Policy",
    "SB3Policy",
    "Trace",
    "ZeroPolicy",
    "as_policy",
    "development_seeds",
    "evaluate",
    "evaluate_batched",
    "evaluate_mode",
    "is_success",
    "load_policy",
    "open_loop_policy",
    "overlaps_protocol",
    "protocol_seeds",
    "rowwise_linear",
    "run_episode",
    "seed_span",
    "state_tilt_deg",
    "summarize",
    "tilt_deg",
    "vecnormalize_path",
    "zero_policy",
]
