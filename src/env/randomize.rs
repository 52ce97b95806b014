//! Domain randomisation: per-episode draws of the vehicle's parameters around their nominal values.

use rand::Rng;
use rand_chacha::ChaCha12Rng;

use crate::params::{Error, Params};

/// Relative half-widths of the uniform per-episode draws around the nominal values: a value v becomes
/// v·(1 + u), u uniform in [−r, r] (default: all 0, no randomisation; v1: ±15 % on mass, inertia,
/// k_f and k_m).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Randomization {
    /// Total mass m.
    pub mass: f64,
    /// Each principal body inertia, drawn independently.
    pub inertia: f64,
    /// Thrust coefficient k_f.
    pub k_f: f64,
    /// Drag-moment coefficient k_m.
    pub k_m: f64,
    /// Arm length L.
    pub arm_length: f64,
}

impl Randomization {
    pub fn is_active(&self) -> bool {
        [self.mass, self.inertia, self.k_f, self.k_m, self.arm_length]
            .iter()
            .any(|r| *r > 0.0)
    }

    pub fn validate(&self) -> Result<(), Error> {
        let fields = [
            ("randomize_mass", self.mass),
            ("randomize_inertia", self.inertia),
            ("randomize_k_f", self.k_f),
            ("randomize_k_m", self.k_m),
            ("randomize_arm_length", self.arm_length),
        ];
        for (name, r) in fields {
            if !(0.0..1.0).contains(&r) {
                return Err(Error::invalid(name, r, "must lie in [0, 1) (a relative half-width)"));
            }
        }
        Ok(())
    }

    /// The episode's parameters: the nominal ones with the randomised fields drawn, then both motor time
    /// constants drawn from `motor_tau_range` if given. Draws only for what is switched on.
    pub fn draw(&self, nominal: &Params, motor_tau_range: Option<(f64, f64)>, rng: &mut ChaCha12Rng) -> Params {
        let mut p = *nominal;
        self.each(&mut p, |r, v| *v *= 1.0 + rng.random_range(-r..=r));
        if let Some((lo, hi)) = motor_tau_range {
            p.cone_motor_tau = rng.random_range(lo..=hi);
            p.rotor_motor_tau = rng.random_range(lo..=hi);
        }
        p
    }

    /// The parameters at one end of every draw: each randomised field at nominal·(1 + side·r), `side`
    /// −1 or 1. Every draw of [`Randomization::draw`] lies between the two ends, field by field.
    pub fn bound(&self, nominal: &Params, side: f64) -> Params {
        let mut p = *nominal;
        self.each(&mut p, |r, v| *v *= 1.0 + side * r);
        p
    }

    /// Calls `f(r, field)` for each randomised field with its half-width r > 0, in the draw's order
    /// (mass, the three inertias, k_f, k_m, arm length).
    fn each(&self, p: &mut Params, mut f: impl FnMut(f64, &mut f64)) {
        let mut scale = |r: f64, v: &mut f64| {
            if r > 0.0 {
                f(r, v);
            }
        };
        scale(self.mass, &mut p.mass);
        for v in p.body_inertia.iter_mut() {
            scale(self.inertia, v);
        }
        scale(self.k_f, &mut p.k_f);
        scale(self.k_m, &mut p.k_m);
        scale(self.arm_length, &mut p.arm_length);
    }
}
