"""The low-level simulator from Python: state API, physics spot checks, closed forms, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import quadcone_gym as qg
from quadcone_gym import QuadConeBatchSim, QuadConeSim

G = 9.8
HOVER_THETA = [0.0, math.pi, 0.0, math.pi]


def test_default_state_is_at_rest_level_at_origin() -> None:
    s = QuadConeSim().state()
    assert set(s) >= {"position", "velocity", "quaternion", "body_rates", "cone_angles", "euler",
                      "acceleration", "time"}
    np.testing.assert_array_equal(s["position"], 0.0)
    np.testing.assert_array_equal(s["quaternion"], [1.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(s["cone_angles"], 0.0)
    assert s["time"] == 0.0
    assert all(v.dtype == np.float64 for k, v in s.items() if k != "time")


def test_set_state_keeps_omitted_fields_and_normalises_the_quaternion() -> None:
    sim = QuadConeSim()
    sim.set_state(position=[1.0, 2.0, 3.0])
    sim.set_state(quaternion=[2.0, 0.0, 0.0, 0.0], body_rates=[0.1, 0.2, 0.3])
    s = sim.state()
    np.testing.assert_array_equal(s["position"], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(s["quaternion"], [1.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(s["body_rates"], [0.1, 0.2, 0.3])


@pytest.mark.parametrize("phi", [0.0, math.pi / 20, math.pi / 10, math.pi / 5, 0.75])
def test_hover_rates_hold_the_vehicle(phi: float) -> None:
    sim = QuadConeSim(phi=phi)
    sim.set_state(cone_angles=HOVER_THETA)
    u = qg.hover_inputs(phi=phi)
    sim.step(u[:4], u[4:], n=1000)
    s = sim.state()
    # measured: |a| <= 1e-13, |ω̇| <= 5e-14, |p| <= 1.4e-14 after 1 s
    assert np.abs(s["acceleration"]).max() < 1e-12
    assert np.abs(s["angular_acceleration"]).max() < 1e-12
    assert np.linalg.norm(s["position"]) < 1e-12
    assert s["time"] == pytest.approx(1.0, rel=1e-12)


def test_closed_forms_match_the_paper() -> None:
    w13, w24 = qg.hover_rotor_rates()
    base = math.sqrt(0.429 * G / (4 * 8.048e-6))  # eq. 28 with Fig. 9's m and k_f
    assert w13 == pytest.approx(361.38, abs=0.01)  # MODEL_NOTES: ≈ 361.38 rad/s
    assert w13 == pytest.approx(base, rel=1e-14)
    assert w24 == pytest.approx(w13 / math.sqrt(math.cos(math.pi / 5)), rel=1e-14)
    assert qg.fault_hover_cone_rate() == pytest.approx(399.5, abs=0.05)  # ≈ 399.5 rad/s at φ = π/10
    assert qg.fault_hover_cone_rate() == pytest.approx(base / math.cos(math.pi / 10) ** 2, rel=1e-14)
    assert qg.fault_hover_oscillation_amplitude() == pytest.approx(G * math.tan(math.pi / 10) ** 2, rel=1e-14)
    assert qg.cone_range(0.3) == pytest.approx(2 * math.pi * 0.01 * math.sin(0.3), rel=1e-14)
    k = 0.429**2 * G * 0.01 / (4 * 8.048e-6)
    assert qg.centripetal_force(0.3) == pytest.approx(k * math.sin(0.3) / math.cos(0.3) ** 3, rel=1e-14)
    # The minimiser of eq. 36 beats its neighbours.
    for mu in (1e-4, 1e-3, 1e-2):
        phi = qg.trade_off_minimizer(mu)
        for d in (-1e-3, 1e-3):
            if 0 <= phi + d <= math.pi / 4:
                assert qg.trade_off_cost(phi, mu) <= qg.trade_off_cost(phi + d, mu)
    assert qg.trade_off_minimizer(0.0) == pytest.approx(math.pi / 4, rel=1e-14)


def test_admissible_region_of_eq_37() -> None:
    assert qg.is_admissible(10.0, 100.0)
    assert not qg.is_admissible(10.1, 100.0)
    assert qg.is_admissible(-10.0, 100.0)
    assert qg.is_admissible(400.0, 0.0, rotor_failed=True)
    assert not qg.is_admissible(-1.0, 0.0, rotor_failed=True)
    assert qg.is_admissible(-1.0, 0.0, rotor_failed=True, allow_reverse=True)
    assert not qg.is_admissible(1.0, 5.0, rotor_failed=True)
    rng = np.random.default_rng(0)
    for c, w, failed in zip(rng.uniform(-500, 500, 2000), rng.uniform(-100, 900, 2000),
                            rng.integers(0, 2, 2000), strict=True):
        cc, ww = qg.clip_admissible(c, w, bool(failed))
        assert qg.is_admissible(cc, ww, bool(failed))
        assert qg.clip_admissible(cc, ww, bool(failed)) == (cc, ww)  # a projection: idempotent


def test_zero_inputs_free_fall() -> None:
    sim = QuadConeSim()
    sim.step(np.zeros(4), np.zeros(4), n=500)
    s = sim.state()
    assert s["position"][2] == pytest.approx(-0.5 * G * 0.5**2, abs=1e-13)  # measured: 5e-15
    np.testing.assert_allclose(s["acceleration"], [0.0, 0.0, -G], rtol=0, atol=1e-14)  # measured: 0


def test_batch_matches_single_vehicles() -> None:
    rng = np.random.default_rng(3)
    n = 70
    cone = rng.uniform(-30, 30, (n, 4))
    rotor = rng.uniform(300, 450, (n, 4))
    angles = np.tile(HOVER_THETA, (n, 1)) + rng.uniform(-0.3, 0.3, (n, 4))
    batch = QuadConeBatchSim(n, num_threads=2)
    batch.set_state(cone_angles=angles)
    batch.step(cone, rotor, n=50)
    got = batch.state()
    for i in (0, 17, n - 1):
        sim = QuadConeSim()
        sim.set_state(cone_angles=angles[i])
        sim.step(cone[i], rotor[i], n=50)
        s = sim.state()
        for key in ("position", "quaternion", "body_rates", "cone_angles"):
            np.testing.assert_array_equal(got[key][i], s[key])


def test_motor_lag_is_a_first_order_response() -> None:
    sim = QuadConeSim(motor_tau=0.05)
    sim.step(np.zeros(4), np.full(4, 400.0), n=50)
    # RK4 at dt = tau/50 follows the exponential to 8e-10 (measured)
    assert sim.state()["rotor_rates"] == pytest.approx(np.full(4, 400.0 * (1 - math.exp(-1.0))), rel=1e-8)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"phi": math.pi / 4}, ValueError, "phi"),
        ({"phi": -0.1}, ValueError, "phi"),
        ({"mass": 0.0}, ValueError, "mass"),
        ({"dt": 0.0}, ValueError, "dt"),
        ({"dt": -1e-3}, ValueError, "dt"),
        ({"k_f": float("nan")}, ValueError, "k_f"),
        ({"k_f": float("inf")}, ValueError, "k_f"),
        ({"cone_motor_tau": -1.0}, ValueError, "cone_motor_tau"),
        ({"body_inertia": [1e-3, 0.0, 1e-3]}, ValueError, "body_inertia"),
        ({"mass": "heavy"}, TypeError, "mass"),
        ({"body_inertia": [1e-3, 1e-3]}, ValueError, "body_inertia"),
        ({"body_inertia": 1e-3}, TypeError, "body_inertia"),
        ({"mass": True}, TypeError, "mass"),
        # Python's wording for an unknown keyword, as in the envs; env keywords are unknown here.
        ({"wingspan": 1.0}, TypeError, "unexpected keyword argument 'wingspan'"),
        ({"preset": "v1"}, TypeError, "unexpected keyword argument 'preset'"),
    ],
)
def test_bad_parameters_name_the_argument(kwargs: dict, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        QuadConeSim(**kwargs)


def test_bad_step_and_state_arguments_name_the_argument() -> None:
    sim = QuadConeSim()
    with pytest.raises(ValueError, match="cone_rates"):
        sim.step([0.0, 0.0, 0.0], np.zeros(4))
    with pytest.raises(ValueError, match="rotor_rates"):
        sim.step(np.zeros(4), [0.0, 0.0, float("nan"), 0.0])
    with pytest.raises(TypeError, match="rotor_rates"):
        sim.step(np.zeros(4), ["a", "b", "c", "d"])
    with pytest.raises(TypeError, match="cone_rates"):
        sim.step(np.zeros(4, dtype=complex), np.zeros(4))
    with pytest.raises(TypeError, match="n"):
        sim.step(np.zeros(4), np.zeros(4), n=1.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="position"):
        sim.set_state(position=[0.0, np.inf, 0.0])
    with pytest.raises(ValueError, match="quaternion"):
        sim.set_state(quaternion=[0.0, 0.0, 0.0, 0.0])
    with pytest.raises(TypeError, match="altitude"):
        sim.set_state(altitude=[1.0])
    with pytest.raises(ValueError, match="cone_rates"):
        QuadConeBatchSim(3).step(np.zeros((2, 4)), np.zeros((3, 4)))
    np.testing.assert_array_equal(sim.state()["position"], 0.0)  # rejected calls changed nothing


def test_the_simulated_time_is_set_to_a_finite_value_and_refuses_others() -> None:
    sim = QuadConeBatchSim(2)
    sim.set_state(time=1.5)
    assert sim.time == 1.5
    sim.step(np.zeros((2, 4)), np.zeros((2, 4)))
    assert sim.time > 1.5
    with pytest.raises(ValueError, match="time must be finite"):
        sim._sim.time = float("nan")
    assert sim.time > 1.5
