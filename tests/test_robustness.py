"""Careless or hostile use: copies and pickles, idempotent close, property-based checks of the boundary."""

from __future__ import annotations

import copy
import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import quadcone_gym as qg
from quadcone_gym import MODES, QuadConeEnv, QuadConeSim, QuadConeVectorEnv

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)


def run(env: gym.Env, steps: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 8).astype(np.float32))
        out.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
            out.append(obs)
    return out


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_env_copies_continue_exactly(mode: str, how: str) -> None:
    env = QuadConeEnv(mode=mode, fault_window=(0.1, 0.3))
    env.reset(seed=3)
    run(env, 25)
    twin = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    a, b = run(env, 150, seed=1), run(twin, 150, seed=1)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_vector_env_and_sb3_vec_env_pickle() -> None:
    venv = QuadConeVectorEnv(3, mode="rotor_loss")
    venv.reset(seed=0)
    twin = pickle.loads(pickle.dumps(venv))
    a = np.zeros((3, 8), dtype=np.float32)
    for _ in range(10):
        np.testing.assert_array_equal(venv.step(a)[0], twin.step(a)[0])
    pytest.importorskip("stable_baselines3")
    from quadcone_gym.sb3 import QuadConeSB3VecEnv

    sb = QuadConeSB3VecEnv(2)
    sb.seed(1)
    sb.reset()
    twin_sb = copy.deepcopy(sb)
    for _ in range(10):
        np.testing.assert_array_equal(sb.step(a[:2])[0], twin_sb.step(a[:2])[0])


def test_sb3_subproc_vec_env_runs_the_env() -> None:
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = SubprocVecEnv([lambda: gym.make("QuadCone-v0") for _ in range(2)], start_method="fork")
    venv.seed(0)
    obs = venv.reset()
    obs, *_ = venv.step(np.zeros((2, 8), dtype=np.float32))
    assert obs.shape == (2, 35) and np.all(np.isfinite(obs))
    venv.close()


def test_close_is_idempotent() -> None:
    pytest.importorskip("pygame")
    env = gym.make("QuadCone-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.render()
    env.close()
    env.close()
    venv = QuadConeVectorEnv(2)
    venv.close()
    venv.close()


def test_vector_env_rejects_bad_input() -> None:
    venv = QuadConeVectorEnv(2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="actions"):
        venv.step(np.zeros((3, 8), dtype=np.float32))
    with pytest.raises(ValueError, match="actions"):
        venv.step(np.full((2, 8), np.nan, dtype=np.float32))
    with pytest.raises(ValueError, match="seed"):
        venv.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": [True]})
    with pytest.raises(ValueError, match="num_envs"):
        QuadConeVectorEnv(0)
    with pytest.raises(ValueError, match="autoreset_mode"):
        QuadConeVectorEnv(2, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="num_threads"):
        QuadConeVectorEnv(2, num_threads=0)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    position=st.lists(finite, min_size=3, max_size=3),
    velocity=st.lists(finite, min_size=3, max_size=3),
    quaternion=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: sum(v * v for v in q) > 1e-6),
    body_rates=st.lists(finite, min_size=3, max_size=3),
    cone_angles=st.lists(finite, min_size=4, max_size=4),
    cone_rates=st.lists(finite, min_size=4, max_size=4),
    rotor_rates=st.lists(finite, min_size=4, max_size=4),
    phi=st.floats(0.0, math.pi / 4, exclude_max=True),
)
def test_simulator_never_panics_and_keeps_a_unit_quaternion(position, velocity, quaternion, body_rates,
                                                           cone_angles, cone_rates, rotor_rates, phi) -> None:
    sim = QuadConeSim(phi=phi)
    sim.set_state(position=position, velocity=velocity, quaternion=quaternion, body_rates=body_rates,
                  cone_angles=cone_angles)
    sim.step(cone_rates, rotor_rates, n=3)
    s = sim.state()
    q = s["quaternion"]
    if np.all(np.isfinite(q)):
        assert abs(float(np.linalg.norm(q)) - 1.0) < 1e-12
    applied = s["inputs"]
    p = sim.params
    assert np.all(np.abs(applied[:4]) <= p["cone_rate_max"]) and np.all(applied[4:] >= 0)


@settings(max_examples=40, deadline=None)
@given(
    mode=st.sampled_from(MODES),
    actions=st.lists(st.lists(st.floats(-1e3, 1e3, allow_nan=False), min_size=8, max_size=8), min_size=1,
                     max_size=30),
    seed=st.integers(0, 2**32),
    phi=st.floats(0.0, 0.7),
)
def test_env_outputs_are_finite_and_inputs_admissible(mode, actions, seed, phi) -> None:
    env = QuadConeEnv(mode=mode, phi=phi, fault_window=(0.0, 0.2))
    obs, info = env.reset(seed=seed)
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(np.asarray(a, dtype=np.float32))
        assert env.observation_space.contains(obs) and math.isfinite(reward)
        r = info["applied_rates"]
        assert all(qg.is_admissible(float(r[k]), float(r[4 + k]), info["rotor_failed"]) for k in range(4))
        q = env.state()[6:10]
        assert abs(float(np.linalg.norm(q)) - 1.0) < 1e-12
        if terminated:
            break


@settings(max_examples=40, deadline=None)
@given(params=st.dictionaries(st.sampled_from(["mass", "k_f", "k_m", "dt", "gravity", "arm_length",
                                               "rotor_inertia_axial", "cone_motor_tau"]),
                              st.one_of(st.floats(-10.0, 10.0), st.sampled_from([math.nan, math.inf, -math.inf])),
                              max_size=3))
def test_parameters_are_accepted_or_rejected_with_a_named_value_error(params) -> None:
    try:
        sim = QuadConeSim(**params)
    except ValueError as exc:
        assert any(name in str(exc) for name in params)
        return
    sim.step(np.zeros(4), np.full(4, 300.0), n=2)
    assert all(np.all(np.isfinite(v)) for v in sim.state().values())


def test_step_accepts_any_real_action_layout_and_gives_the_same_result() -> None:
    # float32 arrays of shape (8,) take the direct path; lists, float64 and strided arrays are
    # converted first. All of them must step the same way.
    rng = np.random.default_rng(3)
    action = rng.uniform(-1, 1, 8).astype(np.float32)
    strided = np.zeros(16, dtype=np.float32)
    strided[::2] = action
    forms = [action, action.tolist(), action.astype(np.float64), strided[::2]]
    results = []
    for form in forms:
        env = gym.make("QuadCone-v0")
        env.reset(seed=5)
        results.append(env.step(form)[0])
    for obs in results[1:]:
        np.testing.assert_array_equal(obs, results[0])
