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


#: The simulator's documented motor ranges (eq. 2): θ̇ ∈ [−2000, 2000], ϖ ∈ [0, 2000] rad/s by default.
SIM_RATE_MAX = 2000.0

# Fig. 9 and the env's defaults, written out, for the bounds the paper and the docs state.
MASS, GRAVITY, K_F = 0.429, 9.8, 8.048e-6


def env_rate_limits(phi: float) -> tuple[float, float]:
    """ϖ_max = 2·ϖ_2 (eq. 29) and θ̇_max = 2·θ̇_c (eq. 32-33) at cone angle φ."""
    w2 = math.sqrt(MASS * GRAVITY / (4 * K_F * math.cos(2 * phi)))
    theta_c = math.sqrt(MASS * GRAVITY / (4 * K_F)) / math.cos(phi) ** 2
    return 2 * w2, 2 * theta_c


def documented_observation_bounds(terminate_distance: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """The bounds of the env docstring's observation table."""
    pb = 2 * terminate_distance
    lo = np.array([-pb] * 3 + [-20.0] * 3 + [-1.0] * 9 + [-50.0] * 3 + [-1.0] * 12 + [0.0] * 5)
    hi = np.array([pb] * 3 + [20.0] * 3 + [1.0] * 9 + [50.0] * 3 + [1.0] * 12 + [1.0] * 5)
    return lo, hi


def assert_eq37(rates: np.ndarray, failed: bool, phi: float) -> None:
    """Eq. 37 as the paper states it (Fig. 15 for the failed cone rates), within the action ranges."""
    cone, rotor = np.asarray(rates[:4]), np.asarray(rates[4:])
    w_max, c_max = env_rate_limits(phi)
    if failed:
        assert np.all(rotor == 0.0) and np.all(cone >= 0.0), rates
        assert np.all(cone <= c_max * (1 + 1e-12)), rates
    else:
        assert np.all(rotor >= 10.0 * np.abs(cone)), rates
        assert np.all(rotor <= w_max * (1 + 1e-12)), rates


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
    # the commands saturated to the documented motor ranges (eq. 2), computed here
    want = np.concatenate([np.clip(cone_rates, -SIM_RATE_MAX, SIM_RATE_MAX), np.clip(rotor_rates, 0.0, SIM_RATE_MAX)])
    np.testing.assert_array_equal(s["inputs"], want)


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
    lo, hi = documented_observation_bounds()
    obs, info = env.reset(seed=seed)
    fault_time = info["fault_time"]
    for k, a in enumerate(actions):
        obs, reward, terminated, truncated, info = env.step(np.asarray(a, dtype=np.float32))
        assert obs.shape == (35,) and obs.dtype == np.float32 and math.isfinite(reward)
        assert np.all(obs >= lo) and np.all(obs <= hi), obs
        # rotor_loss: failed from the first step; fault_injection: from the step starting at the fault
        failed = mode == "rotor_loss" or (mode == "fault_injection" and k * 0.01 >= fault_time - 1e-9)
        assert info["rotor_failed"] is failed and obs[34] == float(failed)
        assert_eq37(info["applied_rates"], failed, phi)
        q = env.state()[6:10]
        assert abs(float(np.linalg.norm(q)) - 1.0) < 1e-12
        if terminated:
            break


@settings(max_examples=40, deadline=None)
@given(
    mode=st.sampled_from(MODES),
    direction=st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: sum(x * x for x in v) > 1e-2),
    rate=st.floats(2e4, 9e5),
    velocity=st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3),
    offset=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
    action=st.lists(st.floats(-1, 1), min_size=8, max_size=8),
    seed=st.integers(0, 2**32),
)
def test_a_state_that_diverges_during_the_step_terminates_with_the_last_observation(
        mode, direction, rate, velocity, offset, action, seed) -> None:
    # Finite and inside the divergence bound (1e6) before the step; body rates of 2e4-9e5 rad/s blow up
    # in the RK4 substeps, so the bound is crossed (or the state overflows) during integration.
    env = QuadConeEnv(mode=mode)
    first, _ = env.reset(seed=seed)
    state = env.state()
    state[0:3] = env.target + np.asarray(offset)
    state[3:6] = velocity
    state[10:13] = rate * np.asarray(direction) / np.linalg.norm(direction)
    env.set_state(state)
    before = env.state().copy()
    assert np.all(np.isfinite(before)) and np.max(np.abs(before)) < 1e6
    obs, reward, terminated, truncated, info = env.step(np.asarray(action, dtype=np.float32))
    assert terminated and not truncated and info["diverged"] and reward == 0.0
    assert all(v == 0.0 for v in info["reward_terms"].values())
    np.testing.assert_array_equal(env.state(), before)  # the state stays at the last finite one
    np.testing.assert_array_equal(obs, first)  # and so does the observation
    lo, hi = documented_observation_bounds()
    assert np.all(np.isfinite(obs)) and np.all(obs >= lo) and np.all(obs <= hi)
    obs, _ = env.reset(seed=seed)  # the env is usable again
    np.testing.assert_array_equal(obs, first)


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
