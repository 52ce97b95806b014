//! The keyword interface of the env core: what each keyword sets (read back through the config and
//! `get`), how competing keywords combine (`PRECEDENCE`), and the settings refused because they cannot
//! do what they say. Each test states the rule from the docs and checks it on the parsed configuration.

use std::f64::consts::PI;

use quadcone_gym::env::config::{physics_from_keywords, EnvConfig, KEYWORDS, MAX_SUBSTEPS};
use quadcone_gym::env::disturbances::{Disturbances, MAX_GUSTS};
use quadcone_gym::env::faults::FailedRotors;
use quadcone_gym::env::{EnvCore, Mode, Value};
use quadcone_gym::params::{num, Error};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;

fn f(x: f64) -> Value {
    Value::Float(x)
}

fn list(xs: &[f64]) -> Value {
    Value::List(xs.iter().map(|x| Value::Float(*x)).collect())
}

fn build(items: &[(&str, Value)]) -> Result<EnvConfig, Error> {
    EnvConfig::from_keywords(items.iter().map(|(k, v)| (*k, v)))
}

fn v1(items: &[(&str, Value)]) -> Result<EnvConfig, Error> {
    let mut all = vec![("preset", Value::Text("v1".into()))];
    all.extend(items.iter().cloned());
    build(&all)
}

fn message(r: Result<EnvConfig, Error>) -> String {
    r.expect_err("the settings must be refused").to_string()
}

#[test]
fn range_keywords_are_parsed_to_their_bounds_and_read_back() {
    let c = build(&[("motor_tau_range", list(&[0.02, 0.03]))]).unwrap();
    assert_eq!(c.actuators.motor_tau_range, Some((0.02, 0.03)));
    assert_eq!(c.get("motor_tau_range"), Some(list(&[0.02, 0.03])));
    let c = build(&[("gust_duration", list(&[0.3, 0.7]))]).unwrap();
    assert_eq!(c.disturbances.gust_duration, (0.3, 0.7));
    assert_eq!(c.get("gust_duration"), Some(list(&[0.3, 0.7])));
}

#[test]
fn gusts_sets_the_number_of_gusts_drawn_per_episode() {
    for n in 0..=MAX_GUSTS {
        let c = build(&[("gusts", Value::Int(n as i64)), ("gust_max", f(0.3))]).unwrap();
        assert_eq!(c.disturbances.gusts, n);
        assert_eq!(c.get("gusts"), Some(Value::Int(n as i64)));
        let w = c.disturbances.draw(1.0, &mut ChaCha12Rng::seed_from_u64(3));
        assert_eq!(w.gusts.iter().filter(|g| g.duration > 0.0).count(), n);
    }
    assert!(message(build(&[("gusts", Value::Int(MAX_GUSTS as i64 + 1))])).starts_with("gusts = 5"));
}

#[test]
fn motor_tau_reads_back_only_when_both_time_constants_agree() {
    let c = build(&[("motor_tau", f(0.02))]).unwrap();
    assert_eq!(c.get("motor_tau"), Some(f(0.02)));
    assert_eq!((c.params.cone_motor_tau, c.params.rotor_motor_tau), (0.02, 0.02));
    let c = build(&[("motor_tau", f(0.02)), ("rotor_motor_tau", f(0.04))]).unwrap();
    assert_eq!(c.get("motor_tau"), Some(Value::None));
    assert_eq!((c.params.cone_motor_tau, c.params.rotor_motor_tau), (0.02, 0.04));
}

#[test]
fn an_explicit_time_constant_switches_the_presets_lag_draw_off() {
    assert_eq!(v1(&[]).unwrap().actuators.motor_tau_range, Some((0.01, 0.05)));
    for key in ["motor_tau", "cone_motor_tau", "rotor_motor_tau"] {
        let c = v1(&[(key, f(0.05))]).unwrap();
        assert_eq!(c.actuators.motor_tau_range, None, "{key}");
        assert!(!c.randomizes_model() || c.randomization.is_active());
    }
    let c = v1(&[("motor_tau", f(0.05))]).unwrap();
    assert_eq!((c.params.cone_motor_tau, c.params.rotor_motor_tau), (0.05, 0.05));
    // None switches the draw off; a range with a time constant is refused, naming both.
    assert_eq!(
        v1(&[("motor_tau_range", Value::None)])
            .unwrap()
            .actuators
            .motor_tau_range,
        None
    );
    let err = message(v1(&[("motor_tau", f(0.05)), ("motor_tau_range", list(&[0.01, 0.02]))]));
    assert!(
        err.contains("motor_tau_range") && err.contains("motor_tau = 0.05"),
        "{err}"
    );
}

#[test]
fn an_explicit_nominal_value_switches_its_presets_draw_off_and_keeps_an_explicit_width() {
    let base = v1(&[]).unwrap().randomization;
    assert!(base.mass > 0.0 && base.inertia > 0.0 && base.k_f > 0.0 && base.k_m > 0.0);
    let c = v1(&[("mass", f(0.5))]).unwrap();
    assert_eq!((c.params.mass, c.randomization.mass), (0.5, 0.0));
    assert_eq!(c.randomization.k_f, base.k_f, "only the given quantity's draw is off");
    let c = v1(&[("body_inertia", list(&[3e-3, 3e-3, 5e-3]))]).unwrap();
    assert_eq!(c.randomization.inertia, 0.0);
    let c = v1(&[("k_f", f(9e-6)), ("k_m", f(3e-7))]).unwrap();
    assert_eq!((c.randomization.k_f, c.randomization.k_m), (0.0, 0.0));
    let c = v1(&[("mass", f(0.5)), ("randomize_mass", f(0.1))]).unwrap();
    assert_eq!((c.params.mass, c.randomization.mass), (0.5, 0.1));
    let c = build(&[("arm_length", f(0.2)), ("randomize_arm_length", f(0.1))]).unwrap();
    assert_eq!(c.randomization.arm_length, 0.1);
}

#[test]
fn fault_pattern_weights_apply_only_to_random_fault_sets() {
    let w = list(&[1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    let c = v1(&[("fault_pattern_weights", w.clone())]).unwrap();
    assert_eq!(c.faults.failed_rotors, FailedRotors::Random);
    assert_eq!(c.faults.pattern_weights, [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    let err = message(v1(&[
        ("failed_rotors", Value::List(vec![Value::Int(1)])),
        ("fault_pattern_weights", w.clone()),
    ]));
    assert!(
        err.contains("fault_pattern_weights") && err.contains("failed_rotors"),
        "{err}"
    );
    // v0's fault set is all four arms, which the weights cannot change.
    assert!(message(build(&[("fault_pattern_weights", w)])).contains("failed_rotors is \"all\""));
}

#[test]
fn ints_beyond_64_bits_are_reals_or_refused_by_name() {
    let huge = Value::BigInt("1180591620717411303424".into());
    let c = build(&[("wind_max", huge.clone())]);
    assert!(c.is_err() || c.unwrap().disturbances.wind_max > 1e21);
    for key in ["gusts", "action_delay", "substeps"] {
        let err = message(build(&[(key, huge.clone())]));
        assert!(
            err.starts_with(&format!("{key} = 1180591620717411303424 is invalid")),
            "{err}"
        );
    }
    assert!(message(build(&[("failed_rotors", Value::List(vec![huge]))])).starts_with("failed_rotors"));
}

#[test]
fn every_randomised_vehicle_is_valid_or_the_width_is_refused() {
    for (field, width) in [("k_m", "randomize_k_m"), ("arm_length", "randomize_arm_length")] {
        let err = message(build(&[(field, f(f64::MAX)), (width, f(0.15))]));
        assert!(err.starts_with(width) && err.contains(field), "{err}");
    }
    let err = message(build(&[
        ("body_inertia", list(&[f64::MAX; 3])),
        ("randomize_inertia", f(0.15)),
    ]));
    assert!(
        err.starts_with("randomize_inertia") && err.contains("body_inertia"),
        "{err}"
    );
    // Without the draw, the largest finite value is a valid nominal value.
    build(&[("k_m", f(f64::MAX))]).unwrap();
    // Every draw of a valid configuration builds its model: a batch reset over many seeds never fails.
    let cfg = build(&[("k_m", f(f64::MAX / 2.0)), ("randomize_k_m", f(0.9))]).unwrap();
    let mut core = EnvCore::new(cfg, 64, 1).unwrap();
    for i in 0..64 {
        core.seed(i, i as u64);
        core.reset(i, true);
        assert!(core.slots()[i].params.k_m.is_finite());
    }
}

#[test]
fn a_zero_thrust_coefficient_is_refused_by_its_own_name() {
    let err = message(build(&[("k_f", f(0.0))]));
    assert!(err.starts_with("k_f = 0 is invalid"), "{err}");
    let err = message(build(&[("k_f", f(1e-320))]));
    assert!(err.starts_with("k_f = "), "{err}");
}

#[test]
fn a_target_or_termination_distance_beyond_the_divergence_bound_is_refused() {
    let err = message(build(&[("target", list(&[0.0, 0.0, 2e6]))]));
    assert!(err.starts_with("target = (0, 0, 2000000) is invalid"), "{err}");
    assert!(message(build(&[("terminate_distance", f(2e6))])).starts_with("target"));
    build(&[("target", list(&[1e5, -1e5, 10.0]))]).unwrap();
}

#[test]
fn a_fault_window_must_end_inside_the_episode() {
    let fi = ("mode", Value::Text("fault_injection".into()));
    let mut cfg = build(&[fi.clone(), ("fault_window", list(&[20.0, 30.0]))]).unwrap();
    cfg.max_steps = 1000;
    let err = cfg.clone().validated().unwrap_err().to_string();
    assert!(
        err.starts_with("fault_window = (20, 30) is invalid") && err.contains("10 s"),
        "{err}"
    );
    cfg.fault_window = (1.0, 9.99);
    cfg.clone().validated().unwrap();
    cfg.fault_window = (1.0, 10.0);
    assert!(
        cfg.clone().validated().is_err(),
        "step 1000 is past the last step (999)"
    );
    // Irrelevant when no fault strikes mid-flight.
    cfg.fault_window = (20.0, 30.0);
    cfg.fault_at_start_probability = 1.0;
    cfg.clone().validated().unwrap();
    cfg.fault_at_start_probability = 0.0;
    cfg.mode = Mode::RotorLoss;
    cfg.validated().unwrap();
}

#[test]
fn a_fault_window_without_a_control_instant_names_the_control_period() {
    let err = message(build(&[("substeps", Value::Int(MAX_SUBSTEPS as i64))]));
    assert!(
        err.starts_with("fault_window") && err.contains("substeps") && err.contains("= 10 s"),
        "{err}"
    );
}

#[test]
fn sensor_errors_and_pattern_weights_stay_where_no_sample_overflows() {
    for key in [
        "noise_attitude",
        "bias_attitude",
        "noise_cone_angles",
        "bias_cone_angles",
        "noise_position",
    ] {
        let err = message(build(&[(key, f(1e200))]));
        assert!(
            err.starts_with(&format!("{key} = 1e200 is invalid")) && err.contains("1e6"),
            "{err}"
        );
        build(&[(key, f(1e6))]).unwrap();
    }
    let err = message(build(&[
        ("failed_rotors", Value::Text("random".into())),
        ("fault_pattern_weights", list(&[1e308; 6])),
    ]));
    assert!(err.starts_with("fault_pattern_weights"), "{err}");
}

#[test]
fn messages_show_floats_in_their_short_form_and_state_the_rule() {
    assert_eq!(num(1e300), "1e300");
    assert_eq!(num(-2.5e-7), "-2.5e-7");
    assert_eq!(num(0.25), "0.25");
    assert_eq!(num(123456.0), "123456");
    let err = message(build(&[("phi", f(1e300))]));
    assert!(err.starts_with("phi = 1e300 is invalid"), "{err}");
    let err = message(build(&[("gust_duration", list(&[0.5, 0.2]))]));
    assert!(err.contains("0 < low <= high"), "{err}");
    let err = message(build(&[("motor_tau_range", list(&[0.05, 0.01]))]));
    assert!(err.contains("0 <= low <= high"), "{err}");
    let err = message(build(&[("frameskip", Value::Int(4))]));
    assert!(
        err.starts_with("got an unexpected keyword argument 'frameskip'"),
        "{err}"
    );
    // None keeps a declared keyword's preset value; an unknown name is refused whatever its value.
    let err = message(build(&[("frameskip", Value::None)]));
    assert!(
        err.starts_with("got an unexpected keyword argument 'frameskip'"),
        "{err}"
    );
}

#[test]
fn a_batch_too_large_for_memory_is_an_error_naming_num_envs() {
    let n = usize::MAX / 64;
    let err = EnvCore::new(EnvConfig::default(), n, 1).err().expect("refused");
    assert!(matches!(err, Error::Memory { .. }), "{err}");
    assert!(err.to_string().starts_with(&format!("num_envs = {n} needs")), "{err}");
}

#[test]
fn gust_directions_are_unit_vectors_and_peaks_stay_in_range() {
    let d = Disturbances {
        gust_max: 0.5,
        gust_moment_max: 0.01,
        gusts: MAX_GUSTS,
        ..Disturbances::default()
    };
    let weight = 4.2;
    let mut rng = ChaCha12Rng::seed_from_u64(11);
    let (mut largest, mut smallest) = (0.0f64, f64::MAX);
    for _ in 0..500 {
        let w = d.draw(weight, &mut rng);
        for g in &w.gusts {
            let mag = g.force.norm();
            assert!(mag <= 0.5 * weight * (1.0 + 1e-12));
            largest = largest.max(mag);
            smallest = smallest.min(mag);
            assert!(g.moment.norm() <= 0.01 * (1.0 + 1e-12));
        }
    }
    // Peaks fill [0, gust_max·m·g]: the direction has norm 1 (a longer or shorter one would shift them).
    assert!(
        largest > 0.49 * weight && smallest < 0.01 * weight,
        "{smallest} {largest}"
    );
    let d1 = Disturbances { gust_max: 1.0, ..d };
    // A direction uniform on the sphere: the mean squared z share is 1/3.
    let mut sum_z2 = 0.0;
    let mut count = 0.0;
    let mut rng = ChaCha12Rng::seed_from_u64(13);
    for _ in 0..2000 {
        let w = d1.draw(1.0, &mut rng);
        for g in &w.gusts {
            let n = g.force.norm();
            if n > 0.1 {
                sum_z2 += (g.force.z / n).powi(2);
                count += 1.0;
            }
        }
    }
    assert!((sum_z2 / count - 1.0 / 3.0).abs() < 0.02, "{}", sum_z2 / count);
}

#[test]
fn a_gust_is_a_one_minus_cosine_pulse_inside_its_window() {
    let d = Disturbances {
        gust_max: 0.5,
        gust_moment_max: 0.02,
        gusts: 1,
        ..Disturbances::default()
    };
    let w = d.draw(1.0, &mut ChaCha12Rng::seed_from_u64(5));
    let g = w.gusts[0];
    assert!(g.duration > 0.0 && g.force.norm() > 0.0);
    for (frac, share) in [(0.0, 0.0), (0.25, 0.5), (0.5, 1.0), (0.75, 0.5)] {
        let e = w.at(g.onset + frac * g.duration);
        let expected = 0.5 * (1.0 - (2.0 * PI * frac).cos());
        assert!((expected - share).abs() < 1e-12);
        assert!(
            (e.force - g.force * share).norm() < 1e-9 * g.force.norm(),
            "at {frac}: {:?}",
            e.force
        );
        assert!((e.moment - g.moment * share).norm() < 1e-9 * g.moment.norm().max(1e-12));
    }
    // Nothing before the onset or after the end.
    assert_eq!(w.at(g.onset - 1e-6).force.norm(), 0.0);
    assert_eq!(w.at(g.onset + g.duration + 1e-6).force.norm(), 0.0);
}

#[test]
fn stuck_cones_and_target_are_set_and_read_back() {
    let c = build(&[("stuck_cones", Value::List(vec![Value::Int(2), Value::Int(4)]))]).unwrap();
    assert_eq!(c.faults.stuck_cones, [false, true, false, true]);
    assert_eq!(
        c.get("stuck_cones"),
        Some(Value::List(vec![Value::Int(2), Value::Int(4)]))
    );
    let c = build(&[("target", list(&[0.5, -1.0, 2.0]))]).unwrap();
    assert_eq!(c.target, [0.5, -1.0, 2.0]);
    assert_eq!(c.get("target"), Some(list(&[0.5, -1.0, 2.0])));
    // A negative sensor or disturbance figure is refused by its name.
    for key in [
        "noise_position",
        "bias_body_rates",
        "wind_max",
        "gust_max",
        "gust_moment_max",
    ] {
        assert!(message(build(&[(key, f(-1e-9))])).starts_with(key));
    }
}

#[test]
fn disturbances_are_active_exactly_when_a_part_is_on() {
    let off = Disturbances {
        gusts: 2,
        ..Disturbances::default()
    };
    assert!(!off.is_active());
    assert!(Disturbances { wind_max: 0.1, ..off }.is_active());
    assert!(Disturbances { gust_max: 0.1, ..off }.is_active());
    assert!(Disturbances {
        gust_moment_max: 0.01,
        ..off
    }
    .is_active());
    assert!(!Disturbances {
        gust_max: 0.1,
        gusts: 0,
        ..off
    }
    .is_active());
}

#[test]
fn the_steady_wind_is_horizontal_and_fills_zero_to_wind_max_times_the_weight() {
    let d = Disturbances {
        wind_max: 0.2,
        ..Disturbances::default()
    };
    let weight = 4.2;
    let mut rng = ChaCha12Rng::seed_from_u64(21);
    let mags: Vec<f64> = (0..500)
        .map(|_| {
            let w = d.draw(weight, &mut rng).wind;
            assert_eq!(w.z, 0.0);
            w.norm()
        })
        .collect();
    let (lo, hi) = mags.iter().fold((f64::MAX, 0.0f64), |(a, b), m| (a.min(*m), b.max(*m)));
    assert!(hi <= 0.2 * weight * (1.0 + 1e-12) && hi > 0.19 * weight, "{hi}");
    assert!(lo < 0.01 * weight, "{lo}");
}

#[test]
fn a_list_keyword_of_the_wrong_length_is_refused_by_name() {
    for (key, n) in [
        ("target", 3),
        ("fault_window", 2),
        ("rotor_effectiveness", 4),
        ("body_inertia", 3),
    ] {
        for len in [0, n - 1, n + 1] {
            let err = message(build(&[(key, list(&vec![0.5; len]))]));
            assert!(
                err.starts_with(key) && err.contains(&format!("must have {n} entries, got {len}")),
                "{err}"
            );
        }
    }
}

#[test]
fn the_observation_layout_is_read_back() {
    assert_eq!(build(&[]).unwrap().get("observation"), Some(Value::Text("v0".into())));
    assert_eq!(v1(&[]).unwrap().get("observation"), Some(Value::Text("v1".into())));
}

#[test]
fn a_moment_only_gust_setting_draws_gusts() {
    let d = Disturbances {
        gust_moment_max: 0.02,
        ..Disturbances::default()
    };
    let w = d.draw(1.0, &mut ChaCha12Rng::seed_from_u64(2));
    let drawn: Vec<_> = w.gusts.iter().filter(|g| g.duration > 0.0).collect();
    assert_eq!(drawn.len(), d.gusts);
    assert!(drawn.iter().all(|g| g.force.norm() == 0.0 && g.moment.norm() > 0.0));
}

#[test]
fn randomisation_alone_draws_each_episodes_vehicle() {
    let cfg = build(&[("randomize_mass", f(0.15))]).unwrap();
    assert!(cfg.randomization.is_active() && cfg.randomizes_model());
    assert!(!build(&[]).unwrap().randomizes_model());
    let mut core = EnvCore::new(cfg, 8, 1).unwrap();
    let mut masses = Vec::new();
    for i in 0..8 {
        core.seed(i, 30 + i as u64);
        core.reset(i, true);
        masses.push(core.slots()[i].params.mass);
    }
    masses.dedup();
    assert_eq!(masses.len(), 8, "{masses:?}");
}

#[test]
fn a_delay_line_restores_every_head_position() {
    use quadcone_gym::env::delay::{DelayLine, MAX_DELAY_CONTROL_STEPS};
    let history = [[0.0; 8]; MAX_DELAY_CONTROL_STEPS + 1];
    for head in 0..=MAX_DELAY_CONTROL_STEPS {
        assert_eq!(DelayLine::from_parts(history, head).as_slice().1, head);
    }
    assert_eq!(
        DelayLine::from_parts(history, MAX_DELAY_CONTROL_STEPS + 1).as_slice().1,
        0
    );
}

#[test]
fn a_sensor_bias_is_added_to_each_measured_quantity() {
    use quadcone_gym::env::sensors::{Sensors, N_SENSED};
    use quadcone_gym::model::{rest_state, CONE_ANGLE, POS, RATES, VEL};
    // Bias only (a tiny noise in one group switches the model on, and is far below the bias checked).
    let s = Sensors {
        noise: [0.0, 0.0, 0.0, 0.0, 0.0, 1e-300],
        bias: [0.0; 6],
    };
    let bias: [f64; N_SENSED] = std::array::from_fn(|k| 0.01 * (k as f64 + 1.0));
    let y = rest_state();
    let motor = [100.0; 8];
    let out = s.sense(&y, &motor, &bias, &mut ChaCha12Rng::seed_from_u64(0));
    for k in 0..3 {
        assert_eq!(out.state[POS + k] - y[POS + k], bias[k]);
        assert_eq!(out.state[VEL + k] - y[VEL + k], bias[3 + k]);
        assert_eq!(out.state[RATES + k] - y[RATES + k], bias[9 + k]);
    }
    for k in 0..4 {
        assert_eq!(out.state[CONE_ANGLE + k] - y[CONE_ANGLE + k], bias[12 + k]);
    }
    for k in 0..8 {
        assert!((out.motor[k] - motor[k] - bias[16 + k]).abs() < 1e-12);
    }
}

/// Values of the kind of `v` to try for a keyword: `v` scaled, `v` flipped, an arm list, a range.
fn others(v: &Value) -> Vec<Value> {
    let scaled = |s: f64| match v {
        Value::Float(x) if *x != 0.0 => Value::Float(x * s),
        Value::Float(_) => Value::Float(0.01 * s),
        Value::Int(i) => Value::Int(i + 1),
        Value::Bool(b) => Value::Bool(!b),
        Value::List(items) => Value::List(
            items
                .iter()
                .map(|x| match x {
                    Value::Float(x) => Value::Float(x * s),
                    other => other.clone(),
                })
                .collect(),
        ),
        other => other.clone(),
    };
    let range = Value::List(vec![Value::Float(0.0), Value::Float(0.01)]);
    let mut v = vec![scaled(0.9), scaled(1.1), Value::List(vec![Value::Int(1)]), range];
    // The choices of the text keywords that no preset sets.
    v.extend(["figure_eight", "smooth"].map(Value::text));
    v
}

#[test]
fn every_declared_keyword_sets_the_field_that_get_reads_back() {
    // The presets, and v1 with the tracking and the landing task (whose keywords the hover task refuses).
    let track = [("task", Value::text("track"))];
    let land = [("task", Value::text("land"))];
    let bases: [(&str, &[(&str, Value)]); 4] = [("v0", &[]), ("v1", &[]), ("v1", &track), ("v1", &land)];
    let presets = bases.map(|(name, extra)| {
        let mut items = vec![("preset", Value::text(name))];
        items.extend(extra.iter().cloned());
        (items.clone(), build(&items).unwrap())
    });
    for k in KEYWORDS.iter().filter(|k| k.name != "preset") {
        // A value the keyword accepts on a base, other than the base's own: another base's, or one of the
        // same kind.
        let found = presets.iter().find_map(|(items, base)| {
            let now = base.get(k.name).expect("declared keywords read back");
            let mut candidates: Vec<Value> = presets.iter().map(|p| p.1.get(k.name).unwrap()).collect();
            candidates.extend(others(&now));
            candidates
                .into_iter()
                .find(|c| {
                    let mut with = items.clone();
                    with.push((k.name, c.clone()));
                    *c != now && build(&with).is_ok()
                })
                .map(|c| (items, base, c))
        });
        let (items, base, new) = found.unwrap_or_else(|| panic!("no other value for {}", k.name));
        let mut c = base.clone();
        c.set(k.name, &new).unwrap();
        assert_eq!(c.get(k.name), Some(new.clone()), "{}", k.name);
        let mut with = items.clone();
        with.push((k.name, new.clone()));
        let built = build(&with).unwrap();
        assert_eq!(built.get(k.name), Some(new), "{}", k.name);
    }
    assert_eq!(EnvConfig::default().get("frameskip"), None);
}

#[test]
fn the_unknown_keyword_message_lists_exactly_the_declared_keywords() {
    let Err(Error::Unknown { allowed, .. }) = EnvConfig::default().set("frameskip", &Value::Int(4)) else {
        panic!("frameskip is not a keyword")
    };
    let (task, physics) = allowed.split_once(", or a physics parameter: ").unwrap();
    let listed: Vec<&str> = task.split(", ").chain(physics.split(", ")).collect();
    let mut declared: Vec<&str> = KEYWORDS.iter().filter(|k| !k.physics).map(|k| k.name).collect();
    declared.extend(KEYWORDS.iter().filter(|k| k.physics).map(|k| k.name));
    assert_eq!(listed, declared);
    // The simulator takes the physics keywords only, with the same errors.
    let base = quadcone_gym::Params::default();
    let err = physics_from_keywords(base, [("preset", &Value::Text("v1".into()))]).unwrap_err();
    assert!(
        matches!(err, Error::Unknown { ref allowed, .. } if allowed == physics),
        "{err}"
    );
    let p = physics_from_keywords(base, [("rotor_motor_tau", &f(0.04)), ("motor_tau", &f(0.02))]).unwrap();
    assert_eq!((p.cone_motor_tau, p.rotor_motor_tau), (0.02, 0.04));
    let err = physics_from_keywords(base, [("mass", &Value::Bool(true))]).unwrap_err();
    assert!(matches!(err, Error::Type { .. }), "{err}");
    // Every physics field of `Params` is a declared physics keyword.
    for name in quadcone_gym::params::SCALAR_FIELDS.iter().chain(&["body_inertia"]) {
        assert!(KEYWORDS.iter().any(|k| k.name == *name && k.physics), "{name}");
    }
}
