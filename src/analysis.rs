//! The paper's closed forms: hover rates (eq. 28-29), the fault-hover cone rate (eq. 32-33), the
//! cone-angle trade-off (eq. 34-36) and the admissible input region (eq. 37).

use std::f64::consts::{FRAC_PI_4, PI};

use crate::params::{Error, Params};

/// Symmetric open-loop hover rates (ϖ_1 = ϖ_3, ϖ_2 = ϖ_4) at θ = (0, π, 0, π) [rad/s] (eq. 28-29).
pub fn hover_rotor_rates(p: &Params) -> (f64, f64) {
    let base = p.mass * p.gravity / (4.0 * p.k_f);
    (base.sqrt(), (base / (2.0 * p.phi).cos()).sqrt())
}

/// The cone angles of the symmetric hover of Section IV.
pub const HOVER_CONE_ANGLES: [f64; 4] = [0.0, PI, 0.0, PI];

/// The eight motor rates of the symmetric hover: θ̇ = 0, ϖ from eq. 28-29.
pub fn hover_inputs(p: &Params) -> [f64; 8] {
    let (w13, w24) = hover_rotor_rates(p);
    [0.0, 0.0, 0.0, 0.0, w13, w24, w13, w24]
}

/// Fault-hover cone rate θ̇_c(φ) [rad/s]: the root of eq. 32-33.
///
/// With A(t) = ∫₀ᵗ f, f(t) = k_f (θ̇ cos φ)² (cos²φ + sin²φ cos θ̇t) − mg/4, eq. 33 reads
/// (k_f θ̇² cos⁴φ − mg/4)·T²/2 = 0 over a period T = 2π/θ̇, so θ̇_c = √(mg/4k_f) / cos²φ.
pub fn fault_hover_cone_rate(p: &Params) -> f64 {
    hover_rotor_rates(p).0 / p.phi.cos().powi(2)
}

/// Amplitude of the fault-hover vertical acceleration oscillation, g·tan²φ [m/s²].
pub fn fault_hover_oscillation_amplitude(p: &Params) -> f64 {
    p.gravity * p.phi.tan().powi(2)
}

/// Range of thrust directions R(φ) = 2π d sin φ [m] (eq. 35).
pub fn cone_range(p: &Params, phi: f64) -> f64 {
    2.0 * PI * p.link_length * phi.sin()
}

/// Centripetal force F_C(φ) = m² g d / (4 k_f) · sin φ / cos³φ (eq. 34).
pub fn centripetal_force(p: &Params, phi: f64) -> f64 {
    p.mass * p.mass * p.gravity * p.link_length / (4.0 * p.k_f) * phi.sin() / phi.cos().powi(3)
}

/// Weighted-sum cost C(φ; μ) = −R(φ) + μ F_C(φ) (eq. 36).
pub fn trade_off_cost(p: &Params, phi: f64, mu: f64) -> f64 {
    -cone_range(p, phi) + mu * centripetal_force(p, phi)
}

/// The minimiser of C(φ; μ) over φ ∈ [0, π/4] (eq. 36), μ ≥ 0.
///
/// dC/dφ = −2πd cos φ + μK (1 + 2 sin²φ)/cos⁴φ with K = m²gd/(4k_f) is increasing in φ, so the
/// minimiser is its root, found by bisection, or an end of the interval.
pub fn trade_off_minimizer(p: &Params, mu: f64) -> Result<f64, Error> {
    if !mu.is_finite() || mu < 0.0 {
        return Err(Error::invalid("mu", mu, "must be finite and >= 0"));
    }
    let k = p.mass * p.mass * p.gravity * p.link_length / (4.0 * p.k_f);
    let slope =
        |phi: f64| -2.0 * PI * p.link_length * phi.cos() + mu * k * (1.0 + 2.0 * phi.sin().powi(2)) / phi.cos().powi(4);
    let (mut lo, mut hi) = (0.0, FRAC_PI_4);
    if slope(lo) >= 0.0 {
        return Ok(0.0);
    }
    if slope(hi) <= 0.0 {
        return Ok(FRAC_PI_4);
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if slope(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Ratio of the rotor rate to the cone rate required in the normal mode of eq. 37.
pub const ADMISSIBLE_RATIO: f64 = 10.0;

/// Whether (θ̇, ϖ) of one arm lies in the admissible region of eq. 37.
///
/// Normal mode: ϖ ≥ 10·|θ̇|. Loss-in-thrust mode: ϖ = 0 and, following Fig. 15 unless
/// `allow_reverse` is set, θ̇ ≥ 0 (eq. 37 itself leaves θ̇ unrestricted there).
pub fn is_admissible(cone_rate: f64, rotor_rate: f64, rotor_failed: bool, allow_reverse: bool) -> bool {
    if !cone_rate.is_finite() || !rotor_rate.is_finite() {
        return false;
    }
    if rotor_failed {
        rotor_rate == 0.0 && (allow_reverse || cone_rate >= 0.0)
    } else {
        rotor_rate >= ADMISSIBLE_RATIO * cone_rate.abs()
    }
}

/// Maps (θ̇, ϖ) of one arm into the admissible region of eq. 37; returns (θ̇, ϖ).
///
/// Normal mode: ϖ is first held at ≥ 0 (eq. 2), then θ̇ is clipped to [−ϖ/10, ϖ/10], so the rotor
/// motor keeps setting the thrust magnitude and the cone motor only adjusts its direction (Section VII).
/// This is the projection onto the region along the θ̇ axis; it leaves admissible points unchanged.
/// Loss-in-thrust mode: ϖ = 0, and θ̇ ≥ 0 unless `allow_reverse`.
#[inline]
pub fn clip_admissible(cone_rate: f64, rotor_rate: f64, rotor_failed: bool, allow_reverse: bool) -> (f64, f64) {
    if rotor_failed {
        let c = if allow_reverse { cone_rate } else { cone_rate.max(0.0) };
        (c, 0.0)
    } else {
        let w = rotor_rate.max(0.0);
        let mut lim = w / ADMISSIBLE_RATIO;
        // Round the bound down so that 10·|θ̇| ≤ ϖ holds exactly in floating point.
        while ADMISSIBLE_RATIO * lim > w {
            lim = f64::from_bits(lim.to_bits() - 1);
        }
        (cone_rate.clamp(-lim, lim), w)
    }
}
