"""The level-attitude trim (quadcone_gym.trim): checked against the geometry's closed-form bound, the vehicle's
four-fold symmetry, the eq. 28-29 hover, and the integrator flying the trim."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("scipy")

import quadcone_gym  # noqa: F401  (registers the envs)
from quadcone_gym import _core
from quadcone_gym.sim import QuadConeBatchSim, ideal_motor_params
from quadcone_gym.trim import level_accelerations, level_trim, rotor_rate_max

P = dict(_core.default_params())


def test_the_hover_inputs_are_a_level_trim_of_zero_acceleration() -> None:
    w13, w24 = _core.hover_rotor_rates(phi=P["phi"], mass=P["mass"], gravity=P["gravity"], k_f=P["k_f"])
    a, alpha = level_accelerations(P, [[0.0, math.pi, 0.0, math.pi]], [[w13, w24, w13, w24]])
    np.testing.assert_allclose(a, 0.0, atol=1e-9)
    np.testing.assert_allclose(alpha, 0.0, atol=1e-9)
    assert rotor_rate_max(P) == pytest.approx(2 * w24)
    # the env's own ϖ_max, which scales its actions
    assert rotor_rate_max(P) == pytest.approx(gym.make("QuadCone-v0").unwrapped.params["rotor_rate_max"], rel=1e-12)


@pytest.mark.parametrize("phi", [math.pi / 20, math.pi / 10, math.pi / 8])
def test_the_trim_is_within_the_cones_bound_and_grows_with_phi(phi: float) -> None:
    # Every thrust axis is within 2φ of body Z (eq. 38), so a/g <= tan 2φ; the cones give a good part of it.
    params = {**P, "phi": phi}
    t = level_trim(params, starts=8)
    bound = P["gravity"] * math.tan(2 * phi)
    assert 0.3 * bound < t.acceleration < bound
    assert t.residual < 1e-6
    assert max(t.rotor_rates) <= rotor_rate_max(params) + 1e-9 and min(t.rotor_rates) >= 0.0
    if phi > math.pi / 20:
        assert t.acceleration > level_trim({**P, "phi": math.pi / 20}, starts=8).acceleration


def test_the_trim_has_the_vehicle_s_four_fold_symmetry() -> None:
    along_x = level_trim(P, 0.0, starts=8)
    along_y = level_trim(P, math.pi / 2, starts=8)
    backwards = level_trim(P, math.pi, starts=8)
    assert along_y.acceleration == pytest.approx(along_x.acceleration, rel=1e-6)
    assert backwards.acceleration == pytest.approx(along_x.acceleration, rel=1e-6)
    # the arm along the heading leans its thrust axis out along it: θ near π (eq. 6), in both trims
    assert abs(along_x.cone_angles[0] - math.pi) < 0.1 and abs(along_y.cone_angles[1] - math.pi) < 0.1


def test_the_integrator_flies_the_trim_level_at_its_acceleration() -> None:
    heading = math.radians(30)
    t = level_trim(P, heading, starts=8)
    sim = QuadConeBatchSim(1, **ideal_motor_params(P))
    sim.set_state(position=np.zeros((1, 3)), velocity=np.zeros((1, 3)), quaternion=[[1.0, 0, 0, 0]],
                  body_rates=np.zeros((1, 3)), cone_angles=[t.cone_angles])
    duration = 0.2
    n = round(duration / float(sim.params["dt"]))
    sim.step(np.zeros((1, 4)), [t.rotor_rates], n=n)
    s = sim.state()
    expected = t.acceleration * duration * np.array([math.cos(heading), math.sin(heading), 0.0])
    np.testing.assert_allclose(s["velocity"][0], expected, atol=1e-6)
    np.testing.assert_allclose(s["body_rates"][0], 0.0, atol=1e-6)
    np.testing.assert_allclose(s["quaternion"][0], [1.0, 0.0, 0.0, 0.0], atol=1e-7)
