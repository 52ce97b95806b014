"""The LQR of the hover (quadcone_gym.lqr): the linearisation against the paper's closed forms, the gain's closed
loop, the policy's reading of the observation and its inverse of the action mapping (eq. 37), its flight by the
protocol, and what it refuses."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import quadcone_gym  # noqa: F401  (registers the envs)
from quadcone_gym import _core, lqr, scenarios
from quadcone_gym.evaluation import evaluate, protocol_seeds
from quadcone_gym.evaluation.policies import NAMED_POLICIES

P = _core.default_params()
M, G, KF, PHI = P["mass"], P["gravity"], P["k_f"], P["phi"]
HOVER_SEEDS = protocol_seeds(10)
ROOT = Path(__file__).resolve().parent.parent


def idx(block: str, k: int = 0) -> int:
    """Index of entry k of a block of the LQR's state."""
    start = 0
    for name, n in lqr.STATE_BLOCKS:
        if name == block:
            return start + k
        start += n
    raise KeyError(block)


@pytest.fixture(scope="module")
def lin() -> lqr.Linearisation:
    return lqr.linearise()


def test_hover_has_zero_drift(lin: lqr.Linearisation) -> None:
    # Eq. 28-29 at θ = (0, π, 0, π): zero linear and angular acceleration, so the derivative vanishes.
    w13 = math.sqrt(M * G / (4 * KF))
    w24 = math.sqrt(M * G / (4 * KF * math.cos(2 * PHI)))
    assert lin.u_hover == pytest.approx([0, 0, 0, 0, w13, w24, w13, w24], rel=1e-12)
    assert np.abs(lin.drift).max() < 1e-10
    # Every rotor rate scaled by s: thrust s² times the weight, v̇_z = g(s² − 1), nothing else moves.
    s = 1.05
    f = lqr.state_derivative(P, np.zeros((1, lqr.N_STATE)), (lin.u_hover * s)[None, :])[0]
    assert f[idx("velocity", 2)] == pytest.approx(G * (s**2 - 1), rel=1e-9)
    assert np.abs(np.delete(f, idx("velocity", 2))).max() < 1e-9


@pytest.mark.parametrize("phi", [PHI, 0.5])
def test_jacobian_matches_closed_forms(phi: float) -> None:
    lin = lqr.linearise({**P, "phi": phi})
    a, b = lin.A, lin.B
    # Tilting the hover thrust m·g·Z_B: v̇ = R f/m − g e_z, R ≈ 1 + [δ]×, so ∂v̇_x/∂δ_y = g, ∂v̇_y/∂δ_x = −g.
    assert a[idx("velocity", 0), idx("attitude", 1)] == pytest.approx(G, rel=1e-6)
    assert a[idx("velocity", 1), idx("attitude", 0)] == pytest.approx(-G, rel=1e-6)
    # Thrust k_f ϖ² along Z_Ri whose vertical component is cos κ = 1 − 2 sin²φ sin²(θ/2) (eq. 38): 1 at θ = 0
    # (arms 1, 3), cos 2φ at θ = π (arms 2, 4); so ∂v̇_z/∂ϖ_i = 2 k_f ϖ_i cos κ_i / m.
    for i in range(4):
        w = lin.u_hover[4 + i]
        cos_kappa = 1.0 if i % 2 == 0 else math.cos(2 * phi)
        expected = 2 * KF * w * cos_kappa / M
        assert b[idx("velocity", 2), 4 + i] == pytest.approx(expected, rel=1e-6)
        # A cone rate spins the propeller too, Ω = θ̇ cos φ + ϖ (eq. 26): cos φ times the rotor's effect.
        assert b[idx("velocity", 2), i] == pytest.approx(expected * math.cos(phi), rel=1e-6)
    # Kinematics: ṗ = v, δ̇ = ω_B at δ = 0, θ̇_i = the cone rate.
    np.testing.assert_allclose(a[:3, 3:6], np.eye(3), atol=1e-9)
    np.testing.assert_allclose(a[idx("attitude"):idx("attitude") + 3, idx("body_rates"):idx("body_rates") + 3],
                               np.eye(3), atol=1e-9)
    np.testing.assert_allclose(b[idx("cone_angles"):, :4], np.eye(4), atol=1e-9)


def test_rotation_vector_log_and_rate() -> None:
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(0)
    delta = rng.uniform(-0.6, 0.6, (20, 3))
    rot = Rotation.from_rotvec(delta).as_matrix()
    np.testing.assert_allclose(lqr.rotation_log(rot), delta, atol=1e-12)
    # δ̇ = J_r⁻¹ ω_B against the numerical derivative of log(R exp([ω_B]× h)) (Ṙ = R [ω_B]×).
    omega = rng.normal(size=(20, 3))
    h = 1e-6
    ahead = lqr.rotation_log(rot @ Rotation.from_rotvec(omega * h).as_matrix())
    behind = lqr.rotation_log(rot @ Rotation.from_rotvec(-omega * h).as_matrix())
    np.testing.assert_allclose(lqr.rotation_vector_rate(delta, omega), (ahead - behind) / (2 * h), atol=1e-6)


def test_closed_loop_is_stable_and_the_model_controllable(lin: lqr.Linearisation) -> None:
    assert lqr.controllability_rank(lin.A, lin.B) == lqr.N_STATE
    # The check can fail: one cone motor alone does not reach every state.
    assert lqr.controllability_rank(lin.A, lin.B[:, :1], (lqr.STATE_SCALES, lqr.INPUT_SCALES[:1])) < lqr.N_STATE
    # The open loop is not stable (the hover is an equilibrium of integrators), the closed loops are.
    assert np.linalg.eigvals(lin.A).real.max() > -1e-9
    q, r = lqr.bryson_weights()
    k = lqr.lqr_gain(lin.A, lin.B, q, r)
    assert np.linalg.eigvals(lin.A - lin.B @ k).real.max() < 0
    dt = 0.01
    kd = lqr.lqr_gain(lin.A, lin.B, q, r, dt=dt)
    ad, bd = lqr.discretise(lin.A, lin.B, dt)
    assert np.abs(np.linalg.eigvals(ad - bd @ kd)).max() < 1
    assert np.linalg.eigvals(lin.A - lin.B @ kd).real.max() < 0


def test_the_motor_lag_model_and_its_gain(lin: lqr.Linearisation) -> None:
    """with_motor_lag: the rigid body driven by the applied rates, which follow their commands with 1/τ; the
    discrete gain of that model stabilises it, and the gain of the ideal-motor model, on the same weights, does
    not once the lag is long and the attitude weighed heavily."""
    tau, dt = 0.05, 0.01
    a, b = lqr.with_motor_lag(lin.A, lin.B, tau)
    n, m = lqr.N_STATE, lqr.N_INPUTS
    np.testing.assert_array_equal(a[:n, :n], lin.A)
    np.testing.assert_array_equal(a[:n, n:], lin.B)
    np.testing.assert_array_equal(a[n:, :n], 0.0)
    np.testing.assert_allclose(a[n:, n:], -np.eye(m) / tau)
    np.testing.assert_array_equal(b[:n], 0.0)
    np.testing.assert_allclose(b[n:], np.eye(m) / tau)
    scales = lqr.STATE_SCALES.copy()
    scales[idx("attitude", 0):idx("attitude", 2)] = 0.02
    ad, bd = lqr.discretise(a, b, dt)
    lagged = lqr.design(dt=dt, state_scales=scales, motor_tau=tau)
    assert lagged.K.shape == (m, n + m) and lagged.motor_tau == tau
    assert np.abs(np.linalg.eigvals(ad - bd @ lagged.K)).max() < 1
    ideal = lqr.design(dt=dt, state_scales=scales)
    blind = np.hstack([ideal.K, np.zeros((m, m))])  # commands from the rigid body's state alone
    assert np.abs(np.linalg.eigvals(ad - bd @ blind)).max() > 1
    for bad in (0.0, -0.01, float("nan"), True, "measured"):
        with pytest.raises(ValueError, match=r"motor_tau = .* must be a time constant > 0 s"):
            lqr.LQRPolicy(motor_tau=bad)
    for scale in (0.0, -1.0, float("inf"), True, "0.1"):
        with pytest.raises(ValueError, match=r"integral = .* must be an integral of the position error > 0"):
            lqr.LQRPolicy(integral=scale)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="predict_latency must be a bool"):
        lqr.LQRPolicy(predict_latency=1)  # type: ignore[arg-type]


def test_a_lag_pair_gives_the_cone_and_the_rotor_motors_their_own_time_constant(lin: lqr.Linearisation) -> None:
    """with_motor_lag with (τ_cone, τ_rotor): θ̇_1..4 follow with the first, ϖ_1..4 with the second."""
    a, b = lqr.with_motor_lag(lin.A, lin.B, (0.02, 0.04))
    n = lqr.N_STATE
    rate = np.diag([1 / 0.02] * 4 + [1 / 0.04] * 4)
    np.testing.assert_allclose(a[n:, n:], -rate)
    np.testing.assert_allclose(b[n:], rate)
    np.testing.assert_array_equal(a[:n, n:], lin.B)
    for bad in ((0.02, 0.0), (0.02,), (0.01, 0.02, 0.03), (True, 0.02)):
        with pytest.raises(ValueError, match=r"motor_tau = .* must be a time constant > 0 s"):
            lqr.with_motor_lag(lin.A, lin.B, bad)  # type: ignore[arg-type]


def test_the_latency_predictor_s_closed_form() -> None:
    """P = A_hᴰ and M[j − 1] sums A_h^{D−1−n} B_h over the physics steps n that run on command k − j: for
    ẋ = u (one integrator), x̂ = x + h·(the physics steps each command still acts), so M counts them."""
    p, m = lqr.latency_predictor(np.zeros((1, 1)), np.ones((1, 1)), 0.001, 10, 7, 16)
    assert p.shape == (1, 1) and p[0, 0] == pytest.approx(1.0)
    # D = 23 physics steps: the last 10 run on command k − 1, the 10 before on k − 2, the first 3 on k − 3.
    np.testing.assert_allclose(m[:, 0, 0], [0.010, 0.010, 0.003])
    p, m = lqr.latency_predictor(np.zeros((1, 1)), np.ones((1, 1)), 0.001, 10, 0, 0)
    assert p[0, 0] == 1.0 and m.shape == (0, 1, 1)
    for name, value in (("observation_delay", -1), ("action_delay", 1.5), ("steps_per_control", 0)):
        args = {"steps_per_control": 10, "observation_delay": 3, "action_delay": 4, name: value}
        with pytest.raises(ValueError, match=f"{name} = {value!r} is invalid"):
            lqr.latency_predictor(np.zeros((1, 1)), np.ones((1, 1)), 0.001, **args)


@pytest.mark.parametrize("motor_tau", [None, "known"])
def test_the_latency_predictor_carries_the_observation_to_the_instant_the_command_acts(motor_tau: Any) -> None:
    """With a 7 ms observation and a 13 ms actuation delay (20 physics steps, two control steps), the state the
    policy predicts when it computes a command is the one the env senses at the instant that command acts: the
    observation two control steps later. The cone angles integrate the applied cone rates, so for them the linear
    prediction is exact (to the observation's float32); a predictor one physics step off misses them by far more.
    With ideal motors and with 30 ms of lag (designed for as known), no noise, no gusts."""
    kwargs = {**scenarios.pattern("none"), **scenarios.condition("ideal"), "observation_delay": 7,
              "action_delay": 13, **({"motor_tau_range": [0.03, 0.03]} if motor_tau else {})}
    env = gym.make("QuadCone-v1", **kwargs)
    obs, _ = env.reset(seed=HOVER_SEEDS[0])
    policy = lqr.LQRPolicy(motor_tau=motor_tau, predict_latency=True)
    observed, predicted, sent = [], [], []
    for _ in range(40):
        observed.append(policy.state(obs[None], env)[0])
        predicted.append(policy.state(obs[None], env, predicted=True)[0])
        u = policy.rates(obs[None], env)[0]
        obs, *_ = env.step(policy(obs, env))
        sent.append(u - lqr.hover_inputs(lqr.LQRPolicy().design_params(env.unwrapped._core.params())))
    x, xp = np.array(observed), np.array(predicted)
    cones = slice(idx("cone_angles"), idx("cone_angles") + 4)
    assert np.abs(x[2:, cones] - x[:-2, cones]).max() > 1e-2  # the cones move over the delay
    assert np.abs(xp[:-2, cones] - x[2:, cones]).max() < 1e-6
    assert np.abs(xp[:-2] - x[2:]).max() < 0.2 * np.abs(x[:-2] - x[2:]).max()  # all entries, to the linearisation
    core = env.unwrapped._core
    model = policy.design_for(core.params(), core.control_dt, (0.03, 0.03) if motor_tau else None).model()
    for delays in ((7, 12), (7, 14)):
        p, m = lqr.latency_predictor(*model, 0.001, 10, *delays)
        off = np.array([x[k] @ p.T + sum(m[j - 1] @ sent[k - j] for j in range(1, len(m) + 1) if k >= j)
                        for k in range(len(x))])
        assert np.abs(off[:-2, cones] - x[2:, cones]).max() > 1e-3


def test_the_memory_starts_over_with_each_episode() -> None:
    """The commands sent and the integral of an episode do not reach into the next: after a reset the policy
    commands what a new one does."""
    kwargs = {**scenarios.pattern("none"), **scenarios.condition("latency")}
    env = gym.make("QuadCone-v1", **kwargs)
    policy = lqr.LQRPolicy(predict_latency=True, integral=0.05)
    obs, _ = env.reset(seed=HOVER_SEEDS[0])
    for _ in range(20):
        obs, *_ = env.step(policy(obs, env))
    obs, _ = env.reset(seed=HOVER_SEEDS[1])
    fresh = lqr.LQRPolicy(predict_latency=True, integral=0.05)
    np.testing.assert_array_equal(policy(obs, env), fresh(obs, env))


def test_the_latency_aware_lqr_flies_the_latency_the_plain_one_cannot() -> None:
    """30 ms around the loop (10 ms observation, 20 ms actuation, 10 ms motors): the LQR without prediction loses
    every episode; predicting across the latency it holds them all. Everything at the bounds at once (50 ms
    motors, noise, the model corner, gusts and that latency): with the motors' time constants known and integral
    action it holds them all; without the prediction it holds none."""
    seeds = HOVER_SEEDS[:4]
    latency = {**scenarios.pattern("none"), **scenarios.condition("latency")}
    assert evaluate(lqr.LQRPolicy(), "QuadCone-v1", seeds, **latency).summary["success_rate"] == 0.0
    flown = evaluate(lqr.LQRPolicy(predict_latency=True), "QuadCone-v1", seeds, **latency)
    assert flown.summary["success_rate"] == 1.0
    every = {**scenarios.pattern("none"), **scenarios.condition("all")}
    aware = {"motor_tau": "known", "integral": 0.05}
    blind = evaluate(lqr.LQRPolicy(**aware), "QuadCone-v1", seeds, **every)  # type: ignore[arg-type]
    assert blind.summary["success_rate"] == 0.0
    flown = evaluate(lqr.LQRPolicy(**aware, predict_latency=True), "QuadCone-v1", seeds, **every)  # type: ignore[arg-type]
    assert flown.summary["success_rate"] == 1.0


def test_known_motor_time_constants_are_each_env_s_own() -> None:
    """motor_tau='known' designs for the env's drawn time constants: on an env whose motors are fixed at 30 ms
    it commands what the design for 30 ms does; on v1's drawn lag the envs' gains differ."""
    env = gym.make("QuadCone-v1", **scenarios.pattern("none"), motor_tau_range=[0.03, 0.03])
    obs, _ = env.reset(seed=HOVER_SEEDS[0])
    np.testing.assert_allclose(lqr.LQRPolicy(motor_tau="known").rates(obs[None], env),
                               lqr.LQRPolicy(motor_tau=0.03).rates(obs[None], env), rtol=1e-9, atol=1e-9)
    envs = gym.make_vec("QuadCone-v1", num_envs=3, vectorization_mode="vector_entry_point",
                        **scenarios.pattern("none"))
    obs, _ = envs.reset(seed=HOVER_SEEDS[0])
    same = np.repeat(obs[:1], 3, axis=0)  # one observation for all three, so only the gains differ
    u = lqr.LQRPolicy(motor_tau="known").rates(same, envs)
    assert np.abs(u[1] - u[0]).max() > 1e-3 and np.abs(u[2] - u[0]).max() > 1e-3


def test_integral_action_takes_out_the_offset_of_the_model_corner() -> None:
    """The model corner 1.5x beyond the training range (22.5 % heavier, k_f 22.5 % lower) sags below the target
    under the nominal design; with integral action on the position error the mean distance is a fraction of it."""
    kwargs = {**scenarios.pattern("none"), **scenarios.condition("model_x1.5")}
    seeds = HOVER_SEEDS[:4]
    plain = evaluate(lqr.LQRPolicy(), "QuadCone-v1", seeds, **kwargs)
    held = evaluate(lqr.LQRPolicy(integral=0.05), "QuadCone-v1", seeds, **kwargs)
    assert held.summary["success_rate"] == 1.0
    assert held.summary["pos_rms_mean"] < 0.4 * plain.summary["pos_rms_mean"]
    with pytest.raises(ValueError, match="integral action needs the discrete design"):
        lqr.design(integral=0.05)
    assert lqr.design(dt=0.01, integral=0.05).K.shape == (lqr.N_INPUTS, lqr.N_STATE + 3)


def test_a_design_for_the_lag_flies_level_where_the_ideal_design_cannot() -> None:
    """With 50 ms of motor lag (the condition "lag", nothing else) and a heavy attitude weight, the design that
    knows the lag tracks the reference level, reading the applied rates from the measured ones; the ideal-motor
    design on the same weights loses the vehicle."""
    scales = lqr.STATE_SCALES.copy()
    scales[idx("attitude", 0):idx("attitude", 2)] = 0.02
    kwargs = {**scenarios.pattern("none"), **scenarios.condition("lag"), "reference": "mixed"}
    seeds = HOVER_SEEDS[:4]
    lagged = evaluate(lqr.LQRPolicy(state_scales=scales, motor_tau=0.05), "QuadConeTrack-v1", seeds, **kwargs)
    assert lagged.summary["success_rate"] == 1.0
    assert max(e.track_tilt or 0.0 for e in lagged.episodes) < 0.5
    ideal = evaluate(lqr.LQRPolicy(state_scales=scales), "QuadConeTrack-v1", seeds, **kwargs)
    assert ideal.summary["success_rate"] == 0.0


def test_tracks_with_the_reference_velocity() -> None:
    """On the tracking task the velocity fed back is the error to ṙ(t): with it the ideal vehicle follows
    figure-eights within a few centimetres (without it, chasing r(t) at rest, the error is 0.16-0.18 m)."""
    kwargs = {**scenarios.pattern("none"), **scenarios.condition("ideal"), "reference": "figure_eight"}
    flown = evaluate(lqr.LQRPolicy(), "QuadConeTrack-v1", HOVER_SEEDS[:4], **kwargs)
    assert flown.summary["success_rate"] == 1.0
    assert max(e.pos_rms for e in flown.episodes) < 0.08


def test_flies_healthy_v0_and_zero_action_does_not() -> None:
    flown = evaluate(lqr.LQRPolicy(), "QuadCone-v0", HOVER_SEEDS, mode="healthy")
    assert flown.summary["success_rate"] == 1.0
    assert all(e.max_distance < 0.2 for e in flown.episodes)
    zero = evaluate("zero", "QuadCone-v0", HOVER_SEEDS, mode="healthy")
    assert zero.summary["success_rate"] < 0.5


def test_flies_v1_without_faults_through_its_layout() -> None:
    # v1's observation (measured rates, four fault flags) and an action history after it: read by block name.
    kwargs = {**scenarios.pattern("none"), **scenarios.condition("ideal")}
    flown = evaluate("lqr", "QuadCone-v1", HOVER_SEEDS[:5], action_history=2, **kwargs)
    assert flown.summary["success_rate"] == 1.0
    assert isinstance(NAMED_POLICIES["lqr"], lqr.LQRPolicy)


@pytest.mark.parametrize("env_id, kwargs", [("QuadCone-v0", {"mode": "healthy"}),
                                            ("QuadCone-v1", {**scenarios.pattern("none"),
                                                             **scenarios.condition("ideal"), "action_history": 1})])
def test_state_is_read_from_the_observation(env_id: str, kwargs: dict[str, Any]) -> None:
    env = gym.make(env_id, **kwargs)
    obs, _ = env.reset(seed=7)
    base: Any = env.unwrapped
    y = base.state()
    fields = quadcone_gym.STATE_FIELDS
    def field(name: str) -> np.ndarray:
        start, n = fields[name]
        return y[start:start + n]

    pos = field("position") - np.asarray(base.target)
    q = field("quaternion")
    angle = 2 * math.atan2(np.linalg.norm(q[1:]), q[0])
    delta = q[1:] / np.linalg.norm(q[1:]) * angle
    cones = field("cone_angles") - lqr.HOVER_CONE_ANGLES
    expected = np.concatenate([pos, field("velocity"), delta, field("body_rates"),
                               (cones + math.pi) % (2 * math.pi) - math.pi])
    x = lqr.LQRPolicy().state(obs[None, :], env)[0]
    np.testing.assert_allclose(x, expected, atol=2e-6)
    env.close()


def test_commands_respect_eq37_and_are_applied_unchanged() -> None:
    env = gym.make("QuadCone-v0", mode="healthy")
    policy = lqr.LQRPolicy()
    obs, _ = env.reset(seed=3)
    base: Any = env.unwrapped
    # Far from the hover (0.4 m off, tilted, spinning): the raw LQR command leaves eq. 37's region and must be
    # put back into it by the policy, not by the env.
    y = base.state()
    y[0:3] += [0.4, -0.3, 0.2]
    y[10:13] = [2.0, -1.5, 1.0]
    base.set_state(y)
    obs, *_ = env.step(base.open_loop_action())
    saturated = 0
    for _ in range(30):
        u = policy.rates(obs[None, :], env)[0]
        assert np.all(u[4:] >= 10 * np.abs(u[:4]))
        raw = lqr.LQRPolicy().design_for(base.params, base.control_dt)
        x = policy.state(obs[None, :], env)[0]
        unclipped = raw.linearisation.u_hover - raw.K @ x
        saturated += int(np.any(unclipped[4:] < 10 * np.abs(unclipped[:4]) - 1e-9))
        obs, _, terminated, truncated, info = env.step(policy(obs, env))
        np.testing.assert_allclose(info["applied_rates"], u, rtol=1e-6, atol=1e-4)
        assert not terminated
    assert saturated > 0
    env.close()


def test_designs_on_the_nominal_vehicle_unless_told() -> None:
    heavy = {**P, "mass": 0.5, "k_f": 7e-6, "phi": 0.3}
    nominal = lqr.LQRPolicy().design_params(heavy)
    assert (nominal["mass"], nominal["k_f"], nominal["phi"]) == (P["mass"], P["k_f"], 0.3)
    known = lqr.LQRPolicy(known_model=True).design_params(heavy)
    assert (known["mass"], known["k_f"]) == (0.5, 7e-6)


def test_refuses_what_it_cannot_fly() -> None:
    policy = lqr.LQRPolicy()
    obs = np.zeros((1, 60), dtype=np.float32)
    with pytest.raises(ValueError, match=r"task = 'land'.*task='hover' or 'track'"):
        policy.batch(obs, gym.make("QuadConeLand-v1"))
    with pytest.raises(ValueError, match=r"mode = 'rotor_loss'.*failed_rotors = 'all'.*mode='healthy'"):
        policy.batch(obs, gym.make("QuadCone-v0", mode="rotor_loss"))
    with pytest.raises(ValueError, match=r"mode = 'fault_injection'.*fault_pattern_weights"):
        policy.batch(obs, gym.make("QuadCone-v1"))
    # Faults from the first step on a v1 that allows only the family "none" are flown; a flag that is set is not.
    env = gym.make("QuadCone-v1", **scenarios.pattern("none"))
    good, _ = env.reset(seed=1)
    policy.batch(good[None, :], env)
    bad = good.copy()
    bad[quadcone_gym.observation_index("rotor_failed", "v1") + 2] = 1.0
    with pytest.raises(ValueError, match=r"row 0 reports a failed rotor motor"):
        policy.batch(bad[None, :], env)
    with pytest.raises(TypeError, match="LQRPolicy flies a quadcone_gym env"):
        policy.batch(good[None, :], gym.make("CartPole-v1"))
    with pytest.raises(TypeError, match="known_model must be a bool, got 'yes'"):
        lqr.LQRPolicy(known_model="yes")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"state_scales and input_scales must be 16 and 8 positive numbers"):
        lqr.LQRPolicy(input_scales=[1.0] * 7)
    with pytest.raises(ValueError, match=r"x and u must have shapes \(K, 16\) and \(K, 8\)"):
        lqr.state_derivative(P, np.zeros((2, 16)), np.zeros((1, 8)))


def test_script_writes_its_rows(tmp_path: Path) -> None:
    subprocess.run([sys.executable, "train/lqr.py", "--rows", "v0/healthy", "v1/latency", "--sweeps", "lag",
                    "--episodes", "3", "--out", str(tmp_path)], cwd=ROOT, check=True, capture_output=True, text=True)
    data = json.loads((tmp_path / "lqr.json").read_text())
    assert [r["row"] for r in data["rows"]] == ["v0/healthy", "v1/latency"]
    v0 = data["rows"][0]
    assert v0["env_id"] == "QuadCone-v0" and v0["env_kwargs"] == {"mode": "healthy"}
    assert v0["success_rate"] == 1.0 and not v0["fails"]
    assert data["rows"][1]["env_kwargs"]["observation_delay"] > 0
    assert v0["command"] == "python train/lqr.py --rows v0/healthy --sweeps none --out runs/lqr --episodes 3"
    (lag,) = data["sweeps"]
    assert lag["part"] == "lag" and lag["command"].startswith("python train/lqr.py --rows none --sweeps lag")
    assert [p["env_kwargs"]["motor_tau_range"][0] for p in lag["points"]] == [0.05, 0.075, 0.1, 0.15, 0.2]
    text = (tmp_path / "lqr.md").read_text()
    assert "| v0/healthy | 100 % |" in text
    bad = subprocess.run([sys.executable, "train/lqr.py", "--rows", "v2/none", "--out", str(tmp_path)], cwd=ROOT,
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "--rows: v2/none not among v0/healthy" in bad.stderr
    bad = subprocess.run([sys.executable, "train/lqr.py", "--sweeps", "wind", "--out", str(tmp_path)], cwd=ROOT,
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "--sweeps: wind not among latency, lag, none" in bad.stderr
    subprocess.run([sys.executable, "train/lqr.py", "--design", "aware", "--rows", "v1/latency", "--sweeps", "none",
                    "--episodes", "3", "--out", str(tmp_path)], cwd=ROOT, check=True, capture_output=True, text=True)
    aware = json.loads((tmp_path / "lqr_aware.json").read_text())
    assert aware["controller"] == ("quadcone_gym.lqr.LQRPolicy(motor_tau='known', predict_latency=True, "
                                   "integral=0.05)")
    (row,) = aware["rows"]
    assert row["success_rate"] == 1.0 and row["command"].startswith("python train/lqr.py --design aware --rows")
    assert json.loads((tmp_path / "lqr.json").read_text())["rows"][1]["success_rate"] == 0.0  # the plain one's


def test_level_script_writes_its_rows(tmp_path: Path) -> None:
    """train/level_lqr.py: one row per design, attitude weight and gust setting; the design for the lag tracks
    level (within the 1° target) in still air."""
    out = tmp_path / "level.md"
    r = subprocess.run([sys.executable, "train/level_lqr.py", "--episodes", "3", "--out", str(out)], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = [line.split(" | ") for line in out.read_text().splitlines() if line.startswith("| motor lag")
            or line.startswith("| ideal")]
    assert len(rows) == 12
    still = [row for row in rows if row[0] == "| motor lag 30 ms" and row[1] == "0.02" and row[2] == "off"]
    assert len(still) == 1 and float(still[0][3]) == 100 and float(still[0][5]) < 1.0
    known = [line.split(" | ") for line in out.read_text().splitlines() if line.startswith("| each episode's motors")]
    assert len(known) == 8 and {row[2] for row in known} == {"v1", "off"}
