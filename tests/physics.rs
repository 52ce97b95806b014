//! Physics checks of the simulation core against the paper's closed forms and invariants.

use std::f64::consts::PI;

use nalgebra::{UnitQuaternion, Vector3};
use quadcone_gym::analysis::{
    fault_hover_cone_rate, fault_hover_oscillation_amplitude, hover_inputs, HOVER_CONE_ANGLES,
};
use quadcone_gym::model::{
    attitude, euler_angles, rest_state, CONE_ANGLE, CONE_RATE, POS, QUAT, RATES, ROTOR_RATE, STATE_LEN, VEL,
};
use quadcone_gym::{Batch, Model, Params, State};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn params(phi: f64) -> Params {
    Params {
        phi,
        ..Params::default()
    }
}

fn hover_state() -> State {
    let mut y = rest_state();
    y[CONE_ANGLE..CONE_ANGLE + 4].copy_from_slice(&HOVER_CONE_ANGLES);
    y
}

#[test]
fn hover_rates_give_zero_acceleration_for_every_cone_angle() {
    for j in 0..16 {
        let phi = j as f64 * (PI / 4.0) / 16.0;
        let model = Model::new(params(phi)).unwrap();
        let u = hover_inputs(model.params());
        let mut y = hover_state();
        model.apply_commands(&mut y, &u);
        let a = model.linear_acceleration(&y, &u);
        let w = model.angular_acceleration(&y, &u);
        assert!(a.norm() < 1e-9, "phi={phi}: |a| = {}", a.norm());
        assert!(w.norm() < 1e-9, "phi={phi}: |w_dot| = {}", w.norm());
    }
}

#[test]
fn hover_holds_position_for_five_seconds() {
    for phi in [0.0, PI / 20.0, PI / 10.0, PI / 5.0, 0.7] {
        let model = Model::new(params(phi)).unwrap();
        let u = hover_inputs(model.params());
        let mut y = hover_state();
        for _ in 0..5000 {
            model.step(&mut y, &u, 1);
        }
        let drift = Vector3::new(y[POS], y[POS + 1], y[POS + 2]).norm();
        assert!(drift < 1e-6, "phi={phi}: drifted {drift} m");
    }
}

/// Samples the world vertical acceleration once per physics step.
fn fault_hover_accelerations(phi: f64, seconds: f64) -> (Params, f64, Vec<f64>) {
    let model = Model::new(params(phi)).unwrap();
    let p = *model.params();
    let rate = fault_hover_cone_rate(&p);
    let u = [rate, rate, rate, rate, 0.0, 0.0, 0.0, 0.0];
    let mut y = rest_state();
    model.apply_commands(&mut y, &u);
    let n = (seconds / p.dt).round() as usize;
    let mut az = Vec::with_capacity(n + 1);
    az.push(model.linear_acceleration(&y, &u).z);
    for _ in 0..n {
        model.step(&mut y, &u, 1);
        az.push(model.linear_acceleration(&y, &u).z);
    }
    (p, rate, az)
}

#[test]
fn fault_hover_has_zero_mean_and_the_predicted_oscillation() {
    for phi in [PI / 20.0, PI / 10.0, 3.0 * PI / 20.0, PI / 5.0] {
        let (p, rate, az) = fault_hover_accelerations(phi, 1.0);
        let dt = p.dt;
        let period = 2.0 * PI / rate;
        // Mean over an integer number of periods (trapezoidal rule on the samples).
        let periods = (0.5 / period).floor();
        let m = (periods * period / dt).round() as usize;
        let mean = (az[1..m].iter().sum::<f64>() + 0.5 * (az[0] + az[m])) / m as f64;
        assert!(mean.abs() < 1e-2, "phi={phi}: mean a_z = {mean}");

        // Spectrum (DTFT of the mean-removed samples) over 1..499 Hz in 0.05 Hz steps.
        let mu = az.iter().sum::<f64>() / az.len() as f64;
        let mut best = (0.0, 0.0);
        let mut f = 1.0;
        while f < 499.0 {
            let (mut re, mut im) = (0.0, 0.0);
            for (k, a) in az.iter().enumerate() {
                let arg = 2.0 * PI * f * k as f64 * dt;
                re += (a - mu) * arg.cos();
                im -= (a - mu) * arg.sin();
            }
            let power = re * re + im * im;
            if power > best.1 {
                best = (f, power);
            }
            f += 0.05;
        }
        let expected = rate / (2.0 * PI);
        assert!(
            (best.0 - expected).abs() < 1.0,
            "phi={phi}: peak at {} Hz, expected {expected} Hz",
            best.0
        );

        // Amplitude by least squares on cos/sin at the cone rate over the integer-period window.
        let (mut c, mut s) = (0.0, 0.0);
        for (k, a) in az[..m].iter().enumerate() {
            let arg = rate * k as f64 * dt;
            c += (a - mean) * arg.cos();
            s += (a - mean) * arg.sin();
        }
        let amplitude = 2.0 * (c * c + s * s).sqrt() / m as f64;
        let closed = fault_hover_oscillation_amplitude(&p);
        assert!(
            ((amplitude - closed) / closed).abs() < 0.02,
            "phi={phi}: amplitude {amplitude}, g tan^2 phi = {closed}"
        );
    }
}

#[test]
fn zero_inputs_fall_freely_with_attitude_unchanged() {
    let model = Model::new(Params::default()).unwrap();
    let mut y = rest_state();
    let q0 = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
    y[QUAT] = q0.w;
    y[QUAT + 1] = q0.i;
    y[QUAT + 2] = q0.j;
    y[QUAT + 3] = q0.k;
    let u = [0.0; 8];
    let a = model.linear_acceleration(&y, &u);
    assert!((a - Vector3::new(0.0, 0.0, -9.8)).norm() < 1e-12);
    for _ in 0..1000 {
        model.step(&mut y, &u, 1);
    }
    assert!((y[POS + 2] + 0.5 * 9.8).abs() < 1e-9, "z after 1 s = {}", y[POS + 2]);
    assert!(y[POS].abs() < 1e-12 && y[POS + 1].abs() < 1e-12);
    assert!(attitude(&y).angle_to(&q0) < 1e-12);
}

/// A vehicle without thrust or drag (no external moment) whose motors, with time constant `tau`
/// (0: ideal), are driven to random rates.
fn random_free_vehicle_with_lag(rng: &mut StdRng, dt: f64, tau: f64) -> (Model, State, [f64; 8]) {
    let p = Params {
        k_f: 0.0,
        k_m: 0.0,
        cone_inertia_transverse: 0.0,
        rotor_inertia_transverse: 0.0,
        cone_motor_tau: tau,
        rotor_motor_tau: tau,
        dt,
        ..Params::default()
    };
    let model = Model::new(p).unwrap();
    let mut y = rest_state();
    for k in 0..3 {
        y[RATES + k] = rng.random_range(-5.0..5.0);
    }
    for k in 0..4 {
        y[CONE_ANGLE + k] = rng.random_range(0.0..2.0 * PI);
    }
    let mut u = [0.0; 8];
    for k in 0..4 {
        u[k] = rng.random_range(-100.0..100.0);
        u[4 + k] = rng.random_range(0.0..400.0);
    }
    (model, y, u)
}

fn momentum_drift(model: &Model, mut y: State, u: &[f64; 8]) -> f64 {
    model.apply_commands(&mut y, u);
    let h0 = model.angular_momentum_world(&y);
    let n = (1.0 / model.params().dt).round() as usize;
    let mut worst: f64 = 0.0;
    for _ in 0..n {
        model.step(&mut y, u, 1);
        worst = worst.max((model.angular_momentum_world(&y) - h0).norm());
    }
    worst / h0.norm()
}

/// Over `trials` random free vehicles with motor time constant `tau`: the relative drift of the total
/// angular momentum over 1 s stays below 1e-6 at dt = 1 ms and falls by 2⁴ = 16 (12-20) when dt halves.
fn assert_momentum_conserved_to_fourth_order(seed: u64, trials: usize, tau: f64) {
    let mut rng = StdRng::seed_from_u64(seed);
    for trial in 0..trials {
        let (model, y, u) = random_free_vehicle_with_lag(&mut rng, 1e-3, tau);
        let coarse = momentum_drift(&model, y, &u);
        let fine_model = Model::new(Params {
            dt: 5e-4,
            ..*model.params()
        })
        .unwrap();
        let fine = momentum_drift(&fine_model, y, &u);
        let ratio = coarse / fine;
        println!("tau {tau}, trial {trial}: drift {coarse:.3e} at 1 ms, {fine:.3e} at 0.5 ms, ratio {ratio:.2}");
        assert!(coarse < 1e-6, "trial {trial}: relative drift {coarse} at dt = 1 ms");
        assert!(
            (12.0..20.0).contains(&ratio),
            "trial {trial}: drift ratio {ratio} (coarse {coarse}, fine {fine})"
        );
    }
}

#[test]
fn angular_momentum_is_conserved_to_fourth_order() {
    assert_momentum_conserved_to_fourth_order(7, 5, 0.0);
}

#[test]
fn angular_momentum_is_conserved_while_lagged_motors_spin_up() {
    // The motor torques are internal: while the cone and rotor motors accelerate (eq. 12-13's
    // θ̈ and ϖ̇ terms), the total angular momentum stays constant, to RK4's order.
    assert_momentum_conserved_to_fourth_order(11, 3, 0.05);
}

#[test]
fn ideal_motor_stepping_matches_plain_rk4_steps() {
    // Model::step takes a shorter road for ideal motors (sin/cos of the cone angles by angle addition,
    // stages that carry only the moving states). Over one control step from random states at cone rates
    // up to the limit it must agree with plain RK4 steps of the full state (Model::rk4_step, sin/cos at
    // every stage) to rounding. (Over long free flights both diverge alike from any rounding: the
    // random thrusts tumble the vehicle chaotically, so the comparison is per step.)
    let model = Model::new(Params::default()).unwrap();
    let mut rng = StdRng::seed_from_u64(5);
    let p = *model.params();
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        let mut y = rest_state();
        for k in 0..3 {
            y[VEL + k] = rng.random_range(-5.0..5.0);
            y[RATES + k] = rng.random_range(-20.0..20.0);
        }
        let q = UnitQuaternion::from_euler_angles(
            rng.random_range(-PI..PI),
            rng.random_range(-1.5..1.5),
            rng.random_range(-PI..PI),
        );
        y[QUAT..QUAT + 4].copy_from_slice(&[q.w, q.i, q.j, q.k]);
        for k in 0..4 {
            y[CONE_ANGLE + k] = rng.random_range(-50.0..50.0);
        }
        let mut u = [0.0; 8];
        for k in 0..4 {
            u[k] = rng.random_range(-p.cone_rate_max..p.cone_rate_max);
            u[4 + k] = rng.random_range(0.0..p.rotor_rate_max);
        }
        let mut plain = y;
        let applied = model.apply_commands(&mut plain, &u);
        model.step(&mut y, &u, 10);
        for _ in 0..10 {
            model.rk4_step(&mut plain, &applied);
        }
        for i in 0..STATE_LEN {
            worst = worst.max((y[i] - plain[i]).abs() / (1.0 + plain[i].abs()));
        }
    }
    println!("largest relative difference after one control step: {worst:.2e}");
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn flip_through_ninety_degrees_of_pitch_is_smooth() {
    // Free rotation about the principal axis Y_B at π/2 rad/s: pitch passes 90° at t = 1 s.
    let model = Model::new(Params::default()).unwrap();
    let mut y = rest_state();
    let rate = PI / 2.0;
    y[RATES + 1] = rate;
    let u = [0.0; 8];
    let mut max_err: f64 = 0.0;
    let mut max_pitch: f64 = 0.0;
    for k in 1..=2000 {
        model.step(&mut y, &u, 1);
        let t = k as f64 * 1e-3;
        let exact = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), rate * t);
        max_err = max_err.max(attitude(&y).angle_to(&exact));
        let e = euler_angles(&y);
        assert!(e.iter().all(|v| v.is_finite()));
        max_pitch = max_pitch.max(e[1]);
        let qn = (y[QUAT..QUAT + 4].iter().map(|v| v * v).sum::<f64>()).sqrt();
        assert!((qn - 1.0).abs() < 1e-12);
        assert!((y[RATES + 1] - rate).abs() < 1e-12 && y[RATES].abs() < 1e-12 && y[RATES + 2].abs() < 1e-12);
    }
    assert!(max_err < 1e-9, "attitude error {max_err} rad");
    assert!(max_pitch > PI / 2.0 - 1e-3, "pitch reached {max_pitch}");
}

#[test]
fn batched_and_single_stepping_agree_bitwise_for_any_thread_count() {
    let n = 300;
    let mut rng = StdRng::seed_from_u64(11);
    let mut starts = Vec::new();
    let mut inputs = Vec::new();
    for _ in 0..n {
        let mut y = hover_state();
        for k in 0..3 {
            y[POS + k] = rng.random_range(-1.0..1.0);
            y[RATES + k] = rng.random_range(-2.0..2.0);
        }
        for k in 0..4 {
            y[CONE_ANGLE + k] += rng.random_range(-0.5..0.5);
        }
        starts.push(y);
        let mut u = [0.0; 8];
        for k in 0..4 {
            u[k] = rng.random_range(-30.0..30.0);
            u[4 + k] = rng.random_range(300.0..450.0);
        }
        inputs.push(u);
    }
    let flat: Vec<f64> = inputs.iter().flatten().copied().collect();
    let single: Vec<State> = starts
        .iter()
        .zip(&inputs)
        .map(|(y0, u)| {
            let mut b = Batch::new(Params::default(), 1, 1).unwrap();
            b.states_mut()[0] = *y0;
            for _ in 0..5 {
                b.step(u, 10).unwrap();
            }
            b.states()[0]
        })
        .collect();
    for threads in [1, 2, 3] {
        let mut b = Batch::new(Params::default(), n, threads).unwrap();
        b.states_mut().copy_from_slice(&starts);
        for _ in 0..5 {
            b.step(&flat, 10).unwrap();
        }
        for (i, (a, s)) in b.states().iter().zip(&single).enumerate() {
            assert!(
                a.iter().zip(s).all(|(x, y)| x.to_bits() == y.to_bits()),
                "vehicle {i} differs with {threads} threads"
            );
        }
    }
}

/// After 20 ms toward a 400 rad/s command from rest, a rotor motor with time constant τ is at
/// 400·(1 − e^(−0.02/τ)); returns that rate.
fn assert_rotor_rate_after_20_ms(y: &State, tau: f64) -> f64 {
    let expected = 400.0 * (1.0 - (-0.02f64 / tau).exp());
    assert!(
        (y[ROTOR_RATE] - expected).abs() < 1e-4,
        "{} vs {expected}",
        y[ROTOR_RATE]
    );
    expected
}

#[test]
fn motor_lag_follows_a_first_order_response() {
    let tau = 0.02;
    let model = Model::new(Params {
        rotor_motor_tau: tau,
        cone_motor_tau: tau,
        ..Params::default()
    })
    .unwrap();
    let mut y = hover_state();
    let u = [10.0, 10.0, 10.0, 10.0, 400.0, 400.0, 400.0, 400.0];
    for _ in 0..20 {
        model.step(&mut y, &u, 1);
    }
    let expected = assert_rotor_rate_after_20_ms(&y, tau);
    assert!((y[CONE_RATE] - expected / 40.0).abs() < 1e-5);
}

#[test]
fn a_lagged_rotor_motor_with_an_ideal_cone_motor_follows_its_own_lag() {
    // Only the rotor motors lag: the rotor rate follows 1 − e^(−t/τ) while the cone rate is
    // applied at once.
    let tau = 0.02;
    let model = Model::new(Params {
        rotor_motor_tau: tau,
        ..Params::default()
    })
    .unwrap();
    let mut y = hover_state();
    let u = [10.0, 10.0, 10.0, 10.0, 400.0, 400.0, 400.0, 400.0];
    model.step(&mut y, &u, 20);
    assert_rotor_rate_after_20_ms(&y, tau);
    assert_eq!(y[CONE_RATE], 10.0);
    // The cone angle advanced at the applied rate for 20 ms.
    assert!(
        (y[CONE_ANGLE] - (HOVER_CONE_ANGLES[0] + 0.2)).abs() < 1e-12,
        "{}",
        y[CONE_ANGLE]
    );
}

#[test]
fn invalid_parameters_name_the_field() {
    let cases: [(Params, &str); 5] = [
        (
            Params {
                phi: PI / 4.0,
                ..Params::default()
            },
            "phi",
        ),
        (
            Params {
                phi: -0.1,
                ..Params::default()
            },
            "phi",
        ),
        (
            Params {
                mass: 0.0,
                ..Params::default()
            },
            "mass",
        ),
        (
            Params {
                dt: -1e-3,
                ..Params::default()
            },
            "dt",
        ),
        (
            Params {
                k_f: f64::NAN,
                ..Params::default()
            },
            "k_f",
        ),
    ];
    for (p, field) in cases {
        let err = Model::new(p).unwrap_err().to_string();
        assert!(err.starts_with(field), "{err}");
    }
}

/// A rotor spinning about its own axis carries I_R,axial·ϖ along that axis, whatever its transverse
/// inertia; a body turning about an axis across a stopped rotor adds I_R,transverse per rotor.
#[test]
fn rotor_momentum_is_axial_inertia_times_the_spin_along_the_rotor_axis() {
    let ra = 2.0e-5;
    let speed = 500.0;
    let mut spinning = rest_state();
    spinning[CONE_ANGLE..CONE_ANGLE + 4].copy_from_slice(&HOVER_CONE_ANGLES);
    spinning[ROTOR_RATE] = speed;
    let mut turning = rest_state();
    turning[CONE_ANGLE..CONE_ANGLE + 4].copy_from_slice(&HOVER_CONE_ANGLES);
    turning[RATES] = 1.0;
    let base = |rt: f64| Params {
        rotor_inertia_axial: ra,
        rotor_inertia_transverse: rt,
        ..Params::default()
    };
    for rt in [0.0, 0.5 * ra, 0.9 * ra] {
        let m = Model::new(base(rt)).unwrap();
        let h = m.angular_momentum_body(&spinning);
        let axis = m.rotor_axis(0, spinning[CONE_ANGLE]);
        assert!(
            (h.norm() - ra * speed).abs() < 1e-12 * ra * speed,
            "rt = {rt}: |H| = {}",
            h.norm()
        );
        assert!(
            (h.normalize().dot(&axis).abs() - 1.0).abs() < 1e-12,
            "rt = {rt}: H not along Z_R1"
        );
        // Turning about X_B with every motor stopped: body, cones and rotors; the rotors add
        // rt + (ra − rt)(z·x)² each, so raising rt from 0 adds 4·rt·(1 − (z·x)²) in all.
        let h0 = Model::new(base(0.0)).unwrap().angular_momentum_body(&turning);
        let h1 = m.angular_momentum_body(&turning);
        let expected: f64 = (0..4)
            .map(|k| rt * (1.0 - m.rotor_axis(k, turning[CONE_ANGLE + k]).x.powi(2)))
            .sum();
        assert!(
            (h1.x - h0.x - expected).abs() < 1e-15,
            "rt = {rt}: {} vs {}",
            h1.x - h0.x,
            expected
        );
    }
}
