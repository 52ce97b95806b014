"""The asymmetric actor-critic (`quadcone_gym.asymmetric`): what the critic sees is the simulation's truth and
the episode's draws, the actor never reads it, and the actor alone flies as a plain MlpPolicy."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

from quadcone_gym import artifacts
from quadcone_gym.asymmetric import AsymmetricActorCriticPolicy, PrivilegedObservation, actor_only, privileged_names
from quadcone_gym.evaluation.policies import PPOPolicy
from quadcone_gym.sb3 import ActionRatePenalty, QuadConeSB3VecEnv
from quadcone_gym.training.hyperparams import policy_class

ROOT = Path(__file__).resolve().parents[1]
V1 = dict(env_id="QuadCone-v1", mode="fault_injection", action_history=4, action_delay_range=[0.0, 0.02],
          observation_delay_range=[0.0, 0.01])


def wrapped(n: int = 6, seed: int = 0, **kwargs: object) -> tuple[QuadConeSB3VecEnv, PrivilegedObservation]:
    base = QuadConeSB3VecEnv(n, **{**V1, **kwargs})  # type: ignore[arg-type]
    base.seed(seed)
    return base, PrivilegedObservation(ActionRatePenalty(base, 0.5))


def entry(names: list[tuple[str, int]], key: str, actor_dim: int) -> slice:
    start = actor_dim
    for name, width in names:
        if name == key:
            return slice(start, start + width)
        start += width
    raise KeyError(key)


def test_the_actor_part_is_the_env_s_own_observation_and_the_rest_the_truth() -> None:
    base, env = wrapped()
    plain, _ = wrapped()  # the same env without the wrapper's entries, stepped alike
    k = env.actor_dim
    names = privileged_names(env)
    assert env.observation_space.shape == (k + sum(w for _, w in names),)
    obs, ref = env.reset(), plain.reset()
    np.testing.assert_array_equal(obs[:, :k], ref)
    rng = np.random.default_rng(1)
    for step in range(1, 40):
        a = rng.uniform(-1, 1, (6, 8)).astype(np.float32)
        obs, _, done, infos = env.step(a)
        ref = plain.step(a)[0]
        np.testing.assert_array_equal(obs[:, :k], ref)
        states = base._core.states()
        target = np.asarray(base._core.target)
        np.testing.assert_allclose(obs[:, entry(names, "true_position_error", k)], states[:, :3] - target, rtol=1e-6,
                                   atol=1e-6)
        # The protocol's distance is computed from the true state: the critic's position error is its vector.
        distance = np.array([i["distance"] for i in infos])
        live = ~done
        np.testing.assert_allclose(np.linalg.norm(obs[live, entry(names, "true_position_error", k)], axis=1),
                                   distance[live], rtol=1e-5)
        q = obs[:, entry(names, "true_quaternion", k)]
        np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, rtol=1e-5)
        assert (q[:, 0] >= 0).all()
        np.testing.assert_allclose(obs[live, entry(names, "time", k)][:, 0], step * base._core.control_dt, rtol=1e-6)


def test_draws_follow_each_episode_and_the_terminal_observation_is_the_ended_one_s() -> None:
    base, env = wrapped(n=8, seed=3)
    k = env.actor_dim
    names = privileged_names(env)
    obs = env.reset()
    mass = entry(names, "mass", k)
    nominal = base._core.params()["mass"]
    drawn = np.array([base._core.scenario(i)["mass"] for i in range(8)]) / nominal
    np.testing.assert_allclose(obs[:, mass][:, 0], drawn, rtol=1e-6)
    ended = 0
    for _ in range(300):  # zero actions: episodes end (crash) within a few hundred steps
        previous = obs
        obs, _, done, infos = env.step(np.full((8, 8), -1.0, np.float32))
        for i in map(int, np.flatnonzero(done)):
            ended += 1
            term = infos[i]["terminal_observation"]
            assert term.shape == obs.shape[1:]
            # The ended episode's draws and its own last true state, not the new episode's.
            np.testing.assert_array_equal(term[mass], previous[i, mass])
            np.testing.assert_allclose(np.linalg.norm(term[entry(names, "true_position_error", k)]),
                                       infos[i]["distance"], rtol=1e-5)
            np.testing.assert_allclose(obs[i, mass][0], base._core.scenario(i)["mass"] / nominal, rtol=1e-6)
            assert obs[i, entry(names, "time", k)][0] == 0.0
    assert ended >= 8


def model(env: PrivilegedObservation) -> PPO:
    return PPO(AsymmetricActorCriticPolicy, VecNormalize(env), n_steps=32, batch_size=64, seed=0,
               policy_kwargs=dict(actor_dim=env.actor_dim, net_arch=dict(pi=[32, 32], vf=[32, 32])))


def test_the_actor_never_reads_the_privileged_entries_and_the_critic_does() -> None:
    _, env = wrapped()
    m = model(env)
    x = torch.as_tensor(env.reset())
    y = x.clone()
    y[:, env.actor_dim:] += 5.0
    with torch.no_grad():
        np.testing.assert_array_equal(m.policy.get_distribution(x).distribution.mean.numpy(),
                                      m.policy.get_distribution(y).distribution.mean.numpy())
        assert not torch.equal(m.policy.predict_values(x), m.policy.predict_values(y))
    with pytest.raises(ValueError, match="actor_dim = 500"):
        PPO(AsymmetricActorCriticPolicy, env, policy_kwargs=dict(actor_dim=500))


def test_the_actor_alone_flies_as_a_plain_mlp_policy(tmp_path: Path) -> None:
    base, env = wrapped()
    m = model(env)
    m.learn(192)
    vn = m.get_vec_normalize_env()
    plain, stats = actor_only(m, vn)
    assert plain.observation_space.shape == base.observation_space.shape
    assert plain.policy.__class__.__name__ == "ActorCriticPolicy" and plain.num_timesteps == m.num_timesteps
    raw = env.reset()
    k = env.actor_dim
    full = m.predict(vn.normalize_obs(raw), deterministic=True)[0]
    np.testing.assert_array_equal(plain.predict(stats.normalize_obs(raw[:, :k]), deterministic=True)[0], full)
    # Saved as an artifact, it loads and flies on the env's own observation like any policy of the project.
    path, _ = artifacts.save(plain, tmp_path / "actor.zip", stats)
    loaded = PPOPolicy(path, env_kwargs=V1)
    np.testing.assert_allclose(loaded.actions(raw[:, :k]), full, atol=1e-6)
    with pytest.raises(TypeError, match="AsymmetricActorCriticPolicy"):
        actor_only(plain, stats)


def test_policy_class_names_the_bad_entry() -> None:
    assert policy_class(None) == "MlpPolicy" and policy_class("MlpPolicy") == "MlpPolicy"
    assert policy_class("quadcone_gym.asymmetric.AsymmetricActorCriticPolicy") is AsymmetricActorCriticPolicy
    with pytest.raises(ValueError, match="policy: 'quadcone_gym.sb3.Curriculum' is not a stable-baselines3"):
        policy_class("quadcone_gym.sb3.Curriculum")
    with pytest.raises(ValueError, match="policy: cannot import 'nowhere.Policy'"):
        policy_class("nowhere.Policy")
    with pytest.raises(ValueError, match=r"policy: expected one class name, got \['MlpPolicy', 'CnnPolicy'\]"):
        policy_class(["MlpPolicy", "CnnPolicy"])


def test_the_wrapper_needs_the_native_vec_env() -> None:
    from stable_baselines3.common.env_util import make_vec_env

    with pytest.raises(TypeError, match="needs a QuadConeSB3VecEnv underneath, got DummyVecEnv"):
        PrivilegedObservation(make_vec_env("CartPole-v1", n_envs=1))


PRIVILEGED_YAML = """\
QuadCone-v1:
  env_kwargs: {mode: fault_injection, action_history: 4}
  vec_env_wrapper:
    - quadcone_gym.asymmetric.PrivilegedObservation
  policy: quadcone_gym.asymmetric.AsymmetricActorCriticPolicy
  n_envs: 4
  n_timesteps: 2048
  n_steps: 256
  batch_size: 512
  normalize: true
  policy_kwargs: "dict(net_arch=dict(pi=[32, 32], vf=[32, 32]))"
"""


@pytest.mark.slow
def test_train_py_fills_actor_dim_and_writes_the_actor_beside_the_model(tmp_path: Path) -> None:
    hp = tmp_path / "privileged.yml"
    hp.write_text(PRIVILEGED_YAML, encoding="utf-8")
    out = tmp_path / "run"
    subprocess.run([sys.executable, "train/train.py", "--hyperparams", str(hp), "--full-budget", "--out", str(out),
                    "--run-dir", str(out), "--eval-freq", "1024", "--eval-episodes", "1", "--tensorboard-log", "",
                    "--no-progress-bar"],
                   cwd=ROOT, check=True, timeout=300)
    full = PPO.load(out / "model.zip")
    assert isinstance(full.policy, AsymmetricActorCriticPolicy) and full.policy.actor_dim == 70
    env_kwargs = dict(env_id="QuadCone-v1", mode="fault_injection", action_history=4)
    actor = PPOPolicy(out / "actor.zip", env_kwargs=env_kwargs)
    obs = QuadConeSB3VecEnv(3, **env_kwargs).reset()  # type: ignore[arg-type]
    assert actor.actions(obs).shape == (3, 8)


@pytest.mark.parametrize("env_id", ["QuadCone-v1", "QuadConeTrack-v1", "QuadConeLand-v1"])
def test_every_task_s_entries_are_those_of_its_episodes(env_id: str) -> None:
    """The wrapper counts the draws before the first reset; every task reports the same draws then as after
    it (the landing task's start height included), so the observation fits its space from the first reset."""
    base = QuadConeSB3VecEnv(2, env_id=env_id)
    before = {k: np.shape(v) for k, v in base._core.scenarios(np.zeros(2, dtype=bool)).items()}
    env = PrivilegedObservation(base)
    obs = env.reset()
    assert obs.shape == (2, *env.observation_space.shape)
    assert {k: np.shape(v) for k, v in base._core.scenarios(np.ones(2, dtype=bool)).items()} == before


def test_a_rebuilt_env_whose_draws_change_shape_is_refused() -> None:
    base, env = wrapped(n=2)
    env.reset()
    base.reconfigure(gusts=3)  # the observation stays; the critic's entries would not
    with pytest.raises(ValueError, match="draws now take .* entries, not"):
        env.reset()
