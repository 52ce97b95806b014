"""A training curriculum over the env's keyword arguments: ``reconfigure`` on the envs and the
`quadcone_gym.sb3.Curriculum` callback that train.py and rl-zoo3 read from a YAML ``callback`` entry."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

# Imported, not importorskip'ed: stable-baselines3 is in the test extra.
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

import quadcone_gym  # noqa: F401
from quadcone_gym.envs.vector import QuadConeVectorEnv
from quadcone_gym.sb3 import ActionRatePenalty, Curriculum, QuadConeSB3VecEnv
from quadcone_gym.training.hyperparams import yaml_callbacks


def lags(core: object, n: int) -> list[float]:
    return [core.scenario(i)["cone_motor_tau"] for i in range(n)]  # type: ignore[attr-defined]


def test_reconfigure_takes_effect_at_the_next_reset_with_a_fresh_seed() -> None:
    env = QuadConeSB3VecEnv(16, preset="v1")
    env.seed(0)
    env.reset()
    assert min(lags(env._core, 16)) < 0.04  # v1 draws the lag in 10-50 ms
    env.reconfigure(motor_tau_range=[0.04, 0.05])
    assert env.kwargs["motor_tau_range"] == [0.04, 0.05]
    assert env._core.config()["motor_tau_range"] == (0.04, 0.05)
    env.seed(7)
    obs = env.reset()
    assert all(0.04 <= t <= 0.05 for t in lags(env._core, 16))
    assert np.isfinite(obs).all()
    # The same reset as a new env built with those arguments: the rebuilt env is that env.
    fresh = QuadConeSB3VecEnv(16, preset="v1", motor_tau_range=[0.04, 0.05])
    fresh.seed(7)
    np.testing.assert_array_equal(fresh.reset(), obs)
    step = np.zeros((16, 8), np.float32)
    np.testing.assert_array_equal(fresh.step(step)[0], env.step(step)[0])


@pytest.mark.parametrize("make", [lambda: QuadConeSB3VecEnv(2, preset="v1"),
                                  lambda: QuadConeVectorEnv(2, preset="v1"),
                                  lambda: gym.make("QuadCone-v1").unwrapped])
def test_reconfigure_refuses_bad_arguments_and_a_new_observation_space(make: object) -> None:
    env = make()  # type: ignore[operator]
    before = dict(env._core.config())
    with pytest.raises(ValueError, match="gust_max"):
        env.reconfigure(gust_max=-1.0)
    with pytest.raises(TypeError, match="nonsense"):
        env.reconfigure(nonsense=1)
    with pytest.raises(ValueError, match="observation space"):
        env.reconfigure(observation="v0")  # 35 entries instead of v1's 38
    assert dict(env._core.config()) == before  # a refused call leaves the env as it was


def test_reconfigure_keeps_what_the_envs_derive_from_their_core() -> None:
    env = gym.make("QuadCone-v0", mode="healthy").unwrapped
    env.reconfigure(mode="rotor_loss")
    assert env.mode == "rotor_loss"
    obs, _ = env.reset(seed=3)
    assert np.isfinite(obs).all()
    vec = QuadConeVectorEnv(2)
    vec.reconfigure(dt=0.002)  # 10 physics steps per control step
    assert vec._control_dt == pytest.approx(0.02)


def test_curriculum_checks_its_phases() -> None:
    for bad, needle in (([], "non-empty"), ([{"from_step": 5}], "keys from_step and env_kwargs"),
                        ([{"from_step": -1, "env_kwargs": {}}], "above -1"),
                        ([{"from_step": 10, "env_kwargs": {}}, {"from_step": 10, "env_kwargs": {}}], "increasing"),
                        ([{"from_step": 1.5, "env_kwargs": {}}], "integer"),
                        ([{"from_step": 0, "env_kwargs": [1]}], "env_kwargs must be a mapping")):
        with pytest.raises(ValueError, match=needle):
            Curriculum(bad)
    for lr in (0, -1e-4, True, "1e-4", float("inf")):
        with pytest.raises(ValueError, match=r"phases\[0\].learning_rate must be a number > 0"):
            Curriculum([{"from_step": 0, "env_kwargs": {}, "learning_rate": lr}])
    with pytest.raises(ValueError, match="optionally learning_rate"):
        Curriculum([{"from_step": 0, "env_kwargs": {}, "lr": 1e-4}])


def test_a_phase_sets_the_learning_rate_from_its_step_on() -> None:
    """The optimizer runs at the YAML's rate before the phase and at the phase's after it, as a resumed run past
    the phase does from its first update."""
    base = QuadConeSB3VecEnv(4, preset="v1")
    base.seed(0)
    model = tiny_ppo(VecNormalize(base))
    rates: list[float] = []

    class Watch(Curriculum):
        def __init__(self) -> None:
            super().__init__([{"from_step": 10**9, "env_kwargs": {}}])

        def _on_rollout_end(self) -> None:
            rates.append(self.model.policy.optimizer.param_groups[0]["lr"])

    phase = {"from_step": 300, "env_kwargs": {}, "learning_rate": 1e-4}
    model.learn(1024, callback=[Curriculum([phase]), Watch()])
    # the optimizer's rate is set at each update, after the rollout: the YAML's (3e-4) until the phase's rollout
    assert rates == [pytest.approx(3e-4)] * 2 + [pytest.approx(3e-4)] + [pytest.approx(1e-4)]
    resumed = tiny_ppo(VecNormalize(base))
    resumed.learn(512, reset_num_timesteps=False, callback=Curriculum([{**phase, "from_step": 0}]))
    assert resumed.policy.optimizer.param_groups[0]["lr"] == pytest.approx(1e-4)


def tiny_ppo(env: object, seed: int = 0) -> PPO:
    return PPO("MlpPolicy", env, n_steps=64, batch_size=128, n_epochs=1, seed=seed, device="cpu",
               policy_kwargs={"net_arch": [16]})


@pytest.mark.slow
def test_curriculum_switches_at_the_first_update_boundary_past_its_step() -> None:
    """4 envs x 64 steps per rollout: a phase from step 300 starts with the rollout at step 512, rebuilds
    the env under VecNormalize, VecMonitor and ActionRatePenalty, and reseeds it away from 1000-1099."""
    base = QuadConeSB3VecEnv(4, preset="v1")
    base.seed(0)
    env = VecNormalize(VecMonitor(ActionRatePenalty(base, 0.5)))
    curriculum = Curriculum([{"from_step": 300, "env_kwargs": {"motor_tau_range": [0.045, 0.05]}}])
    seen: list[tuple[int, int, tuple[float, float]]] = []

    class Watch(Curriculum):
        def __init__(self) -> None:
            super().__init__([{"from_step": 10**9, "env_kwargs": {}}])

        def _on_rollout_start(self) -> None:
            core = self.training_env.unwrapped._core
            seen.append((self.model.num_timesteps, curriculum.phase, core.config()["motor_tau_range"]))

    model = tiny_ppo(env)
    model.learn(1024, callback=[curriculum, Watch()])
    assert [(s, p) for s, p, _ in seen] == [(0, -1), (256, -1), (512, 0), (768, 0)]
    assert [r for _, _, r in seen] == [(0.01, 0.05)] * 2 + [(0.045, 0.05)] * 2
    assert all(0.045 <= t <= 0.05 for t in lags(base._core, 4))


@pytest.mark.slow
def test_curriculum_runs_are_reproducible_and_the_phase_changes_them() -> None:
    def run(phases: list[dict[str, object]]) -> np.ndarray:
        base = QuadConeSB3VecEnv(4, preset="v1")
        base.seed(0)
        model = tiny_ppo(VecNormalize(base))
        model.learn(768, callback=Curriculum(phases))
        return model.policy.action_net.weight.detach().numpy().copy()

    phase = [{"from_step": 256, "env_kwargs": {"motor_tau_range": [0.045, 0.05]}}]
    a, b = run(phase), run(phase)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, run([{"from_step": 256, "env_kwargs": {}}]))


def test_curriculum_on_sb3_s_own_vector_env_of_gym_make() -> None:
    """As rl-zoo3 trains: a DummyVecEnv of gym.make("QuadCone-v1") envs, reconfigured through env_method."""
    env = make_vec_env("QuadCone-v1", n_envs=2, seed=0)
    curriculum = Curriculum([{"from_step": 0, "env_kwargs": {"motor_tau_range": [0.045, 0.05]}}])
    tiny_ppo(env).learn(128, callback=curriculum)
    assert curriculum.phase == 0
    for e in env.envs:
        assert e.unwrapped._core.config()["motor_tau_range"] == (0.045, 0.05)
        assert 0.045 <= e.unwrapped._core.scenario(0)["cone_motor_tau"] <= 0.05


def test_train_py_reads_the_yaml_callback_entry() -> None:
    (cb,) = yaml_callbacks([{"quadcone_gym.sb3.Curriculum": {
        "phases": [{"from_step": 100, "env_kwargs": {"gust_max": 0.25}}]}}])
    assert isinstance(cb, Curriculum) and cb.phases[0]["env_kwargs"] == {"gust_max": 0.25}
    assert yaml_callbacks(None) == []
    with pytest.raises(ValueError, match="callback: 'quadcone_gym.sb3.QuadConeSB3VecEnv' is not a stable-baselines3"):
        yaml_callbacks("quadcone_gym.sb3.QuadConeSB3VecEnv")


def test_a_resumed_run_past_the_switch_enters_the_phase_at_its_first_rollout() -> None:
    """As train.py --resume continues a saved run: the step counter is already past from_step, so the
    phase is applied before the first rollout of the new segment."""
    base = QuadConeSB3VecEnv(4, preset="v1")
    base.seed(0)
    model = tiny_ppo(VecNormalize(base))
    model.learn(256)
    assert base._core.config()["motor_tau_range"] == (0.01, 0.05)
    curriculum = Curriculum([{"from_step": 100, "env_kwargs": {"motor_tau_range": [0.045, 0.05]}}])
    model.learn(256, reset_num_timesteps=False, callback=curriculum)
    assert curriculum.phase == 0 and model.num_timesteps == 512
    assert base._core.config()["motor_tau_range"] == (0.045, 0.05)
