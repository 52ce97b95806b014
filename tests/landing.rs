//! The landing task's touchdown (EVALUATION.md, "Emergency landing"), checked against closed forms from
//! outside its code: an unpowered vehicle dropped level from rest with its feet h above the ground is in
//! free fall (no thrust with every motor at rest, no aerodynamics), so it touches down at t = √(2h/g),
//! in the physics step ⌈t/dt⌉, at the speed √(2gh); each limit of the landed rule, broken by a hair,
//! fails it; the flight volume and the time limit end the episode with their causes.

use quadcone_gym::env::task::land::{Touchdown, LANDED};
use quadcone_gym::env::{Autoreset, EnvConfig, EnvCore, Mode, Outcome, Task};
use quadcone_gym::model::{rest_state, POS, QUAT, VEL};

const G: f64 = 9.8;
const DT: f64 = 1e-3;
const GEAR: f64 = 0.05;

/// `QuadCone-v0`'s vehicle (ideal motors, no scenario) with every rotor motor failed from the start, on
/// the landing task.
fn config() -> EnvConfig {
    let mut cfg = EnvConfig {
        mode: Mode::RotorLoss,
        task: Task::Land,
        max_steps: 1000,
        ..EnvConfig::default()
    };
    cfg.land.landing_gear = GEAR;
    cfg.validated().unwrap()
}

/// The zero action of a failed arm's cone motor is (a + 1)/2·θ̇_max = 0 at a = −1: every motor at rest.
const UNPOWERED: [f32; 8] = [-1.0; 8];

/// Drops the vehicle level from rest with its feet `h` above the ground; steps until the episode ends.
fn drop(h: f64, tilt: Option<f64>) -> (EnvCore, u32) {
    drop_with(config(), h, tilt)
}

/// [`drop`] on the landing task configured as `cfg`.
fn drop_with(cfg: EnvConfig, h: f64, tilt: Option<f64>) -> (EnvCore, u32) {
    let mut core = EnvCore::new(cfg, 1, 1).unwrap();
    core.seed(0, 7);
    core.reset(0, true);
    let slot = &mut core.slots_mut()[0];
    let mut y = rest_state();
    y[POS + 2] = h + GEAR;
    if let Some(a) = tilt {
        // A roll of `a` about X_B: quaternion (cos a/2, sin a/2, 0, 0).
        y[QUAT] = (0.5 * a).cos();
        y[QUAT + 1] = (0.5 * a).sin();
    }
    slot.state = y;
    let mut steps = 0;
    loop {
        core.step(&UNPOWERED, Autoreset::Disabled).unwrap();
        steps += 1;
        let out = &core.slots()[0].out;
        if out.terminated || out.truncated {
            return (core, steps);
        }
        assert!(steps < 1000, "no touchdown");
    }
}

#[test]
fn an_unpowered_drop_touches_down_at_the_free_fall_instant_and_speed() {
    for h in [0.3, 1.0, 1.7, 2.95] {
        let (core, control_steps) = drop(h, None);
        let slot = &core.slots()[0];
        let t = (2.0 * h / G).sqrt();
        let td = slot.touchdown.expect("touched down");
        assert!(slot.out.terminated && !slot.out.truncated);
        let step = (t / DT).ceil() as u64;
        assert_eq!(td.physics_step, step, "h = {h}: t = {t}");
        assert_eq!(control_steps as u64, step.div_ceil(10), "h = {h}");
        assert!((td.time - t).abs() < 1e-9, "h = {h}: contact at {} s, not {t}", td.time);
        let v = (2.0 * G * h).sqrt();
        assert!(
            (td.vertical_speed - v).abs() < 1e-6,
            "h = {h}: {} m/s, not {v}",
            td.vertical_speed
        );
        assert!(td.horizontal_speed < 1e-12 && td.tilt < 1e-9 && td.body_rate < 1e-12 && td.distance < 1e-12);
        // The state is the one at the end of the touchdown's physics step: its feet at or just below the
        // ground, less than one step's fall below.
        let depth = -(slot.state[POS + 2] - GEAR);
        assert!(depth >= 0.0 && depth < v * DT + G * DT * DT, "h = {h}: {depth} m below");
        assert!((-slot.state[VEL + 2] - G * step as f64 * DT).abs() < 1e-9);
        let expected = if v > LANDED.vertical_speed {
            Outcome::Hard
        } else {
            Outcome::Landed
        };
        assert_eq!(slot.outcome, expected, "h = {h}");
    }
}

#[test]
fn a_rolled_drop_touches_down_on_its_lowest_foot() {
    // Rolled by a about X_B, arm 2's foot (0, L, −gear) is the lowest: L·sin a + gear·cos a below the centre.
    let (h, a, arm) = (1.0, 0.2f64, 0.1785);
    let centre_drop = h + GEAR - (arm * a.sin() + GEAR * a.cos());
    let (core, _) = drop(h, Some(a));
    let td = core.slots()[0].touchdown.unwrap();
    let t = (2.0 * centre_drop / G).sqrt();
    assert!((td.time - t).abs() < 1e-9, "{} s, not {t}", td.time);
    assert!((td.tilt - a.to_degrees()).abs() < 1e-9);
    assert_eq!(td.outcome(), Outcome::Hard);
}

#[test]
fn each_landed_limit_broken_by_a_hair_fails_the_rule() {
    let l = LANDED;
    let at_limits = Touchdown {
        time: 3.0,
        physics_step: 3000,
        vertical_speed: l.vertical_speed,
        horizontal_speed: l.horizontal_speed,
        tilt: l.tilt,
        body_rate: 0.0,
        distance: l.distance,
    };
    assert_eq!(at_limits.outcome(), Outcome::Landed);
    let hair = 1e-9;
    let broken = [
        (
            Touchdown {
                vertical_speed: l.vertical_speed + hair,
                ..at_limits
            },
            Outcome::Hard,
        ),
        (
            Touchdown {
                horizontal_speed: l.horizontal_speed + hair,
                ..at_limits
            },
            Outcome::Sliding,
        ),
        (
            Touchdown {
                tilt: l.tilt + hair,
                ..at_limits
            },
            Outcome::Tilted,
        ),
        (
            Touchdown {
                distance: l.distance + hair,
                ..at_limits
            },
            Outcome::OffPad,
        ),
    ];
    for (td, cause) in broken {
        assert_eq!(td.outcome(), cause, "{td:?}");
    }
    // The limits are those of EVALUATION.md.
    assert_eq!(
        (l.vertical_speed, l.horizontal_speed, l.tilt, l.distance),
        (0.5, 0.3, 15.0, 0.3)
    );
}

#[test]
fn leaving_the_flight_volume_and_the_time_limit_end_the_episode_with_their_causes() {
    // Sideways out of the cylinder of radius terminate_distance (2 m) about the pad.
    let mut core = EnvCore::new(config(), 1, 1).unwrap();
    core.reset(0, true);
    let slot = &mut core.slots_mut()[0];
    slot.state[POS] = 2.01;
    core.step(&UNPOWERED, Autoreset::Disabled).unwrap();
    let slot = &core.slots()[0];
    assert!(slot.out.terminated);
    assert_eq!(slot.outcome, Outcome::LeftVolume);
    assert!(slot.touchdown.is_none());
    // Still airborne at the time limit: the vehicle held at the start height by the fault-hover rates.
    let cfg = EnvConfig {
        max_steps: 3,
        ..config()
    };
    let mut core = EnvCore::new(cfg, 1, 1).unwrap();
    core.reset(0, true);
    for _ in 0..3 {
        core.step(&UNPOWERED, Autoreset::Disabled).unwrap();
    }
    let slot = &core.slots()[0];
    assert!(slot.out.truncated && !slot.out.terminated);
    assert_eq!(slot.outcome, Outcome::Airborne);
}

#[test]
fn the_touchdown_bonus_pays_the_steps_left_by_the_touchdowns_quality() {
    // A drop of 5 mm touches down at 0.31 m/s: landed, quality 1 − ½·(0.31/0.5)².
    let h = 0.005;
    let (core, steps) = drop(h, None);
    let slot = &core.slots()[0];
    let v = (2.0 * G * h).sqrt();
    let quality = 1.0 - 0.5 * (v / 0.5) * (v / 0.5);
    assert_eq!(slot.outcome, Outcome::Landed);
    let alive = slot.out.terms[0];
    assert!(
        (alive - (1.0 + (1000 - steps) as f64 * quality)).abs() < 1e-6,
        "{alive}"
    );
}

#[test]
fn touchdown_miss_bonus_scales_the_bonus_of_a_miss_alone() {
    // A drop of 18.4 mm touches down at 0.60 m/s: hard, quality 1 − ½·(0.60/0.5)² = 0.28. A drop of 5 mm
    // lands (0.31 m/s). With `touchdown_miss_bonus` = s the miss earns s times its quality's bonus, the
    // landing all of it.
    let bonus = |h: f64, miss_bonus: f64| {
        let mut cfg = config();
        cfg.land.miss_bonus = miss_bonus;
        let (core, steps) = drop_with(cfg, h, None);
        let slot = &core.slots()[0];
        let v = (2.0 * G * h).sqrt();
        let quality = 1.0 - 0.5 * (v / 0.5) * (v / 0.5);
        (slot.outcome, slot.out.terms[0] - 1.0, (1000 - steps) as f64 * quality)
    };
    let h_miss = 0.6 * 0.6 / (2.0 * G);
    for s in [1.0, 0.25, 0.0] {
        let (outcome, paid, full) = bonus(h_miss, s);
        assert_eq!(outcome, Outcome::Hard);
        assert!(full > 100.0, "{full}");
        assert!(
            (paid - s * full).abs() < 1e-6,
            "miss, s = {s}: {paid}, not {}",
            s * full
        );
        let (outcome, paid, full) = bonus(0.005, s);
        assert_eq!(outcome, Outcome::Landed);
        assert!((paid - full).abs() < 1e-6, "landed, s = {s}: {paid}, not {full}");
    }
}

#[test]
fn a_snapshot_keeps_the_touchdown() {
    let (core, _) = drop(1.0, None);
    let bytes = core.snapshot();
    let mut copy = EnvCore::new(config(), 1, 1).unwrap();
    copy.restore(&bytes).unwrap();
    assert_eq!(copy.slots()[0].touchdown, core.slots()[0].touchdown);
    assert_eq!(copy.slots()[0].outcome, core.slots()[0].outcome);
}

/// The nominal start of the ideal healthy vehicle, level at rest at the hover rates of eq. 28-29, with its
/// centre `h` above the ground; one control step of the zero action (the hover rates within eq. 37: the
/// rotor actions that command them exactly).
fn hover_step(h: f64, radius: f64) -> f64 {
    use quadcone_gym::analysis::hover_rotor_rates;
    let mut cfg = EnvConfig {
        mode: Mode::Healthy,
        task: Task::Land,
        max_steps: 1000,
        ..EnvConfig::default()
    };
    cfg.land.landing_gear = GEAR;
    cfg.land.start_height = (h, h);
    cfg.land.ground_effect_radius = radius;
    let cfg = cfg.validated().unwrap();
    let (w13, w24) = hover_rotor_rates(&cfg.params);
    let max = cfg.params.rotor_rate_max;
    let a = |w: f64| (2.0 * w / max - 1.0) as f32;
    let action = [0.0, 0.0, 0.0, 0.0, a(w13), a(w24), a(w13), a(w24)];
    let mut core = EnvCore::new(cfg, 1, 1).unwrap();
    core.reset(0, false);
    assert!((core.slots()[0].state[POS + 2] - h).abs() < 1e-12);
    core.step(&action, Autoreset::Disabled).unwrap();
    core.slots()[0].state[VEL + 2]
}

#[test]
fn the_ground_effect_lifts_by_cheeseman_and_bennetts_ratio() {
    // Without it, the hover rates hold the vehicle: zero vertical acceleration near the ground too.
    assert!(hover_step(0.3, 0.0).abs() < 1e-9);
    // With it, every rotor's thrust is 1/(1 − (R/4z)²) times its own: a vertical acceleration g·(ratio − 1)
    // (the thrust points are at the centre's height when level), over one control step of 10 ms.
    for (h, radius) in [(0.3f64, 0.12f64), (0.5, 0.12), (0.3, 0.06)] {
        let ratio = 1.0 / (1.0 - (radius / (4.0 * h)).powi(2));
        let want = G * (ratio - 1.0) * 0.01;
        let got = hover_step(h, radius);
        assert!(
            (got - want).abs() < 1e-3 * want,
            "h = {h}, R = {radius}: {got} m/s, not {want}"
        );
    }
}
