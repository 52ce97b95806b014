"""bench/time_to_policy.py on a tiny budget: its records and tables."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

pytestmark = pytest.mark.slow  # trains a policy

ROOT = Path(__file__).resolve().parents[1]


def test_time_to_policy_smoke(tmp_path: Path) -> None:
    out = tmp_path / "ttp"
    subprocess.run([sys.executable, "bench/time_to_policy.py", "--seeds", "0", "--timesteps", "8192",
                    "--eval-every", "4096", "--eval-episodes", "2", "--set", "n_envs=16", "--out", str(out)],
                   cwd=ROOT, check=True, timeout=120)
    data = json.loads(out.with_suffix(".json").read_text())
    run, = data["runs"]
    assert run["steps"] >= 8192 and [c["steps"] for c in run["curve"]] == [4096, 8192]
    assert all(0.0 <= c["success"] <= 1.0 for c in run["curve"])
    assert run["ppo_steps_per_s"] > 0 and run["env_steps_per_s"] > run["ppo_steps_per_s"]
    assert data["overrides"] == ["n_envs=16"] and data["eval_episodes"] == 2
    md = out.with_suffix(".md").read_text()
    assert "| 0 |" in md and "| **median** |" in md
