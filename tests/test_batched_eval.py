"""quadcone_gym.evaluation (train/evaluate.py) flies the protocol's episodes in one vector env: bitwise the
one-env-at-a-time loop."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from quadcone_gym import evaluation

ROOT = Path(__file__).resolve().parents[1]
SEEDS = [1000, 1001, 1002, 1003, 1004]


# The PPO cases fly the committed policy through the episodes twice, batched and one episode at a time: seconds each.
@pytest.mark.parametrize(("mode", "controller"), [pytest.param("rotor_loss", "ppo", marks=pytest.mark.slow),
                                                  ("rotor_loss", "open_loop"),
                                                  pytest.param("fault_injection", "ppo", marks=pytest.mark.slow),
                                                  ("fault_injection", "open_loop"), ("healthy", "zero")])
def test_batched_evaluation_is_the_sequential_one_bitwise(mode: str, controller: str) -> None:
    policy = {"ppo": lambda: evaluation.PPOPolicy(ROOT / "models" / mode / "model.zip"),
              "open_loop": lambda: evaluation.open_loop_policy, "zero": lambda: evaluation.zero_policy}[controller]()
    traced = (SEEDS[0], SEEDS[2])
    batched, batched_traces = evaluation.evaluate_mode(mode, policy, SEEDS, traced, batched=True)
    sequential, sequential_traces = evaluation.evaluate_mode(mode, policy, SEEDS, traced, batched=False)
    # Same seeds, same metrics (dataclass equality compares the floats exactly), same trajectories.
    assert [asdict(e) for e in batched] == [asdict(e) for e in sequential]
    assert set(batched_traces) == set(sequential_traces) == set(traced)
    for seed in traced:
        assert asdict(batched_traces[seed]) == asdict(sequential_traces[seed]), seed
    if controller == "ppo":
        assert all(e.success for e in batched)
    else:
        assert not any(e.survived for e in batched)  # the terminated branches, episodes of unequal length
        assert len({e.steps for e in batched}) > 1


def test_ppo_actions_of_a_batch_are_those_of_its_rows() -> None:
    # The policy's matrix products are summed row by row: a batch gives bitwise the actions of its rows
    # one at a time (torch's BLAS kernels do not), and they are SB3's deterministic actions up to rounding.
    policy = evaluation.PPOPolicy(ROOT / "models" / "rotor_loss" / "model.zip")
    obs = np.random.default_rng(0).normal(0.0, 0.5, size=(64, 35)).astype(np.float32)
    batch = policy.actions(obs)
    assert batch.shape == (64, 8) and batch.dtype == np.float32
    for n in (1, 2, 5, 17, 64):
        assert np.array_equal(policy.actions(obs[:n]), batch[:n]), n
        assert np.array_equal(policy.actions(obs[64 - n:]), batch[64 - n:]), n
    reference, _ = policy.model.predict(policy.vecnormalize.normalize_obs(obs), deterministic=True)
    np.testing.assert_allclose(batch, reference, atol=1e-5)
