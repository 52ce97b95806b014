//! The task definition of the environment core, rebuilt from the documented formulas: action mapping
//! and eq. 37, observation layout, reward, termination and truncation, the start distribution, fault
//! injection, autoreset, snapshots, and determinism across worker-thread counts.
//!
//! Expected values are computed here from the README's task table and the paper's closed forms
//! (eq. 28-33), not by calling the functions under test.

use std::f64::consts::PI;

use quadcone_gym::batch::PARALLEL_MIN;
use quadcone_gym::env::sensors::Sensed;
use quadcone_gym::env::{observe, Autoreset, EnvConfig, EnvCore, Goal, Mode, Reference, Slot, OBS_LEN_V0 as OBS_LEN};
use quadcone_gym::model::attitude;
use quadcone_gym::model::{rest_state, CONE_ANGLE, CONE_RATE, POS, QUAT, RATES, ROTOR_RATE, VEL};
use quadcone_gym::{Params, State};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const MG: f64 = 0.429 * 9.8;
const K_F: f64 = 8.048e-6;

/// Eq. 32-33: θ̇_c = √(mg/4k_f) / cos²φ.
fn theta_c(phi: f64) -> f64 {
    (MG / (4.0 * K_F)).sqrt() / phi.cos().powi(2)
}

/// Eq. 28-29: ϖ_1 = √(mg/4k_f), ϖ_2 = √(mg/(4k_f cos 2φ)).
fn hover_rates(phi: f64) -> (f64, f64) {
    ((MG / (4.0 * K_F)).sqrt(), (MG / (4.0 * K_F * (2.0 * phi).cos())).sqrt())
}

/// The defaults of `QuadCone-v0`: φ = π/10, rate limits derived (0), 10 substeps, target (0, 0, 1),
/// fault window 1-5 s, 1000 steps, 2 m.
fn config(mode: Mode) -> EnvConfig {
    config_with(mode, (1.0, 5.0), 1000)
}

fn config_with(mode: Mode, window: (f64, f64), max_steps: u32) -> EnvConfig {
    EnvConfig {
        mode,
        fault_window: window,
        max_steps,
        ..EnvConfig::default()
    }
    .validated()
    .unwrap()
}

/// The observation of an exactly sensed state.
fn exact(y: &State, applied: &[f64; 8]) -> Sensed {
    Sensed {
        state: *y,
        rotation: attitude(y).to_rotation_matrix(),
        motor: *applied,
    }
}

fn core(mode: Mode, seed: u64) -> EnvCore {
    let mut c = EnvCore::new(config(mode), 1, 1).unwrap();
    c.seed(0, seed);
    c.reset(0, true);
    c
}

/// Body→world rotation matrix of the quaternion (w, x, y, z).
fn rotation(q: [f64; 4]) -> [[f64; 3]; 3] {
    let [w, x, y, z] = q;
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

fn quat(y: &State) -> [f64; 4] {
    [y[QUAT], y[QUAT + 1], y[QUAT + 2], y[QUAT + 3]]
}

fn unit_quaternion(rng: &mut StdRng) -> [f64; 4] {
    let q: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    q.map(|v| v / n)
}

fn norm3(y: &State, i: usize) -> f64 {
    (y[i] * y[i] + y[i + 1] * y[i + 1] + y[i + 2] * y[i + 2]).sqrt()
}

#[test]
fn derived_rate_limits_are_twice_the_hover_rates() {
    let cfg = config(Mode::Healthy);
    let phi = PI / 10.0;
    let p = &cfg.params;
    assert!(
        (p.cone_rate_max - 2.0 * theta_c(phi)).abs() < 1e-9,
        "{}",
        p.cone_rate_max
    );
    assert!(
        (p.rotor_rate_max - 2.0 * hover_rates(phi).1).abs() < 1e-9,
        "{}",
        p.rotor_rate_max
    );
    assert!((cfg.control_dt() - 0.01).abs() < 1e-15);
    assert_eq!(cfg.position_bound(), 4.0);
}

#[test]
fn healthy_actions_map_to_rates_then_into_eq_37() {
    let c = core(Mode::Healthy, 0);
    let p = c.config().params;
    let mut rng = StdRng::seed_from_u64(1);
    for _ in 0..2000 {
        let a: [f64; 8] = std::array::from_fn(|_| rng.random_range(-1.5..1.5));
        let u = c.map_action(&a, [false; 4]);
        for k in 0..4 {
            let (ac, ar) = (a[k].clamp(-1.0, 1.0), a[4 + k].clamp(-1.0, 1.0));
            let w = 0.5 * (ar + 1.0) * p.rotor_rate_max;
            let cone = (ac * p.rotor_rate_max / 10.0).clamp(-w / 10.0, w / 10.0);
            assert!(
                (u[4 + k] - w).abs() <= 1e-12 * p.rotor_rate_max,
                "rotor {k}: {} vs {w}",
                u[4 + k]
            );
            assert!(
                (u[k] - cone).abs() <= 1e-12 * p.rotor_rate_max,
                "cone {k}: {} vs {cone}",
                u[k]
            );
            // Eq. 37, normal mode, exactly in floating point.
            assert!(u[4 + k] >= 10.0 * u[k].abs(), "arm {k}: {u:?}");
        }
    }
    // The ends of the action range: full rotor rate, and the cone at a tenth of it.
    let u = c.map_action(&[1.0, -1.0, 0.0, 1.0, 1.0, 1.0, -1.0, 1.0], [false; 4]);
    assert_eq!(u[4], p.rotor_rate_max);
    assert_eq!(u[6], 0.0);
    assert_eq!(u[2], 0.0);
    assert!((u[0] - p.rotor_rate_max / 10.0).abs() < 1e-9 && (u[1] + p.rotor_rate_max / 10.0).abs() < 1e-9);
}

#[test]
fn failed_rotor_actions_drive_only_forward_cone_rates() {
    let c = core(Mode::RotorLoss, 0);
    let p = c.config().params;
    for a in [-2.0, -1.0, -0.5, 0.0, 0.3, 1.0, 3.0] {
        let u = c.map_action(&[a, a, a, a, 1.0, 1.0, 1.0, 1.0], [true; 4]);
        let expected = 0.5 * (a.clamp(-1.0, 1.0) + 1.0) * p.cone_rate_max;
        for k in 0..4 {
            assert!((u[k] - expected).abs() < 1e-9, "a = {a}: {} vs {expected}", u[k]);
            assert_eq!(u[4 + k], 0.0);
        }
    }
    // With reverse cone rates allowed (eq. 37 as written), a = −1 is full reverse.
    let cfg = EnvConfig {
        mode: Mode::RotorLoss,
        target: [0.0; 3],
        allow_reverse_cone: true,
        ..EnvConfig::default()
    };
    let rev = EnvCore::new(cfg, 1, 1).unwrap();
    let u = rev.map_action(&[-1.0, -0.5, 0.5, 1.0, 1.0, 1.0, 1.0, 1.0], [true; 4]);
    let m = rev.config().params.cone_rate_max;
    for (k, a) in [-1.0, -0.5, 0.5, 1.0].iter().enumerate() {
        assert!((u[k] - a * m).abs() < 1e-9, "{u:?}");
        assert_eq!(u[4 + k], 0.0);
    }
}

#[test]
fn observation_entries_rebuild_from_the_state() {
    let mut rng = StdRng::seed_from_u64(4);
    for (mode, failed) in [(Mode::Healthy, false), (Mode::RotorLoss, true)] {
        let cfg = config(mode);
        let p = cfg.params;
        for _ in 0..200 {
            let mut y = rest_state();
            for k in 0..3 {
                y[POS + k] = cfg.target[k] + rng.random_range(-1.5..1.5);
                y[VEL + k] = rng.random_range(-5.0..5.0);
                y[RATES + k] = rng.random_range(-5.0..5.0);
            }
            y[QUAT..QUAT + 4].copy_from_slice(&unit_quaternion(&mut rng));
            for k in 0..4 {
                y[CONE_ANGLE + k] = rng.random_range(-20.0..20.0);
            }
            let applied: [f64; 8] = std::array::from_fn(|k| {
                if k < 4 {
                    rng.random_range(-p.cone_rate_max..p.cone_rate_max)
                } else {
                    rng.random_range(0.0..p.rotor_rate_max)
                }
            });
            let o = observe(
                &cfg,
                &exact(&y, &applied),
                [failed; 4],
                &Reference::Fixed { centre: cfg.target },
                0.0,
            );
            let r = rotation(quat(&y));
            let mut e = [0f64; OBS_LEN];
            for k in 0..3 {
                e[k] = y[POS + k] - cfg.target[k];
                e[3 + k] = y[VEL + k];
                e[15 + k] = y[RATES + k];
            }
            for i in 0..3 {
                for j in 0..3 {
                    e[6 + 3 * i + j] = r[i][j];
                }
            }
            for k in 0..4 {
                e[18 + k] = y[CONE_ANGLE + k].sin();
                e[22 + k] = y[CONE_ANGLE + k].cos();
                e[26 + k] = applied[k] / p.cone_rate_max;
                e[30 + k] = applied[4 + k] / p.rotor_rate_max;
            }
            e[34] = if failed { 1.0 } else { 0.0 };
            for k in 0..OBS_LEN {
                assert!(
                    (o[k] as f64 - e[k]).abs() <= 1e-6 * (1.0 + e[k].abs()),
                    "entry {k}: {} vs {}",
                    o[k],
                    e[k]
                );
            }
        }
    }
}

#[test]
fn observation_is_clipped_into_its_documented_bounds() {
    let cfg = config(Mode::Healthy);
    let mut y = rest_state();
    y[POS] = 100.0;
    y[POS + 1] = -100.0;
    y[VEL + 2] = 1e3;
    y[VEL] = -1e3;
    y[RATES] = 1e3;
    y[RATES + 2] = -1e3;
    let o = observe(
        &cfg,
        &exact(&y, &[0.0; 8]),
        [false; 4],
        &Reference::Fixed { centre: cfg.target },
        0.0,
    );
    // Position error within ±2·terminate_distance, velocity within ±20 m/s, body rates ±50 rad/s.
    assert_eq!((o[0], o[1], o[2]), (4.0, -4.0, -1.0));
    assert_eq!((o[3], o[5]), (-20.0, 20.0));
    assert_eq!((o[15], o[17]), (50.0, -50.0));
    let (lo, hi) = cfg.observation_bounds();
    let expected_hi: [f32; OBS_LEN] = std::array::from_fn(|k| match k {
        0..=2 => 4.0,
        3..=5 => 20.0,
        15..=17 => 50.0,
        _ => 1.0,
    });
    let expected_lo: [f32; OBS_LEN] = std::array::from_fn(|k| match k {
        0..=2 => -4.0,
        3..=5 => -20.0,
        15..=17 => -50.0,
        30..=34 => 0.0,
        _ => -1.0,
    });
    assert_eq!(hi[..OBS_LEN], expected_hi);
    assert_eq!(lo[..OBS_LEN], expected_lo);
}

#[test]
fn reward_and_its_terms_follow_the_documented_weights() {
    let mut rng = StdRng::seed_from_u64(9);
    let mut c = core(Mode::Healthy, 3);
    for _ in 0..100 {
        c.reset(0, true);
        let mut y = c.slots()[0].state;
        for k in 0..3 {
            y[POS + k] += rng.random_range(-0.5..0.5);
            y[VEL + k] = rng.random_range(-2.0..2.0);
            y[RATES + k] = rng.random_range(-2.0..2.0);
        }
        c.slots_mut()[0].state = y;
        let a: [f32; 8] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        c.step(&a, Autoreset::Disabled).unwrap();
        let s = &c.slots()[0];
        let y = s.state;
        let target = [0.0, 0.0, 1.0];
        let d =
            ((y[POS] - target[0]).powi(2) + (y[POS + 1] - target[1]).powi(2) + (y[POS + 2] - target[2]).powi(2)).sqrt();
        let cos_tilt = rotation(quat(&y))[2][2];
        let terms = [
            1.0,
            -d,
            -0.1 * norm3(&y, VEL),
            -0.02 * norm3(&y, RATES),
            -0.5 * (1.0 - cos_tilt),
        ];
        for k in 0..5 {
            assert!(
                (s.out.terms[k] - terms[k]).abs() < 1e-12,
                "term {k}: {:?} vs {terms:?}",
                s.out.terms
            );
        }
        assert!((s.out.reward - terms.iter().sum::<f64>()).abs() < 1e-12);
        assert!(!s.out.terminated && !s.out.truncated && !s.out.diverged);
    }
}

/// Puts the vehicle at rest at `distance` below the target and takes one step at zero action in
/// rotor-loss mode; returns whether it terminated and the distance after the step.
fn step_from_distance(distance: f64) -> (bool, f64) {
    let mut c = core(Mode::RotorLoss, 0);
    c.reset(0, false);
    let mut y = c.slots()[0].state;
    y[POS + 2] = 1.0 - distance;
    y[VEL..VEL + 3].copy_from_slice(&[0.0; 3]);
    c.slots_mut()[0].state = y;
    // a = 0 maps to the cone rate θ̇_max/2 = θ̇_c: almost no vertical motion within 10 ms.
    c.step(&[0.0; 8], Autoreset::Disabled).unwrap();
    let s = &c.slots()[0];
    let after = (s.state[POS].powi(2) + s.state[POS + 1].powi(2) + (s.state[POS + 2] - 1.0).powi(2)).sqrt();
    (s.out.terminated, after)
}

#[test]
fn termination_flips_exactly_at_the_terminate_distance() {
    let (inside, d_in) = step_from_distance(2.0 - 1e-3);
    let (outside, d_out) = step_from_distance(2.0 + 1e-3);
    assert!(d_in < 2.0 && d_out > 2.0, "{d_in}, {d_out}");
    assert!(!inside, "terminated at {d_in} m");
    assert!(outside, "not terminated at {d_out} m");
}

#[test]
fn episodes_truncate_at_max_steps_and_never_without_a_limit() {
    for max_steps in [0u32, 1, 7] {
        let mut c = EnvCore::new(config_with(Mode::Healthy, (1.0, 5.0), max_steps), 1, 1).unwrap();
        c.reset(0, false);
        let hover = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        for step in 1..=10u32 {
            // a = 0 is half the rotor range, ϖ_2: near hover, so the episode is not terminated.
            c.step(&hover, Autoreset::Disabled).unwrap();
            let s = &c.slots()[0];
            assert!(!s.out.terminated);
            let should = max_steps > 0 && step >= max_steps;
            assert_eq!(s.out.truncated, should, "max_steps {max_steps}, step {step}");
            assert_eq!(s.done, should);
            assert_eq!(s.steps, step);
            if should {
                break;
            }
        }
    }
}

#[test]
fn the_start_distribution_stays_inside_and_fills_its_documented_ranges() {
    let deg = PI / 180.0;
    for mode in [Mode::Healthy, Mode::RotorLoss, Mode::FaultInjection] {
        let mut c = EnvCore::new(config(mode), 1, 1).unwrap();
        // Per quantity: lowest and highest offset from nominal seen.
        let mut lo = [f64::INFINITY; 16];
        let mut hi = [f64::NEG_INFINITY; 16];
        let bounds = [
            0.1,
            0.1,
            0.1,
            0.1,
            0.1,
            0.1,
            5.0 * deg,
            5.0 * deg,
            10.0 * deg,
            0.1,
            0.1,
            0.1,
            0.05,
            0.05,
            0.05,
            0.05,
        ];
        for seed in 0..500u64 {
            c.seed(0, 5000 + seed);
            c.reset(0, true);
            let s = &c.slots()[0];
            let y = s.state;
            let r = rotation(quat(&y));
            // Roll, pitch, yaw of R = R_Z(ψ) R_Y(θ) R_X(φ) (eq. 17).
            let roll = r[2][1].atan2(r[2][2]);
            let pitch = (-r[2][0]).asin();
            let yaw = r[1][0].atan2(r[0][0]);
            let failed = mode == Mode::RotorLoss;
            let cone: [f64; 4] = if failed {
                // A common random phase, then ±0.05 per arm: offsets from the mean of the four.
                let mean = (0..4).map(|k| y[CONE_ANGLE + k]).sum::<f64>() / 4.0;
                std::array::from_fn(|k| y[CONE_ANGLE + k] - mean)
            } else {
                std::array::from_fn(|k| y[CONE_ANGLE + k] - [0.0, PI, 0.0, PI][k])
            };
            let offsets = [
                y[POS],
                y[POS + 1],
                y[POS + 2] - 1.0,
                y[VEL],
                y[VEL + 1],
                y[VEL + 2],
                roll,
                pitch,
                yaw,
                y[RATES],
                y[RATES + 1],
                y[RATES + 2],
                cone[0],
                cone[1],
                cone[2],
                cone[3],
            ];
            for j in 0..16 {
                let bound = if failed && j >= 12 { 0.1 } else { bounds[j] };
                assert!(
                    offsets[j].abs() <= bound + 1e-12,
                    "{mode:?} seed {seed}: quantity {j} = {}",
                    offsets[j]
                );
                lo[j] = lo[j].min(offsets[j]);
                hi[j] = hi[j].max(offsets[j]);
            }
            let (w1, w2) = hover_rates(PI / 10.0);
            let rates: [f64; 8] = if failed {
                let c = theta_c(PI / 10.0);
                [c, c, c, c, 0.0, 0.0, 0.0, 0.0]
            } else {
                [0.0, 0.0, 0.0, 0.0, w1, w2, w1, w2]
            };
            for k in 0..8 {
                assert!(
                    (y[CONE_RATE + k] - rates[k]).abs() < 1e-9,
                    "{mode:?}: rates {:?}",
                    &y[CONE_RATE..]
                );
            }
            assert_eq!(s.any_failed(), failed);
            assert_eq!(s.steps, 0);
            assert!(!s.done);
            match mode {
                Mode::FaultInjection => {
                    let k = s.fault_step.expect("a fault step");
                    assert!((100..=500).contains(&k), "fault step {k} outside 1-5 s");
                }
                _ => assert_eq!(s.fault_step, None),
            }
        }
        for j in 0..12 {
            assert!(
                lo[j] < -0.9 * bounds[j] && hi[j] > 0.9 * bounds[j],
                "{mode:?}: quantity {j} spans only [{}, {}] of ±{}",
                lo[j],
                hi[j],
                bounds[j]
            );
        }
        if mode != Mode::RotorLoss {
            for j in 12..16 {
                assert!(
                    lo[j] < -0.045 && hi[j] > 0.045,
                    "{mode:?}: cone {j} spans [{}, {}]",
                    lo[j],
                    hi[j]
                );
            }
        }
    }
}

#[test]
fn the_rotor_loss_phase_is_drawn_over_the_whole_turn() {
    let mut c = EnvCore::new(config(Mode::RotorLoss), 1, 1).unwrap();
    let mut seen = [false; 8];
    for seed in 0..200u64 {
        c.seed(0, seed);
        c.reset(0, true);
        let y = c.slots()[0].state;
        let mean = (0..4).map(|k| y[CONE_ANGLE + k]).sum::<f64>() / 4.0;
        assert!((-0.05..2.0 * PI + 0.05).contains(&mean), "phase {mean}");
        seen[((mean.rem_euclid(2.0 * PI)) / (PI / 4.0)) as usize % 8] = true;
    }
    assert!(seen.iter().all(|s| *s), "{seen:?}");
}

#[test]
fn the_nominal_start_is_the_documented_hover() {
    for mode in [Mode::Healthy, Mode::RotorLoss, Mode::FaultInjection] {
        let mut c = core(mode, 1);
        c.reset(0, false);
        let y = c.slots()[0].state;
        assert_eq!(&y[POS..POS + 3], &[0.0, 0.0, 1.0]);
        assert_eq!(&y[VEL..VEL + 3], &[0.0; 3]);
        assert_eq!(&y[QUAT..QUAT + 4], &[1.0, 0.0, 0.0, 0.0]);
        assert_eq!(&y[RATES..RATES + 3], &[0.0; 3]);
        let cones = if mode == Mode::RotorLoss {
            [0.0; 4]
        } else {
            [0.0, PI, 0.0, PI]
        };
        assert_eq!(&y[CONE_ANGLE..CONE_ANGLE + 4], &cones);
        let o = c.slots()[0].out;
        assert!(o.reset && !o.terminated && !o.truncated && o.reward == 0.0);
        assert_eq!(o.obs[34], if mode == Mode::RotorLoss { 1.0 } else { 0.0 });
    }
}

#[test]
fn fault_injection_kills_the_rotor_motors_at_the_drawn_step() {
    let mut faults = std::collections::BTreeSet::new();
    for seed in 0..40 {
        let mut c = EnvCore::new(config_with(Mode::FaultInjection, (0.05, 0.2), 0), 1, 1).unwrap();
        c.seed(0, seed);
        c.reset(0, true);
        let k = c.slots()[0].fault_step.unwrap();
        assert!((5..=20).contains(&k), "fault step {k} outside the window");
        faults.insert(k);
        for step in 0..25u32 {
            c.step(&[0.0; 8], Autoreset::Disabled).unwrap();
            let s = &c.slots()[0];
            assert_eq!(s.any_failed(), step >= k, "step {step}, fault at {k}");
            let rotors = &s.out.applied[4..];
            if s.any_failed() {
                assert!(rotors.iter().all(|w| *w == 0.0), "step {step}: {rotors:?}");
                assert!(s.state[ROTOR_RATE..ROTOR_RATE + 4].iter().all(|w| *w == 0.0));
                assert_eq!(s.out.obs[34], 1.0);
            } else {
                assert!(rotors.iter().all(|w| *w > 0.0));
                assert_eq!(s.out.obs[34], 0.0);
            }
        }
    }
    assert!(faults.len() >= 8, "fault steps drawn: {faults:?}");
    assert!(faults.contains(&5) || faults.contains(&20), "{faults:?}");
}

#[test]
fn a_window_of_one_instant_fixes_the_fault_step() {
    let mut c = EnvCore::new(config_with(Mode::FaultInjection, (0.3, 0.3), 0), 1, 1).unwrap();
    for seed in 0..5 {
        c.seed(0, seed);
        c.reset(0, true);
        assert_eq!(c.slots()[0].fault_step, Some(30));
    }
}

#[test]
fn divergence_during_integration_terminates_with_the_last_finite_state() {
    // A start inside the divergence bound (|x| ≤ 1e6) that blows up while it is integrated: body
    // rates of 1e5 rad/s about a non-principal axis make the gyroscopic terms explode within a step.
    let mut c = core(Mode::Healthy, 0);
    let mut y = c.slots()[0].state;
    y[RATES..RATES + 3].copy_from_slice(&[9e5, -7e5, 8e5]);
    c.slots_mut()[0].state = y;
    let obs_before = c.slots()[0].out.obs;
    c.step(&[0.0; 8], Autoreset::Disabled).unwrap();
    let s = &c.slots()[0];
    assert!(s.out.diverged && s.out.terminated && !s.out.truncated);
    assert_eq!(s.state, y, "the state before the step is kept");
    assert_eq!(s.out.obs, obs_before);
    assert_eq!((s.out.reward, s.out.terms), (0.0, [0.0; 5]));
    assert!(s.done);
}

#[test]
fn a_bounded_start_that_stays_bounded_is_not_divergence() {
    let mut c = core(Mode::Healthy, 0);
    let mut y = c.slots()[0].state;
    // Large but harmless: far away (terminates) but finite and bounded after the step.
    y[POS] = 5e5;
    c.slots_mut()[0].state = y;
    c.step(&[0.0; 8], Autoreset::Disabled).unwrap();
    let s = &c.slots()[0];
    assert!(!s.out.diverged && s.out.terminated);
    assert_eq!(s.out.obs[0], 4.0);
}

#[test]
fn next_step_autoreset_resets_and_ignores_the_action() {
    let mut c = EnvCore::new(config_with(Mode::Healthy, (1.0, 5.0), 3), 1, 1).unwrap();
    c.seed(0, 42);
    c.reset(0, true);
    for _ in 0..3 {
        c.step(&[0.0; 8], Autoreset::NextStep).unwrap();
    }
    assert!(c.slots()[0].done && c.slots()[0].out.truncated);
    let mut fresh = EnvCore::new(config_with(Mode::Healthy, (1.0, 5.0), 3), 1, 1).unwrap();
    fresh.seed(0, 42);
    fresh.reset(0, true);
    for _ in 0..3 {
        fresh.step(&[0.0; 8], Autoreset::Disabled).unwrap();
    }
    fresh.reset(0, true);
    c.step(&[1.0; 8], Autoreset::NextStep).unwrap();
    let (a, b) = (&c.slots()[0], &fresh.slots()[0]);
    assert_eq!(a.state, b.state, "the autoreset is the next draw of the stream");
    assert!(a.out.reset && !a.done && a.steps == 0 && !a.out.truncated);
    assert_eq!(a.out.obs, b.out.obs);
    // Without autoreset the finished episode keeps stepping as told.
    c.step(&[0.0; 8], Autoreset::Disabled).unwrap();
    assert!(!c.slots()[0].out.reset && c.slots()[0].steps == 1);
}

#[test]
fn same_step_autoreset_keeps_the_final_observation_apart() {
    let mut c = EnvCore::new(config_with(Mode::Healthy, (1.0, 5.0), 2), 1, 1).unwrap();
    c.seed(0, 7);
    c.reset(0, true);
    let mut plain = EnvCore::new(config_with(Mode::Healthy, (1.0, 5.0), 2), 1, 1).unwrap();
    plain.seed(0, 7);
    plain.reset(0, true);
    let a = [0.1f32, -0.2, 0.3, 0.0, 0.5, 0.2, -0.1, 0.0];
    c.step(&a, Autoreset::SameStep).unwrap();
    plain.step(&a, Autoreset::Disabled).unwrap();
    assert!(!c.slots()[0].out.reset);
    c.step(&a, Autoreset::SameStep).unwrap();
    plain.step(&a, Autoreset::Disabled).unwrap();
    let (s, p) = (&c.slots()[0], &plain.slots()[0]);
    assert!(s.out.reset && s.out.truncated && !s.done && s.steps == 0);
    assert_eq!(s.out.final_obs, p.out.obs);
    assert_eq!(s.out.reward, p.out.reward);
    assert_eq!(s.out.terms, p.out.terms);
    // The ended episode's last step in the final info, its rates, terms and faults; the rest is the new
    // episode's, as the reset that starts it reports it.
    let f = &s.out.final_info;
    assert!(f.truncated && !f.terminated && f.steps == 2);
    assert_eq!(
        (f.applied, f.terms, f.failed, f.fault_step),
        (p.out.applied, p.out.terms, p.failed(), p.fault_step)
    );
    assert_eq!(
        f.distance,
        quadcone_gym::env::distance(&Goal::fixed(c.config().target), &p.state)
    );
    assert_eq!(f.state, p.state);
    plain.reset(0, true);
    assert_eq!(s.out.obs, plain.slots()[0].out.obs);
    assert_eq!(s.out.applied, plain.slots()[0].out.applied);
    assert_eq!(s.state, plain.slots()[0].state);
}

#[test]
fn snapshots_restore_and_continue_bitwise() {
    let mut c = EnvCore::new(config_with(Mode::FaultInjection, (0.05, 0.11), 12), 3, 1).unwrap();
    for i in 0..3 {
        c.seed(i, 100 + i as u64);
        c.reset(i, true);
    }
    let mut rng = StdRng::seed_from_u64(0);
    let actions: Vec<f32> = (0..24 * 40).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut truncations = 0;
    for t in 0..15 {
        c.step(&actions[24 * t..24 * (t + 1)], Autoreset::NextStep).unwrap();
        // Every step's snapshot restores to itself, the step that truncates included.
        truncations += c
            .slots()
            .iter()
            .filter(|s| s.out.truncated && !s.out.terminated)
            .count();
        let w = c.snapshot();
        let mut probe = EnvCore::new(config_with(Mode::FaultInjection, (0.05, 0.11), 12), 3, 1).unwrap();
        probe.restore(&w).unwrap();
        assert_eq!(probe.snapshot(), w, "step {t}");
        for (a, b) in probe.slots().iter().zip(c.slots()) {
            assert_eq!(
                (
                    a.out.terminated,
                    a.out.truncated,
                    a.out.diverged,
                    a.out.reset,
                    a.done,
                    a.any_failed()
                ),
                (
                    b.out.terminated,
                    b.out.truncated,
                    b.out.diverged,
                    b.out.reset,
                    b.done,
                    b.any_failed()
                )
            );
            assert_eq!(
                (a.out.obs, a.out.applied, a.out.reward),
                (b.out.obs, b.out.applied, b.out.reward)
            );
            assert_eq!((a.state, a.steps, a.fault_step), (b.state, b.steps, b.fault_step));
        }
    }
    assert!(truncations > 0);
    let words = c.snapshot();
    let mut copy = EnvCore::new(config_with(Mode::FaultInjection, (0.05, 0.11), 12), 3, 1).unwrap();
    copy.restore(&words).unwrap();
    assert_eq!(copy.snapshot(), words);
    for t in 15..40 {
        c.step(&actions[24 * t..24 * (t + 1)], Autoreset::NextStep).unwrap();
        copy.step(&actions[24 * t..24 * (t + 1)], Autoreset::NextStep).unwrap();
        assert_eq!(slot_bits(&c.slots()[0]), slot_bits(&copy.slots()[0]), "step {t}");
        assert_eq!(c.snapshot(), copy.snapshot(), "step {t}");
    }
    // Bytes that are not a snapshot, another format version, or a non-finite state are refused and
    // change nothing.
    let before = copy.snapshot();
    let err = copy.restore(&words[1..]).unwrap_err().to_string();
    assert!(err.starts_with("snapshot"), "{err}");
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v: serde_json::Value = serde_json::from_slice(&words).unwrap();
        f(&mut v);
        serde_json::to_vec(&v).unwrap()
    };
    let err = copy
        .restore(&edit(&|v| v["version"] = 99.into()))
        .unwrap_err()
        .to_string();
    assert!(err.contains("version 99"), "{err}");
    let nan = f64::NAN.to_bits();
    let err = copy
        .restore(&edit(&|v| v["slots"][0]["state"][0] = nan.into()))
        .unwrap_err()
        .to_string();
    assert!(err.contains("non-finite"), "{err}");
    assert!(copy
        .restore(&edit(&|v| v["slots"][2]["state"][3] = f64::INFINITY.to_bits().into()))
        .is_err());
    let err = copy
        .restore(&edit(&|v| {
            v["slots"].as_array_mut().unwrap().pop();
        }))
        .unwrap_err()
        .to_string();
    assert!(err.contains("2 envs"), "{err}");
    assert_eq!(copy.snapshot(), before);
}

fn slot_bits(s: &Slot) -> Vec<u64> {
    let mut v: Vec<u64> = s.state.iter().map(|x| x.to_bits()).collect();
    v.extend(s.out.obs.iter().map(|x| x.to_bits() as u64));
    v.extend(s.out.terms.iter().map(|x| x.to_bits()));
    v.extend(s.out.final_obs.iter().map(|x| x.to_bits() as u64));
    v.extend(s.out.applied.iter().map(|x| x.to_bits()));
    v.push(s.out.reward.to_bits());
    v.extend([
        s.steps as u64,
        s.fault_step.map_or(u64::MAX, |k| k as u64),
        s.any_failed() as u64,
        s.done as u64,
        s.out.terminated as u64,
        s.out.truncated as u64,
        s.out.diverged as u64,
        s.out.reset as u64,
        s.out.final_info.steps as u64,
        s.out.final_info.terminated as u64,
        s.out.final_info.truncated as u64,
        s.out.final_info.diverged as u64,
    ]);
    v
}

#[test]
fn worker_threads_give_bitwise_the_same_episodes() {
    // Enough environments that the worker threads really split the batch, short episodes so that
    // autoresets happen, and a fault window so early that fault draws and rotor failures happen.
    let n = 4 * PARALLEL_MIN;
    let steps = 60;
    let mut rng = StdRng::seed_from_u64(12);
    let actions: Vec<f32> = (0..n * 8 * steps).map(|_| rng.random_range(-1.0..1.0)).collect();
    for autoreset in [Autoreset::NextStep, Autoreset::SameStep] {
        let mut runs: Vec<(Vec<Vec<u64>>, usize, usize, usize)> = Vec::new();
        for threads in [1, 2, 3] {
            let mut cfg = config_with(Mode::FaultInjection, (0.05, 0.15), 20);
            cfg.terminate_distance = 0.15;
            let mut c = EnvCore::new(cfg, n, threads).unwrap();
            for i in 0..n {
                c.seed(i, 1 + i as u64);
                c.reset(i, true);
            }
            let (mut resets, mut faults, mut terminations) = (0, 0, 0);
            let mut trace = Vec::new();
            for t in 0..steps {
                let before: Vec<bool> = c.slots().iter().map(|s| s.any_failed()).collect();
                c.step(&actions[n * 8 * t..n * 8 * (t + 1)], autoreset).unwrap();
                for (s, was) in c.slots().iter().zip(before) {
                    resets += s.out.reset as usize;
                    faults += (s.any_failed() && !was) as usize;
                    terminations += s.out.terminated as usize;
                    trace.push(slot_bits(s));
                }
            }
            runs.push((trace, resets, faults, terminations));
        }
        let (first, resets, faults, terminations) = &runs[0];
        println!("{autoreset:?}: {resets} resets, {faults} faults, {terminations} terminations");
        assert!(*resets >= n * 2, "{resets} resets");
        assert!(*faults >= n * 2, "{faults} faults");
        assert!(*terminations > 0, "no termination");
        for (k, run) in runs.iter().enumerate().skip(1) {
            for (j, (a, b)) in first.iter().zip(&run.0).enumerate() {
                assert_eq!(a, b, "{} threads, env {} at step {}", k + 1, j % n, j / n);
            }
        }
    }
}

#[test]
fn bad_configurations_name_the_argument() {
    let base = Params {
        cone_rate_max: 0.0,
        rotor_rate_max: 0.0,
        ..Params::default()
    };
    let phi = PI / 10.0;
    let (tc, w2) = (theta_c(phi), hover_rates(phi).1);
    let new = |p: Params, substeps: usize, target: [f64; 3], window: (f64, f64), dist: f64| {
        EnvConfig {
            params: p,
            cone_rate_max: (p.cone_rate_max != 0.0).then_some(p.cone_rate_max),
            rotor_rate_max: (p.rotor_rate_max != 0.0).then_some(p.rotor_rate_max),
            substeps,
            target,
            fault_window: window,
            terminate_distance: dist,
            ..EnvConfig::default()
        }
        .validated()
    };
    let ok = |p: Params| new(p, 10, [0.0; 3], (1.0, 5.0), 2.0);
    // The rate limits may go down to 1.5 x the hover rates, not below.
    assert!(ok(Params {
        cone_rate_max: 1.5 * tc * (1.0 + 1e-12),
        ..base
    })
    .is_ok());
    assert!(ok(Params {
        rotor_rate_max: 1.5 * w2 * (1.0 + 1e-12),
        ..base
    })
    .is_ok());
    let cases: Vec<(Result<EnvConfig, _>, &str)> = vec![
        (
            ok(Params {
                cone_rate_max: 1.5 * tc * (1.0 - 1e-9),
                ..base
            }),
            "cone_rate_max",
        ),
        (
            ok(Params {
                rotor_rate_max: 1.5 * w2 * (1.0 - 1e-9),
                ..base
            }),
            "rotor_rate_max",
        ),
        (ok(Params { mass: -1.0, ..base }), "mass"),
        (new(base, 0, [0.0; 3], (1.0, 5.0), 2.0), "substeps"),
        (new(base, 10_001, [0.0; 3], (1.0, 5.0), 2.0), "substeps"),
        (new(base, 10, [0.0, f64::NAN, 0.0], (1.0, 5.0), 2.0), "target"),
        (new(base, 10, [0.0; 3], (5.0, 1.0), 2.0), "fault_window"),
        (new(base, 10, [0.0; 3], (-0.1, 1.0), 2.0), "fault_window"),
        (new(base, 10, [0.0; 3], (0.0, f64::INFINITY), 2.0), "fault_window"),
        (new(base, 10, [0.0; 3], (0.001, 0.009), 2.0), "fault_window"),
        (new(base, 10, [0.0; 3], (1.0, 5.0), 0.0), "terminate_distance"),
        (new(base, 10, [0.0; 3], (1.0, 5.0), f64::NAN), "terminate_distance"),
    ];
    for (k, (r, field)) in cases.into_iter().enumerate() {
        let err = r.map(|_| ()).unwrap_err().to_string();
        assert!(err.starts_with(field), "case {k}: {err}");
    }
    assert!(new(base, 10_000, [0.0; 3], (0.0, 0.0), 1e-3).is_ok());
    assert!(new(base, 1, [0.0; 3], (0.001, 0.001), 1e-3).is_ok());
    let err = EnvCore::new(config(Mode::Healthy), 0, 1)
        .err()
        .expect("0 envs refused")
        .to_string();
    assert!(err.starts_with("num_envs"), "{err}");
}

#[test]
fn bad_actions_are_refused_and_change_nothing() {
    let mut c = EnvCore::new(config(Mode::Healthy), 2, 1).unwrap();
    c.reset(0, true);
    c.reset(1, true);
    let before = c.snapshot();
    let err = c.step(&[0.0; 15], Autoreset::Disabled).unwrap_err().to_string();
    assert!(err.contains("15 values") && err.contains("need 16"), "{err}");
    let mut a = [0.0f32; 16];
    a[11] = f32::NAN;
    let err = c.step(&a, Autoreset::Disabled).unwrap_err().to_string();
    assert!(err.contains("index 11"), "{err}");
    a[11] = f32::INFINITY;
    assert!(c.step(&a, Autoreset::Disabled).is_err());
    assert_eq!(c.snapshot(), before);
    a[11] = 1e30;
    c.step(&a, Autoreset::Disabled).unwrap();
    assert_eq!(c.len(), 2);
    assert!(!c.is_empty());
}

#[test]
fn modes_parse_by_their_names() {
    for (name, mode) in Mode::NAMES
        .iter()
        .zip([Mode::Healthy, Mode::RotorLoss, Mode::FaultInjection])
    {
        assert_eq!(Mode::parse(name).unwrap(), mode);
    }
    let err = Mode::parse("hover").unwrap_err().to_string();
    assert!(err.starts_with("mode") && err.contains("\"hover\""), "{err}");
}

#[test]
fn the_position_bound_and_the_distance_follow_the_target_and_terminate_distance() {
    // Away from the defaults (target (0, 0, 1), 2 m), where 2·d and 2 + d, or p − t and p + t at
    // t = 0, would coincide.
    let cfg = EnvConfig {
        target: [0.3, -0.2, 1.5],
        terminate_distance: 0.5,
        ..EnvConfig::default()
    }
    .validated()
    .unwrap();
    assert_eq!(cfg.position_bound(), 1.0);
    let (lo, hi) = cfg.observation_bounds();
    assert_eq!((lo[0], hi[2]), (-1.0, 1.0));
    let mut y = rest_state();
    y[POS..POS + 3].copy_from_slice(&[0.6, 0.2, 1.0]);
    let d = quadcone_gym::env::distance(&Goal::fixed(cfg.target), &y);
    assert!((d - (0.09f64 + 0.16 + 0.25).sqrt()).abs() < 1e-15, "{d}");
    let o = observe(
        &cfg,
        &exact(&y, &[0.0; 8]),
        [false; 4],
        &Reference::Fixed { centre: cfg.target },
        0.0,
    );
    assert!((o[0] - 0.3).abs() < 1e-6 && (o[1] - 0.4).abs() < 1e-6 && (o[2] + 0.5).abs() < 1e-6);
    let mut c = EnvCore::new(cfg, 1, 1).unwrap();
    c.reset(0, false);
    assert_eq!(&c.slots()[0].state[POS..POS + 3], &[0.3, -0.2, 1.5]);
}

#[test]
fn the_fault_stops_lagged_rotor_motors_at_once() {
    // Prop. 6: a failed rotor motor is stuck at ϖ = 0 from the fault, even when the motors lag; the
    // cone motors keep their own (lagged) rates.
    let cfg = EnvConfig {
        mode: Mode::FaultInjection,
        fault_window: (0.05, 0.05),
        params: Params {
            cone_motor_tau: 0.02,
            rotor_motor_tau: 0.02,
            ..Params::default()
        },
        ..EnvConfig::default()
    };
    let mut c = EnvCore::new(cfg, 1, 1).unwrap();
    c.reset(0, true);
    for step in 0..8u32 {
        let cone_before = c.slots()[0].state[CONE_RATE..CONE_RATE + 4].to_vec();
        c.step(&[0.2, 0.2, 0.2, 0.2, 0.0, 0.0, 0.0, 0.0], Autoreset::Disabled)
            .unwrap();
        let s = &c.slots()[0];
        let rotors = &s.state[ROTOR_RATE..ROTOR_RATE + 4];
        if step >= 5 {
            assert!(rotors.iter().all(|w| *w == 0.0), "step {step}: {rotors:?}");
            assert!(s.state[CONE_RATE..CONE_RATE + 4]
                .iter()
                .zip(&cone_before)
                .all(|(a, b)| a != b || *b == 0.0));
        } else {
            assert!(rotors.iter().all(|w| *w > 300.0), "step {step}: {rotors:?}");
        }
    }
}

/// FNV-1a over the bits of a stream of f64.
fn fnv(values: impl Iterator<Item = f64>) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for v in values {
        for b in v.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
    }
    h
}

#[test]
fn v0_episodes_are_frozen() {
    // QuadCone-v0's trajectories stay bitwise as released: the start draws, fault instants, action
    // mapping and integration of 3 modes x 2 seeds x 300 steps, as digests of the code before the
    // scenario model (computed there with its own API, and equal here; tests/test_v0_frozen.py checks
    // more of the same through Python).
    let expected: [[u64; 2]; 3] = [
        [0x9d254d03ad0cc17a, 0xfec47f3a710a382d],
        [0x9e69d1272ba24092, 0x8bdbb1bc2097a475],
        [0x554c0fab5917453c, 0x8a1f064a3f2008a8],
    ];
    let mut got = [[0u64; 2]; 3];
    for (m, mode) in [Mode::Healthy, Mode::RotorLoss, Mode::FaultInjection]
        .into_iter()
        .enumerate()
    {
        for (j, seed) in [3u64, 2024].into_iter().enumerate() {
            let mut c = EnvCore::new(
                EnvConfig {
                    mode,
                    fault_window: (0.5, 1.5),
                    max_steps: 1000,
                    ..EnvConfig::default()
                },
                1,
                1,
            )
            .unwrap();
            c.seed(0, seed);
            c.reset(0, true);
            let mut rng = StdRng::seed_from_u64(seed);
            let mut trace = Vec::new();
            for _ in 0..300 {
                let a: [f32; 8] = std::array::from_fn(|_| rng.random_range(-0.2..0.2));
                c.step(&a, Autoreset::NextStep).unwrap();
                let s = &c.slots()[0];
                trace.extend(s.state);
                trace.extend(s.out.obs[..OBS_LEN].iter().map(|v| *v as f64));
                trace.push(s.out.reward);
            }
            got[m][j] = fnv(trace.into_iter());
        }
    }
    assert_eq!(got, expected, "{got:#x?}");
}
