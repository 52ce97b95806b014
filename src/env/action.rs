//! The action mapping per arm (healthy or failed rotor motor, then eq. 37) and the nominal motor rates of
//! the start.

use crate::analysis::{clip_admissible, fault_hover_cone_rate, hover_rotor_rates, ADMISSIBLE_RATIO};
use crate::model::Inputs;
use crate::params::Params;

use super::config::EnvConfig;

/// Length of the action vector.
pub const ACT_LEN: usize = 8;

/// The action mapping of one arm: a healthy rotor θ̇ = a·ϖ_max/10, ϖ = (a + 1)/2·ϖ_max; a failed rotor
/// θ̇ = (a + 1)/2·θ̇_max (or a·θ̇_max with reverse cone rates allowed), ϖ = 0; then eq. 37.
pub fn map_action(cfg: &EnvConfig, a: &[f64; ACT_LEN], failed: [bool; 4]) -> Inputs {
    let p = &cfg.params;
    let mut u = [0.0; 8];
    for k in 0..4 {
        let ac = a[k].clamp(-1.0, 1.0);
        let ar = a[4 + k].clamp(-1.0, 1.0);
        let (c, w) = if failed[k] {
            let c = if cfg.allow_reverse_cone {
                ac * p.cone_rate_max
            } else {
                0.5 * (ac + 1.0) * p.cone_rate_max
            };
            (c, 0.0)
        } else {
            (
                ac * p.rotor_rate_max / ADMISSIBLE_RATIO,
                0.5 * (ar + 1.0) * p.rotor_rate_max,
            )
        };
        let (c, w) = clip_admissible(c, w, failed[k], cfg.allow_reverse_cone);
        u[k] = c;
        u[4 + k] = w;
    }
    u
}

/// Nominal motor rates of the start: each healthy arm at the symmetric hover (eq. 28-29), each arm
/// whose rotor motor has failed at the fault-hover cone rate θ̇_c (eq. 30-33).
pub fn nominal_rates(p: &Params, failed: [bool; 4]) -> Inputs {
    let c = fault_hover_cone_rate(p);
    let (w13, w24) = hover_rotor_rates(p);
    let mut u = [0.0; 8];
    for k in 0..4 {
        if failed[k] {
            u[k] = c;
        } else {
            u[4 + k] = if k % 2 == 0 { w13 } else { w24 };
        }
    }
    u
}
