//! The observation (its layout table, bounds and construction from the sensed state), the distance to
//! the target, the reward terms and the divergence test.

use nalgebra::Vector3;

use crate::model::{attitude, is_finite, Inputs, State, CONE_ANGLE, CONE_RATE, POS, RATES, ROTOR_RATE, VEL};
use crate::params::Error;

use super::config::EnvConfig;
use super::sensors::Sensed;

/// Length of the longest observation (v1's); v0's is [`OBS_LEN_V0`].
pub const OBS_MAX: usize = 38;
/// Length of `QuadCone-v0`'s observation.
pub const OBS_LEN_V0: usize = 35;
/// Number of reward terms (see [`REWARD_TERMS`]).
pub const N_TERMS: usize = 5;
/// Names of the reward terms, in order; the reward is their sum.
pub const REWARD_TERMS: [&str; N_TERMS] = ["alive", "position", "velocity", "body_rate", "tilt"];

/// Observation bounds (besides the position bound, which scales with the termination distance).
pub const VEL_BOUND: f64 = 20.0;
pub const RATE_BOUND: f64 = 50.0;
/// States whose magnitude exceeds this are treated as diverged, like non-finite ones.
pub const DIVERGENCE_BOUND: f64 = 1e6;

/// Reward weights: r = alive − w_p·‖e_p‖ − w_v·‖v‖ − w_ω·‖ω_B‖ − w_tilt·(1 − cos tilt).
pub const ALIVE_BONUS: f64 = 1.0;
pub const W_POSITION: f64 = 1.0;
pub const W_VELOCITY: f64 = 0.1;
pub const W_BODY_RATE: f64 = 0.02;
pub const W_TILT: f64 = 0.5;

/// One block of the observation: name, first index, length, bounds, unit and meaning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObsEntry {
    pub name: &'static str,
    pub start: usize,
    pub len: usize,
    /// Lower and upper bound; `None` for the position error, whose bound is ±2·terminate_distance.
    pub bounds: Option<(f32, f32)>,
    pub unit: &'static str,
    pub meaning: &'static str,
}

const fn entry(
    name: &'static str,
    start: usize,
    len: usize,
    bounds: Option<(f32, f32)>,
    unit: &'static str,
    meaning: &'static str,
) -> ObsEntry {
    ObsEntry {
        name,
        start,
        len,
        bounds,
        unit,
        meaning,
    }
}

const SHARED: [ObsEntry; 6] = [
    entry("position_error", 0, 3, None, "m", "position − target (world, Z up)"),
    entry("velocity", 3, 3, Some((-20.0, 20.0)), "m/s", "velocity (world)"),
    entry(
        "rotation",
        6,
        9,
        Some((-1.0, 1.0)),
        "-",
        "rotation matrix body→world, row-major",
    ),
    entry("body_rates", 15, 3, Some((-50.0, 50.0)), "rad/s", "body rates p, q, r"),
    entry(
        "sin_cone_angles",
        18,
        4,
        Some((-1.0, 1.0)),
        "-",
        "sin θ_1..4 (cone angles)",
    ),
    entry("cos_cone_angles", 22, 4, Some((-1.0, 1.0)), "-", "cos θ_1..4"),
];

/// `QuadCone-v0`'s observation.
pub const LAYOUT_V0: [ObsEntry; 9] = [
    SHARED[0],
    SHARED[1],
    SHARED[2],
    SHARED[3],
    SHARED[4],
    SHARED[5],
    entry(
        "cone_rates",
        26,
        4,
        Some((-1.0, 1.0)),
        "-",
        "applied cone rates / θ̇_max",
    ),
    entry(
        "rotor_rates",
        30,
        4,
        Some((0.0, 1.0)),
        "-",
        "applied rotor rates / ϖ_max",
    ),
    entry(
        "rotor_failed",
        34,
        1,
        Some((0.0, 1.0)),
        "-",
        "rotor motors failed (1) or healthy (0)",
    ),
];

/// `QuadCone-v1`'s observation: the motor rates as measured (the motors' actual rates, which lag the
/// commands), and a fault flag per arm.
pub const LAYOUT_V1: [ObsEntry; 9] = [
    SHARED[0],
    SHARED[1],
    SHARED[2],
    SHARED[3],
    SHARED[4],
    SHARED[5],
    entry(
        "cone_rates",
        26,
        4,
        Some((-1.0, 1.0)),
        "-",
        "measured cone-motor rates / θ̇_max",
    ),
    entry(
        "rotor_rates",
        30,
        4,
        Some((0.0, 1.0)),
        "-",
        "measured rotor-motor rates / ϖ_max",
    ),
    entry(
        "rotor_failed",
        34,
        4,
        Some((0.0, 1.0)),
        "-",
        "rotor motor of arm 1..4 failed (1) or working (0)",
    ),
];

/// The motor rates an observation reports: the applied commands (v0) or the motors' actual rates (v1).
pub fn observed_motor_rates(cfg: &EnvConfig, y: &State, applied: &Inputs) -> Inputs {
    match cfg.observation {
        ObservationLayout::V0 => *applied,
        ObservationLayout::V1 => {
            let mut m = [0.0; 8];
            m[..4].copy_from_slice(&y[CONE_RATE..CONE_RATE + 4]);
            m[4..].copy_from_slice(&y[ROTOR_RATE..ROTOR_RATE + 4]);
            m
        }
    }
}

/// Which observation a task gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObservationLayout {
    /// 35 entries: the applied (commanded) motor rates and one rotors-failed flag.
    V0,
    /// 38 entries: the measured motor rates and a rotor-failed flag per arm.
    V1,
}

impl ObservationLayout {
    pub fn parse(name: &str) -> Result<Self, Error> {
        match name {
            "v0" => Ok(ObservationLayout::V0),
            "v1" => Ok(ObservationLayout::V1),
            _ => Err(Error::invalid(
                "observation",
                format!("{name:?}"),
                "must be 'v0' or 'v1'",
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            ObservationLayout::V0 => "v0",
            ObservationLayout::V1 => "v1",
        }
    }

    pub fn entries(self) -> &'static [ObsEntry] {
        match self {
            ObservationLayout::V0 => &LAYOUT_V0,
            ObservationLayout::V1 => &LAYOUT_V1,
        }
    }

    /// Number of entries.
    pub fn len(self) -> usize {
        let last = self.entries().last().expect("entries");
        last.start + last.len
    }

    pub fn is_empty(self) -> bool {
        false
    }
}

impl EnvConfig {
    /// Length of the observation.
    pub fn obs_len(&self) -> usize {
        self.observation.len()
    }

    /// Lower and upper observation bounds (the first `obs_len()` entries are used).
    pub fn observation_bounds(&self) -> ([f32; OBS_MAX], [f32; OBS_MAX]) {
        let mut lo = [0f32; OBS_MAX];
        let mut hi = [0f32; OBS_MAX];
        let pb = self.position_bound() as f32;
        for e in self.observation.entries() {
            let (l, h) = e.bounds.unwrap_or((-pb, pb));
            for k in e.start..e.start + e.len {
                lo[k] = l;
                hi[k] = h;
            }
        }
        (lo, hi)
    }
}

/// The observation of a sensed state; every entry is clipped into its documented bounds.
pub fn observe(cfg: &EnvConfig, sensed: &Sensed, failed: [bool; 4]) -> [f32; OBS_MAX] {
    let p = &cfg.params;
    let y = &sensed.state;
    let mut o = [0f64; OBS_MAX];
    for k in 0..3 {
        o[k] = y[POS + k] - cfg.target[k];
        o[3 + k] = y[VEL + k];
        o[15 + k] = y[RATES + k];
    }
    let r = sensed.rotation;
    for i in 0..3 {
        for j in 0..3 {
            o[6 + 3 * i + j] = r[(i, j)];
        }
    }
    let v1 = cfg.observation == ObservationLayout::V1;
    for k in 0..4 {
        let (s, c) = y[CONE_ANGLE + k].sin_cos();
        o[18 + k] = s;
        o[22 + k] = c;
        o[26 + k] = sensed.motor[k] / p.cone_rate_max;
        o[30 + k] = sensed.motor[4 + k] / p.rotor_rate_max;
    }
    if v1 {
        for k in 0..4 {
            o[34 + k] = if failed[k] { 1.0 } else { 0.0 };
        }
    } else {
        o[34] = if failed.iter().any(|f| *f) { 1.0 } else { 0.0 };
    }
    let (lo, hi) = cfg.observation_bounds();
    let mut out = [0f32; OBS_MAX];
    for k in 0..cfg.obs_len() {
        out[k] = (o[k] as f32).clamp(lo[k], hi[k]);
    }
    out
}

/// Distance from a state's position to the target [m] (reward, termination and `info["distance"]`).
pub fn distance(cfg: &EnvConfig, y: &State) -> f64 {
    Vector3::new(
        y[POS] - cfg.target[0],
        y[POS + 1] - cfg.target[1],
        y[POS + 2] - cfg.target[2],
    )
    .norm()
}

/// Reward terms of a state: alive bonus and the weighted penalties (their sum is the reward).
pub fn reward_terms(cfg: &EnvConfig, y: &State) -> [f64; N_TERMS] {
    let v = Vector3::new(y[VEL], y[VEL + 1], y[VEL + 2]);
    let w = Vector3::new(y[RATES], y[RATES + 1], y[RATES + 2]);
    let cos_tilt = attitude(y).to_rotation_matrix()[(2, 2)];
    [
        ALIVE_BONUS,
        -W_POSITION * distance(cfg, y),
        -W_VELOCITY * v.norm(),
        -W_BODY_RATE * w.norm(),
        -W_TILT * (1.0 - cos_tilt),
    ]
}

/// Whether a state has diverged: non-finite, or beyond [`DIVERGENCE_BOUND`] in any entry.
pub fn diverged(y: &State) -> bool {
    !is_finite(y) || y.iter().any(|v| v.abs() > DIVERGENCE_BOUND)
}
