"""rl-zoo3 reads the hyperparameter files as train.py does: the env id, the env_kwargs (the mode) and the
vec_env_wrapper. Before, rotor_loss.yml silently trained the healthy mode under rl-zoo3."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

# Imported, not importorskip'ed: rl-zoo3 is in the test extra.
import pytest
import rl_zoo3  # noqa: F401
import yaml

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(("conf", "env_id", "mode"), [("rotor_loss.yml", "QuadCone-v0", "rotor_loss"),
                                                      ("robust.yml", "QuadCone-v1", "fault_injection")])
def test_rl_zoo3_trains_the_yaml_s_env_and_mode(conf: str, env_id: str, mode: str, tmp_path: Path) -> None:
    hp = tmp_path / conf
    # A tiny budget: one rollout of 4 envs x 512 steps.
    hp.write_text((ROOT / "train" / "hyperparams" / conf).read_text().replace("n_envs: 32", "n_envs: 4")
                  .replace("n_envs: 16", "n_envs: 4"))
    r = subprocess.run(
        [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", env_id, "--gym-packages", "quadcone_gym",
         "--conf-file", str(hp), "-n", "1024", "-f", str(tmp_path / "logs"), "--seed", "0", "--eval-freq", "-1",
         "--n-eval-envs", "1"],
        cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    assert f"env_kwargs={{'mode': '{mode}'}}" in r.stdout, r.stdout
    run = tmp_path / "logs" / "ppo" / f"{env_id}_1"
    config = dict(yaml.unsafe_load((run / env_id / "config.yml").read_text()))
    assert config["env_kwargs"] == {"mode": mode}
    assert (run / f"{env_id}.zip").is_file()
    if conf == "robust.yml":
        assert "quadcone_gym.sb3.ActionRatePenalty" in str(config["vec_env_wrapper"])
