"""rl-zoo3 reads the hyperparameter files as train.py does: the env id, the env_kwargs (the mode), the
vec_env_wrapper and the callback (the curriculum). Before, rotor_loss.yml silently trained the healthy mode
under rl-zoo3."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

# Imported, not importorskip'ed: rl-zoo3 is in the test extra.
import pytest
import rl_zoo3  # noqa: F401
import yaml

pytestmark = pytest.mark.slow  # rl-zoo3 trains a policy

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(("conf", "env_id", "mode"), [("rotor_loss.yml", "QuadCone-v0", "rotor_loss"),
                                                      ("robust.yml", "QuadCone-v1", "fault_injection"),
                                                      ("track.yml", "QuadConeTrack-v1", "fault_injection"),
                                                      ("land.yml", "QuadConeLand-v1", "fault_injection")])
def test_rl_zoo3_trains_the_yaml_s_env_and_mode(conf: str, env_id: str, mode: str, tmp_path: Path) -> None:
    hp = tmp_path / conf
    # A tiny budget: one rollout of 4 envs x 512 steps.
    # The curriculum's phase from the first rollout on, so that rl-zoo3's own vector env is reconfigured.
    text = (ROOT / "train" / "hyperparams" / conf).read_text().replace("n_envs: 32", "n_envs: 4")
    text = re.sub(r"        phases:\n          - from_step: \d+", "        verbose: 1\n        phases:\n"
                  "          - from_step: 0", text.replace("n_envs: 16", "n_envs: 4"))
    hp.write_text(text)
    r = subprocess.run(
        [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", env_id, "--gym-packages", "quadcone_gym",
         "--conf-file", str(hp), "-n", "1024", "-f", str(tmp_path / "logs"), "--seed", "0", "--eval-freq", "-1",
         "--n-eval-envs", "1"],
        cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    entry = yaml.safe_load(text)[env_id]
    assert entry["env_kwargs"]["mode"] == mode
    assert f"env_kwargs={entry['env_kwargs']}" in r.stdout, r.stdout
    run = tmp_path / "logs" / "ppo" / f"{env_id}_1"
    config = dict(yaml.unsafe_load((run / env_id / "config.yml").read_text()))
    assert config["env_kwargs"] == entry["env_kwargs"]
    assert (run / f"{env_id}.zip").is_file()
    if conf == "robust.yml":
        assert "quadcone_gym.sb3.ActionRatePenalty" in str(config["vec_env_wrapper"])
        assert "quadcone_gym.sb3.Curriculum" in str(config["callback"])
        phase = entry["callback"][0]["quadcone_gym.sb3.Curriculum"]["phases"][0]["env_kwargs"]
        assert f"curriculum: phase 0 from step 0: {phase}" in r.stdout, r.stdout


@pytest.mark.parametrize(("algo", "conf", "env_id", "mode"), [
    ("sac", "sac_v0_rotor_loss.yml", "QuadCone-v0", "rotor_loss"),
    ("td3", "td3_v1_hover.yml", "QuadCone-v1", "fault_injection"),
    ("ppo_lstm", "ppo_lstm_v0_rotor_loss.yml", "QuadCone-v0", "rotor_loss"),
])
def test_rl_zoo3_trains_a_benchmark_file_on_its_env_and_mode(algo: str, conf: str, env_id: str, mode: str,
                                                             tmp_path: Path) -> None:
    # train/benchmark.py's files, in rl-zoo3's format: its normalize string, noise keys and recurrent policy.
    hp = tmp_path / conf
    text = (ROOT / "train" / "hyperparams" / "benchmark" / conf).read_text()
    hp.write_text(re.sub(r"n_envs: \d+", "n_envs: 2", text).replace("learning_starts: 10000", "learning_starts: 256")
                  .replace("n_steps: 128", "n_steps: 64").replace("batch_size: 1024", "batch_size: 64"))
    r = subprocess.run(
        [sys.executable, "-m", "rl_zoo3.train", "--algo", algo, "--env", env_id, "--gym-packages", "quadcone_gym",
         "--conf-file", str(hp), "-n", "1024", "-f", str(tmp_path / "logs"), "--seed", "0", "--eval-freq", "-1",
         "--n-eval-envs", "1"],
        cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    run = tmp_path / "logs" / algo / f"{env_id}_1"
    config = dict(yaml.unsafe_load((run / env_id / "config.yml").read_text()))
    entry = yaml.safe_load(text)[env_id]
    assert config["env_kwargs"] == entry["env_kwargs"]
    assert (run / f"{env_id}.zip").is_file()
    model = __import__("rl_zoo3").ALGOS[algo].load(run / f"{env_id}.zip")
    assert model.num_timesteps >= 1024
    import gymnasium as gym

    import quadcone_gym  # noqa: F401  (registers the env ids)

    env = gym.make(env_id, **entry["env_kwargs"])
    assert env.unwrapped._core.mode == mode
    assert model.observation_space.shape == env.observation_space.shape
