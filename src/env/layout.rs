//! The observation's layout: its blocks (name, index range, bounds, unit, meaning) for v0 and v1.

use crate::params::Error;

/// Length of the longest observation (v1's); v0's is [`OBS_LEN_V0`].
pub const OBS_MAX: usize = 38;
/// Length of `QuadCone-v0`'s observation.
pub const OBS_LEN_V0: usize = 35;
/// Observation bounds of the velocity [m/s] and the body rates [rad/s] (the position bound scales with the
/// termination distance).
pub const VEL_BOUND: f64 = 20.0;
pub const RATE_BOUND: f64 = 50.0;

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
    entry(
        "velocity",
        3,
        3,
        Some((-VEL_BOUND as f32, VEL_BOUND as f32)),
        "m/s",
        "velocity (world)",
    ),
    entry(
        "rotation",
        6,
        9,
        Some((-1.0, 1.0)),
        "-",
        "rotation matrix body→world, row-major",
    ),
    entry(
        "body_rates",
        15,
        3,
        Some((-RATE_BOUND as f32, RATE_BOUND as f32)),
        "rad/s",
        "body rates p, q, r",
    ),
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
