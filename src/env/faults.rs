//! Faults per arm: which rotor motors fail (a fixed set, or a pattern drawn per episode), partial loss
//! of a rotor motor's effectiveness, and stuck cone motors; and how a fault changes an arm's commands.

use rand::Rng;
use rand_chacha::ChaCha12Rng;

use crate::analysis::clip_admissible;
use crate::model::Inputs;
use crate::params::{num, Error};

/// The fault-pattern families drawn by `failed_rotors = "random"`, in the order of their weights.
pub const PATTERN_NAMES: [&str; 6] = ["none", "single", "opposite", "adjacent", "triple", "all"];

/// Which rotor motors fail.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FailedRotors {
    /// These arms (index 0-3 for arms 1-4); `[true; 4]` is the paper's total rotor loss.
    Arms([bool; 4]),
    /// A pattern drawn per episode: a family by [`Faults::pattern_weights`], then uniformly one of its
    /// members (any one arm; either opposite pair; any adjacent pair; any three arms).
    Random,
}

/// The faults of a task, applied when the mode's schedule says (from the start, or at the fault
/// instant).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Faults {
    /// Rotor motors that fail: ϖ ≡ 0 from the fault on, the cone motor then a speed motor with θ̇ ≥ 0
    /// (default: all four, the paper's case).
    pub failed_rotors: FailedRotors,
    /// Weights of the families none, single, opposite, adjacent, triple, all, for `Random`
    /// (default: equal).
    pub pattern_weights: [f64; 6],
    /// Fraction of the commanded rate that each rotor motor delivers after the fault, a partial loss
    /// of effectiveness (default: 1 for every arm, no loss).
    pub rotor_effectiveness: [f64; 4],
    /// Cone motors that stop at the fault, their angle frozen (default: none).
    pub stuck_cones: [bool; 4],
}

impl Default for Faults {
    fn default() -> Self {
        Faults {
            failed_rotors: FailedRotors::Arms([true; 4]),
            pattern_weights: [1.0; 6],
            rotor_effectiveness: [1.0; 4],
            stuck_cones: [false; 4],
        }
    }
}

impl Faults {
    pub fn validate(&self) -> Result<(), Error> {
        let w = &self.pattern_weights;
        let sum = w.iter().sum::<f64>();
        if w.iter().any(|x| !(x.is_finite() && *x >= 0.0)) || !(sum > 0.0 && sum.is_finite()) {
            return Err(Error::invalid(
                "fault_pattern_weights",
                format!("({})", w.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")),
                format!(
                    "must be 6 finite weights >= 0 with a positive, finite sum, for {}",
                    PATTERN_NAMES.join(", ")
                ),
            ));
        }
        if let Some(e) = self.rotor_effectiveness.iter().find(|e| !(0.0..=1.0).contains(*e)) {
            return Err(Error::invalid(
                "rotor_effectiveness",
                e,
                "each entry must lie in [0, 1]",
            ));
        }
        Ok(())
    }

    /// The rotor motors that fail this episode (draws from `rng` only for `Random`).
    pub fn draw_failed(&self, rng: &mut ChaCha12Rng) -> [bool; 4] {
        match self.failed_rotors {
            FailedRotors::Arms(a) => a,
            FailedRotors::Random => {
                let w = &self.pattern_weights;
                let x = rng.random::<f64>() * w.iter().sum::<f64>();
                let mut acc = 0.0;
                let mut family = w.len() - 1;
                for (k, wk) in w.iter().enumerate() {
                    acc += wk;
                    if x < acc && *wk > 0.0 {
                        family = k;
                        break;
                    }
                }
                pattern(family, rng)
            }
        }
    }
}

/// A member of fault-pattern family `family` (see [`PATTERN_NAMES`]), drawn uniformly.
fn pattern(family: usize, rng: &mut ChaCha12Rng) -> [bool; 4] {
    let mut a = [false; 4];
    match family {
        0 => {}
        1 => a[rng.random_range(0..4)] = true,
        2 => {
            let k = rng.random_range(0..2);
            a[k] = true;
            a[k + 2] = true;
        }
        3 => {
            let k = rng.random_range(0..4);
            a[k] = true;
            a[(k + 1) % 4] = true;
        }
        4 => {
            a = [true; 4];
            a[rng.random_range(0..4)] = false;
        }
        _ => a = [true; 4],
    }
    a
}

/// The fault state of one episode's arms.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ArmFaults {
    /// Rotor motors that fail at the fault (drawn at reset).
    pub pending: [bool; 4],
    /// Whether the fault has struck.
    pub active: bool,
}

impl ArmFaults {
    /// Rotor motors failed now.
    #[inline]
    pub fn failed(&self) -> [bool; 4] {
        if self.active {
            self.pending
        } else {
            [false; 4]
        }
    }

    /// Whether any rotor motor has failed.
    #[inline]
    pub fn any_failed(&self) -> bool {
        self.active && self.pending.iter().any(|f| *f)
    }
}

/// An arm's commands after its faults: a failed rotor motor gives ϖ = 0 and its cone motor θ̇ ≥ 0
/// (unless `allow_reverse`); a partly effective one delivers that fraction of ϖ, with θ̇ clipped again
/// into eq. 37; a stuck cone motor gives θ̇ = 0. Healthy arms, and every arm before the fault, pass
/// unchanged (the commands are already inside eq. 37).
#[inline]
pub fn apply(faults: &Faults, state: &ArmFaults, u: &Inputs, allow_reverse: bool) -> Inputs {
    if !state.active {
        return *u;
    }
    let mut out = *u;
    for k in 0..4 {
        let failed = state.pending[k];
        let eff = faults.rotor_effectiveness[k];
        let (mut c, mut w) = (u[k], u[4 + k]);
        if failed {
            (c, w) = clip_admissible(c, 0.0, true, allow_reverse);
        } else if eff != 1.0 {
            (c, w) = clip_admissible(c, eff * w, false, allow_reverse);
        }
        if faults.stuck_cones[k] {
            c = 0.0;
        }
        out[k] = c;
        out[4 + k] = w;
    }
    out
}
