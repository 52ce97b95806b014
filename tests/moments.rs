//! The moments and the full derivative of the model, checked where the symmetric hover cases cannot
//! see them: closed forms for one rotor off its hover rate, the frame conventions of each arm, and a
//! second, independently written derivative of eq. 6-27 on random asymmetric states.
//!
//! The reference in this file is written from the paper and `docs/MODEL_NOTES.md` alone, with plain
//! arrays and its own matrices; it shares no code with `src/` beyond reading `Params`' fields.

use std::f64::consts::{FRAC_PI_2, PI};

use quadcone_gym::model::{rest_state, CONE_ANGLE, CONE_RATE, QUAT, RATES, ROTOR_RATE, STATE_LEN, VEL};
use quadcone_gym::{Model, Params, State};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

type V = [f64; 3];
type M = [[f64; 3]; 3];

fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn scale(a: V, s: f64) -> V {
    [a[0] * s, a[1] * s, a[2] * s]
}

fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: V) -> f64 {
    dot(a, a).sqrt()
}

fn mul(a: &M, b: &M) -> M {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..3 {
                c[i][j] += a[i][k] * b[k][j];
            }
        }
    }
    c
}

fn apply(a: &M, v: V) -> V {
    [dot(a[0], v), dot(a[1], v), dot(a[2], v)]
}

fn transpose(a: &M) -> M {
    let mut t = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            t[i][j] = a[j][i];
        }
    }
    t
}

fn madd(a: &M, b: &M) -> M {
    let mut c = *a;
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] += b[i][j];
        }
    }
    c
}

fn diag(d: V) -> M {
    [[d[0], 0.0, 0.0], [0.0, d[1], 0.0], [0.0, 0.0, d[2]]]
}

fn column(a: &M, j: usize) -> V {
    [a[0][j], a[1][j], a[2][j]]
}

/// Eq. 3: rotation about X.
fn rx(t: f64) -> M {
    [[1.0, 0.0, 0.0], [0.0, t.cos(), -t.sin()], [0.0, t.sin(), t.cos()]]
}

/// Eq. 5: rotation about Z.
fn rz(t: f64) -> M {
    [[t.cos(), -t.sin(), 0.0], [t.sin(), t.cos(), 0.0], [0.0, 0.0, 1.0]]
}

/// d/dt of R_Z(t).
fn rz_prime(t: f64) -> M {
    [[-t.sin(), -t.cos(), 0.0], [t.cos(), -t.sin(), 0.0], [0.0, 0.0, 0.0]]
}

/// Solves a x = b by Gaussian elimination with partial pivoting.
fn solve(a: &M, b: V) -> V {
    let mut m = [[0.0; 4]; 3];
    for i in 0..3 {
        m[i][..3].copy_from_slice(&a[i]);
        m[i][3] = b[i];
    }
    for c in 0..3 {
        let p = (c..3).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs())).unwrap();
        m.swap(c, p);
        for r in 0..3 {
            if r != c {
                let f = m[r][c] / m[c][c];
                let pivot = m[c];
                for (x, p) in m[r].iter_mut().zip(pivot).skip(c) {
                    *x -= f * p;
                }
            }
        }
    }
    [m[0][3] / m[0][0], m[1][3] / m[1][1], m[2][3] / m[2][2]]
}

/// Body→world rotation matrix of a unit quaternion (w, x, y, z).
fn quat_matrix(q: [f64; 4]) -> M {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let [w, x, y, z] = [q[0] / n, q[1] / n, q[2] / n, q[3] / n];
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// s_i = (−1)^i for arm i = 1..4.
fn sign(i: usize) -> f64 {
    if i.is_multiple_of(2) {
        1.0
    } else {
        -1.0
    }
}

/// Cone frame A_i (eq. 6).
fn cone_frame(i: usize, phi: f64) -> M {
    mul(&rz(-PI + i as f64 * FRAC_PI_2), &rx(-phi))
}

/// Rotor frame R_i = A_i R_Z(s_i θ) R_X(φ) (eq. 6).
fn rotor_frame(i: usize, phi: f64, theta: f64) -> M {
    mul(&mul(&cone_frame(i, phi), &rz(sign(i) * theta)), &rx(phi))
}

/// Arm tip r_i = L (cos((i−1)π/2), sin((i−1)π/2), 0).
fn tip(i: usize, l: f64) -> V {
    let a = (i as f64 - 1.0) * FRAC_PI_2;
    [l * a.cos(), l * a.sin(), 0.0]
}

/// The state derivative of eq. 6-27 as MODEL_NOTES.md reads them: the Euler equation of the whole
/// assembly, dH/dt|_B + ω × H = Σ r_i × T_i + Σ τ_drag,i, with H the sum of I·ω of body, cones and
/// rotors in F_B, and first-order motors when their time constants are positive. `u` must lie inside
/// the motor ranges.
fn reference_derivative(p: &Params, y: &State, u: &[f64; 8]) -> State {
    let phi = p.phi;
    let w: V = [y[RATES], y[RATES + 1], y[RATES + 2]];
    let mut inertia = diag(p.body_inertia);
    let mut h = apply(&diag(p.body_inertia), w);
    let mut known = [0.0; 3];
    let mut moment = [0.0; 3];
    let mut force = [0.0; 3];
    let cone_acc = |k: usize| {
        if p.cone_motor_tau > 0.0 {
            (u[k] - y[CONE_RATE + k]) / p.cone_motor_tau
        } else {
            0.0
        }
    };
    let rotor_acc = |k: usize| {
        if p.rotor_motor_tau > 0.0 {
            (u[4 + k] - y[ROTOR_RATE + k]) / p.rotor_motor_tau
        } else {
            0.0
        }
    };
    for i in 1..=4 {
        let k = i - 1;
        let s = sign(i);
        let theta = y[CONE_ANGLE + k];
        let (cone_rate, rotor_rate) = (y[CONE_RATE + k], y[ROTOR_RATE + k]);
        let a_frame = cone_frame(i, phi);
        let r_frame = rotor_frame(i, phi, theta);
        let a = column(&a_frame, 2);
        let z = column(&r_frame, 2);
        // The rotor frame turns with the cone: Ṙ_i = A_i (s θ̇ R_Z'(s θ)) R_X(φ).
        let r_dot_frame = mul(&mul(&a_frame, &rz_prime(s * theta)), &rx(phi));
        let r_dot_frame = r_dot_frame.map(|row| row.map(|v| v * s * cone_rate));
        let z_dot = column(&r_dot_frame, 2);
        let i_cone = mul(
            &mul(
                &a_frame,
                &diag([
                    p.cone_inertia_transverse,
                    p.cone_inertia_transverse,
                    p.cone_inertia_axial,
                ]),
            ),
            &transpose(&a_frame),
        );
        let i_r_local = diag([
            p.rotor_inertia_transverse,
            p.rotor_inertia_transverse,
            p.rotor_inertia_axial,
        ]);
        let i_rotor = mul(&mul(&r_frame, &i_r_local), &transpose(&r_frame));
        let i_rotor_dot = madd(
            &mul(&mul(&r_dot_frame, &i_r_local), &transpose(&r_frame)),
            &mul(&mul(&r_frame, &i_r_local), &transpose(&r_dot_frame)),
        );
        // Eq. 8-11: the cone turns at s θ̇ about its axis, the propeller at s ϖ about the rotor axis.
        let w_cone = add(w, scale(a, s * cone_rate));
        let w_prop = add(w_cone, scale(z, s * rotor_rate));
        inertia = madd(&madd(&inertia, &i_cone), &i_rotor);
        h = add(h, add(apply(&i_cone, w_cone), apply(&i_rotor, w_prop)));
        // d/dt(I ω) beyond (I_C + I_R) ω̇_B: the rotor inertia turning, and the parts' own accelerations.
        let (th_dd, wr_d) = (cone_acc(k), rotor_acc(k));
        let w_cone_rel_dot = scale(a, s * th_dd);
        let w_prop_rel_dot = add(w_cone_rel_dot, add(scale(z, s * wr_d), scale(z_dot, s * rotor_rate)));
        known = add(known, apply(&i_rotor_dot, w_prop));
        known = add(known, apply(&i_cone, w_cone_rel_dot));
        known = add(known, apply(&i_rotor, w_prop_rel_dot));
        // Eq. 21-22, 26: thrust along +Z_Ri at the tip, drag moment opposing the spin s_i Ω_i.
        let spin = cone_rate * phi.cos() + rotor_rate;
        let thrust = scale(z, p.k_f * spin * spin.abs());
        let drag = scale(z, -p.k_m * spin * spin.abs() * s);
        force = add(force, thrust);
        moment = add(moment, add(cross(tip(i, p.arm_length), thrust), drag));
    }
    let w_dot = solve(&inertia, sub(sub(moment, cross(w, h)), known));
    let q = [y[QUAT], y[QUAT + 1], y[QUAT + 2], y[QUAT + 3]];
    let acc = sub(
        scale(apply(&quat_matrix(q), force), 1.0 / p.mass),
        [0.0, 0.0, p.gravity],
    );
    // q̇ = ½ q ⊗ (0, ω), Hamilton product.
    let q_dot = [
        0.5 * (-q[1] * w[0] - q[2] * w[1] - q[3] * w[2]),
        0.5 * (q[0] * w[0] + q[2] * w[2] - q[3] * w[1]),
        0.5 * (q[0] * w[1] + q[3] * w[0] - q[1] * w[2]),
        0.5 * (q[0] * w[2] + q[1] * w[1] - q[2] * w[0]),
    ];
    let mut dy = [0.0; STATE_LEN];
    dy[..3].copy_from_slice(&y[VEL..VEL + 3]);
    dy[VEL..VEL + 3].copy_from_slice(&acc);
    dy[QUAT..QUAT + 4].copy_from_slice(&q_dot);
    dy[RATES..RATES + 3].copy_from_slice(&w_dot);
    for k in 0..4 {
        dy[CONE_ANGLE + k] = y[CONE_RATE + k];
        dy[CONE_RATE + k] = cone_acc(k);
        dy[ROTOR_RATE + k] = rotor_acc(k);
    }
    dy
}

/// Largest difference between two derivatives, per group of entries, relative to 1 + the group's size.
fn worst_relative_difference(a: &State, b: &State) -> (f64, &'static str) {
    let groups: [(&str, std::ops::Range<usize>); 7] = [
        ("velocity", 0..3),
        ("acceleration", VEL..VEL + 3),
        ("quaternion rate", QUAT..QUAT + 4),
        ("angular acceleration", RATES..RATES + 3),
        ("cone rate", CONE_ANGLE..CONE_ANGLE + 4),
        ("cone acceleration", CONE_RATE..CONE_RATE + 4),
        ("rotor acceleration", ROTOR_RATE..ROTOR_RATE + 4),
    ];
    let mut worst = (0.0, "");
    for (name, r) in groups {
        let size = b[r.clone()].iter().map(|v| v * v).sum::<f64>().sqrt();
        let diff = a[r.clone()]
            .iter()
            .zip(&b[r])
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f64>()
            .sqrt();
        let rel = diff / (1.0 + size);
        if rel > worst.0 {
            worst = (rel, name);
        }
    }
    worst
}

fn random_params(rng: &mut StdRng) -> Params {
    let lagged = |rng: &mut StdRng| {
        if rng.random_bool(0.3) {
            0.0
        } else {
            rng.random_range(0.005..0.1)
        }
    };
    Params {
        phi: rng.random_range(0.0..0.78),
        arm_length: rng.random_range(0.1..0.3),
        mass: rng.random_range(0.2..1.5),
        body_inertia: [
            rng.random_range(1e-3..5e-3),
            rng.random_range(1e-3..5e-3),
            rng.random_range(2e-3..8e-3),
        ],
        // Transverse inertias large enough that every term of eq. 12-14 shows.
        cone_inertia_transverse: rng.random_range(1e-7..1e-5),
        cone_inertia_axial: rng.random_range(1e-5..5e-5),
        rotor_inertia_transverse: rng.random_range(1e-7..1e-5),
        rotor_inertia_axial: rng.random_range(1e-5..5e-5),
        k_f: rng.random_range(4e-6..1.2e-5),
        k_m: rng.random_range(1e-7..5e-7),
        cone_motor_tau: lagged(rng),
        rotor_motor_tau: lagged(rng),
        ..Params::default()
    }
}

fn random_state(rng: &mut StdRng, p: &Params) -> (State, [f64; 8]) {
    let mut y = rest_state();
    for k in 0..3 {
        y[k] = rng.random_range(-3.0..3.0);
        y[VEL + k] = rng.random_range(-5.0..5.0);
        y[RATES + k] = rng.random_range(-10.0..10.0);
    }
    let q: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    for k in 0..4 {
        y[QUAT + k] = q[k] / n;
        y[CONE_ANGLE + k] = rng.random_range(-10.0..10.0);
        y[CONE_RATE + k] = rng.random_range(-600.0..600.0);
        y[ROTOR_RATE + k] = rng.random_range(0.0..800.0);
    }
    let mut u = [0.0; 8];
    for k in 0..4 {
        u[k] = rng.random_range(-p.cone_rate_max..p.cone_rate_max);
        u[4 + k] = rng.random_range(0.0..p.rotor_rate_max);
    }
    (y, u)
}

#[test]
fn the_derivative_matches_an_independent_implementation_on_random_asymmetric_states() {
    let mut rng = StdRng::seed_from_u64(2024);
    let mut worst = (0.0, "");
    for trial in 0..2000 {
        let p = random_params(&mut rng);
        let model = Model::new(p).unwrap();
        let (y, u) = random_state(&mut rng, &p);
        let core = model.derivative(&y, &u);
        let reference = reference_derivative(&p, &y, &u);
        let diff = worst_relative_difference(&core, &reference);
        assert!(
            diff.0 < 1e-13,
            "trial {trial}: {} differs by {:.3e} (relative)\n core {:?}\n reference {:?}",
            diff.1,
            diff.0,
            core,
            reference
        );
        if diff.0 > worst.0 {
            worst = diff;
        }
    }
    println!("largest relative difference: {:.2e} ({})", worst.0, worst.1);
}

#[test]
fn the_reference_derivative_sees_each_term_it_is_meant_to_check() {
    // The comparison above earns its place only if the reference reacts to the terms that the
    // symmetric cases cancel: a wrong arm length, a flipped drag sign or a doubled k_m must move the
    // angular acceleration by far more than the comparison's tolerance.
    let mut rng = StdRng::seed_from_u64(3);
    let p = random_params(&mut rng);
    let (y, u) = random_state(&mut rng, &p);
    let base = reference_derivative(&p, &y, &u);
    let variants = [
        Params {
            arm_length: p.arm_length * 1.01,
            ..p
        },
        Params { k_m: -p.k_m, ..p },
        Params { k_m: 2.0 * p.k_m, ..p },
        Params { k_f: 1.01 * p.k_f, ..p },
    ];
    for (j, v) in variants.iter().enumerate() {
        let d = reference_derivative(v, &y, &u);
        let (diff, _) = worst_relative_difference(&d, &base);
        assert!(diff > 1e-6, "variant {j} changes the derivative by only {diff:.2e}");
    }
}

/// Model and hover state at cone angle φ = 0: every rotor axis is Z_B, whatever θ.
fn flat_model() -> (Model, Params) {
    let p = Params {
        phi: 0.0,
        ..Params::default()
    };
    (Model::new(p).unwrap(), p)
}

fn rotor_state(rotor_rates: [f64; 4]) -> (State, [f64; 8]) {
    let mut y = rest_state();
    y[CONE_ANGLE..CONE_ANGLE + 4].copy_from_slice(&[0.0, PI, 0.0, PI]);
    let mut u = [0.0; 8];
    u[4..].copy_from_slice(&rotor_rates);
    y[ROTOR_RATE..ROTOR_RATE + 4].copy_from_slice(&rotor_rates);
    (y, u)
}

/// Transverse (x, y) and axial (z) inertia of the assembly at φ = 0: I_B plus four cones and rotors.
fn flat_inertia(p: &Params) -> V {
    let transverse = 4.0 * (p.cone_inertia_transverse + p.rotor_inertia_transverse);
    let axial = 4.0 * (p.cone_inertia_axial + p.rotor_inertia_axial);
    [
        p.body_inertia[0] + transverse,
        p.body_inertia[1] + transverse,
        p.body_inertia[2] + axial,
    ]
}

fn assert_close(what: &str, got: f64, expected: f64, rel: f64) {
    assert!(
        (got - expected).abs() <= rel * expected.abs().max(1e-300),
        "{what}: {got} vs the closed form {expected} (relative {:.2e})",
        ((got - expected) / expected).abs()
    );
}

#[test]
fn pitch_moment_of_a_thrust_difference_on_arms_1_and_3() {
    // ϖ_1 = w + δ, ϖ_3 = w − δ: the thrusts k_f(w ± δ)² at ±L on X_B give the pitch moment
    // −L k_f ((w + δ)² − (w − δ)²) = −4 L k_f w δ. The yaw drag moments of arms 1 and 3 (s = −1) add
    // k_m((w + δ)² + (w − δ)²), those of arms 2 and 4 subtract 2 k_m w²: 2 k_m δ² in all.
    let (model, p) = flat_model();
    let (w, delta) = (360.0, 25.0);
    let (y, u) = rotor_state([w + delta, w, w - delta, w]);
    let j = flat_inertia(&p);
    let wd = model.angular_acceleration(&y, &u);
    let a = model.linear_acceleration(&y, &u);
    assert_close("pitch", wd.y, -4.0 * p.arm_length * p.k_f * w * delta / j[1], 1e-12);
    assert_close("yaw", wd.z, 2.0 * p.k_m * delta * delta / j[2], 1e-12);
    assert!(wd.x.abs() < 1e-12 * wd.y.abs(), "roll {}", wd.x);
    let thrust = p.k_f * (4.0 * w * w + 2.0 * delta * delta);
    assert_close("a_z", a.z, thrust / p.mass - p.gravity, 1e-12);
    assert!(a.x.abs() < 1e-12 && a.y.abs() < 1e-12);
}

#[test]
fn roll_moment_of_a_thrust_difference_on_arms_2_and_4() {
    // ϖ_2 = w + δ, ϖ_4 = w − δ: thrusts at ±L on Y_B give the roll moment +4 L k_f w δ.
    let (model, p) = flat_model();
    let (w, delta) = (360.0, 25.0);
    let (y, u) = rotor_state([w, w + delta, w, w - delta]);
    let j = flat_inertia(&p);
    let wd = model.angular_acceleration(&y, &u);
    assert_close("roll", wd.x, 4.0 * p.arm_length * p.k_f * w * delta / j[0], 1e-12);
    assert_close("yaw", wd.z, -2.0 * p.k_m * delta * delta / j[2], 1e-12);
    assert!(wd.y.abs() < 1e-12 * wd.x.abs(), "pitch {}", wd.y);
}

#[test]
fn yaw_moment_of_a_drag_difference_between_the_arm_pairs() {
    // ϖ_1,3 = w − δ, ϖ_2,4 = w + δ: no net thrust moment; the drag moments −k_m Ω² s_i Z_B give
    // 2 k_m (w − δ)² − 2 k_m (w + δ)² = −8 k_m w δ about Z_B.
    let (model, p) = flat_model();
    let (w, delta) = (360.0, 25.0);
    let (y, u) = rotor_state([w - delta, w + delta, w - delta, w + delta]);
    let j = flat_inertia(&p);
    let wd = model.angular_acceleration(&y, &u);
    assert_close("yaw", wd.z, -8.0 * p.k_m * w * delta / j[2], 1e-12);
    assert!(
        wd.x.abs() < 1e-12 * wd.z.abs() && wd.y.abs() < 1e-12 * wd.z.abs(),
        "{wd:?}"
    );
    let a = model.linear_acceleration(&y, &u);
    assert_close(
        "a_z",
        a.z,
        4.0 * p.k_f * (w * w + delta * delta) / p.mass - p.gravity,
        1e-12,
    );
}

#[test]
fn one_spinning_rotor_pushes_and_twists_by_its_own_arm_and_sign() {
    // Only rotor i spins, at w, flat cones: thrust k_f w² along Z_B at r_i gives r_i × T, and its
    // drag −k_m w² s_i Z_B: arm 1 (+X, s = −1) pitches down (−y) and yaws +z, arm 2 (+Y, s = +1)
    // rolls +x and yaws −z, arm 3 (−X) pitches +y and yaws +z, arm 4 (−Y) rolls −x and yaws −z.
    let (model, p) = flat_model();
    let w = 300.0;
    let j = flat_inertia(&p);
    let (tf, tm) = (p.k_f * w * w, p.k_m * w * w);
    let l = p.arm_length;
    let expected: [V; 4] = [
        [0.0, -l * tf / j[1], tm / j[2]],
        [l * tf / j[0], 0.0, -tm / j[2]],
        [0.0, l * tf / j[1], tm / j[2]],
        [-l * tf / j[0], 0.0, -tm / j[2]],
    ];
    for (k, e) in expected.iter().enumerate() {
        let mut rates = [0.0; 4];
        rates[k] = w;
        let (y, u) = rotor_state(rates);
        let wd = model.angular_acceleration(&y, &u);
        for c in 0..3 {
            assert!(
                (wd[c] - e[c]).abs() <= 1e-12 * norm(*e),
                "arm {}: angular acceleration {wd:?}, expected {e:?}",
                k + 1
            );
        }
        assert_close(
            "thrust a_z",
            model.linear_acceleration(&y, &u).z + p.gravity,
            tf / p.mass,
            1e-12,
        );
        let tip_ = model.arm_tip(k);
        let want = tip(k + 1, p.arm_length);
        assert!(
            (0..3).all(|c| (tip_[c] - want[c]).abs() < 1e-15),
            "arm {} tip {tip_:?}",
            k + 1
        );
    }
}

#[test]
fn axes_of_each_arm_follow_eq_6() {
    // MODEL_NOTES.md: the cone axis leans outward along its arm by φ; the rotor axis is Z_B at θ = 0
    // and leans outward by 2φ at θ = π; in between it follows A_i R_Z(s_i θ) R_X(φ) e_z, whose
    // tangential component at θ = π/2 is −s_i sin φ (counter-clockwise positive): a positive cone
    // rate swings the thrust of arms 1 and 3 counter-clockwise and that of arms 2 and 4 clockwise.
    let phi = PI / 10.0;
    let model = Model::new(Params {
        phi,
        ..Params::default()
    })
    .unwrap();
    for k in 0..4 {
        let i = k + 1;
        let alpha = k as f64 * FRAC_PI_2;
        let outward = [alpha.cos(), alpha.sin(), 0.0];
        let tangential = [-alpha.sin(), alpha.cos(), 0.0];
        let cone = model.cone_axis(k);
        let lean = |a: f64| add(scale(outward, a.sin()), [0.0, 0.0, a.cos()]);
        let close = |v: nalgebra::Vector3<f64>, e: V, what: &str| {
            assert!(
                (0..3).all(|c| (v[c] - e[c]).abs() < 1e-15),
                "arm {i} {what}: {v:?} vs {e:?}"
            );
        };
        close(cone, lean(phi), "cone axis");
        close(model.rotor_axis(k, 0.0), [0.0, 0.0, 1.0], "rotor axis at theta = 0");
        close(model.rotor_axis(k, PI), lean(2.0 * phi), "rotor axis at theta = pi");
        let quarter = model.rotor_axis(k, FRAC_PI_2);
        let t = dot([quarter.x, quarter.y, quarter.z], tangential);
        assert!(
            t * sign(i) < 0.0 && (t.abs() - phi.sin()).abs() < 1e-15,
            "arm {i}: tangential component {t} at theta = pi/2"
        );
        for theta in [0.3, 1.7, 2.9, 4.4, -0.8] {
            close(
                model.rotor_axis(k, theta),
                column(&rotor_frame(i, phi, theta), 2),
                "rotor axis",
            );
        }
        // Eq. 38: the vertical component is 1 − 2 sin²φ sin²(θ/2).
        for theta in [0.0, 0.5, 1.0, 2.0, 3.0] {
            let z = model.rotor_axis(k, theta).z;
            let e = 1.0 - 2.0 * phi.sin().powi(2) * (theta / 2.0).sin().powi(2);
            assert!((z - e).abs() < 1e-15, "arm {i}, theta {theta}: z = {z}, eq. 38 {e}");
        }
    }
}

#[test]
fn arm_state_reports_the_spin_and_thrust_of_eq_21_26() {
    let mut rng = StdRng::seed_from_u64(17);
    let p = Params::default();
    let model = Model::new(p).unwrap();
    for _ in 0..100 {
        let (y, _) = random_state(&mut rng, &p);
        for k in 0..4 {
            let a = model.arm_state(&y, k);
            let spin = y[CONE_RATE + k] * p.phi.cos() + y[ROTOR_RATE + k];
            assert!(
                (a.spin - spin).abs() <= 1e-12 * spin.abs().max(1.0),
                "{} vs {spin}",
                a.spin
            );
            assert!((a.thrust - p.k_f * spin * spin.abs()).abs() <= 1e-12 * (p.k_f * spin * spin).max(1e-9));
            let z = column(&rotor_frame(k + 1, p.phi, y[CONE_ANGLE + k]), 2);
            assert!((0..3).all(|c| (a.rotor_axis[c] - z[c]).abs() < 1e-14));
        }
    }
}
