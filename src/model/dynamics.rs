//! The Newton-Euler dynamics: thrust and drag of each arm, the angular momentum of the assembly and the
//! state's time derivative under motor commands and an external force and moment.
//!
//! # Thrust and drag
//! - Propeller spin relative to the body in its own positive sense (eq. 25-26):
//!   Ω_i = θ̇_i cos φ + ϖ_i. Thrust T_i = k_f Ω_i |Ω_i| along +Z_Ri at the arm tip (eq. 21, Prop. 2);
//!   drag moment −k_m Ω_i |Ω_i| s_i Z_Ri (eq. 22, Prop. 3: it opposes the spin).
//!
//! # Rotation
//! Eq. 12-14 are summed into the Euler equation of the whole assembly written in the body frame:
//! with H = I_B ω_B + Σ I_Ci ω_Ci + Σ I_Ri ω_Pi (every inertia expressed in F_B, eq. 8-11),
//! dH/dt|_B + ω_B × H = Σ r_i × T_i + Σ τ_ext,i. The parts' inertias are axisymmetric about their
//! spin axes (Fig. 9), so I_Ci is constant in F_B and I_Ri turns with the rotor axis Z_Ri at the cone
//! rate. Collecting the ω̇_B terms gives one 3×3 solve
//! (I_B + Σ I_Ci + Σ I_Ri)·ω̇_B = moments − ω_B × H − (cone-rate, motor-acceleration and rotor-axis
//! turning terms). This is the exact Newton-Euler balance of each part in a frame that does not spin
//! with it (the frame's rate in the cross product, see MODEL_NOTES.md); it differs from the paper's
//! ω × Iω form only by terms proportional to the transverse inertias, and it conserves total angular
//! momentum whenever the external moments vanish.

use nalgebra::{Quaternion, Vector3};

use super::geometry::Model;
use super::state::{
    attitude, put3, v3, Inputs, State, CONE_ANGLE, CONE_RATE, POS, QUAT, RATES, ROTOR_RATE, STATE_LEN, VEL,
};

/// An external force and moment on the vehicle, constant over a step: wind, gusts, a push (Σ F_ext of
/// eq. 16 and Σ τ_ext of eq. 12-14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct External {
    /// Force on the centre of mass, world frame [N].
    pub force: Vector3<f64>,
    /// Moment about the centre of mass, body frame F_B [N·m].
    pub moment: Vector3<f64>,
}

impl External {
    /// No external force or moment.
    pub const NONE: External = External {
        force: Vector3::new(0.0, 0.0, 0.0),
        moment: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Whether any component is non-zero (a zero input leaves the integration bitwise untouched).
    #[inline]
    pub fn is_active(&self) -> bool {
        self.force != Vector3::zeros() || self.moment != Vector3::zeros()
    }
}

/// The per-arm quantities that depend only on the motor rates, as arrays over the four arms; constant
/// over a control step when both motors are ideal.
#[derive(Debug, Clone, Copy)]
pub(super) struct ArmRates {
    /// s_i ϖ_i [rad/s].
    pub(super) rotor: [f64; 4],
    /// Thrust k_f Ω|Ω| [N] and drag moment k_m Ω|Ω| s_i [N·m] (eq. 21-22, 26).
    pub(super) thrust: [f64; 4],
    pub(super) drag: [f64; 4],
    /// The cone's rate relative to the body, s_i θ̇_i Z_Ci, component first.
    pub(super) rel: [[f64; 4]; 3],
}

/// Per-arm quantities at a state, shared by the derivative and the diagnostics.
#[derive(Debug, Clone, Copy)]
pub struct ArmState {
    /// Rotor (thrust) axis Z_Ri in F_B.
    pub rotor_axis: Vector3<f64>,
    /// Propeller spin relative to the body in its positive sense, Ω_i = θ̇_i cos φ + ϖ_i (eq. 26).
    pub spin: f64,
    /// Thrust along +Z_Ri [N].
    pub thrust: f64,
}

impl Model {
    /// Propeller spin relative to the body, Ω = θ̇ cos φ + ϖ (eq. 26), and its signed square Ω|Ω|,
    /// which scales the thrust k_f Ω|Ω| (eq. 21) and the drag moment k_m Ω|Ω| (eq. 22).
    #[inline]
    fn spin(&self, cone_rate: f64, rotor_rate: f64) -> (f64, f64) {
        let spin = cone_rate * self.cos_phi + rotor_rate;
        (spin, spin * spin.abs())
    }

    /// Rotor axis, spin and thrust of arm index k at a state.
    #[inline]
    pub fn arm_state(&self, y: &State, k: usize) -> ArmState {
        let (spin, spin_sq) = self.spin(y[CONE_RATE + k], y[ROTOR_RATE + k]);
        ArmState {
            rotor_axis: self.rotor_axis(k, y[CONE_ANGLE + k]),
            spin,
            thrust: self.params.k_f * spin_sq,
        }
    }

    /// Motor-rate derivatives: first-order lag toward the (saturated) command, or zero for ideal motors
    /// (whose rates are set to the command at the start of each step).
    #[inline]
    fn motor_accelerations(&self, y: &State, u: &Inputs) -> ([f64; 4], [f64; 4]) {
        let p = &self.params;
        let mut cone = [0.0; 4];
        let mut rotor = [0.0; 4];
        for k in 0..4 {
            if p.cone_motor_tau > 0.0 {
                cone[k] = (u[k] - y[CONE_RATE + k]) / p.cone_motor_tau;
            }
            if p.rotor_motor_tau > 0.0 {
                rotor[k] = (u[4 + k] - y[ROTOR_RATE + k]) / p.rotor_motor_tau;
            }
        }
        (cone, rotor)
    }

    /// Total angular momentum of body, cones and rotors about the centre of mass, in F_B [N·m·s].
    pub fn angular_momentum_body(&self, y: &State) -> Vector3<f64> {
        let w = v3(y, RATES);
        let mut h = self.body_inertia * w;
        for k in 0..4 {
            let arm = &self.arms[k];
            let z = self.rotor_axis(k, y[CONE_ANGLE + k]);
            let rel = arm.axis * (arm.s * y[CONE_RATE + k]);
            let w_cone = w + rel;
            let w_prop = w_cone + z * (arm.s * y[ROTOR_RATE + k]);
            h += self.cone_inertias[k] * w_cone + self.rotor_momentum(&z, &w_prop);
        }
        h
    }

    /// Total angular momentum in the world frame [N·m·s].
    pub fn angular_momentum_world(&self, y: &State) -> Vector3<f64> {
        attitude(y) * self.angular_momentum_body(y)
    }

    /// Angular momentum I_Ri ω_P of a rotor with axis z, in F_B: I_Ri = rt·1 + (ra − rt)·z zᵀ
    /// (axisymmetric about z).
    #[inline]
    fn rotor_momentum(&self, z: &Vector3<f64>, w_prop: &Vector3<f64>) -> Vector3<f64> {
        let rt = self.params.rotor_inertia_transverse;
        let ra = self.params.rotor_inertia_axial;
        w_prop * rt + z * ((ra - rt) * z.dot(w_prop))
    }

    /// The motor-rate quantities of each arm at a state.
    #[inline]
    pub(super) fn arm_rates(&self, y: &State) -> ArmRates {
        let p = &self.params;
        let g = &self.arm_arrays;
        let mut r = ArmRates {
            rotor: [0.0; 4],
            thrust: [0.0; 4],
            drag: [0.0; 4],
            rel: [[0.0; 4]; 3],
        };
        for k in 0..4 {
            let s = g.s[k];
            let cone = s * y[CONE_RATE + k];
            r.rotor[k] = s * y[ROTOR_RATE + k];
            // Spin relative to the body (eq. 26), its thrust (eq. 21) and drag moment (eq. 22).
            let (_, spin_sq) = self.spin(y[CONE_RATE + k], y[ROTOR_RATE + k]);
            r.thrust[k] = p.k_f * spin_sq;
            r.drag[k] = p.k_m * spin_sq * s;
            for c in 0..3 {
                r.rel[c][k] = g.axis[c][k] * cone;
            }
        }
        r
    }

    /// Time derivative of the state under motor commands `u` (already saturated).
    pub fn derivative(&self, y: &State, u: &Inputs) -> State {
        self.derivative_external(y, u, &External::NONE)
    }

    /// [`Model::derivative`] with an external force and moment acting.
    pub fn derivative_external(&self, y: &State, u: &Inputs, ext: &External) -> State {
        self.derivative_with_axes(y, u, &self.rotor_axes(y), &self.arm_rates(y), ext)
    }

    /// [`Model::derivative`] with the rotor axes of `y` already computed.
    ///
    /// The angular momentum is gathered as H = J₀ ω_B + Σ_i [(I_C,axial + I_R,transverse) s_i θ̇_i Z_Ci
    /// plus I_R,transverse s_i ϖ_i Z_Ri plus (I_R,axial − I_R,transverse) Z_Ri (Z_Ri·ω_Pi)], with the
    /// constant J₀ = I_B + Σ I_Ci + 4 I_R,transverse·1. This is the sum of the parts' I·ω (eq. 8-11),
    /// because each cone's inertia maps its own axis to I_C,axial times it.
    #[inline]
    pub(super) fn derivative_with_axes(
        &self,
        y: &State,
        u: &Inputs,
        axes: &[Vector3<f64>; 4],
        rates: &ArmRates,
        ext: &External,
    ) -> State {
        let p = &self.params;
        let mut dy = [0.0; STATE_LEN];
        let w = v3(y, RATES);
        let lagged = p.cone_motor_tau > 0.0 || p.rotor_motor_tau > 0.0;
        let (cone_acc, rotor_acc) = self.motor_accelerations(y, u);
        let rt = p.rotor_inertia_transverse;
        let d = p.rotor_inertia_axial - rt;
        let ca_rt = p.cone_inertia_axial + rt;
        let j = &self.inertia_const;

        // Per-arm terms, computed as arrays over the four arms (one straight-line loop that the
        // compiler can run two arms at a time), then summed in arm order.
        let g = &self.arm_arrays;
        let (wx, wy, wz) = (w.x, w.y, w.z);
        let mut f = [[0.0f64; 4]; 3];
        let mut mo = [[0.0f64; 4]; 3];
        let mut hh = [[0.0f64; 4]; 3];
        let mut kn = [[0.0f64; 4]; 3];
        let mut zz = [[0.0f64; 4]; 6];
        for k in 0..4 {
            let (zx, zy, zz_) = (axes[k].x, axes[k].y, axes[k].z);
            let rotor_rate = rates.rotor[k];
            // Thrust along +Z_Ri at the arm tip (eq. 21, Prop. 2).
            let t = rates.thrust[k];
            let (fx, fy, fz) = (zx * t, zy * t, zz_ * t);
            f[0][k] = fx;
            f[1][k] = fy;
            f[2][k] = fz;
            // r × thrust, and the drag moment opposing the spin s_i Ω_i about Z_Ri (eq. 22, Prop. 3).
            let (rx, ry, rz) = (g.r[0][k], g.r[1][k], g.r[2][k]);
            let drag = rates.drag[k];
            mo[0][k] = ry * fz - rz * fy - zx * drag;
            mo[1][k] = rz * fx - rx * fz - zy * drag;
            mo[2][k] = rx * fy - ry * fx - zz_ * drag;
            // Angular velocities relative to the world, in F_B (eq. 8-11): rel = s θ̇ Z_C, and the
            // propeller's ω_P = ω_B + rel + s ϖ Z_R.
            let (ex, ey, ez) = (rates.rel[0][k], rates.rel[1][k], rates.rel[2][k]);
            let (px, py, pz) = (
                wx + ex + zx * rotor_rate,
                wy + ey + zy * rotor_rate,
                wz + ez + zz_ * rotor_rate,
            );
            let z_w = zx * px + zy * py + zz_ * pz;
            let c = rt * rotor_rate + d * z_w;
            hh[0][k] = ex * ca_rt + zx * c;
            hh[1][k] = ey * ca_rt + zy * c;
            hh[2][k] = ez * ca_rt + zz_ * c;
            zz[0][k] = zx * zx;
            zz[1][k] = zy * zy;
            zz[2][k] = zz_ * zz_;
            zz[3][k] = zx * zy;
            zz[4][k] = zx * zz_;
            zz[5][k] = zy * zz_;
            // Rotor: d/dt(I_R ω_P)|_B beyond I_R ω̇_B (eq. 12), with ż = rel × z.
            let (dx, dy_, dz) = (ey * zz_ - ez * zy, ez * zx - ex * zz_, ex * zy - ey * zx);
            let zd_w = d * (dx * px + dy_ * py + dz * pz);
            kn[0][k] = dx * c + zx * zd_w;
            kn[1][k] = dy_ * c + zy * zd_w;
            kn[2][k] = dz * c + zz_ * zd_w;
        }
        if lagged {
            for k in 0..4 {
                // Motor accelerations: the cone's (eq. 13) and the rotor's, through ω̇_P.
                let (a_c, a_r) = (g.s[k] * cone_acc[k], g.s[k] * rotor_acc[k]);
                let z = axes[k];
                let axis = Vector3::new(g.axis[0][k], g.axis[1][k], g.axis[2][k]);
                let extra = axis * (ca_rt * a_c) + z * (rt * a_r + d * (a_c * z.dot(&axis) + a_r));
                for c in 0..3 {
                    kn[c][k] += extra[c];
                }
            }
        }
        let sum = |a: &[f64; 4]| a[0] + a[1] + a[2] + a[3];
        let force = Vector3::new(sum(&f[0]), sum(&f[1]), sum(&f[2]));
        let moment = Vector3::new(sum(&mo[0]), sum(&mo[1]), sum(&mo[2]));
        let known = Vector3::new(sum(&kn[0]), sum(&kn[1]), sum(&kn[2]));
        let h = Vector3::new(
            j[0] * wx + j[3] * wy + j[4] * wz + sum(&hh[0]),
            j[3] * wx + j[1] * wy + j[5] * wz + sum(&hh[1]),
            j[4] * wx + j[5] * wy + j[2] * wz + sum(&hh[2]),
        );
        let zz: [f64; 6] = std::array::from_fn(|c| sum(&zz[c]));
        // Euler equation of the assembly in F_B: one 3×3 solve for ω̇_B (eq. 12-14).
        let mut rhs = moment - w.cross(&h) - known;
        let active = ext.is_active();
        if active {
            rhs += ext.moment;
        }
        let m = [
            j[0] + d * zz[0],
            j[1] + d * zz[1],
            j[2] + d * zz[2],
            j[3] + d * zz[3],
            j[4] + d * zz[4],
            j[5] + d * zz[5],
        ];
        let w_dot = solve_symmetric3(&m, &rhs);

        // Translation (eq. 16), Z up: the thrust turned to the world frame by the attitude q, as
        // q f q* / |q|² (the RK4 stages' quaternions are not exactly of unit length).
        let qr = Quaternion::new(y[QUAT], y[QUAT + 1], y[QUAT + 2], y[QUAT + 3]);
        let (qw, qv) = (qr.w, qr.imag());
        let qv2 = qv.norm_squared();
        let turned = force * (qw * qw - qv2) + qv * (2.0 * qv.dot(&force)) + qv.cross(&force) * (2.0 * qw);
        let mut acc = turned / ((qw * qw + qv2) * p.mass) - Vector3::new(0.0, 0.0, p.gravity);
        if active {
            acc += ext.force / p.mass;
        }
        put3(&mut dy, POS, &v3(y, VEL));
        put3(&mut dy, VEL, &acc);
        // Attitude kinematics: q̇ = ½ q ⊗ (0, ω_B).
        let qd = qr * Quaternion::new(0.0, w.x, w.y, w.z) * 0.5;
        dy[QUAT] = qd.w;
        dy[QUAT + 1] = qd.i;
        dy[QUAT + 2] = qd.j;
        dy[QUAT + 3] = qd.k;
        put3(&mut dy, RATES, &w_dot);
        dy[CONE_ANGLE..CONE_ANGLE + 4].copy_from_slice(&y[CONE_RATE..CONE_RATE + 4]);
        dy[CONE_RATE..CONE_RATE + 4].copy_from_slice(&cone_acc);
        dy[ROTOR_RATE..ROTOR_RATE + 4].copy_from_slice(&rotor_acc);
        dy
    }

    /// World-frame linear acceleration at a state under commands `u` [m/s²].
    pub fn linear_acceleration(&self, y: &State, u: &Inputs) -> Vector3<f64> {
        let d = self.derivative(y, u);
        v3(&d, VEL)
    }

    /// Body angular acceleration ω̇_B at a state under commands `u` [rad/s²].
    pub fn angular_acceleration(&self, y: &State, u: &Inputs) -> Vector3<f64> {
        let d = self.derivative(y, u);
        v3(&d, RATES)
    }
}

/// Solves M x = b for a symmetric 3×3 M given as (m00, m11, m22, m01, m02, m12), by its adjugate.
/// A singular M gives NaN, which the callers report as divergence.
#[inline]
fn solve_symmetric3(m: &[f64; 6], b: &Vector3<f64>) -> Vector3<f64> {
    let [a, e, i, bb, c, f] = *m;
    // Cofactors of [[a, bb, c], [bb, e, f], [c, f, i]].
    let c00 = e * i - f * f;
    let c01 = c * f - bb * i;
    let c02 = bb * f - c * e;
    let c11 = a * i - c * c;
    let c12 = bb * c - a * f;
    let c22 = a * e - bb * bb;
    let det = a * c00 + bb * c01 + c * c02;
    if det.is_nan() || det <= 0.0 {
        return Vector3::repeat(f64::NAN);
    }
    let inv = 1.0 / det;
    Vector3::new(
        (c00 * b.x + c01 * b.y + c02 * b.z) * inv,
        (c01 * b.x + c11 * b.y + c12 * b.z) * inv,
        (c02 * b.x + c12 * b.y + c22 * b.z) * inv,
    )
}
