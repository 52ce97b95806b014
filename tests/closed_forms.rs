//! The paper's closed forms (eq. 28-37) in `analysis`, each against the formula written out here or
//! against a brute-force search that does not use it.

use std::f64::consts::{FRAC_PI_4, PI};

use quadcone_gym::analysis::{
    centripetal_force, clip_admissible, cone_range, fault_hover_cone_rate, fault_hover_oscillation_amplitude,
    hover_inputs, hover_rotor_rates, is_admissible, trade_off_cost, trade_off_minimizer, ADMISSIBLE_RATIO,
};
use quadcone_gym::Params;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn vehicles() -> Vec<Params> {
    let mut rng = StdRng::seed_from_u64(8);
    let mut out = vec![Params::default()];
    for _ in 0..20 {
        out.push(Params {
            phi: rng.random_range(0.0..0.78),
            mass: rng.random_range(0.2..2.0),
            gravity: rng.random_range(1.0..20.0),
            k_f: rng.random_range(1e-6..1e-4),
            link_length: rng.random_range(0.001..0.05),
            ..Params::default()
        });
    }
    out
}

fn close(what: &str, got: f64, expected: f64) {
    assert!(
        (got - expected).abs() <= 1e-13 * expected.abs(),
        "{what}: {got} vs {expected}"
    );
}

#[test]
fn hover_rates_are_eq_28_29() {
    for p in vehicles() {
        let (w13, w24) = hover_rotor_rates(&p);
        close("w1", w13, (p.mass * p.gravity / (4.0 * p.k_f)).sqrt());
        close(
            "w2",
            w24,
            (p.mass * p.gravity / (4.0 * p.k_f * (2.0 * p.phi).cos())).sqrt(),
        );
        let u = hover_inputs(&p);
        assert_eq!(u, [0.0, 0.0, 0.0, 0.0, w13, w24, w13, w24]);
    }
    // The paper's figure at Fig. 9's parameters: ϖ_1 ≈ 361.38 rad/s.
    assert!((hover_rotor_rates(&Params::default()).0 - 361.38).abs() < 0.01);
}

#[test]
fn fault_hover_cone_rate_zeroes_the_mean_vertical_force_of_eq_33() {
    for p in vehicles() {
        let c = fault_hover_cone_rate(&p);
        close(
            "theta_c",
            c,
            (p.mass * p.gravity / (4.0 * p.k_f)).sqrt() / p.phi.cos().powi(2),
        );
        // Eq. 32-33: f(t) = k_f (θ̇ cos φ)² (cos²φ + sin²φ cos θ̇t) − mg/4 averages to zero over a period
        // exactly at θ̇_c (midpoint rule over one period, exact for the cosine).
        let mean = |rate: f64| {
            let n = 1000;
            let period = 2.0 * PI / rate;
            (0..n)
                .map(|j| {
                    let t = (j as f64 + 0.5) * period / n as f64;
                    p.k_f
                        * (rate * p.phi.cos()).powi(2)
                        * (p.phi.cos().powi(2) + p.phi.sin().powi(2) * (rate * t).cos())
                        - p.mass * p.gravity / 4.0
                })
                .sum::<f64>()
                / n as f64
        };
        assert!(mean(c).abs() < 1e-12 * p.mass * p.gravity, "mean force {}", mean(c));
        assert!(mean(c * 1.001) > 0.0 && mean(c * 0.999) < 0.0);
        close(
            "amplitude",
            fault_hover_oscillation_amplitude(&p),
            p.gravity * p.phi.tan().powi(2),
        );
    }
    assert!((fault_hover_cone_rate(&Params::default()) - 399.5).abs() < 0.05);
}

#[test]
fn cone_range_centripetal_force_and_cost_are_eq_34_36() {
    for p in vehicles() {
        for phi in [0.01, 0.2, 0.5, 0.78] {
            close("R", cone_range(&p, phi), 2.0 * PI * p.link_length * phi.sin());
            let f = p.mass * p.mass * p.gravity * p.link_length / (4.0 * p.k_f) * phi.sin() / phi.cos().powi(3);
            close("F_C", centripetal_force(&p, phi), f);
            for mu in [0.0, 1e-3, 0.5] {
                let c = -2.0 * PI * p.link_length * phi.sin() + mu * f;
                assert!(
                    (trade_off_cost(&p, phi, mu) - c).abs() <= 1e-13 * c.abs().max(1e-3 * f),
                    "C"
                );
            }
        }
    }
}

/// The minimiser of C(φ; μ) on a fine grid of [0, π/4], written without `analysis`.
fn grid_minimizer(p: &Params, mu: f64) -> f64 {
    let k = p.mass * p.mass * p.gravity * p.link_length / (4.0 * p.k_f);
    let cost = |phi: f64| -2.0 * PI * p.link_length * phi.sin() + mu * k * phi.sin() / phi.cos().powi(3);
    let n = 200_000;
    (0..=n)
        .map(|j| FRAC_PI_4 * j as f64 / n as f64)
        .min_by(|a, b| cost(*a).total_cmp(&cost(*b)))
        .unwrap()
}

#[test]
fn trade_off_minimizer_finds_the_minimum_of_eq_36() {
    let p = Params::default();
    let k = p.mass * p.mass * p.gravity * p.link_length / (4.0 * p.k_f);
    // dC/dφ at 0 is −2πd + μK: every μ ≥ 2πd/K puts the minimum at φ = 0.
    let mu0 = 2.0 * PI * p.link_length / k;
    for mu in [0.15 * mu0, 0.2 * mu0, 0.3 * mu0, 0.7 * mu0, 0.99 * mu0] {
        let phi = trade_off_minimizer(&p, mu).unwrap();
        let grid = grid_minimizer(&p, mu);
        assert!((phi - grid).abs() < 1e-5, "mu {mu}: {phi} vs grid {grid}");
        assert!(phi > 0.0 && phi < FRAC_PI_4, "mu {mu}: {phi}");
    }
    assert_eq!(trade_off_minimizer(&p, mu0 * 1.0001).unwrap(), 0.0);
    assert_eq!(trade_off_minimizer(&p, 10.0 * mu0).unwrap(), 0.0);
    // μ = 0: C = −R, smallest at the largest cone angle.
    assert_eq!(trade_off_minimizer(&p, 0.0).unwrap(), FRAC_PI_4);
    // A tiny μ whose slope at π/4 is still negative keeps the end point too.
    let slope_end = |mu: f64| -2.0 * PI * p.link_length * FRAC_PI_4.cos() + mu * k * 2.0 / FRAC_PI_4.cos().powi(4);
    let tiny = 0.5 * 2.0 * PI * p.link_length * FRAC_PI_4.cos() / (k * 2.0 / FRAC_PI_4.cos().powi(4));
    assert!(slope_end(tiny) < 0.0);
    assert_eq!(trade_off_minimizer(&p, tiny).unwrap(), FRAC_PI_4);
    for bad in [-1e-9, f64::NAN, f64::INFINITY] {
        let err = trade_off_minimizer(&p, bad).unwrap_err().to_string();
        assert!(err.starts_with("mu"), "{err}");
    }
}

#[test]
fn eq_37_region_boundaries() {
    assert_eq!(ADMISSIBLE_RATIO, 10.0);
    // Normal mode: ϖ ≥ 10 |θ̇|, the boundary included.
    assert!(is_admissible(40.0, 400.0, false, false));
    assert!(is_admissible(-40.0, 400.0, false, false));
    assert!(!is_admissible(40.0 + 1e-9, 400.0, false, false));
    assert!(!is_admissible(-40.0 - 1e-9, 400.0, false, false));
    assert!(is_admissible(0.0, 0.0, false, false));
    assert!(!is_admissible(0.0, -1.0, false, false));
    // Loss-in-thrust mode: ϖ ≡ 0, θ̇ ≥ 0 by Fig. 15, any θ̇ with reverse allowed.
    assert!(is_admissible(500.0, 0.0, true, false));
    assert!(is_admissible(0.0, 0.0, true, false));
    assert!(!is_admissible(-1e-9, 0.0, true, false));
    assert!(is_admissible(-500.0, 0.0, true, true));
    assert!(!is_admissible(500.0, 1e-9, true, false));
    assert!(!is_admissible(500.0, 1e-9, true, true));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(!is_admissible(bad, 400.0, false, false));
        assert!(!is_admissible(0.0, bad, false, false));
        assert!(!is_admissible(bad, 0.0, true, true));
    }
}

#[test]
fn clipping_holds_eq_37_exactly_and_is_the_nearest_point_along_the_cone_rate() {
    let mut rng = StdRng::seed_from_u64(21);
    let mut rounded_down = 0;
    for _ in 0..100_000 {
        let w = rng.random_range(-100.0..4000.0);
        let c = rng.random_range(-1000.0..1000.0);
        let (cc, ww) = clip_admissible(c, w, false, false);
        assert_eq!(ww, w.max(0.0));
        // The paper's bound, exactly in floating point.
        assert!(10.0 * cc.abs() <= ww, "({c}, {w}) -> ({cc}, {ww})");
        if 10.0 * c.abs() <= ww {
            assert_eq!(cc, c, "an admissible cone rate is kept");
        } else {
            // On the boundary, with the sign of the command: within one ulp of the largest |θ̇| with
            // 10 |θ̇| ≤ ϖ (ϖ/10 rounded, and one ulp lower where the rounding went up).
            assert_eq!(cc.signum(), c.signum());
            let up2 = f64::from_bits(cc.abs().to_bits() + 2);
            assert!(10.0 * up2 > ww, "({c}, {w}): {cc} is not at the boundary");
            if ww / 10.0 * 10.0 > ww {
                rounded_down += 1;
            }
        }
        // Failed rotor: ϖ = 0 and θ̇ ≥ 0 (Fig. 15), or θ̇ unchanged with reverse allowed.
        assert_eq!(clip_admissible(c, w, true, false), (c.max(0.0), 0.0));
        assert_eq!(clip_admissible(c, w, true, true), (c, 0.0));
    }
    assert!(rounded_down > 100, "the rounding case was hit {rounded_down} times");
}
