//! The landing task (EVALUATION.md, "Emergency landing"): the vehicle starts hovering 1.5-3 m above a pad
//! at the origin of a ground plane z = 0 and must touch down on it, softly, within the time limit.
//!
//! - **Contact geometry**: five body-frame points can touch the ground: four feet `landing_gear` below the
//!   thrust points r_i (the arm tips, L along ±X_B, ±Y_B) and the hub, the body's origin (the first point to
//!   touch when the vehicle is upside down). The vehicle's lowest point is the lowest of the five.
//! - **Touchdown** is detected at the physics step: the first step at whose end the lowest point is at or
//!   below the ground. The instant of contact inside that step is the root of the cubic Hermite interpolant
//!   of the lowest point's height (from its heights and rates at both ends of the step, exact for a
//!   free fall, whose height is quadratic in t); the velocity, body rate and tilt at contact are linear
//!   interpolations (exact for the free fall's velocity). The episode terminates on that step.
//! - **Landed** (success): vertical speed ≤ 0.5 m/s, horizontal speed ≤ 0.3 m/s, tilt ≤ 15° and horizontal
//!   distance to the pad's centre ≤ 0.3 m at contact ([`LANDED`]). Every other ending is a failure with its
//!   cause ([`Outcome`]).
//! - **Descent reference** (the reward's goal, not part of the success rule): from the start height straight
//!   down over the pad at `descent_speed`'s approach speed, slowing to its touchdown speed
//!   [`SLOW_HEIGHT`] above the contact height, and on down to [`OVERSHOOT`] below it (so that a vehicle
//!   following it touches down at the touchdown speed), where it stops.
//! - **Ground effect** (`ground_effect_radius` R > 0; off by default): each rotor's thrust is scaled by
//!   Cheeseman and Bennett's 1/(1 − (R/4z)²), z the height of its thrust point above the ground (held at
//!   R/2 or more, where the formula stops being a fit to measurements), as an external force and moment
//!   updated at every physics step (docs/landing.md gives the measurement and the literature).

use nalgebra::{Rotation3, Vector3};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::model::{arm_tip_at, attitude, External, Model, State, CONE_RATE, POS, RATES, ROTOR_RATE, VEL};
use crate::params::{check_range, num, Error};

use super::Goal;

/// The landed rule's thresholds, at contact: vertical speed [m/s], horizontal speed [m/s], tilt [deg] and
/// horizontal distance to the pad's centre [m] (EVALUATION.md).
pub const LANDED: Thresholds = Thresholds {
    vertical_speed: 0.5,
    horizontal_speed: 0.3,
    tilt: 15.0,
    distance: 0.3,
};
/// Height above the contact height [m] at which the descent reference slows to its touchdown speed.
pub const SLOW_HEIGHT: f64 = 0.5;
/// How far below the contact height the descent reference goes on [m].
pub const OVERSHOOT: f64 = 0.1;
/// The flight volume's ceiling above the highest start [m] (its radius is `terminate_distance`).
pub const CEILING_MARGIN: f64 = 1.0;
/// How far above the contact height the lowest start height must be [m].
pub const START_CLEARANCE: f64 = 0.2;
/// Contact points of the body frame: the four feet (under the arm tips) and the hub.
pub const CONTACT_POINTS: usize = 5;

/// Limits of the landed rule (see [`LANDED`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    pub vertical_speed: f64,
    pub horizontal_speed: f64,
    pub tilt: f64,
    pub distance: f64,
}

/// The landing task's settings (its keywords).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Land {
    /// Range of the start's height above the pad [m] (the centre of the start's position, default 1.5-3).
    pub start_height: (f64, f64),
    /// Height of the feet below the thrust points [m] (default 0.05): the contact height of the level body.
    pub landing_gear: f64,
    /// The descent reference's approach and touchdown speeds [m/s] (default 0.5 and 0.25).
    pub descent_speed: (f64, f64),
    /// Rotor radius R of the ground-effect model [m]; 0 = no ground effect (default).
    pub ground_effect_radius: f64,
    /// Scale in [0, 1] of the touchdown bonus for a touchdown that breaks the landed rule (default 1: the
    /// bonus is the quality's alone, continuous across the limits; 0: a miss earns no bonus).
    pub miss_bonus: f64,
}

impl Default for Land {
    fn default() -> Self {
        Land {
            start_height: (1.5, 3.0),
            landing_gear: 0.05,
            descent_speed: (0.5, 0.25),
            ground_effect_radius: 0.0,
            miss_bonus: 1.0,
        }
    }
}

impl Land {
    pub fn validate(&self) -> Result<(), Error> {
        if !(self.landing_gear.is_finite() && (0.0..=1.0).contains(&self.landing_gear)) {
            return Err(Error::invalid("landing_gear", self.landing_gear, "must be in [0, 1] m"));
        }
        check_range("start_height", self.start_height, true)?;
        if self.start_height.0 < self.landing_gear + START_CLEARANCE {
            return Err(Error::invalid(
                "start_height",
                format!("({}, {})", num(self.start_height.0), num(self.start_height.1)),
                format!(
                    "must start at least {START_CLEARANCE} m above the contact height, landing_gear = {} \
                     (the start's position is drawn within 0.1 m of it)",
                    num(self.landing_gear)
                ),
            ));
        }
        let r = self.ground_effect_radius;
        if !(r.is_finite() && (0.0..=1.0).contains(&r)) {
            return Err(Error::invalid(
                "ground_effect_radius",
                r,
                "must be in [0, 1] m (0: no ground effect)",
            ));
        }
        let m = self.miss_bonus;
        if !(m.is_finite() && (0.0..=1.0).contains(&m)) {
            return Err(Error::invalid(
                "touchdown_miss_bonus",
                m,
                "must be in [0, 1] (the share of the touchdown bonus a touchdown that does not land keeps)",
            ));
        }
        let (fast, slow) = self.descent_speed;
        if !(fast.is_finite() && slow.is_finite() && fast > 0.0 && slow > 0.0) {
            return Err(Error::invalid(
                "descent_speed",
                format!("({}, {})", num(fast), num(slow)),
                "must be two finite speeds > 0 (approach, touchdown)",
            ));
        }
        Ok(())
    }

    /// The contact height [m]: the height of the centre of mass of the level vehicle standing on its feet.
    pub fn contact_height(&self) -> f64 {
        self.landing_gear
    }

    /// One episode's start height: uniform in `start_height` (its middle when `perturb` is false).
    pub fn draw_height(&self, perturb: bool, rng: &mut impl Rng) -> f64 {
        let (lo, hi) = self.start_height;
        if perturb {
            rng.random_range(lo..=hi)
        } else {
            0.5 * (lo + hi)
        }
    }

    /// The descent reference from height `top` over the pad at `pad` (x, y).
    pub fn descent(&self, pad: [f64; 2], top: f64) -> Descent {
        Descent {
            pad,
            top,
            slow_at: self.contact_height() + SLOW_HEIGHT,
            bottom: self.contact_height() - OVERSHOOT,
            fast: self.descent_speed.0,
            slow: self.descent_speed.1,
        }
    }

    /// The flight volume's ceiling [m].
    pub fn ceiling(&self) -> f64 {
        self.start_height.1 + CEILING_MARGIN
    }
}

/// The descent reference: straight down over the pad from `top`, at `fast` to `slow_at` (or at `slow` from
/// the start when it starts below), then at `slow` to `bottom`, where it stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Descent {
    pub pad: [f64; 2],
    pub top: f64,
    pub slow_at: f64,
    pub bottom: f64,
    pub fast: f64,
    pub slow: f64,
}

impl Descent {
    /// The reference's position and velocity at time t.
    pub fn at(&self, t: f64) -> Goal {
        let fast_span = (self.top - self.slow_at).max(0.0);
        let t_slow = fast_span / self.fast;
        let from = self.top.min(self.slow_at);
        let (z, vz) = if t < t_slow {
            (self.top - self.fast * t, -self.fast)
        } else {
            let z = from - self.slow * (t - t_slow);
            if z > self.bottom {
                (z, -self.slow)
            } else {
                (self.bottom, 0.0)
            }
        };
        Goal {
            position: [self.pad[0], self.pad[1], z],
            velocity: [0.0, 0.0, vz],
        }
    }

    pub fn to_values(&self) -> [f64; 7] {
        [
            self.pad[0],
            self.pad[1],
            self.top,
            self.slow_at,
            self.bottom,
            self.fast,
            self.slow,
        ]
    }

    pub fn from_values(v: &[f64]) -> Descent {
        Descent {
            pad: [v[0], v[1]],
            top: v[2],
            slow_at: v[3],
            bottom: v[4],
            fast: v[5],
            slow: v[6],
        }
    }
}

/// The body-frame contact points of a vehicle of arm length `arm`: a foot `gear` below each arm tip, and the
/// centre of the body.
pub fn contact_points(arm: f64, gear: f64) -> [Vector3<f64>; CONTACT_POINTS] {
    let foot = |k: usize| arm_tip_at(arm, k) - Vector3::new(0.0, 0.0, gear);
    [foot(0), foot(1), foot(2), foot(3), Vector3::zeros()]
}

/// The height of the vehicle's lowest point above the ground [m], and which point it is.
pub fn lowest(y: &State, points: &[Vector3<f64>; CONTACT_POINTS]) -> (f64, usize) {
    lowest_at(y[POS + 2], &attitude(y).to_rotation_matrix(), points)
}

/// [`lowest`] of a body whose centre is `z` above the ground with attitude `rotation` (body→world).
pub fn lowest_at(z: f64, rotation: &Rotation3<f64>, points: &[Vector3<f64>; CONTACT_POINTS]) -> (f64, usize) {
    let row = rotation.matrix().row(2).transpose();
    let mut best = (f64::INFINITY, 0);
    for (k, b) in points.iter().enumerate() {
        let height = z + row.dot(b);
        if height < best.0 {
            best = (height, k);
        }
    }
    best
}

/// Height [m] and vertical rate [m/s] of body point `b`: p_z + (R·b)_z and v_z + (R·(ω_B × b))_z.
fn point_height(y: &State, b: &Vector3<f64>) -> (f64, f64) {
    let r = attitude(y).to_rotation_matrix();
    let omega = Vector3::new(y[RATES], y[RATES + 1], y[RATES + 2]);
    let row = r.matrix().row(2).transpose();
    (y[POS + 2] + row.dot(b), y[VEL + 2] + row.dot(&omega.cross(b)))
}

/// Cheeseman and Bennett's in-ground-effect thrust ratio T/T∞ = 1/(1 − (R/4z)²) of a rotor of radius
/// `radius` whose disc is `z` above the ground, with z held at R/2 or more.
pub fn ground_effect_ratio(radius: f64, z: f64) -> f64 {
    let q = radius / (4.0 * z.max(0.5 * radius));
    1.0 / (1.0 - q * q)
}

/// The ground effect as an external force (world) and moment (body): each rotor's extra thrust
/// (ratio − 1)·k_f·Ω|Ω| along its axis at its thrust point, from the state's motor rates and attitude.
pub fn ground_effect(model: &Model, y: &State, radius: f64) -> External {
    let p = model.params();
    let rot = attitude(y).to_rotation_matrix();
    let row = rot.matrix().row(2).transpose();
    let axes = model.rotor_axes(y);
    let mut force = Vector3::zeros();
    let mut moment = Vector3::zeros();
    for (k, axis) in axes.iter().enumerate() {
        let tip = model.arm_tip(k);
        let z = y[POS + 2] + row.dot(&tip);
        let spin = y[CONE_RATE + k] * p.phi.cos() + y[ROTOR_RATE + k];
        let extra = (ground_effect_ratio(radius, z) - 1.0) * p.k_f * spin * spin.abs();
        let f = axis * extra;
        force += f;
        moment += tip.cross(&f);
    }
    External {
        force: rot * force,
        moment,
    }
}

/// Tilt of a state: the angle between body Z and world Z [deg].
pub fn tilt_deg(y: &State) -> f64 {
    attitude(y).to_rotation_matrix()[(2, 2)]
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// The cubic Hermite interpolant at fraction `s` of a step of `dt` between (value, rate) `a` at its start
/// and `b` at its end: exact for any quantity that is a cubic in t.
fn hermite(s: f64, a: (f64, f64), b: (f64, f64), dt: f64) -> f64 {
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * a.0
        + (s3 - 2.0 * s2 + s) * dt * a.1
        + (-2.0 * s3 + 3.0 * s2) * b.0
        + (s3 - s2) * dt * b.1
}

/// Where, inside a physics step of `dt` from `before` to `after`, the point `b` reaches the ground: the
/// fraction in (0, 1] at which the cubic Hermite interpolant of its height crosses zero (bisection; the
/// interpolant is positive at 0 and at most zero at 1).
pub fn contact_fraction(before: &State, after: &State, b: &Vector3<f64>, dt: f64) -> f64 {
    let (h0, d0) = point_height(before, b);
    let (h1, d1) = point_height(after, b);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if hermite(mid, (h0, d0), (h1, d1), dt) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// What the vehicle did at contact (EVALUATION.md's `info["touchdown"]`); serialised as the bits of its
/// figures, so that a snapshot round-trips it exactly.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Touchdown {
    /// Time of contact from the episode's start [s], and the physics step (counted from 1) it falls in.
    pub time: f64,
    pub physics_step: u64,
    /// Speed down [m/s] (positive when descending), horizontal speed [m/s], tilt [deg], body-rate norm
    /// [rad/s], horizontal distance to the pad's centre [m].
    pub vertical_speed: f64,
    pub horizontal_speed: f64,
    pub tilt: f64,
    pub body_rate: f64,
    pub distance: f64,
}

/// Names of the touchdown's figures, in the order of [`Touchdown::figures`].
pub const TOUCHDOWN_FIGURES: [&str; 7] = [
    "time",
    "physics_step",
    "vertical_speed",
    "horizontal_speed",
    "tilt",
    "body_rate",
    "distance",
];

impl Touchdown {
    /// The touchdown between `before` and `after` at `fraction` of the step, over the pad at `pad`; `time`
    /// is the start of the step, `physics_step` its number (from 1).
    pub fn between(
        before: &State,
        after: &State,
        fraction: f64,
        dt: f64,
        start: f64,
        physics_step: u64,
        pad: [f64; 2],
    ) -> Self {
        let lerp = |k: usize| before[k] + fraction * (after[k] - before[k]);
        let position = |k: usize| {
            let at = |y: &State| (y[POS + k], y[VEL + k]);
            hermite(fraction, at(before), at(after), dt)
        };
        let rates = Vector3::new(lerp(RATES), lerp(RATES + 1), lerp(RATES + 2));
        let (t0, t1) = (tilt_deg(before), tilt_deg(after));
        Touchdown {
            time: start + fraction * dt,
            physics_step,
            vertical_speed: -lerp(VEL + 2),
            horizontal_speed: lerp(VEL).hypot(lerp(VEL + 1)),
            tilt: t0 + fraction * (t1 - t0),
            body_rate: rates.norm(),
            distance: (position(0) - pad[0]).hypot(position(1) - pad[1]),
        }
    }

    /// The figures in the order of [`TOUCHDOWN_FIGURES`].
    pub fn figures(&self) -> [f64; 7] {
        [
            self.time,
            self.physics_step as f64,
            self.vertical_speed,
            self.horizontal_speed,
            self.tilt,
            self.body_rate,
            self.distance,
        ]
    }

    /// The inverse of [`Touchdown::figures`].
    pub fn from_figures(v: [f64; 7]) -> Self {
        Touchdown {
            time: v[0],
            physics_step: v[1] as u64,
            vertical_speed: v[2],
            horizontal_speed: v[3],
            tilt: v[4],
            body_rate: v[5],
            distance: v[6],
        }
    }

    /// How the touchdown ends the episode: landed, or the first limit of [`LANDED`] it breaks.
    pub fn outcome(&self) -> Outcome {
        let l = LANDED;
        if self.vertical_speed > l.vertical_speed {
            Outcome::Hard
        } else if self.horizontal_speed > l.horizontal_speed {
            Outcome::Sliding
        } else if self.tilt > l.tilt {
            Outcome::Tilted
        } else if self.distance > l.distance {
            Outcome::OffPad
        } else {
            Outcome::Landed
        }
    }

    /// The touchdown's quality in [0, 1]: 1 − ½·max(e²) over the figures e normalised by their limits
    /// (at least ½ when landed), 0 beyond √2 of a limit. The reward's touchdown bonus scales with it.
    pub fn quality(&self) -> f64 {
        let l = LANDED;
        let e = [
            self.vertical_speed.max(0.0) / l.vertical_speed,
            self.horizontal_speed / l.horizontal_speed,
            self.tilt / l.tilt,
            self.distance / l.distance,
        ]
        .into_iter()
        .fold(0.0f64, f64::max);
        (1.0 - 0.5 * e * e).max(0.0)
    }

    /// The share of the steps left that the touchdown bonus pays: the quality, times `miss_bonus` for a
    /// touchdown that does not land.
    pub fn bonus(&self, miss_bonus: f64) -> f64 {
        if self.outcome() == Outcome::Landed {
            self.quality()
        } else {
            miss_bonus * self.quality()
        }
    }
}

impl Serialize for Touchdown {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.figures().iter().map(|x| x.to_bits()))
    }
}

impl<'de> Deserialize<'de> for Touchdown {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let bits = <[u64; 7]>::deserialize(d)?;
        Ok(Touchdown::from_figures(bits.map(f64::from_bits)))
    }
}

/// How a landing episode ended (`info["landing"]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Outcome {
    /// Not ended (or not the landing task).
    #[default]
    Flying,
    Landed,
    /// Touchdown too fast downwards, too fast sideways, too tilted, off the pad.
    Hard,
    Sliding,
    Tilted,
    OffPad,
    /// Left the flight volume (a cylinder of radius `terminate_distance` about the pad, up to the ceiling).
    LeftVolume,
    /// Still airborne at the time limit.
    Airborne,
    /// The simulation diverged.
    Diverged,
}

/// Every outcome, in the order of their codes.
pub const OUTCOMES: [Outcome; 9] = [
    Outcome::Flying,
    Outcome::Landed,
    Outcome::Hard,
    Outcome::Sliding,
    Outcome::Tilted,
    Outcome::OffPad,
    Outcome::LeftVolume,
    Outcome::Airborne,
    Outcome::Diverged,
];

impl Outcome {
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Flying => "flying",
            Outcome::Landed => "landed",
            Outcome::Hard => "hard",
            Outcome::Sliding => "sliding",
            Outcome::Tilted => "tilted",
            Outcome::OffPad => "off_pad",
            Outcome::LeftVolume => "left_volume",
            Outcome::Airborne => "airborne",
            Outcome::Diverged => "diverged",
        }
    }

    pub fn code(self) -> u8 {
        OUTCOMES.iter().position(|o| *o == self).unwrap_or(0) as u8
    }
}
