"""A model-based reference controller for the healthy vehicle: an LQR on the model linearised at the symmetric
hover of eq. 28-29.

The linearisation
-----------------
The state derivative is the core's (`QuadConeBatchSim`: ``acceleration`` and ``angular_acceleration`` at a set
state and inputs) plus the kinematics, on a minimal state of 16 entries (`STATE_BLOCKS`):

| block | entries | meaning |
|---|---|---|
| ``position`` | 3 | p − p_hover, world frame [m] |
| ``velocity`` | 3 | world frame [m/s] |
| ``attitude`` | 3 | rotation vector δ of the attitude, R = exp([δ]×) (body→world, level and yaw 0 at δ = 0) [rad] |
| ``body_rates`` | 3 | p, q, r [rad/s] |
| ``cone_angles`` | 4 | θ_i − θ_i,hover, θ_hover = (0, π, 0, π) (Section IV) [rad] |

and the 8 inputs of the paper's order (eq. 30-31): θ̇_1..4, then ϖ_1..4 [rad/s]. The cone angles are states, the
integrals of the cone rates (θ̇_i is an input). The motors are ideal, as in the paper (its inputs are the motor
rates themselves): the applied rates are the commands, so they carry no state of their own. The rotation vector
is three numbers with no constraint and, unlike Euler angles, no singularity near the hover; its kinematics are
δ̇ = J_r(δ)⁻¹ ω_B with the right Jacobian of SO(3). The derivative is ṗ = v (kinematics), v̇ and ω̇_B (the core),
δ̇ (kinematics) and θ̇ = the applied cone rate (the core's saturated command).

A and B are central finite differences of that derivative at the hover (`linearise`): state zero (at the target,
level, yaw 0, at rest, θ = θ_hover) and the inputs of eq. 28-29 (θ̇ = 0, ϖ_1 = ϖ_3 = √(mg/4k_f),
ϖ_2 = ϖ_4 = √(mg/(4k_f cos 2φ))), at which the derivative vanishes.

The gain
--------
`lqr_gain` solves the continuous Riccati equation (``dt=None``) or, as `LQRPolicy` does, the discrete one of the
model held over the env's control step (zero-order hold, `discretise`), with the weights of Bryson's rule
(`bryson_weights`): Q = diag(1/x_max²), R = diag(1/u_max²), the largest acceptable excursion of each state and
input being `STATE_SCALES` and `INPUT_SCALES`.

The controller
--------------
`LQRPolicy` reads the env's observation (never the true state) through the env's observation layout, so that
`QuadCone-v0` (35 entries) and `QuadCone-v1` (38, with measured motor rates and a flag per arm) and the optional
action history are read the same way, computes u = u_hover − K x and maps the 8 rates to the env's action by the
exact inverse of its mapping. It is designed on the nominal vehicle (see `LQRPolicy`). scipy is imported by the
functions that solve an equation, so that importing quadcone_gym does not need it.

Motor lag
---------
The design's motors are ideal unless ``motor_tau`` is given: then (`with_motor_lag`) the 8 applied motor rates
become states of their own, each following its command with a first-order lag of time constant τ (the model's
motor lag, `cone_motor_tau` and `rotor_motor_tau`, docs/SCENARIO.md), u̇_applied = (u_cmd − u_applied)/τ, and the
controller reads them from the observation's motor rates (v1's are measured). Where the attitude is weighed
heavily, the lag drives a design for ideal motors unstable; a design for the lag holds the body level
(docs/tracking.md, "How level a model-based controller flies").

Loop latency
------------
With ``predict_latency=True`` the controller knows each env's loop latency (its episode's observation delay d_o and
actuation delay d_a, in physics steps; docs/SCENARIO.md, "Loop latency") and predicts across it, as a Smith
predictor does (`latency_predictor`): the observation is the state d_o physics steps old, the command being
computed takes effect d_a physics steps from now, and in between the vehicle runs on the commands already sent.
The design's model, held over one physics step, carries the observed state across those d_o + d_a steps under
the controller's own last commands, and the gain acts on that predicted state.

Tasks
-----
The hover, and the tracking task (`QuadConeTrack-v1`), where the velocity it feeds back is the error to the
reference's, v − ṙ(t) (the observation's ``reference_velocity``), as the position is the error to r(t). The
preview is not read.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .sim import QuadConeBatchSim, ideal_motor_params

__all__ = ["INPUT_SCALES", "MODEL_PARAMETERS", "N_INPUTS", "N_STATE", "STATE_BLOCKS", "STATE_SCALES", "Design",
           "Linearisation", "LQRPolicy", "bryson_weights", "check_flyable", "controllability_rank", "design",
           "discrete_lqr_gain", "discretise", "hover_inputs", "latency_predictor", "linearise", "lqr_gain",
           "rotation_log", "rotation_vector_rate", "state_derivative", "with_motor_lag", "with_position_integral"]

#: The minimal state's blocks, in order, with their lengths.
STATE_BLOCKS: tuple[tuple[str, int], ...] = (("position", 3), ("velocity", 3), ("attitude", 3), ("body_rates", 3),
                                            ("cone_angles", 4))
N_STATE = sum(n for _, n in STATE_BLOCKS)
N_INPUTS = 8
_START = {name: sum(n for _, n in STATE_BLOCKS[:i]) for i, (name, _) in enumerate(STATE_BLOCKS)}
POS, VEL, ATT, RATES, CONES = (slice(_START[b], _START[b] + n) for b, n in STATE_BLOCKS)
HOVER_CONE_ANGLES = np.asarray(_core.HOVER_CONE_ANGLES, dtype=np.float64)

#: Bryson's rule, the largest acceptable excursion of each state entry from the hover: 0.1 m of position (the
#: start's spread per axis; success allows 0.5 m), 0.5 m/s, 0.1 rad (5.7°) of roll and pitch and 0.5 rad of yaw
#: (the reward and the success rule leave yaw free), 1 rad/s of body rate and 0.5 rad of cone angle.
STATE_SCALES: NDArray[np.float64] = np.array([0.1] * 3 + [0.5] * 3 + [0.1, 0.1, 0.5] + [1.0] * 3 + [0.5] * 4)
#: Bryson's rule, the largest acceptable input deviation from the hover: 20 rad/s of cone rate (eq. 37 admits
#: |θ̇_i| ≤ ϖ_i/10, 36-40 rad/s at the hover) and 100 rad/s of rotor rate (a quarter of ϖ_2 of eq. 29).
INPUT_SCALES: NDArray[np.float64] = np.array([20.0] * 4 + [100.0] * 4)

#: The vehicle's parameters a controller cannot measure: those v1 randomises per episode (``randomize_*``) and
#: its ``model`` condition perturbs. `LQRPolicy` takes them at their nominal values (Fig. 9) unless told to
#: know the env's.
MODEL_PARAMETERS = ("mass", "body_inertia", "k_f", "k_m", "arm_length")

#: Central-difference steps: of the state entries (m, m/s, rad, rad/s) and of the inputs (rad/s, the hover's
#: rotor rates being ~400 rad/s).
STATE_STEP = 1e-5
INPUT_STEP = 1e-2


def hover_inputs(params: Mapping[str, Any]) -> NDArray[np.float64]:
    """The 8 inputs of the symmetric hover (eq. 28-29): θ̇ = 0, ϖ_1 = ϖ_3 = √(mg/4k_f),
    ϖ_2 = ϖ_4 = √(mg/(4k_f cos 2φ)) [rad/s]."""
    w13, w24 = _core.hover_rotor_rates(phi=params["phi"], mass=params["mass"], gravity=params["gravity"],
                                       k_f=params["k_f"])
    return np.array([0.0] * 4 + [w13, w24, w13, w24])


def _quaternion(delta: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit quaternions (w, x, y, z) of rotation vectors, shape (K, 3) -> (K, 4)."""
    angle = np.linalg.norm(delta, axis=1)
    # sin(a/2)/a, by its series below 1e-4 rad.
    s = np.where(angle > 1e-4, np.sin(0.5 * angle) / np.where(angle > 1e-4, angle, 1.0), 0.5 - angle**2 / 48)
    return np.concatenate([np.cos(0.5 * angle)[:, None], s[:, None] * delta], axis=1)


def rotation_log(rotation: ArrayLike) -> NDArray[np.float64]:
    """Rotation vectors δ of rotation matrices, R = exp([δ]×), shape (K, 3, 3) -> (K, 3), for rotations by less than
    π: the axis and sin of the angle from the antisymmetric part (R − Rᵀ)/2, the cos from (tr R − 1)/2 (an
    observation's float32 matrix, orthogonal to its rounding, is read the same way)."""
    r = np.asarray(rotation, dtype=np.float64)
    v = 0.5 * np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], axis=1)
    s = np.linalg.norm(v, axis=1)
    c = 0.5 * (np.trace(r, axis1=1, axis2=2) - 1.0)
    angle = np.arctan2(s, c)
    scale = np.where(s > 1e-9, angle / np.where(s > 1e-9, s, 1.0), 1.0)
    return scale[:, None] * v


def rotation_vector_rate(delta: NDArray[np.float64], body_rates: NDArray[np.float64]) -> NDArray[np.float64]:
    """δ̇ = J_r(δ)⁻¹ ω_B for R = exp([δ]×) and Ṙ = R [ω_B]×, shape (K, 3) each:
    J_r⁻¹ = 1 + ½[δ]× + (1/a² − (1 + cos a)/(2a sin a))[δ]×², a = |δ|."""
    a = np.linalg.norm(delta, axis=1)
    big = a > 1e-4
    safe = np.where(big, a, 1.0)
    coef = np.where(big, 1.0 / safe**2 - (1.0 + np.cos(safe)) / (2.0 * safe * np.sin(safe)), 1.0 / 12.0)
    cross = np.cross(delta, body_rates)
    return body_rates + 0.5 * cross + coef[:, None] * np.cross(delta, cross)


def state_derivative(params: Mapping[str, Any], x: ArrayLike, u: ArrayLike) -> NDArray[np.float64]:
    """The time derivative of the minimal state (`STATE_BLOCKS`) under the inputs u (θ̇_1..4, ϖ_1..4, rad/s), for a
    batch: x (K, 16), u (K, 8) -> (K, 16). The linear and angular accelerations are the core's (one
    `QuadConeBatchSim` of K vehicles with ``params``, motors ideal, the inputs saturated to the motor ranges as
    the core does), the rest is kinematics: ṗ = v, δ̇ = J_r(δ)⁻¹ ω_B, θ̇_i = the applied cone rate."""
    xs = np.atleast_2d(np.asarray(x, dtype=np.float64))
    us = np.atleast_2d(np.asarray(u, dtype=np.float64))
    if xs.shape[1:] != (N_STATE,) or us.shape != (len(xs), N_INPUTS):
        raise ValueError(f"x and u must have shapes (K, {N_STATE}) and (K, {N_INPUTS}), got {xs.shape} and {us.shape}")
    sim = QuadConeBatchSim(len(xs), **ideal_motor_params(params))
    sim.set_state(position=xs[:, POS], velocity=xs[:, VEL], quaternion=_quaternion(xs[:, ATT]),
                  body_rates=xs[:, RATES], cone_angles=HOVER_CONE_ANGLES + xs[:, CONES])
    # Zero physics steps: the commands are saturated and, the motors being ideal, become the applied rates.
    sim.step(us[:, :4], us[:, 4:], n=0)
    s = sim.state()
    out = np.empty_like(xs)
    out[:, POS] = xs[:, VEL]
    out[:, VEL] = s["acceleration"]
    out[:, ATT] = rotation_vector_rate(xs[:, ATT], xs[:, RATES])
    out[:, RATES] = s["angular_acceleration"]
    out[:, CONES] = s["inputs"][:, :4]
    return out


@dataclass(frozen=True)
class Linearisation:
    """ẋ ≈ A x + B (u − u_hover) about the hover: A (16, 16), B (16, 8), the hover's inputs u_hover (8), the
    derivative at the hover (``drift``, ~0) and the parameters it was taken with."""

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    u_hover: NDArray[np.float64]
    drift: NDArray[np.float64]
    params: dict[str, Any]


def linearise(params: Mapping[str, Any] | None = None, state_step: float = STATE_STEP,
              input_step: float = INPUT_STEP) -> Linearisation:
    """A and B by central finite differences of `state_derivative` at the hover (state 0, inputs of eq. 28-29):
    column j is (f(z + h e_j) − f(z − h e_j)) / 2h over z = (x, u), all 48 points and the hover itself in one
    batch of the core. ``params``: the vehicle (default: Fig. 9, ``quadcone_gym.default_params()``)."""
    p = dict(_core.default_params() if params is None else params)
    u0 = hover_inputs(p)
    n = N_STATE + N_INPUTS
    steps = np.array([state_step] * N_STATE + [input_step] * N_INPUTS)
    z = np.tile(np.concatenate([np.zeros(N_STATE), u0]), (2 * n + 1, 1))
    z[np.arange(n), np.arange(n)] += steps
    z[n + np.arange(n), np.arange(n)] -= steps
    f = state_derivative(p, z[:, :N_STATE], z[:, N_STATE:])
    jac = ((f[:n] - f[n:2 * n]) / (2.0 * steps[:, None])).T
    return Linearisation(A=jac[:, :N_STATE], B=jac[:, N_STATE:], u_hover=u0, drift=f[-1], params=p)


def discretise(A: ArrayLike, B: ArrayLike, dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The model held over ``dt`` (zero-order hold): A_d = e^{A dt}, B_d = ∫₀^dt e^{A s} ds B, by the matrix
    exponential of [[A, B], [0, 0]]·dt."""
    from scipy.linalg import expm

    a, b = np.asarray(A, dtype=np.float64), np.asarray(B, dtype=np.float64)
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = a
    block[:n, n:] = b
    e = expm(block * dt)
    return e[:n, :n], e[:n, n:]


def with_motor_lag(A: ArrayLike, B: ArrayLike, tau: float | tuple[float, float]
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The model with first-order motors: the state (x, u_applied − u_hover), 16 + 8 entries, the input the
    commanded rates, A' = [[A, B], [0, −T⁻¹]] and B' = [[0], [T⁻¹]] with T = diag(τ) (each applied rate follows its
    command with its time constant τ > 0 [s]: one for all, or a pair (cone motors', rotor motors') for the 8
    inputs θ̇_1..4, ϖ_1..4)."""
    a, b = np.asarray(A, dtype=np.float64), np.asarray(B, dtype=np.float64)
    tau = _motor_tau(tau)
    n, m = b.shape
    if isinstance(tau, tuple) and m != N_INPUTS:
        raise ValueError(f"motor_tau = {tau!r} is a (cone, rotor) pair, which needs the {N_INPUTS} inputs; B has {m}")
    rate = np.diag(1.0 / np.repeat(tau, m // 2)) if isinstance(tau, tuple) else np.eye(m) / tau
    aa = np.zeros((n + m, n + m))
    aa[:n, :n], aa[:n, n:], aa[n:, n:] = a, b, -rate
    bb = np.zeros((n + m, m))
    bb[n:] = rate
    return aa, bb


def latency_predictor(A: ArrayLike, B: ArrayLike, dt: float, steps_per_control: int, observation_delay: int,
                      action_delay: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The linear model's state at the instant the next command takes effect, from the observed state and the
    commands still to act: x̂ = P x + Σ_j M[j − 1] u_{k−j}, j = 1..J.

    ``A``, ``B``: the continuous model (ẋ = A x + B u, deviations from the hover); ``dt``: the physics step [s];
    ``steps_per_control``: physics steps per control step (T); the delays in physics steps. The observation handed
    over before command k was sensed at physics step T k − d_o and command k acts from physics step T k + d_a on
    (docs/SCENARIO.md), so the D = d_o + d_a physics steps between run on the commands sent before: in the n-th of
    them (n = 0..D−1), command k − j with j = ⌈(D − n)/T⌉. With (A_h, B_h) the model held over one physics step
    (`discretise`), P = A_hᴰ and M[j − 1] = Σ over those n of A_h^{D−1−n} B_h; J = ⌈D/T⌉ (0 without a delay:
    P = I)."""
    for name, value in (("steps_per_control", steps_per_control), ("observation_delay", observation_delay),
                        ("action_delay", action_delay)):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < (
                1 if name == "steps_per_control" else 0):
            raise ValueError(f"{name} = {value!r} is invalid: must be a whole number of physics steps "
                             f"{'>= 1' if name == 'steps_per_control' else '>= 0'}")
    ah, bh = discretise(A, B, dt)
    n_x, n_u = bh.shape
    total, per = int(observation_delay) + int(action_delay), int(steps_per_control)
    m = np.zeros((-(-total // per), n_x, n_u))
    power = np.eye(n_x)  # A_h^{D−1−n}, from n = D − 1 down
    for n in range(total - 1, -1, -1):
        m[-((n - total) // per) - 1] += power @ bh
        power = ah @ power
    return power, m


def _motor_tau(tau: Any) -> float | tuple[float, float]:
    """``tau`` as a motor time constant [s], or a (cone motors', rotor motors') pair of them; ValueError naming it
    unless it is a finite number > 0 or a pair of such."""
    def valid(t: Any) -> bool:
        return not isinstance(t, (bool, np.bool_)) and isinstance(t, (int, float, np.integer, np.floating)) and bool(
            math.isfinite(t) and t > 0)
    if isinstance(tau, (tuple, list)) and len(tau) == 2 and all(valid(t) for t in tau):
        return float(tau[0]), float(tau[1])
    if not valid(tau):
        raise ValueError(f"motor_tau = {tau!r} is invalid: must be a time constant > 0 s, or a (cone, rotor) pair "
                         f"of them (None: ideal motors)")
    return float(tau)


def bryson_weights(state_scales: ArrayLike = STATE_SCALES,
                   input_scales: ArrayLike = INPUT_SCALES) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Q = diag(1/x_max²) and R = diag(1/u_max²) (Bryson's rule) from the largest acceptable excursions."""
    xs, us = np.asarray(state_scales, dtype=np.float64), np.asarray(input_scales, dtype=np.float64)
    if xs.shape != (N_STATE,) or us.shape != (N_INPUTS,) or not (np.all(xs > 0) and np.all(us > 0)):
        raise ValueError(f"state_scales and input_scales must be {N_STATE} and {N_INPUTS} positive numbers, got "
                         f"{xs.tolist()} and {us.tolist()}")
    return np.diag(1.0 / xs**2), np.diag(1.0 / us**2)


def lqr_gain(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, dt: float | None = None) -> NDArray[np.float64]:
    """The LQR gain K (8, 16), u − u_hover = −K x: of the continuous model (``dt=None``, K = R⁻¹BᵀP with P from
    ``scipy.linalg.solve_continuous_are``) or of the model held over ``dt`` (`discretise`, then
    K = (R + B_dᵀPB_d)⁻¹B_dᵀPA_d with P from ``solve_discrete_are``)."""
    from scipy.linalg import solve_continuous_are

    a, b, q, r = (np.asarray(m, dtype=np.float64) for m in (A, B, Q, R))
    if dt is None:
        p = solve_continuous_are(a, b, q, r)
        return np.asarray(np.linalg.solve(r, b.T @ p))
    return discrete_lqr_gain(*discretise(a, b, dt), q, r)


def controllability_rank(A: ArrayLike, B: ArrayLike, scales: tuple[ArrayLike, ArrayLike] | None = None,
                         tol: float = 1e-9) -> int:
    """Rank of the controllability matrix [B, AB, …, A^{n−1}B] of the model scaled by the state and input
    excursions (``scales``, default `STATE_SCALES`, `INPUT_SCALES`) and with A normalised to unit norm, which keeps
    its columns comparable; singular values below ``tol`` times the largest count as zero."""
    xs, us = (STATE_SCALES, INPUT_SCALES) if scales is None else scales
    tx, tu = np.diag(np.asarray(xs, dtype=np.float64)), np.diag(np.asarray(us, dtype=np.float64))
    a = np.linalg.solve(tx, np.asarray(A, dtype=np.float64) @ tx)
    b = np.linalg.solve(tx, np.asarray(B, dtype=np.float64) @ tu)
    a = a / max(float(np.linalg.norm(a, 2)), 1e-300)
    blocks = [b]
    for _ in range(len(a) - 1):
        blocks.append(a @ blocks[-1])
    sv = np.linalg.svd(np.hstack(blocks), compute_uv=False)
    return int(np.sum(sv > tol * sv[0]))


@dataclass(frozen=True)
class Design:
    """An LQR design: the linearisation, the weights and the gain (for the control step ``dt``; None:
    continuous); with ``motor_tau``, of the model with first-order motors (`with_motor_lag`), K (8, 24)."""

    linearisation: Linearisation
    Q: NDArray[np.float64]
    R: NDArray[np.float64]
    K: NDArray[np.float64]
    dt: float | None
    motor_tau: float | tuple[float, float] | None = None
    #: Bryson's scale of the position error's integral [m·s] (None: no integral action; else K has 3 more
    #: columns, the integral's, and the design is the discrete one of `with_position_integral`).
    integral: float | None = None

    def model(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The continuous model the gain is designed on: (A, B) of the linearisation, or with ``motor_tau`` those of
        `with_motor_lag`, (24, 24) and (24, 8)."""
        lin = self.linearisation
        return (lin.A, lin.B) if self.motor_tau is None else with_motor_lag(lin.A, lin.B, self.motor_tau)


def design(params: Mapping[str, Any] | None = None, dt: float | None = None, state_scales: ArrayLike = STATE_SCALES,
           input_scales: ArrayLike = INPUT_SCALES, motor_tau: float | tuple[float, float] | None = None,
           integral: float | None = None) -> Design:
    """`linearise` the vehicle ``params`` (default Fig. 9's), weigh by Bryson's rule and solve for the gain. With
    ``motor_tau`` [s] (one time constant, or a (cone, rotor) pair), of the model with first-order motors
    (`with_motor_lag`), the applied rates unweighted (they are costed through the states they move). With
    ``integral`` [m·s], of the discrete model augmented by the position error's integral
    (`with_position_integral`), weighed by Bryson's rule with that largest acceptable integral."""
    return _designed(linearise(params), dt, state_scales, input_scales, motor_tau,
                     None if integral is None else _integral(integral))


def _designed(lin: Linearisation, dt: float | None, state_scales: ArrayLike, input_scales: ArrayLike,
              motor_tau: float | tuple[float, float] | None, integral: float | None = None) -> Design:
    q, r = bryson_weights(state_scales, input_scales)
    if motor_tau is None:
        a, b = lin.A, lin.B
    else:
        a, b = with_motor_lag(lin.A, lin.B, motor_tau)
        q = np.pad(q, (0, N_INPUTS))
        motor_tau = _motor_tau(motor_tau)
    if integral is None:
        return Design(linearisation=lin, Q=q, R=r, K=lqr_gain(a, b, q, r, dt), dt=dt, motor_tau=motor_tau)
    if dt is None:
        raise ValueError("integral action needs the discrete design: give dt")
    ai, bi = with_position_integral(a, b, dt)
    qi = np.pad(q, (0, 3))
    qi[-3:, -3:] = np.eye(3) / _integral(integral) ** 2
    return Design(linearisation=lin, Q=qi, R=r, K=discrete_lqr_gain(ai, bi, qi, r), dt=dt, motor_tau=motor_tau,
                  integral=float(integral))


def with_position_integral(A: ArrayLike, B: ArrayLike, dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The continuous model (A, B) held over ``dt`` (`discretise`) and augmented by the integral of the position
    error, z_{k+1} = z_k + dt·p_k (3 entries, last): A_i = [[A_d, 0], [dt·C, I]], B_i = [[B_d], [0]], C picking the
    position (the state's first 3 entries)."""
    ad, bd = discretise(A, B, dt)
    n, m = bd.shape
    ai = np.eye(n + 3)
    ai[:n, :n] = ad
    ai[n:, POS] = dt * np.eye(3)
    return ai, np.vstack([bd, np.zeros((3, m))])


def discrete_lqr_gain(Ad: ArrayLike, Bd: ArrayLike, Q: ArrayLike, R: ArrayLike) -> NDArray[np.float64]:
    """The gain K = (R + B_dᵀPB_d)⁻¹B_dᵀPA_d of a discrete model, P from ``scipy.linalg.solve_discrete_are``."""
    from scipy.linalg import solve_discrete_are

    ad, bd, q, r = (np.asarray(m, dtype=np.float64) for m in (Ad, Bd, Q, R))
    p = solve_discrete_are(ad, bd, q, r)
    return np.asarray(np.linalg.solve(r + bd.T @ p @ bd, bd.T @ p @ ad))


def _integral(scale: Any) -> float:
    """``integral`` as Bryson's largest acceptable integral of the position error [m·s]; ValueError naming it unless
    it is a finite number > 0."""
    if isinstance(scale, (bool, np.bool_)) or not isinstance(scale, (int, float, np.integer, np.floating)) or not (
            math.isfinite(scale) and scale > 0):
        raise ValueError(f"integral = {scale!r} is invalid: must be an integral of the position error > 0 m·s "
                         f"(None: no integral action)")
    return float(scale)


def _block(layout: dict[str, tuple[int, int]], name: str, length: int) -> slice:
    start, n = layout[name]
    if n != length:
        raise ValueError(f"the observation block {name!r} has {n} entries; LQRPolicy reads {length}")
    return slice(start, start + n)


@dataclass(frozen=True)
class _Plan:
    """What `LQRPolicy` keeps per env core: the observation's blocks, the linearisation, the gain of a fixed
    design, the hover's inputs and the action scales."""

    position: slice
    velocity: slice
    rotation: slice
    body_rates: slice
    sin_cones: slice
    cos_cones: slice
    failed: slice
    linearisation: Linearisation
    #: The gain of the design for ``motor_tau`` (None with ``motor_tau="known"``: a gain per env's motors).
    K: NDArray[np.float64] | None
    rotor_rate_max: float
    #: The 8 motors' rate maxima (the cone motors', then the rotor motors').
    rate_max: NDArray[np.float64]
    #: The control step and the physics step [s], and the physics steps per control step.
    control_dt: float
    dt: float
    steps_per_control: int
    #: The tracking task's reference velocity (None: the hover's target is at rest).
    reference_velocity: slice | None = None
    #: With a design for the motor lag: the measured cone and rotor rates.
    motor_rates: tuple[slice, slice] | None = None

    @property
    def u_hover(self) -> NDArray[np.float64]:
        return self.linearisation.u_hover


#: A loop's key: the motors' time constants designed for (None: ideal, or the fixed ``motor_tau``) and the
#: observation and actuation delays predicted across (None: no prediction).
_LoopKey = tuple[tuple[float, float] | None, tuple[int, int] | None]


class LQRPolicy:
    """The LQR of the hover (`design`) as a policy: ``batch(obs, envs)`` (the runner's batched call) and
    ``policy(obs, env)`` (one env).

    State from the observation: the position error and the velocity as they are; the attitude as the rotation
    vector of the observed rotation matrix (`rotation_log`; the LQR holds the body level at yaw 0); the body rates;
    the cone angles as atan2(sin θ_i, cos θ_i) − θ_i,hover, wrapped to (−π, π]. Each block is found by name in the
    env's observation layout (``_core.observation_layout()``), so v0's and v1's observations, with or without an
    action history, are read alike. The motor-rate blocks are not read: the design's motors are ideal.

    Command: u = u_hover − K x, then each arm's pair is put into the admissible region of eq. 37 (normal mode):
    ϖ_i ∈ [0, ϖ_max], then θ̇_i ∈ [−ϖ_i/10, ϖ_i/10]. Action: the inverse of the env's mapping of a healthy arm
    (θ̇_i = a_i·ϖ_max/10, ϖ_i = (a_{4+i} + 1)/2·ϖ_max; ``rotor_rate_max`` of the env), a_i = 10 θ̇_i/ϖ_max and
    a_{4+i} = 2ϖ_i/ϖ_max − 1, both in [−1, 1]. Since the commanded pair already satisfies ϖ_i ≥ 10|θ̇_i|, the
    env's own clipping into eq. 37 leaves it as it is (up to the float32 rounding of the action): the rates the
    LQR asks for are the rates applied.

    The model: the env's vehicle as the env states it (``params``: φ, g, the rate limits), with the parameters a
    controller cannot measure (`MODEL_PARAMETERS`: mass, body inertia, k_f, k_m, arm length) at their nominal
    values of Fig. 9 (``quadcone_gym.default_params()``), as a controller built for the nominal vehicle has them;
    ``known_model=True`` takes those from the env too. The gain is the discrete one at the env's control step
    (``control_dt``, zero-order hold), with Bryson's weights of ``state_scales`` and ``input_scales``.

    ``motor_tau`` [s] designs for motors of that time constant, or of a (cone motors', rotor motors') pair
    (`with_motor_lag`; None, the default: ideal motors), the applied rates read from the observation's motor rates
    (``cone_rates`` times ``cone_rate_max``, ``rotor_rates`` times ``rotor_rate_max``: measured on v1, the applied
    ones on v0). ``motor_tau="known"`` designs for each env's own time constants of its episode
    (``info["scenario"]``'s ``cone_motor_tau`` and ``rotor_motor_tau``, read from the env, a motor without lag
    designed as one of a physics step), as for motors whose time constants were measured; a gain per distinct
    pair. On the tracking task the velocity is the error to the reference's (``reference_velocity``).

    ``predict_latency=True`` predicts the state across each env's loop latency (`latency_predictor`): the delays
    are each env's own for its episode (``info["scenario"]``'s ``observation_delay`` and ``action_delay``, read
    from the env), as for a setup whose latency was measured, and the commands still to act are the controller's
    own, remembered from its calls of ``batch`` (one per control step of the env). An env's memory starts over
    with the hover's commands, as the env's command line does, when its episode is at its first step.

    ``integral`` [m·s] adds integral action on the position error (`with_position_integral`, Bryson's largest
    acceptable integral): the controller sums the (predicted) position error of each control step, per env, from
    the first step of its episode. It takes out the steady offset of a vehicle heavier or weaker than the
    nominal one.

    Refused (ValueError naming the setting, its value and what is allowed): the landing task (``task``), and an
    env in which a rotor motor can fail (``mode`` other than ``"healthy"`` unless ``failed_rotors`` is
    ``"none"`` or ``"random"`` with all of ``fault_pattern_weights`` on the family ``"none"``); an observation that
    reports a failed rotor motor, should one occur, is refused too.
    """

    def __init__(self, known_model: bool = False, state_scales: ArrayLike = STATE_SCALES,
                 input_scales: ArrayLike = INPUT_SCALES, motor_tau: float | tuple[float, float] | str | None = None,
                 predict_latency: bool = False, integral: float | None = None) -> None:
        for name, flag in (("known_model", known_model), ("predict_latency", predict_latency)):
            if not isinstance(flag, (bool, np.bool_)):
                raise TypeError(f"{name} must be a bool, got {flag!r}")
        bryson_weights(state_scales, input_scales)  # checks them
        if isinstance(motor_tau, str) and motor_tau != "known":
            raise ValueError(f"motor_tau = {motor_tau!r} is invalid: must be a time constant > 0 s, a (cone, rotor) "
                             f"pair of them, 'known' (each env's own) or None (ideal motors)")
        self.motor_tau: float | tuple[float, float] | str | None = (
            motor_tau if motor_tau is None or isinstance(motor_tau, str) else _motor_tau(motor_tau))
        self.known_model = bool(known_model)
        self.predict_latency = bool(predict_latency)
        self.integral = None if integral is None else _integral(integral)
        self.state_scales = np.array(state_scales, dtype=np.float64)
        self.input_scales = np.array(input_scales, dtype=np.float64)
        self._designs: dict[tuple[Any, ...], Design] = {}
        self._core: Any = None
        self._plan: _Plan | None = None
        self._loops: dict[_LoopKey, tuple[NDArray[np.float64], NDArray[np.float64] | None,
                                          NDArray[np.float64] | None]] = {}
        #: Per env, the last commands sent (deviations from the hover's), newest first, and the position error's
        #: integral.
        self._sent = np.zeros((0, 0, N_INPUTS))
        self._integral = np.zeros((0, 3))

    def design_params(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """The vehicle the LQR is designed on, from an env's ``params`` (see the class's docstring)."""
        p = dict(params)
        if not self.known_model:
            nominal = _core.default_params()
            p.update({k: nominal[k] for k in MODEL_PARAMETERS})
        return p

    def design_for(self, params: Mapping[str, Any], dt: float,
                   motor_tau: float | tuple[float, float] | None = None) -> Design:
        """The design for an env of ``params``, control step ``dt`` and the policy's ``motor_tau`` (with
        ``motor_tau="known"``: the one given here), computed once per distinct set."""
        tau = motor_tau if self.motor_tau == "known" else self.motor_tau
        assert not isinstance(tau, str)
        p = self.design_params(params)
        key = (tuple(sorted((k, tuple(v) if isinstance(v, (list, tuple)) else v) for k, v in p.items())), dt, tau)
        if key not in self._designs:
            base = next((d for d in self._designs.values() if d.linearisation.params == p), None)
            lin = linearise(p) if base is None else base.linearisation
            self._designs[key] = _designed(lin, dt, self.state_scales, self.input_scales, tau, self.integral)
        return self._designs[key]

    def _plan_for(self, core: Any) -> _Plan:
        if core is self._core and self._plan is not None:
            return self._plan
        cfg = core.config()
        check_flyable(cfg)
        layout = {name: (int(start), int(n)) for name, start, n, *_ in core.observation_layout()}
        missing = [b for b in ("position_error", "velocity", "rotation", "body_rates", "sin_cone_angles",
                               "cos_cone_angles", "rotor_failed") if b not in layout]
        if missing:
            raise ValueError(f"the env's observation has no block {', '.join(map(repr, missing))}; LQRPolicy reads "
                             f"the hover observation of QuadCone-v0 or QuadCone-v1 (observation='v0' or 'v1')")
        params = core.params()
        motors = None if self.motor_tau is None else (_block(layout, "cone_rates", 4), _block(layout, "rotor_rates", 4))
        control_dt, dt = float(core.control_dt), float(cfg["dt"])
        d = self.design_for(params, control_dt)
        start, n = layout["rotor_failed"]
        plan = _Plan(position=_block(layout, "position_error", 3), velocity=_block(layout, "velocity", 3),
                     rotation=_block(layout, "rotation", 9), body_rates=_block(layout, "body_rates", 3),
                     sin_cones=_block(layout, "sin_cone_angles", 4), cos_cones=_block(layout, "cos_cone_angles", 4),
                     failed=slice(start, start + n), linearisation=d.linearisation,
                     K=None if self.motor_tau == "known" else d.K, rotor_rate_max=float(params["rotor_rate_max"]),
                     rate_max=np.array([params["cone_rate_max"]] * 4 + [params["rotor_rate_max"]] * 4),
                     control_dt=control_dt, dt=dt, steps_per_control=int(round(control_dt / dt)),
                     reference_velocity=_block(layout, "reference_velocity", 3)
                     if "reference_velocity" in layout else None,
                     motor_rates=motors)
        self._core, self._plan, self._loops = core, plan, {}
        self._sent = np.zeros((int(core.num_envs), 0, N_INPUTS))
        self._integral = np.zeros((int(core.num_envs), 3))
        return plan

    def state(self, obs: ArrayLike, envs: Any, predicted: bool = False) -> NDArray[np.float64]:
        """The LQR's state (K, 16), or (K, 24) with the applied motor rates' deviations from the hover's for a
        design with ``motor_tau``, from a batch of observations (K, n) of ``envs`` (an env or a vector env): as
        observed, or with ``predicted`` and ``predict_latency``, as predicted for the instant the next command
        acts (from the memory of sent commands as it is)."""
        if predicted:
            return self._command(obs, envs)[1]
        plan = self._plan_for(_core_of(envs))
        return _state(plan, np.atleast_2d(np.asarray(obs, dtype=np.float64)))

    def rates(self, obs: ArrayLike, envs: Any) -> NDArray[np.float64]:
        """The motor rates (K, 8) the LQR commands, θ̇_1..4 then ϖ_1..4 [rad/s], inside eq. 37's normal mode (with
        the memory of ``predict_latency`` and ``integral`` as it is: `batch` is the control step that adds to it)."""
        return self._command(obs, envs)[0]

    def _stateful(self) -> bool:
        return self.motor_tau == "known" or self.predict_latency or self.integral is not None

    def _command(self, obs: ArrayLike, envs: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The rates (`rates`) and the state they answer (predicted across the latency)."""
        core = _core_of(envs)
        plan = self._plan_for(core)
        o = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        failed = np.flatnonzero((o[:, plan.failed] > 0.5).any(axis=1))
        if len(failed):
            raise ValueError(f"observation row {int(failed[0])} reports a failed rotor motor (rotor_failed = "
                             f"{o[failed[0], plan.failed].tolist()}); LQRPolicy flies healthy rotor motors only")
        x = _state(plan, o)
        if plan.K is not None and not self._stateful():
            u = plan.u_hover - x @ plan.K.T
        else:
            u = np.empty((len(o), N_INPUTS))
            for key, rows in self._loop_rows(plan, core, len(o)):
                k, p, m = self._loop(plan, key)
                if p is not None and m is not None:
                    x[rows] = x[rows] @ p.T + np.einsum("kju,jnu->kn", self._sent[rows, :len(m)], m)
                n = x.shape[1]
                u[rows] = plan.u_hover - x[rows] @ k[:, :n].T
                if self.integral is not None:
                    u[rows] -= self._integral[rows] @ k[:, n:].T
        w = np.clip(u[:, 4:], 0.0, plan.rotor_rate_max)
        c = np.clip(u[:, :4], -w / 10.0, w / 10.0)
        return np.concatenate([c, w], axis=1), x

    def _loop_rows(self, plan: _Plan, core: Any, n: int) -> list[tuple[_LoopKey, NDArray[np.intp]]]:
        """The envs' rows grouped by their loop (`_LoopKey`), from each env's draws of its episode; the memory of
        an env at the first step of its episode (sent commands, integral) is cleared first."""
        if n != core.num_envs:
            raise ValueError(f"motor_tau='known', predict_latency and integral read one observation per env: got {n} "
                             f"for {core.num_envs} envs")
        starting = core.details()["elapsed_steps"] == 0
        self._sent[starting] = 0.0
        self._integral[starting] = 0.0
        draws = core.scenarios(np.ones(n, dtype=bool))
        cols: list[NDArray[np.float64]] = [np.zeros(n)]
        if self.motor_tau == "known":
            cols += [np.maximum(np.asarray(draws[f"{kind}_motor_tau"], dtype=np.float64), plan.dt)
                     for kind in ("cone", "rotor")]
        if self.predict_latency:
            cols += [np.asarray(draws[f"{kind}_delay"], dtype=np.float64) for kind in ("observation", "action")]
        table = np.stack(cols, axis=1)
        out = []
        for values in np.unique(table, axis=0):
            rows = np.flatnonzero((table == values).all(axis=1))
            v = [float(t) for t in values[1:]]
            tau = (v[0], v[1]) if self.motor_tau == "known" else None
            delays = (int(v[-2]), int(v[-1])) if self.predict_latency else None
            out.append(((tau, delays), rows))
        return out

    def _loop(self, plan: _Plan, key: _LoopKey) -> tuple[NDArray[np.float64], NDArray[np.float64] | None,
                                                           NDArray[np.float64] | None]:
        """The gain for the key's motors and, with its delays, the `latency_predictor` on that design's model; the
        memory of sent commands grows to the predictor's length."""
        if key not in self._loops:
            tau, delays = key
            d = self.design_for(plan.linearisation.params, plan.control_dt, tau) if tau is not None else None
            k = plan.K if d is None else d.K
            assert k is not None
            p = m = None
            if delays is not None:
                model = d.model() if d is not None else self.design_for(plan.linearisation.params,
                                                                        plan.control_dt).model()
                p, m = latency_predictor(*model, plan.dt, plan.steps_per_control, *delays)
                if self._sent.shape[1] < len(m):
                    grown = np.zeros((len(self._sent), len(m), N_INPUTS))
                    grown[:, :self._sent.shape[1]] = self._sent
                    self._sent = grown
            self._loops[key] = (k, p, m)
        return self._loops[key]

    def batch(self, obs: NDArray[np.float32], envs: Any) -> NDArray[np.float32]:
        plan = self._plan_for(_core_of(envs))
        u, x = self._command(obs, envs)
        if self.predict_latency and self._sent.shape[1]:
            self._sent = np.roll(self._sent, 1, axis=1)
            self._sent[:, 0] = u - plan.u_hover
        if self.integral is not None:
            self._integral += plan.control_dt * x[:, POS]
        a = np.concatenate([10.0 * u[:, :4] / plan.rotor_rate_max, 2.0 * u[:, 4:] / plan.rotor_rate_max - 1.0], axis=1)
        return np.clip(a, -1.0, 1.0).astype(np.float32)

    def __call__(self, obs: NDArray[np.float32], env: gym.Env[Any, Any]) -> NDArray[np.float32]:
        return self.batch(np.asarray(obs)[None, :], env)[0]


def _core_of(envs: Any) -> Any:
    core = getattr(getattr(envs, "unwrapped", envs), "_core", None)
    if core is None:
        raise TypeError(f"LQRPolicy flies a quadcone_gym env or vector env, got {type(envs).__name__}")
    return core


def _state(plan: _Plan, o: NDArray[np.float64]) -> NDArray[np.float64]:
    x = np.empty((len(o), N_STATE + (N_INPUTS if plan.motor_rates is not None else 0)))
    x[:, POS] = o[:, plan.position]
    x[:, VEL] = o[:, plan.velocity]
    if plan.reference_velocity is not None:
        x[:, VEL] -= o[:, plan.reference_velocity]
    if plan.motor_rates is not None:
        cones, rotors = plan.motor_rates
        x[:, N_STATE:] = np.concatenate([o[:, cones], o[:, rotors]], axis=1) * plan.rate_max - plan.u_hover
    x[:, ATT] = rotation_log(o[:, plan.rotation].reshape(-1, 3, 3))
    x[:, RATES] = o[:, plan.body_rates]
    theta = np.arctan2(o[:, plan.sin_cones], o[:, plan.cos_cones]) - HOVER_CONE_ANGLES
    x[:, CONES] = np.remainder(theta + math.pi, 2.0 * math.pi) - math.pi
    return x


def check_flyable(config: Mapping[str, Any]) -> None:
    """Refuses (ValueError naming the setting, its value and what is allowed) an env configuration the LQR cannot
    fly: the landing task, or one in which a rotor motor can fail."""
    task = config.get("task", "hover")
    if task not in ("hover", "track"):
        raise ValueError(f"task = {task!r} is not flown by LQRPolicy: it holds a hover or follows a reference "
                         f"(task='hover' or 'track': QuadCone-v0, QuadCone-v1, QuadConeTrack-v1), not a landing")
    mode = config.get("mode", "healthy")
    if mode == "healthy":
        return
    failed = config.get("failed_rotors")
    weights = config.get("fault_pattern_weights")
    families = list(_core.FAULT_PATTERNS)
    no_fault = failed == "none" or (isinstance(failed, (list, tuple)) and len(failed) == 0) or (
        failed == "random" and weights is not None and all(w == 0 for f, w in zip(families, weights, strict=True)
                                                           if f != "none"))
    if not no_fault:
        raise ValueError(f"mode = {mode!r} with failed_rotors = {failed!r} and fault_pattern_weights = {weights!r} "
                         f"can fail a rotor motor, which LQRPolicy cannot fly: it needs mode='healthy', or "
                         f"failed_rotors='none', or failed_rotors='random' with all weight on the family 'none' "
                         f"(quadcone_gym.scenarios.pattern('none'))")
