//! The vehicle's fixed geometry: the elementary rotations, the cone and rotor frames, the arms and the
//! constant inertias, precomputed once in [`Model`], and the rotor axes at given cone angles.
//!
//! # Frames and conventions
//! - World frame: Z up. Body frame F_B: X_B along arm 1, Y_B along arm 2, arms counter-clockwise.
//! - Cone frame A_i = R_Z(−π + iπ/2)·R_X(−φ) and rotor frame R_i = A_i·R_Z(s_i θ_i)·R_X(φ) (eq. 6),
//!   s_i = (−1)^i.

use nalgebra::{Matrix3, Vector3};

use super::state::{State, CONE_ANGLE, CONE_RATE};
use crate::params::{Error, Params};

/// Elementary rotation about X (eq. 3).
pub fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Elementary rotation about Z (eq. 5).
pub fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// The tip of arm index k (0-based) in F_B for arms of length `arm_length`: r_i = L·(cos((i−1)π/2),
/// sin((i−1)π/2), 0), arms counter-clockwise from X_B (the thrust point of [`Model::arm_tip`]).
pub fn arm_tip_at(arm_length: f64, k: usize) -> Vector3<f64> {
    let angle = k as f64 * std::f64::consts::FRAC_PI_2;
    arm_length * Vector3::new(angle.cos(), angle.sin(), 0.0)
}

/// Arm i's sign s_i = (−1)^i, i = 1..4.
pub fn arm_sign(i: usize) -> f64 {
    if i.is_multiple_of(2) {
        1.0
    } else {
        -1.0
    }
}

/// Fixed geometry of one arm.
#[derive(Debug, Clone, Copy)]
pub(super) struct Arm {
    /// s_i = (−1)^i.
    pub(super) s: f64,
    /// Thrust point r_i in F_B [m].
    r: Vector3<f64>,
    /// Cone axis Z_Ci in F_B.
    pub(super) axis: Vector3<f64>,
    /// The rotor axis as z = z_sin·sin θ + z_cos·cos θ + z_const: the columns of A_i scaled by
    /// s_i sin φ, −sin φ and cos φ (eq. 6 with sin(s_i θ) = s_i sin θ).
    z_sin: Vector3<f64>,
    z_cos: Vector3<f64>,
    z_const: Vector3<f64>,
}

/// The arms' fixed geometry as arrays over the four arms, component first (`r[c][k]` is component c
/// of arm k), for the derivative's per-arm loop.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct ArmArrays {
    pub(super) s: [f64; 4],
    pub(super) r: [[f64; 4]; 3],
    pub(super) axis: [[f64; 4]; 3],
}

/// Precomputed model of one vehicle: parameters plus the geometry derived from them.
#[derive(Debug, Clone)]
pub struct Model {
    pub(super) params: Params,
    pub(super) arms: [Arm; 4],
    pub(super) arm_arrays: ArmArrays,
    /// Body inertia I_B.
    pub(super) body_inertia: Matrix3<f64>,
    /// Σ I_Ci.
    pub(super) cone_inertias: [Matrix3<f64>; 4],
    /// I_B + Σ I_Ci + 4 I_R,transverse·1, the part of the assembly's inertia that does not turn with
    /// the rotor axes, as (xx, yy, zz, xy, xz, yz).
    pub(super) inertia_const: [f64; 6],
    pub(super) cos_phi: f64,
}

impl Model {
    /// Builds the model after validating the parameters.
    pub fn new(params: Params) -> Result<Self, Error> {
        params.validate()?;
        let phi = params.phi;
        let ct = params.cone_inertia_transverse;
        let ca = params.cone_inertia_axial;
        let mut arms = [Arm {
            s: 0.0,
            r: Vector3::zeros(),
            axis: Vector3::z(),
            z_sin: Vector3::zeros(),
            z_cos: Vector3::zeros(),
            z_const: Vector3::z(),
        }; 4];
        let mut cone_inertias = [Matrix3::zeros(); 4];
        let body_inertia = Matrix3::from_diagonal(&Vector3::from(params.body_inertia));
        let mut inertia_fixed = body_inertia;
        for (k, arm) in arms.iter_mut().enumerate() {
            let i = k + 1;
            let cone_frame = rot_z(-std::f64::consts::PI + i as f64 * std::f64::consts::FRAC_PI_2) * rot_x(-phi);
            let axis = cone_frame.column(2).into_owned();
            let s = arm_sign(i);
            *arm = Arm {
                s,
                r: arm_tip_at(params.arm_length, k),
                axis,
                z_sin: cone_frame.column(0) * (s * phi.sin()),
                z_cos: cone_frame.column(1) * -phi.sin(),
                z_const: axis * phi.cos(),
            };
            // Axisymmetric inertia about the cone axis, expressed in F_B: A_i I_C A_iᵀ.
            cone_inertias[k] = Matrix3::identity() * ct + axis * axis.transpose() * (ca - ct);
            inertia_fixed += cone_inertias[k];
        }
        let rt4 = 4.0 * params.rotor_inertia_transverse;
        let f = &inertia_fixed;
        let inertia_const = [
            f[(0, 0)] + rt4,
            f[(1, 1)] + rt4,
            f[(2, 2)] + rt4,
            f[(0, 1)],
            f[(0, 2)],
            f[(1, 2)],
        ];
        let mut arm_arrays = ArmArrays::default();
        for (k, arm) in arms.iter().enumerate() {
            arm_arrays.s[k] = arm.s;
            for c in 0..3 {
                arm_arrays.r[c][k] = arm.r[c];
                arm_arrays.axis[c][k] = arm.axis[c];
            }
        }
        Ok(Model {
            params,
            arms,
            arm_arrays,
            inertia_const,
            body_inertia,
            cone_inertias,
            cos_phi: phi.cos(),
        })
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Rotor axis Z_Ri in F_B for arm index k (0-based) at cone angle θ:
    /// A_i·R_Z(s_i θ)·R_X(φ)·e_z = A_i·(sin φ sin(s_i θ), −sin φ cos(s_i θ), cos φ).
    #[inline]
    pub fn rotor_axis(&self, k: usize, theta: f64) -> Vector3<f64> {
        let (sin, cos) = theta.sin_cos();
        self.rotor_axis_trig(k, sin, cos)
    }

    /// [`Model::rotor_axis`] from sin θ and cos θ.
    #[inline]
    pub(super) fn rotor_axis_trig(&self, k: usize, sin: f64, cos: f64) -> Vector3<f64> {
        let arm = &self.arms[k];
        arm.z_sin * sin + arm.z_cos * cos + arm.z_const
    }

    /// Cone axis Z_Ci in F_B for arm index k (0-based).
    pub fn cone_axis(&self, k: usize) -> Vector3<f64> {
        self.arms[k].axis
    }

    /// Thrust point r_i in F_B for arm index k (0-based).
    pub fn arm_tip(&self, k: usize) -> Vector3<f64> {
        self.arms[k].r
    }

    /// The four rotor axes Z_Ri in F_B at a state's cone angles.
    #[inline]
    pub fn rotor_axes(&self, y: &State) -> [Vector3<f64>; 4] {
        std::array::from_fn(|k| self.rotor_axis(k, y[CONE_ANGLE + k]))
    }

    /// The four rotor axes Z_Ri in F_B at the cone angles whose sin and cos `t` holds.
    #[inline]
    pub(super) fn rotor_axes_trig(&self, t: &ConeTrig) -> [Vector3<f64>; 4] {
        std::array::from_fn(|k| self.rotor_axis_trig(k, t.sin[k], t.cos[k]))
    }
}

/// sin and cos of the four cone angles θ_i, and of the half-step increment θ̇_i·h/2, for cone angles
/// that move at constant rates.
#[derive(Debug, Clone, Copy)]
pub(super) struct ConeTrig {
    sin: [f64; 4],
    cos: [f64; 4],
    step_sin: [f64; 4],
    step_cos: [f64; 4],
}

impl ConeTrig {
    #[inline]
    pub(super) fn new(y: &State, half: f64) -> Self {
        let mut t = ConeTrig {
            sin: [0.0; 4],
            cos: [0.0; 4],
            step_sin: [0.0; 4],
            step_cos: [0.0; 4],
        };
        for k in 0..4 {
            (t.sin[k], t.cos[k]) = y[CONE_ANGLE + k].sin_cos();
            (t.step_sin[k], t.step_cos[k]) = (half * y[CONE_RATE + k]).sin_cos();
        }
        t
    }

    /// θ_i ← θ_i + θ̇_i·h/2: sin(a + b) = sin a cos b + cos a sin b, cos(a + b) = cos a cos b − sin a sin b.
    #[inline]
    pub(super) fn advance(&mut self) {
        for k in 0..4 {
            let (s, c) = (self.sin[k], self.cos[k]);
            self.sin[k] = s * self.step_cos[k] + c * self.step_sin[k];
            self.cos[k] = c * self.step_cos[k] - s * self.step_sin[k];
        }
    }
}
