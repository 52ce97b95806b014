//! The action mapping per arm (healthy or failed rotor motor, then eq. 37), the nominal motor rates of
//! the start, and the actuation delay line.

use crate::analysis::{clip_admissible, fault_hover_cone_rate, hover_rotor_rates, ADMISSIBLE_RATIO};
use crate::model::Inputs;
use crate::params::Params;

use super::config::EnvConfig;

/// Length of the action vector.
pub const ACT_LEN: usize = 8;

/// Longest actuation delay, in control steps.
pub const MAX_DELAY_CONTROL_STEPS: usize = 10;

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

/// The commands of the last control steps, for an actuation delay of `delay` physics steps: the
/// command issued at control step j takes effect at physics step j·S + delay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DelayLine {
    /// Ring of the last commands; `history[head]` is the newest.
    history: [Inputs; MAX_DELAY_CONTROL_STEPS + 1],
    head: usize,
}

impl DelayLine {
    /// A line whose past commands are all `u` (the rates the episode starts with).
    pub fn filled(u: Inputs) -> Self {
        DelayLine {
            history: [u; MAX_DELAY_CONTROL_STEPS + 1],
            head: 0,
        }
    }

    /// Pushes the newest command.
    #[inline]
    pub fn push(&mut self, u: Inputs) {
        self.head = (self.head + 1) % self.history.len();
        self.history[self.head] = u;
    }

    /// The command issued `age` control steps ago (0: the newest).
    #[inline]
    pub fn back(&self, age: usize) -> &Inputs {
        let n = self.history.len();
        &self.history[(self.head + n - age) % n]
    }

    pub fn as_slice(&self) -> (&[Inputs], usize) {
        (&self.history, self.head)
    }

    pub fn from_parts(history: [Inputs; MAX_DELAY_CONTROL_STEPS + 1], head: usize) -> Self {
        DelayLine {
            history,
            head: head % (MAX_DELAY_CONTROL_STEPS + 1),
        }
    }
}

/// The segments of one control step of `substeps` physics steps under a delay of `delay` physics
/// steps: (age of the command in control steps, number of physics steps), oldest first. At most two.
#[inline]
pub fn delay_segments(delay: usize, substeps: usize) -> [(usize, usize); 2] {
    // Physics step j of the control step runs the command issued floor((j − delay)/S) control steps
    // from now: age a = ceil(delay/S) for j < delay mod S (when that is non-zero), else floor(delay/S).
    let whole = delay / substeps;
    let part = delay % substeps;
    if part == 0 {
        [(whole, substeps), (0, 0)]
    } else {
        [(whole + 1, part), (whole, substeps - part)]
    }
}
