//! The quad-cone-rotor's Newton-Euler model (Sections II-III, eq. 3-27), read as
//! `docs/MODEL_NOTES.md` says, and its RK4 integration.
//!
//! # Frames and conventions
//! - World frame: Z up. Body frame F_B: X_B along arm 1, Y_B along arm 2, arms counter-clockwise.
//! - Cone frame A_i = R_Z(−π + iπ/2)·R_X(−φ) and rotor frame R_i = A_i·R_Z(s_i θ_i)·R_X(φ) (eq. 6),
//!   s_i = (−1)^i.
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
//!
//! # State layout
//! A state is `[f64; STATE_LEN]`: position (3, world, m), velocity (3, world, m/s), attitude quaternion
//! body→world (w, x, y, z), body rates p, q, r (3, F_B, rad/s), cone angles θ_1..4 (rad), applied cone
//! rates θ̇_1..4 (rad/s) and applied rotor rates ϖ_1..4 (rad/s).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use crate::params::{Error, Params};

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
fn v3(s: &[f64], i: usize) -> Vector3<f64> {
    Vector3::new(s[i], s[i + 1], s[i + 2])
}

#[inline]
fn put3(s: &mut [f64], i: usize, v: &Vector3<f64>) {
    s[i] = v.x;
    s[i + 1] = v.y;
    s[i + 2] = v.z;
}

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

/// Arm i's sign s_i = (−1)^i, i = 1..4.
pub fn arm_sign(i: usize) -> f64 {
    if i.is_multiple_of(2) {
        1.0
    } else {
        -1.0
    }
}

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

/// Fixed geometry of one arm.
#[derive(Debug, Clone, Copy)]
struct Arm {
    /// s_i = (−1)^i.
    s: f64,
    /// Thrust point r_i in F_B [m].
    r: Vector3<f64>,
    /// Cone axis Z_Ci in F_B.
    axis: Vector3<f64>,
    /// The rotor axis as z = z_sin·sin θ + z_cos·cos θ + z_const: the columns of A_i scaled by
    /// s_i sin φ, −sin φ and cos φ (eq. 6 with sin(s_i θ) = s_i sin θ).
    z_sin: Vector3<f64>,
    z_cos: Vector3<f64>,
    z_const: Vector3<f64>,
}

/// The arms' fixed geometry as arrays over the four arms, component first (`r[c][k]` is component c
/// of arm k), for the derivative's per-arm loop.
#[derive(Debug, Clone, Copy, Default)]
struct ArmArrays {
    s: [f64; 4],
    r: [[f64; 4]; 3],
    axis: [[f64; 4]; 3],
}

/// The per-arm quantities that depend only on the motor rates, as arrays over the four arms; constant
/// over a control step when both motors are ideal.
#[derive(Debug, Clone, Copy)]
struct ArmRates {
    /// s_i ϖ_i [rad/s].
    rotor: [f64; 4],
    /// Thrust k_f Ω|Ω| [N] and drag moment k_m Ω|Ω| s_i [N·m] (eq. 21-22, 26).
    thrust: [f64; 4],
    drag: [f64; 4],
    /// The cone's rate relative to the body, s_i θ̇_i Z_Ci, component first.
    rel: [[f64; 4]; 3],
}

/// Precomputed model of one vehicle: parameters plus the geometry derived from them.
#[derive(Debug, Clone)]
pub struct Model {
    params: Params,
    arms: [Arm; 4],
    arm_arrays: ArmArrays,
    /// Body inertia I_B.
    body_inertia: Matrix3<f64>,
    /// Σ I_Ci.
    cone_inertias: [Matrix3<f64>; 4],
    /// I_B + Σ I_Ci + 4 I_R,transverse·1, the part of the assembly's inertia that does not turn with
    /// the rotor axes, as (xx, yy, zz, xy, xz, yz).
    inertia_const: [f64; 6],
    cos_phi: f64,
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
            let angle = (i as f64 - 1.0) * std::f64::consts::FRAC_PI_2;
            let cone_frame = rot_z(-std::f64::consts::PI + i as f64 * std::f64::consts::FRAC_PI_2) * rot_x(-phi);
            let axis = cone_frame.column(2).into_owned();
            let s = arm_sign(i);
            *arm = Arm {
                s,
                r: params.arm_length * Vector3::new(angle.cos(), angle.sin(), 0.0),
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
    fn rotor_axis_trig(&self, k: usize, sin: f64, cos: f64) -> Vector3<f64> {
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

    /// Saturates motor commands to the motor ranges: θ̇ ∈ [−θ̇_max, θ̇_max], ϖ ∈ [0, ϖ_max] (eq. 2).
    #[inline]
    pub fn saturate(&self, u: &Inputs) -> Inputs {
        let p = &self.params;
        let mut out = *u;
        for k in 0..4 {
            out[k] = u[k].clamp(-p.cone_rate_max, p.cone_rate_max);
            out[4 + k] = u[4 + k].clamp(0.0, p.rotor_rate_max);
        }
        out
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

    /// The four rotor axes Z_Ri in F_B at a state's cone angles.
    #[inline]
    pub fn rotor_axes(&self, y: &State) -> [Vector3<f64>; 4] {
        std::array::from_fn(|k| self.rotor_axis(k, y[CONE_ANGLE + k]))
    }

    /// The motor-rate quantities of each arm at a state.
    #[inline]
    fn arm_rates(&self, y: &State) -> ArmRates {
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
    fn derivative_with_axes(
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

    /// Prepares a step: saturates the commands and, for ideal motors, sets the applied rates to them.
    #[inline]
    pub fn apply_commands(&self, y: &mut State, u: &Inputs) -> Inputs {
        let u = self.saturate(u);
        if self.params.cone_motor_tau == 0.0 {
            y[CONE_RATE..CONE_RATE + 4].copy_from_slice(&u[..4]);
        }
        if self.params.rotor_motor_tau == 0.0 {
            y[ROTOR_RATE..ROTOR_RATE + 4].copy_from_slice(&u[4..]);
        }
        u
    }

    /// One RK4 step of length `dt` under constant (saturated) commands, then quaternion renormalisation.
    #[inline]
    pub fn rk4_step(&self, y: &mut State, u: &Inputs) {
        self.rk4_step_from(y, u, self.rotor_axes(y), &External::NONE);
    }

    /// [`Model::rk4_step`] given the rotor axes at `y`; returns the rotor axes at the new state.
    #[inline]
    fn rk4_step_from(&self, y: &mut State, u: &Inputs, axes1: [Vector3<f64>; 4], ext: &External) -> [Vector3<f64>; 4] {
        let h = self.params.dt;
        let k1 = self.derivative_with_axes(y, u, &axes1, &self.arm_rates(y), ext);
        let start = angles(y);
        let y2 = axpy(y, 0.5 * h, &k1);
        // An arm whose cone angle did not move between stages keeps its rotor axis (a cone motor at
        // rest, or stages 2 and 3 under a constant cone rate): only the others are evaluated again.
        let axes2 = self.axes_moved(&start, &axes1, &y2);
        let k2 = self.derivative_with_axes(&y2, u, &axes2, &self.arm_rates(&y2), ext);
        let y3 = axpy(y, 0.5 * h, &k2);
        let axes3 = self.axes_moved(&angles(&y2), &axes2, &y3);
        let k3 = self.derivative_with_axes(&y3, u, &axes3, &self.arm_rates(&y3), ext);
        let y4 = axpy(y, h, &k3);
        let axes4 = self.axes_moved(&angles(&y3), &axes3, &y4);
        let k4 = self.derivative_with_axes(&y4, u, &axes4, &self.arm_rates(&y4), ext);
        for i in 0..STATE_LEN {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        normalize_quaternion(y);
        // With equal slopes in all four stages (constant cone rates), RK4's exact angle update is
        // θ + h·θ̇, which is stage 4's angle: take it, so stage 4's axes serve the next step's stage 1.
        let a = CONE_ANGLE..CONE_ANGLE + 4;
        if k1[a.clone()] == k2[a.clone()] && k2[a.clone()] == k3[a.clone()] && k3[a.clone()] == k4[a.clone()] {
            y[a.clone()].copy_from_slice(&y4[a]);
            axes4
        } else {
            self.axes_moved(&start, &axes1, y)
        }
    }

    /// The rotor axes at `to`'s cone angles, given `axes` at the angles `from`: an arm whose angle is
    /// unchanged keeps its axis (the same value a fresh evaluation gives), the others are evaluated.
    #[inline]
    fn axes_moved(&self, from: &[f64; 4], axes: &[Vector3<f64>; 4], to: &State) -> [Vector3<f64>; 4] {
        std::array::from_fn(|k| {
            let theta = to[CONE_ANGLE + k];
            if theta == from[k] {
                axes[k]
            } else {
                self.rotor_axis(k, theta)
            }
        })
    }

    /// RK4 step for ideal motors, whose rates are constant over the step (`rates`): the cone angles
    /// move linearly, so the axes at the half and full step come from `trig` advanced by the
    /// angle-addition formulas, and stages 2 and 3 share theirs. Returns the rotor axes at the new
    /// state.
    #[inline]
    fn rk4_step_constant_cones(
        &self,
        y: &mut State,
        u: &Inputs,
        axes1: &[Vector3<f64>; 4],
        rates: &ArmRates,
        trig: &mut ConeTrig,
        ext: &External,
    ) -> [Vector3<f64>; 4] {
        let h = self.params.dt;
        // The derivative reads the cone angles only through the axes, and the motor rates are
        // constant, so the stages need only position, velocity, attitude and body rates.
        let k1 = self.derivative_with_axes(y, u, axes1, rates, ext);
        let y2 = axpy_moving(y, 0.5 * h, &k1);
        trig.advance();
        let axes2 = self.rotor_axes_trig(trig);
        let k2 = self.derivative_with_axes(&y2, u, &axes2, rates, ext);
        let y3 = axpy_moving(y, 0.5 * h, &k2);
        let k3 = self.derivative_with_axes(&y3, u, &axes2, rates, ext);
        let y4 = axpy_moving(y, h, &k3);
        trig.advance();
        let axes4 = self.rotor_axes_trig(trig);
        let k4 = self.derivative_with_axes(&y4, u, &axes4, rates, ext);
        for i in 0..CONE_ANGLE {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        normalize_quaternion(y);
        // All four stages have the slope θ̇, so RK4's angle update is exactly θ + h·θ̇.
        for k in 0..4 {
            y[CONE_ANGLE + k] += h * y[CONE_RATE + k];
        }
        axes4
    }

    #[inline]
    fn rotor_axes_trig(&self, t: &ConeTrig) -> [Vector3<f64>; 4] {
        std::array::from_fn(|k| self.rotor_axis_trig(k, t.sin[k], t.cos[k]))
    }

    /// Advances `n` physics steps holding the motor commands `u` [rad/s] (saturated to the motor ranges).
    #[inline]
    pub fn step(&self, y: &mut State, u: &Inputs, n: usize) {
        self.step_external(y, u, n, &External::NONE);
    }

    /// [`Model::step`] with an external force and moment acting, constant over the `n` steps.
    #[inline]
    pub fn step_external(&self, y: &mut State, u: &Inputs, n: usize, ext: &External) {
        let u = self.apply_commands(y, u);
        if self.params.cone_motor_tau == 0.0 && self.params.rotor_motor_tau == 0.0 {
            let half = 0.5 * self.params.dt;
            let rates = self.arm_rates(y);
            let mut done = 0;
            while done < n {
                // Restart the angle-addition walk from the state's angles every TRIG_RESYNC steps, so
                // its rounding (about one ulp per half step) never accumulates beyond ~1e-14.
                let mut trig = ConeTrig::new(y, half);
                let mut axes = self.rotor_axes_trig(&trig);
                for _ in 0..TRIG_RESYNC.min(n - done) {
                    axes = self.rk4_step_constant_cones(y, &u, &axes, &rates, &mut trig, ext);
                }
                done += TRIG_RESYNC.min(n - done);
            }
        } else {
            let mut axes = self.rotor_axes(y);
            for _ in 0..n {
                axes = self.rk4_step_from(y, &u, axes, ext);
            }
        }
    }
}

/// The four cone angles of a state.
#[inline]
fn angles(y: &State) -> [f64; 4] {
    std::array::from_fn(|k| y[CONE_ANGLE + k])
}

/// Physics steps between fresh evaluations of sin and cos of the cone angles (constant cone rates).
const TRIG_RESYNC: usize = 16;

/// sin and cos of the four cone angles θ_i, and of the half-step increment θ̇_i·h/2, for cone angles
/// that move at constant rates.
#[derive(Debug, Clone, Copy)]
struct ConeTrig {
    sin: [f64; 4],
    cos: [f64; 4],
    step_sin: [f64; 4],
    step_cos: [f64; 4],
}

impl ConeTrig {
    #[inline]
    fn new(y: &State, half: f64) -> Self {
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
    fn advance(&mut self) {
        for k in 0..4 {
            let (s, c) = (self.sin[k], self.cos[k]);
            self.sin[k] = s * self.step_cos[k] + c * self.step_sin[k];
            self.cos[k] = c * self.step_cos[k] - s * self.step_sin[k];
        }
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

/// y + a·k over the first `n` entries of the state; the rest is copied from `y`.
#[inline]
fn axpy_first(y: &State, a: f64, k: &State, n: usize) -> State {
    let mut out = *y;
    for i in 0..n {
        out[i] += a * k[i];
    }
    out
}

/// y + a·k.
#[inline]
fn axpy(y: &State, a: f64, k: &State) -> State {
    axpy_first(y, a, k, STATE_LEN)
}

/// y + a·k over position, velocity, attitude and body rates (the entries before the cone angles).
#[inline]
fn axpy_moving(y: &State, a: f64, k: &State) -> State {
    axpy_first(y, a, k, CONE_ANGLE)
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
