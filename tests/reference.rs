//! The tracking task's reference family (EVALUATION.md, "Tracking a moving reference"), checked from
//! outside its code: over random settings and seeds, every drawn reference keeps its speed and its
//! acceleration (central differences of `at`) within the bounds, its velocity is the derivative of its
//! position, and it starts at the target; the figure-eight's closed forms (its period and its peak speed,
//! √2·A·ω at the centre) hold.

use proptest::prelude::*;
use quadcone_gym::env::task::track::{Reference, ReferenceFamily, Track};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;

const CENTRE: [f64; 3] = [0.3, -0.2, 1.0];

fn norm(v: [f64; 3]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|k| a[k] - b[k])
}

fn family() -> impl Strategy<Value = ReferenceFamily> {
    prop_oneof![
        Just(ReferenceFamily::FigureEight),
        Just(ReferenceFamily::Smooth),
        Just(ReferenceFamily::Mixed)
    ]
}

fn settings() -> impl Strategy<Value = Track> {
    (
        family(),
        0.05f64..2.0,
        0.05f64..2.0,
        (0.1f64..2.0, 0.0f64..1.0),
        (1.0f64..20.0, 0.0f64..10.0),
        0.1f64..3.0,
    )
        .prop_map(|(family, speed_max, accel_max, (w, dw), (p, dp), extent)| Track {
            family,
            speed_max,
            accel_max,
            half_width: (w, w + dw),
            period: (p, p + dp),
            extent,
            ..Track::default()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn every_drawn_reference_keeps_its_speed_and_acceleration_bounds(track in settings(), seed in any::<u64>()) {
        let r = track.draw(CENTRE, &mut ChaCha12Rng::seed_from_u64(seed));
        prop_assert!(norm(sub(r.at(0.0).position, CENTRE)) < 1e-12);
        let h = 1e-4;
        for i in 0..600 {
            let t = 0.1 * i as f64;
            let g = r.at(t);
            prop_assert!(norm(g.velocity) <= track.speed_max * (1.0 + 1e-9), "speed {} at t = {t}", norm(g.velocity));
            // The velocity is the position's derivative, and the acceleration (a central difference of the
            // velocity, error O(h²) far below the margin) stays within its bound.
            let (before, after) = (r.at(t - h), r.at(t + h));
            let dp: [f64; 3] = std::array::from_fn(|k| (after.position[k] - before.position[k]) / (2.0 * h));
            prop_assert!(norm(sub(dp, g.velocity)) < 1e-6, "velocity {:?} vs dp/dt {:?}", g.velocity, dp);
            let a: [f64; 3] = std::array::from_fn(|k| (after.velocity[k] - before.velocity[k]) / (2.0 * h));
            prop_assert!(norm(a) <= track.accel_max * (1.0 + 1e-6) + 1e-7, "accel {} at t = {t}", norm(a));
        }
    }
}

#[test]
fn a_figure_eight_closes_after_its_period_and_peaks_at_the_centre() {
    // Wide bounds: the drawn period is not lengthened, so it lies in its range.
    let track = Track {
        family: ReferenceFamily::FigureEight,
        speed_max: 100.0,
        accel_max: 100.0,
        ..Track::default()
    };
    for seed in 0..20 {
        let r = track.draw(CENTRE, &mut ChaCha12Rng::seed_from_u64(seed));
        let Reference::FigureEight { half_width, omega, .. } = r else {
            panic!("a figure-eight")
        };
        let period = std::f64::consts::TAU / omega;
        assert!((8.0..=12.0).contains(&period), "{period}");
        assert!((0.5..=1.0).contains(&half_width), "{half_width}");
        assert!(norm(sub(r.at(period).position, CENTRE)) < 1e-12);
        assert!(
            norm(sub(r.at(period / 4.0).position, CENTRE)) > 0.4,
            "the quarter period is at a lobe's tip"
        );
        assert!((norm(r.at(0.0).velocity) - 2f64.sqrt() * half_width * omega).abs() < 1e-12);
        let peak = (0..10_000)
            .map(|i| norm(r.at(period * i as f64 / 10_000.0).velocity))
            .fold(0.0, f64::max);
        assert!((peak - 2f64.sqrt() * half_width * omega).abs() < 1e-12);
    }
}

#[test]
fn the_bound_that_binds_is_reached() {
    // A figure-eight of 1 m at the default bounds: its speed bound lengthens the period beyond 12 s, and its
    // peak speed is the bound.
    let track = Track {
        family: ReferenceFamily::FigureEight,
        half_width: (1.0, 1.0),
        ..Track::default()
    };
    let r = track.draw(CENTRE, &mut ChaCha12Rng::seed_from_u64(3));
    assert!((norm(r.at(0.0).velocity) - 0.5).abs() < 1e-12);
    let Reference::FigureEight { omega, .. } = r else {
        panic!("a figure-eight")
    };
    assert!(std::f64::consts::TAU / omega > 12.0);
}

#[test]
fn the_same_seed_draws_the_same_reference_and_another_seed_another() {
    let track = Track::default();
    let draw = |seed| track.draw(CENTRE, &mut ChaCha12Rng::seed_from_u64(seed));
    assert_eq!(draw(7), draw(7));
    assert_ne!(draw(7), draw(8));
    let families: Vec<bool> = (0..200)
        .map(|s| matches!(draw(s), Reference::FigureEight { .. }))
        .collect();
    let eights = families.iter().filter(|f| **f).count();
    assert!(
        (70..=130).contains(&eights),
        "mixed draws both families: {eights} of 200 figure-eights"
    );
    // A reference survives its snapshot form.
    for s in 0..20 {
        let r = draw(s);
        assert_eq!(Reference::from_values(&r.to_values()).unwrap(), r);
    }
    let constant = Track {
        family: ReferenceFamily::Constant,
        ..Track::default()
    };
    let r = constant.draw(CENTRE, &mut ChaCha12Rng::seed_from_u64(1));
    assert_eq!(r, Reference::Fixed { centre: CENTRE });
    assert_eq!(r.at(123.0).velocity, [0.0; 3]);
}
