//! The state vector and the motor inputs: their layout, the rest state, and the attitude read from a
//! state.
//!
//! # State layout
//! A state is `[f64; STATE_LEN]`: position (3, world, m), velocity (3, world, m/s), attitude quaternion
//! body→world (w, x, y, z), body rates p, q, r (3, F_B, rad/s), cone angles θ_1..4 (rad), applied cone
//! rates θ̇_1..4 (rad/s) and applied rotor rates ϖ_1..4 (rad/s).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Number of f64 in one vehicle's state.
pub const STATE_LEN: usize = 25;
/// Number of motor inputs: θ̇_1..4 then ϖ_1..4 (paper order, Fig. 7).
pub const N_INPUTS: usize = 8;

pub const POS: usize = 0;
pub const VEL: usize = 3;
pub const QUAT: usize = 6;
pub const RATES: usize = 10;
pub const CONE_ANGLE: usize = 13;
pub const CONE_RATE: usize = 17;
pub const ROTOR_RATE: usize = 21;

/// One vehicle's state vector.
pub type State = [f64; STATE_LEN];
/// Motor-rate commands: θ̇_1..4 then ϖ_1..4 [rad/s].
pub type Inputs = [f64; N_INPUTS];

/// The state at rest at the origin, level, cone angles zero, motors stopped.
pub fn rest_state() -> State {
    let mut s = [0.0; STATE_LEN];
    s[QUAT] = 1.0;
    s
}

#[inline]
pub(super) fn v3(s: &[f64], i: usize) -> Vector3<f64> {
    Vector3::new(s[i], s[i + 1], s[i + 2])
}

#[inline]
pub(super) fn put3(s: &mut [f64], i: usize, v: &Vector3<f64>) {
    s[i] = v.x;
    s[i + 1] = v.y;
    s[i + 2] = v.z;
}

/// Renormalises the attitude quaternion in place (scaled first, so huge components do not overflow).
#[inline]
pub fn normalize_quaternion(y: &mut State) {
    let m = y[QUAT..QUAT + 4].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if !(m > 0.0 && m.is_finite()) {
        return;
    }
    let q = [y[QUAT] / m, y[QUAT + 1] / m, y[QUAT + 2] / m, y[QUAT + 3] / m];
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    for i in 0..4 {
        y[QUAT + i] = q[i] / n;
    }
}

/// Attitude (body→world) of a state, normalised.
#[inline]
pub fn attitude(y: &State) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(y[QUAT], y[QUAT + 1], y[QUAT + 2], y[QUAT + 3]))
}

/// Roll, pitch, yaw (φ, θ, ψ) of eq. 17: R = R_Z(ψ)·R_Y(θ)·R_X(φ) [rad].
pub fn euler_angles(y: &State) -> [f64; 3] {
    let (r, p, yaw) = attitude(y).euler_angles();
    [r, p, yaw]
}

/// Whether every entry of the state is finite.
#[inline]
pub fn is_finite(y: &State) -> bool {
    y.iter().all(|v| v.is_finite())
}
