"""Loop latency and the action history through the Python API: the keywords, their refusals, the draws in
``info["scenario"]``, the observation space, and that v1 stays as it was with them off."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import quadcone_gym  # noqa: F401
from quadcone_gym import QuadConeVectorEnv, scenarios


def test_drawn_delays_are_in_info_and_in_their_ranges() -> None:
    env = gym.make("QuadCone-v1", action_delay_range=[0.0, 0.02], observation_delay_range=[0.005, 0.01])
    seen = set()
    for seed in range(60):
        _, info = env.reset(seed=seed)
        sc = info["scenario"]
        assert 0 <= sc["action_delay"] <= 20 and 5 <= sc["observation_delay"] <= 10
        seen.add((sc["action_delay"], sc["observation_delay"]))
    assert len(seen) > 30
    _, info = gym.make("QuadCone-v1").reset(seed=0)
    assert (info["scenario"]["action_delay"], info["scenario"]["observation_delay"]) == (0, 0)


def test_an_observation_delay_repeats_the_start_then_lags_the_undelayed_env() -> None:
    """Without noise and with actions that do not depend on the observation, the delayed env's observation
    after step k is the undelayed env's after step k - 2 (20 physics steps), the start's before that."""
    quiet = {k: 0.0 for k in scenarios.SENSOR_KEYS}
    plain = gym.make("QuadCone-v1", **quiet)
    late = gym.make("QuadCone-v1", observation_delay=20, **quiet)
    o_plain, _ = plain.reset(seed=5)
    o_late, _ = late.reset(seed=5)
    history = [o_plain]
    rng = np.random.default_rng(0)
    for k in range(30):
        a = rng.uniform(-0.2, 0.2, 8).astype(np.float32)
        o_plain, *_ = plain.step(a)
        o_late, *_ = late.step(a)
        history.append(o_plain)
        np.testing.assert_array_equal(o_late, history[max(0, k + 1 - 2)], err_msg=f"step {k}")


def test_the_action_history_extends_the_observation_space() -> None:
    env = gym.make("QuadCone-v1", action_history=3)
    assert env.observation_space.shape == (38 + 24,)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs) and not obs[38:].any()
    a = np.full(8, 3.0, dtype=np.float32)
    obs, *_ = env.step(a)
    np.testing.assert_array_equal(obs[38:46], np.ones(8, dtype=np.float32))
    assert not obs[46:].any()
    vec = QuadConeVectorEnv(2, preset="v1", action_history=2)
    assert vec.single_observation_space.shape == (54,) and vec.reset(seed=0)[0].shape == (2, 54)
    assert [e[0] for e in env.unwrapped._core.observation_layout()][-1] == "action_history"


def test_the_loop_block_is_each_episode_s_delays_and_motor_time_constants() -> None:
    """observe_loop: after the sensed part and before the action history, the episode's observation and
    actuation delays [s] and its cone and rotor motors' time constants [s], at the reset and at every step of the
    episode, undelayed (the setup knows them), and new ones with each episode's draws; in the native vector env
    too. Off, the observation is v1's."""
    kwargs = {"observation_delay_range": [0.0, 0.01], "action_delay_range": [0.0, 0.02], "action_history": 2}
    env = gym.make("QuadCone-v1", observe_loop=True, **kwargs)
    layout = {name: (start, n) for name, start, n, *_ in env.unwrapped._core.observation_layout()}
    assert layout["loop_delays"] == (38, 2) and layout["motor_time_constants"] == (40, 2)
    assert layout["action_history"] == (42, 16) and env.observation_space.shape == (58,)
    assert env.observation_space.low[38:42].tolist() == [0.0] * 4
    seen = set()
    for seed in range(6):
        obs, info = env.reset(seed=seed)
        sc = info["scenario"]
        want = np.array([sc["observation_delay"] * 1e-3, sc["action_delay"] * 1e-3, sc["cone_motor_tau"],
                         sc["rotor_motor_tau"]], dtype=np.float32)
        for _ in range(5):
            np.testing.assert_array_equal(obs[38:42], want)
            assert env.observation_space.contains(obs)
            obs, *_ = env.step(np.zeros(8, dtype=np.float32))
        seen.add(tuple(want.tolist()))
    assert len(seen) == 6
    vec = QuadConeVectorEnv(3, preset="v1", observe_loop=True, **kwargs)
    obs, info = vec.reset(seed=0)
    np.testing.assert_array_equal(obs[:, 40], info["scenario"]["cone_motor_tau"].astype(np.float32))
    plain = gym.make("QuadCone-v1", **kwargs)
    assert plain.observation_space.shape == (54,)
    np.testing.assert_array_equal(plain.reset(seed=3)[0], np.delete(env.reset(seed=3)[0], range(38, 42)))


@pytest.mark.parametrize(("kwargs", "needle"), [
    ({"action_history": 5}, "action_history"),
    ({"observation_delay": 101}, "observation_delay"),
    ({"observation_delay_range": [0.0, 0.2]}, "observation_delay_range"),
    ({"action_delay_range": [0.01, 0.0]}, "action_delay_range"),
    ({"action_delay": 3, "action_delay_range": [0.0, 0.01]}, "action_delay"),
    ({"observation_delay_range": [0.0]}, "observation_delay_range"),
    ({"observe_loop": 1}, "observe_loop"),
])
def test_bad_latency_settings_are_refused_by_name(kwargs: dict[str, object], needle: str) -> None:
    with pytest.raises((TypeError, ValueError), match=needle):
        gym.make("QuadCone-v1", **kwargs)


def test_v1_with_latency_off_flies_exactly_as_v1() -> None:
    base = gym.make("QuadCone-v1")
    off = gym.make("QuadCone-v1", action_delay=0, observation_delay=0, action_history=0,
                   action_delay_range=None, observation_delay_range=None)
    o1, _ = base.reset(seed=3)
    o2, _ = off.reset(seed=3)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(1)
    for _ in range(200):
        a = rng.uniform(-1, 1, 8).astype(np.float32)
        r1 = base.step(a)
        r2 = off.step(a)
        np.testing.assert_array_equal(r1[0], r2[0])
        assert r1[1:4] == r2[1:4]
        if r1[2] or r1[3]:
            break
