"""`QuadCone-v0` is frozen: its spaces, defaults and trajectories stay bitwise as recorded in
`tests/fixtures/v0_trajectories.json` (by `tests/fixtures/record_v0.py`, before the scenario model), so that
published numbers stay reproducible."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fixtures import record_v0

FIXTURES = Path(__file__).resolve().parent / "fixtures"


@pytest.fixture(scope="module")
def recorded() -> dict:
    return json.loads((FIXTURES / "v0_trajectories.json").read_text())


@pytest.fixture(scope="module")
def fresh() -> dict:
    return record_v0.record()


def test_v0_reproduces_its_recorded_trajectories_bitwise(recorded: dict, fresh: dict) -> None:
    assert sorted(fresh) == sorted(recorded)
    differing = record_v0.differing(recorded, fresh)
    assert not differing, f"{len(differing)} recorded arrays changed: " + "; ".join(differing[:10])


def test_the_fixture_covers_episode_ends_faults_and_the_lag_path(fresh: dict) -> None:
    # The recording is only a guard if it reaches what could change: terminations and truncations, the
    # rotor failure of fault_injection, and the lagged-motor integrator.
    ends = sum(int(fresh[k].sum()) for k in fresh if k.startswith("single/") and k.endswith("/terminated"))
    assert ends > 0
    for seed in (3, 2024):
        obs = fresh[f"single/fault_injection/early_fault_lagged/{seed}/obs"]
        assert obs[0, 34] == 0.0 and obs[:, 34].max() == 1.0
    lagged = fresh["single/healthy/early_fault_lagged/3/applied_rates"]
    states = fresh["single/healthy/early_fault_lagged/3/state"]
    assert not np.array_equal(states[:, 21:25], lagged[:, 4:8]), "the lag path was not taken"
