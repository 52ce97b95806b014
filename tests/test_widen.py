"""`quadcone_gym.training.widen`: the hover policy carried over to the tracking task's wider observation
flies it as the hover policy does on the shared columns (the new entries' weights are zero), and train.py
trains on from it with --init-model."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from quadcone_gym import artifacts
from quadcone_gym.envs import shared_columns
from quadcone_gym.evaluation.policies import ColumnsPolicy, PPOPolicy
from quadcone_gym.evaluation.runner import evaluate_batched
from quadcone_gym.evaluation.suite import SUITE_MODELS
from quadcone_gym.training.widen import widen

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def widened(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return widen(ROOT / SUITE_MODELS["robust"], tmp_path_factory.mktemp("widened"), "QuadConeTrack-v1")


def test_the_widened_policy_acts_as_the_hover_policy_on_the_shared_columns(widened: Path) -> None:
    kwargs = {"preset": "v1", "task": "track", "action_history": 4}
    wide = PPOPolicy(widened, env_kwargs=kwargs)
    hover = ColumnsPolicy(PPOPolicy(ROOT / SUITE_MODELS["robust"], env_kwargs={"preset": "v1", "action_history": 4}),
                          shared_columns(kwargs, {"preset": "v1", "action_history": 4}))
    episodes = {}
    for name, policy in (("wide", wide), ("hover", hover)):
        episodes[name], _ = evaluate_batched(None, policy, [20000, 20001, 20002], env_id="QuadConeTrack-v1",
                                             env_kwargs={"action_history": 4})
    obs = np.random.default_rng(0).normal(size=(64, 79)).astype(np.float32)
    np.testing.assert_allclose(wide.batch(obs, None), hover.batch(obs, None), atol=1e-5)
    for w, h in zip(episodes["wide"], episodes["hover"], strict=True):
        assert w.success == h.success and w.steps == h.steps
        assert w.pos_rms == pytest.approx(h.pos_rms, rel=1e-3)
    record = json.loads((widened.parent / "training.json").read_text())
    assert record["commands"][-1].startswith("python -m quadcone_gym.training.widen")
    assert record["total_wall_time_s"] > 0  # the hover policy's training counts


@pytest.mark.slow
def test_train_py_trains_on_from_the_widened_policy(widened: Path, tmp_path: Path) -> None:
    hp = tmp_path / "track.yml"
    text = (ROOT / "train" / "hyperparams" / "track_scratch.yml").read_text()
    hp.write_text(text.replace("n_envs: 32", "n_envs: 4").replace("n_timesteps: 3000000", "n_timesteps: 4096"))
    r = subprocess.run([sys.executable, "train/train.py", "--hyperparams", str(hp), "--full-budget", "--seed", "0",
                        "--init-model", str(widened), "--out", str(tmp_path / "run"),
                        "--run-dir", str(tmp_path / "logs"), "--eval-freq", "0", "--tensorboard-log", "",
                        "--no-progress-bar"],
                       cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    record = json.loads((tmp_path / "run" / "training.json").read_text())
    assert record["commands"][-2].startswith("python -m quadcone_gym.training.widen")
    assert (tmp_path / "run" / "model.zip").is_file()


def test_the_task_s_preview_can_be_chosen_when_widening(tmp_path: Path) -> None:
    """--env-kwargs sets the task's observation keywords (here one preview instant instead of the default two):
    the widened policy reads that observation and still flies as the hover policy on the shared columns; a
    keyword that is not an observation keyword is refused, naming the allowed ones."""
    preview = {"reference_preview": [0.5]}
    path = widen(ROOT / SUITE_MODELS["robust"], tmp_path / "w", "QuadConeTrack-v1", preview)
    kwargs = {"preset": "v1", "task": "track", "action_history": 4, **preview}
    wide = PPOPolicy(path, env_kwargs=kwargs)
    assert wide.model.observation_space.shape == (76,)  # the default's 79 less one preview instant (3 entries)
    hover = ColumnsPolicy(PPOPolicy(ROOT / SUITE_MODELS["robust"], env_kwargs={"preset": "v1", "action_history": 4}),
                          shared_columns(kwargs, {"preset": "v1", "action_history": 4}))
    obs = np.random.default_rng(1).normal(size=(32, 76)).astype(np.float32)
    np.testing.assert_allclose(wide.batch(obs, None), hover.batch(obs, None), atol=1e-5)
    record = json.loads((tmp_path / "w" / "training.json").read_text())
    assert record["env_kwargs"] == {"action_history": 4, **preview}
    assert "--env-kwargs 'reference_preview=[0.5]'" in record["command"]
    r = subprocess.run([sys.executable, "-m", "quadcone_gym.training.widen", str(ROOT / SUITE_MODELS["robust"]),
                        str(tmp_path / "x"), "--env-id", "QuadConeTrack-v1", "--env-kwargs", "gust_max=0.1"],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "'gust_max' is not an observation keyword" in r.stderr
    assert "reference_preview" in r.stderr and not (tmp_path / "x").exists()


def test_the_hover_policy_widened_to_the_loop_block_and_its_statistics(tmp_path: Path) -> None:
    """The hover env itself with more observation keywords (observe_loop): the widened policy flies as the hover
    policy on the shared columns, and the new entries' statistics are those of the episodes of
    --sample-env-kwargs (the delays drawn in 0-10 and 0-20 ms: their means near 5 and 10 ms), not of v1's
    episodes without delay."""
    sample = {"observation_delay_range": [0.0, 0.01], "action_delay_range": [0.0, 0.02]}
    path = widen(ROOT / SUITE_MODELS["robust"], tmp_path / "w", "QuadCone-v1", {"observe_loop": True}, sample)
    kwargs = {"preset": "v1", "action_history": 4, "observe_loop": True}
    wide = PPOPolicy(path, env_kwargs=kwargs)
    hover = ColumnsPolicy(PPOPolicy(ROOT / SUITE_MODELS["robust"], env_kwargs={"preset": "v1", "action_history": 4}),
                          shared_columns(kwargs, {"preset": "v1", "action_history": 4}))
    obs = np.random.default_rng(2).normal(size=(32, 74)).astype(np.float32)
    np.testing.assert_allclose(wide.batch(obs, None), hover.batch(obs, None), atol=1e-5)
    with open(tmp_path / "w" / "vecnormalize.pkl", "rb") as f:
        stats = pickle.load(f).obs_rms
    assert 0.002 < stats.mean[38] < 0.008 and 0.005 < stats.mean[39] < 0.015 and stats.var[38] > 0
    record = json.loads((tmp_path / "w" / "training.json").read_text())
    assert "--sample-env-kwargs 'action_delay_range=[0.0, 0.02]'" in record["command"]


PRIVILEGED_CRITIC_YAML = """
QuadCone-v1:
  env_kwargs:
    mode: fault_injection
    action_history: 4
  vec_env_wrapper:
    - quadcone_gym.sb3.ActionRatePenalty:
        weight: 0.5
    - quadcone_gym.asymmetric.PrivilegedObservation
  policy: {policy}
  n_envs: 4
  n_timesteps: 2048
  n_steps: 256
  batch_size: 512
  normalize: true
"""


def test_a_critic_widened_to_the_privileged_entries_starts_as_the_policy_s_own(tmp_path: Path) -> None:
    """--critic-for: the hover policy as an asymmetric actor-critic whose actor is the policy and whose critic is
    its value network, the privileged entries' weights zero, over the policy's own statistics for the shared
    entries; a file whose policy is not the asymmetric one is refused, naming it."""
    import torch
    from stable_baselines3 import PPO

    from quadcone_gym.asymmetric import AsymmetricActorCriticPolicy
    from quadcone_gym.training.widen import widen_critic

    hp = tmp_path / "privileged.yml"
    hp.write_text(PRIVILEGED_CRITIC_YAML.format(policy="quadcone_gym.asymmetric.AsymmetricActorCriticPolicy"))
    source = ROOT / SUITE_MODELS["robust"]
    path = widen_critic(source, tmp_path / "w", hp)
    old, new = PPO.load(source, device="cpu"), PPO.load(path, device="cpu")
    assert isinstance(new.policy, AsymmetricActorCriticPolicy) and new.policy.actor_dim == 70
    x = torch.as_tensor(np.random.default_rng(2).normal(size=(16, new.observation_space.shape[0])),
                        dtype=torch.float32)
    with torch.no_grad():
        np.testing.assert_allclose(new.policy.predict_values(x), old.policy.predict_values(x[:, :70]), atol=1e-5)
        np.testing.assert_array_equal(new.policy.get_distribution(x).distribution.mean,
                                      old.policy.get_distribution(x[:, :70]).distribution.mean)
    old_vn, new_vn = (pickle.loads(artifacts.stats_path(p).read_bytes()) for p in (source, path))
    np.testing.assert_array_equal(new_vn.obs_rms.mean[:70], old_vn.obs_rms.mean)
    assert np.all(np.isfinite(new_vn.obs_rms.mean)) and np.all(new_vn.obs_rms.var >= 0)
    record = json.loads((tmp_path / "w" / "training.json").read_text())
    assert record["commands"][-1].endswith(f"--critic-for {hp}") and record["actor_dim"] == 70
    hp.write_text(PRIVILEGED_CRITIC_YAML.format(policy="MlpPolicy"))
    with pytest.raises(ValueError, match="policy is 'MlpPolicy'"):
        widen_critic(source, tmp_path / "x", hp)
    hp.write_text(PRIVILEGED_CRITIC_YAML.format(policy="quadcone_gym.asymmetric.AsymmetricActorCriticPolicy")
                  .replace("    - quadcone_gym.asymmetric.PrivilegedObservation\n", ""))
    with pytest.raises(ValueError, match="vec_env_wrapper has no quadcone_gym.asymmetric.PrivilegedObservation"):
        widen_critic(source, tmp_path / "x", hp)
    with pytest.raises(ValueError, match="trained on another environment"):  # already widened: the critic's entries
        widen_critic(path, tmp_path / "x", _asymmetric_file(tmp_path))
    r = subprocess.run([sys.executable, "-m", "quadcone_gym.training.widen", str(source), str(tmp_path / "x"),
                        "--critic-for", str(hp), "--env-id", "QuadConeTrack-v1"],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "give neither --env-id nor --env-kwargs" in r.stderr
    assert not (tmp_path / "x").exists()


def _asymmetric_file(tmp_path: Path) -> Path:
    hp = tmp_path / "asymmetric.yml"
    hp.write_text(PRIVILEGED_CRITIC_YAML.format(policy="quadcone_gym.asymmetric.AsymmetricActorCriticPolicy"))
    return hp
