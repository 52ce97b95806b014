"""`QuadCone-v1` is frozen: its spaces, defaults and trajectories (with and without the loop latency) stay
bitwise as recorded in `tests/fixtures/v1_trajectories.json` (by `tests/fixtures/record_v1.py`, before the
tasks past hover), so that published numbers stay reproducible."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from fixtures import record_v0, record_v1

FIXTURES = Path(__file__).resolve().parent / "fixtures"


def test_v1_reproduces_its_recorded_trajectories_bitwise() -> None:
    recorded = json.loads((FIXTURES / "v1_trajectories.json").read_text())
    fresh = record_v1.record()
    assert sorted(fresh) == sorted(recorded)
    differing = record_v0.differing(recorded, fresh)
    assert not differing, f"{len(differing)} recorded arrays changed: " + "; ".join(differing[:10])
    # The recording reaches what could change: episode ends, faults, and the delays' observation history.
    assert sum(int(fresh[k].sum()) for k in fresh if k.endswith("/terminated")) > 0
    assert any(fresh[k].any() for k in fresh if k.startswith("single/fault_injection") and k.endswith("failed_mask"))
    assert fresh["single/healthy/latency/3/obs"].shape[1] == 38 + 32
    assert not np.array_equal(fresh["single/healthy/latency/3/obs"][:, :38], fresh["single/healthy/default/3/obs"])
