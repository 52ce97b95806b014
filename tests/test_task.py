"""The task of QuadCone-v0 as documented (README "The task", the env's docstring), re-derived in numpy.

Every expected value here is computed from the raw simulator state (`env.unwrapped.state()`) and the
paper's formulas with the Fig. 9 parameters written out below, not through the environment's own code:
the reward and its terms, every observation entry, the action mapping with the clipping of eq. 37,
termination at the distance bound, and the start distribution.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import quadcone_gym  # noqa: F401  (registers QuadCone-v0)

# Fig. 9 and the environment's defaults, written out.
MASS, GRAVITY, K_F, PHI = 0.429, 9.8, 8.048e-6, math.pi / 10
TARGET = np.array([0.0, 0.0, 1.0])
TERMINATE_DISTANCE = 2.0
CONTROL_DT = 0.01
W13 = math.sqrt(MASS * GRAVITY / (4 * K_F))  # eq. 28
W24 = math.sqrt(MASS * GRAVITY / (4 * K_F * math.cos(2 * PHI)))  # eq. 29: ϖ_2
THETA_C = math.sqrt(MASS * GRAVITY / (4 * K_F)) / math.cos(PHI) ** 2  # eq. 32-33
ROTOR_RATE_MAX = 2 * W24  # ϖ_max = 2·ϖ_2
CONE_RATE_MAX = 2 * THETA_C  # θ̇_max = 2·θ̇_c
HOVER_CONE_ANGLES = np.array([0.0, math.pi, 0.0, math.pi])
REWARD_TERMS = ("alive", "position", "velocity", "body_rate", "tilt")

# A fault instant that is one exact control step (step index 5, t = 0.05 s).
FAULT_STEP = 5
FAULT_WINDOW = (FAULT_STEP * CONTROL_DT, FAULT_STEP * CONTROL_DT)


def rotation_matrix(q: np.ndarray) -> np.ndarray:
    """Body-to-world rotation of a quaternion (w, x, y, z), normalised first."""
    w, x, y, z = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def euler_zyx(q: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw with R = R_Z(yaw)·R_Y(pitch)·R_X(roll) (eq. 17)."""
    r = rotation_matrix(q)
    return np.array([math.atan2(r[2, 1], r[2, 2]), -math.asin(max(-1.0, min(1.0, r[2, 0]))),
                     math.atan2(r[1, 0], r[0, 0])])


def quaternion_from_euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])


def expected_rates(action: np.ndarray, failed: bool) -> np.ndarray:
    """The README's action mapping, then eq. 37 (healthy: θ̇ ∈ [−ϖ/10, ϖ/10]; failed: ϖ = 0, θ̇ ≥ 0)."""
    a = np.clip(np.asarray(action, dtype=np.float32).astype(np.float64), -1.0, 1.0)
    if failed:
        cone = (a[:4] + 1) / 2 * CONE_RATE_MAX
        rotor = np.zeros(4)
        cone = np.maximum(cone, 0.0)
    else:
        rotor = (a[4:] + 1) / 2 * ROTOR_RATE_MAX
        cone = np.clip(a[:4] * ROTOR_RATE_MAX / 10, -rotor / 10, rotor / 10)
    return np.concatenate([cone, rotor])


def observation_bounds(terminate_distance: float = TERMINATE_DISTANCE) -> tuple[np.ndarray, np.ndarray]:
    """The bounds of the docstring's observation table."""
    pb = 2 * terminate_distance
    lo = np.array([-pb] * 3 + [-20.0] * 3 + [-1.0] * 9 + [-50.0] * 3 + [-1.0] * 12 + [0.0] * 5)
    hi = np.array([pb] * 3 + [20.0] * 3 + [1.0] * 9 + [50.0] * 3 + [1.0] * 12 + [1.0] * 5)
    return lo, hi


def expected_observation(state: np.ndarray, applied: np.ndarray, failed: bool) -> np.ndarray:
    raw = np.concatenate([
        state[0:3] - TARGET, state[3:6], rotation_matrix(state[6:10]).ravel(), state[10:13],
        np.sin(state[13:17]), np.cos(state[13:17]), applied[:4] / CONE_RATE_MAX, applied[4:] / ROTOR_RATE_MAX,
        [1.0 if failed else 0.0],
    ])
    lo, hi = observation_bounds()
    return np.clip(raw, lo, hi)


def expected_reward_terms(state: np.ndarray) -> dict[str, float]:
    cos_tilt = rotation_matrix(state[6:10])[2, 2]  # body Z against world Z
    return {
        "alive": 1.0,
        "position": -float(np.linalg.norm(state[0:3] - TARGET)),
        "velocity": -0.1 * float(np.linalg.norm(state[3:6])),
        "body_rate": -0.02 * float(np.linalg.norm(state[10:13])),
        "tilt": -0.5 * (1.0 - cos_tilt),
    }


def make_state(position: Any, velocity: Any = (0, 0, 0), euler: Any = (0, 0, 0), body_rates: Any = (0, 0, 0),
               cone_angles: Any = HOVER_CONE_ANGLES, cone_rates: Any = (0, 0, 0, 0),
               rotor_rates: Any = (W13, W24, W13, W24)) -> np.ndarray:
    return np.concatenate([np.asarray(position, float), np.asarray(velocity, float), quaternion_from_euler(*euler),
                           np.asarray(body_rates, float), np.asarray(cone_angles, float),
                           np.asarray(cone_rates, float), np.asarray(rotor_rates, float)])


# Known states: near hover, tilted and spinning, and one whose observation is clipped (velocity beyond
# ±20 m/s, body rates beyond ±50 rad/s, position error beyond ±4 m).
STATES = [
    make_state(TARGET + [0.05, -0.03, 0.02], [0.1, -0.2, 0.05], (0.05, -0.04, 0.3), [0.2, -0.1, 0.3],
               [0.1, math.pi - 0.1, 0.2, math.pi + 0.05]),
    make_state(TARGET + [-0.4, 0.3, -0.6], [1.0, 0.5, -2.0], (0.4, 0.3, -2.5), [1.5, -2.0, 0.7],
               [1.0, 2.0, -3.0, 7.5], [100.0, -50.0, 30.0, 0.0], [300.0, 350.0, 400.0, 450.0]),
    make_state(TARGET + [4.5, -0.2, 0.1], [25.0, -30.0, 5.0], (0.1, 1.2, 3.0), [60.0, -70.0, 10.0],
               [0.0, 0.0, 0.0, 0.0]),
]

# Actions in and out of [-1, 1], including ones that the eq. 37 clip binds (|θ̇| > ϖ/10).
ACTIONS = [
    np.zeros(8),
    np.ones(8),
    -np.ones(8),
    np.array([1.0, -1.0, 0.5, -0.5, 0.0, 0.0, -0.8, -1.0]),  # cone commands beyond ϖ/10
    np.array([0.3, -0.2, 0.1, 0.05, 0.9, 0.7, 0.8, 0.6]),
    np.array([2.5, -3.0, 0.25, -0.75, 1.7, -4.0, 0.4, 1.2]),  # clipped to [-1, 1] first
]


def check_step(env: gym.Env, state: np.ndarray, action: np.ndarray, failed: bool) -> None:
    env.unwrapped.set_state(state)  # type: ignore[attr-defined]
    obs, reward, terminated, truncated, info = env.step(action.astype(np.float32))
    after = env.unwrapped.state()  # type: ignore[attr-defined]
    assert not np.array_equal(after[:13], state[:13]), "the step did not move the state"
    assert info["rotor_failed"] is failed
    assert not info["diverged"]

    applied = np.asarray(info["applied_rates"])
    want = expected_rates(action, failed)
    np.testing.assert_allclose(applied, want, rtol=1e-12, atol=1e-12, err_msg="applied rates (mapping, eq. 37)")
    if failed:
        assert np.all(applied[4:] == 0.0) and np.all(applied[:4] >= 0.0), applied
    else:
        assert np.all(applied[4:] >= 10 * np.abs(applied[:4])), applied  # eq. 37, exactly

    terms = expected_reward_terms(after)
    assert tuple(info["reward_terms"]) == REWARD_TERMS
    for name in REWARD_TERMS:
        assert info["reward_terms"][name] == pytest.approx(terms[name], rel=1e-12, abs=1e-14), name
    assert reward == pytest.approx(sum(terms.values()), rel=1e-12, abs=1e-14)

    distance = float(np.linalg.norm(after[:3] - TARGET))
    assert info["distance"] == pytest.approx(distance, rel=1e-14)
    assert terminated == (distance > TERMINATE_DISTANCE) and not truncated

    expected = expected_observation(after, applied, failed)
    assert obs.dtype == np.float32 and obs.shape == (35,)
    np.testing.assert_allclose(obs, expected, rtol=1e-7, atol=1e-12, err_msg="observation")


def test_paper_rate_limits_are_the_action_ranges() -> None:
    p = gym.make("QuadCone-v0").unwrapped.params  # type: ignore[attr-defined]
    assert (p["mass"], p["gravity"], p["k_f"], p["phi"]) == (MASS, GRAVITY, K_F, PHI)
    assert p["rotor_rate_max"] == pytest.approx(ROTOR_RATE_MAX, rel=1e-14)
    assert p["cone_rate_max"] == pytest.approx(CONE_RATE_MAX, rel=1e-14)
    assert ROTOR_RATE_MAX == pytest.approx(803.56, abs=0.01) and CONE_RATE_MAX == pytest.approx(799.07, abs=0.01)


@pytest.mark.parametrize("mode", ["healthy", "rotor_loss"])
def test_reward_observation_and_applied_rates_from_the_state(mode: str) -> None:
    env = gym.make("QuadCone-v0", mode=mode)
    env.reset(seed=7)
    for state in STATES:
        for action in ACTIONS:
            check_step(env, state, action, failed=mode == "rotor_loss")


def test_reward_observation_and_applied_rates_before_and_after_the_fault() -> None:
    env = gym.make("QuadCone-v0", mode="fault_injection", fault_window=FAULT_WINDOW)
    _, info = env.reset(seed=7)
    assert info["fault_time"] == pytest.approx(FAULT_STEP * CONTROL_DT) and not info["rotor_failed"]
    rng = np.random.default_rng(4)
    for k in range(2 * FAULT_STEP):
        # the fault takes effect at the step that starts at the fault instant
        check_step(env, STATES[k % len(STATES)], ACTIONS[k % len(ACTIONS)], failed=k >= FAULT_STEP)
    for _ in range(20):  # random actions after the fault
        check_step(env, STATES[0], rng.uniform(-1.2, 1.2, 8), failed=True)


def test_the_start_observation_follows_the_same_definition() -> None:
    for mode, failed in (("healthy", False), ("rotor_loss", True), ("fault_injection", False)):
        env = gym.make("QuadCone-v0", mode=mode)
        obs, info = env.reset(seed=11)
        state = env.unwrapped.state()  # type: ignore[attr-defined]
        nominal = np.array([THETA_C] * 4 + [0.0] * 4) if failed else np.array([0.0] * 4 + [W13, W24, W13, W24])
        np.testing.assert_allclose(info["applied_rates"], nominal, rtol=1e-14)
        np.testing.assert_allclose(state[17:25], nominal, rtol=1e-14)
        np.testing.assert_allclose(obs, expected_observation(state, nominal, failed), rtol=1e-7, atol=1e-12)
        assert info["distance"] == pytest.approx(float(np.linalg.norm(state[:3] - TARGET)), rel=1e-14)


# ------------------------------------------------------------------------------------------ termination


@pytest.mark.parametrize("terminate_distance", [TERMINATE_DISTANCE, 0.7])
@pytest.mark.parametrize("eps", [1e-6, 1e-8])
def test_termination_flips_at_the_distance_bound(terminate_distance: float, eps: float) -> None:
    direction = np.array([0.48, -0.6, 0.64])  # a unit vector
    kwargs: dict[str, Any] = {}
    if terminate_distance != TERMINATE_DISTANCE:
        kwargs["terminate_distance"] = terminate_distance
    env = gym.make("QuadCone-v0", **kwargs)
    env.reset(seed=0, options={"perturb": False})
    action = env.unwrapped.open_loop_action()  # type: ignore[attr-defined]  # eq. 28-29: no acceleration
    for sign in (-1.0, 1.0):
        d0 = terminate_distance + sign * eps
        env.unwrapped.set_state(make_state(TARGET + d0 * direction))  # type: ignore[attr-defined]
        _, _, terminated, truncated, info = env.step(action)
        d1 = float(np.linalg.norm(env.unwrapped.state()[:3] - TARGET))  # type: ignore[attr-defined]
        assert abs(d1 - d0) < 0.1 * eps, f"the hover step moved the vehicle by {abs(d1 - d0):.3g} m"
        assert (d1 > terminate_distance) == (sign > 0)
        assert terminated == (sign > 0), f"distance {d1!r}, bound {terminate_distance}: terminated={terminated}"
        assert not truncated and not info["diverged"]


# ------------------------------------------------------------------------------------ start distribution

N_STARTS = 500
START_SEEDS = range(20_000, 20_000 + N_STARTS)  # away from the protocol's 1000-1099
DEG = math.pi / 180


def starts(mode: str) -> tuple[np.ndarray, list[dict[str, Any]]]:
    env = gym.make("QuadCone-v0", mode=mode)
    states, infos = [], []
    for seed in START_SEEDS:
        _, info = env.reset(seed=seed)
        states.append(env.unwrapped.state().copy())  # type: ignore[attr-defined]
        infos.append(info)
    return np.array(states), infos


def check_fills(name: str, values: np.ndarray, lo: float, hi: float, ends: float = 0.05) -> None:
    """Inside [lo, hi], with the smallest and largest values within ``ends`` of the width of the ends."""
    width = hi - lo
    assert values.min() >= lo and values.max() <= hi, f"{name}: [{values.min()}, {values.max()}] not in [{lo}, {hi}]"
    assert values.min() <= lo + ends * width, f"{name}: smallest {values.min()} far above {lo}"
    assert values.max() >= hi - ends * width, f"{name}: largest {values.max()} far below {hi}"


@pytest.mark.parametrize("mode", ["healthy", "rotor_loss", "fault_injection"])
def test_start_distribution_fills_the_documented_ranges(mode: str) -> None:
    states, infos = starts(mode)
    for k, axis in enumerate("xyz"):
        check_fills(f"position {axis}", states[:, k] - TARGET[k], -0.1, 0.1)
        check_fills(f"velocity {axis}", states[:, 3 + k], -0.1, 0.1)
        check_fills(f"body rate {axis}", states[:, 10 + k], -0.1, 0.1)
    np.testing.assert_allclose(np.linalg.norm(states[:, 6:10], axis=1), 1.0, atol=1e-15)
    euler = np.array([euler_zyx(q) for q in states[:, 6:10]])
    check_fills("roll", euler[:, 0], -5 * DEG, 5 * DEG)
    check_fills("pitch", euler[:, 1], -5 * DEG, 5 * DEG)
    check_fills("yaw", euler[:, 2], -10 * DEG, 10 * DEG)
    cones = states[:, 13:17]
    if mode == "rotor_loss":
        # a common phase uniform in [0, 2π), each cone ± 0.05 rad around it
        spread = cones.max(axis=1) - cones.min(axis=1)
        assert spread.max() <= 0.1 and spread.max() >= 0.09, spread.max()
        phase = cones.mean(axis=1)
        check_fills("common phase", phase, -0.05, 2 * math.pi + 0.05)
        counts = np.histogram(phase, bins=10, range=(0.0, 2 * math.pi))[0]
        assert counts.min() >= 25, f"phase not uniform over [0, 2π): {counts}"
        for k in range(1, 4):  # independent offsets: pairwise differences fill [-0.1, 0.1]
            check_fills(f"cone {k + 1} - cone 1", cones[:, k] - cones[:, 0], -0.1, 0.1, ends=0.1)
        nominal_rates = np.array([THETA_C] * 4 + [0.0] * 4)
    else:
        for k in range(4):
            check_fills(f"cone angle {k + 1}", cones[:, k] - HOVER_CONE_ANGLES[k], -0.05, 0.05)
        nominal_rates = np.array([0.0] * 4 + [W13, W24, W13, W24])
    np.testing.assert_allclose(states[:, 17:25], np.tile(nominal_rates, (N_STARTS, 1)), rtol=1e-14)
    failed = [info["rotor_failed"] for info in infos]
    assert failed == [mode == "rotor_loss"] * N_STARTS
    times = np.array([info["fault_time"] for info in infos])
    if mode == "fault_injection":
        # uniform among the control steps inside the default window of 1-5 s
        check_fills("fault time", times, 1.0, 5.0)
        np.testing.assert_allclose(times / CONTROL_DT, np.round(times / CONTROL_DT), atol=1e-9)
        assert len(np.unique(np.round(times / CONTROL_DT))) > 250
    else:
        assert np.all(times == -1.0)


@pytest.mark.parametrize("mode", ["healthy", "rotor_loss", "fault_injection"])
def test_unperturbed_start_is_exactly_nominal(mode: str) -> None:
    env = gym.make("QuadCone-v0", mode=mode)
    failed = mode == "rotor_loss"
    cones = np.zeros(4) if failed else HOVER_CONE_ANGLES  # rotor_loss: phase 0
    rates = [THETA_C] * 4 + [0.0] * 4 if failed else [0.0] * 4 + [W13, W24, W13, W24]
    nominal = np.concatenate([TARGET, np.zeros(3), [1.0, 0.0, 0.0, 0.0], np.zeros(3), cones, rates])
    for seed in (0, 1, 12345):
        obs, info = env.reset(seed=seed, options={"perturb": False})
        state = env.unwrapped.state()  # type: ignore[attr-defined]
        np.testing.assert_array_equal(state[:17], nominal[:17])
        np.testing.assert_allclose(state[17:], nominal[17:], rtol=1e-14)
        assert info["distance"] == 0.0 and info["rotor_failed"] is failed
        np.testing.assert_array_equal(obs[:6], 0.0)
        np.testing.assert_array_equal(obs[6:15], np.eye(3).ravel())
