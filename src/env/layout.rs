//! The layouts of the observation (its blocks: name, index range, bounds, unit, meaning, for v0 and v1)
//! and of the sensors' errors: where each block lies is written here once, as a [`Block`], and the code
//! that fills a vector indexes it through these.

use std::ops::Range;

use crate::params::Error;

use super::task::MAX_PREVIEW;

/// Where one block of a vector lies: its first index and its length.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Block {
    pub start: usize,
    pub len: usize,
}

impl Block {
    /// The block of `len` entries that follows this one.
    pub const fn then(self, len: usize) -> Block {
        Block { start: self.end(), len }
    }

    /// One past the block's last index.
    pub const fn end(self) -> usize {
        self.start + self.len
    }

    pub const fn range(self) -> Range<usize> {
        self.start..self.end()
    }
}

/// The observation's blocks, in order; v0 and v1 differ only in the length of the fault flags.
pub const OBS_POSITION_ERROR: Block = Block { start: 0, len: 3 };
pub const OBS_VELOCITY: Block = OBS_POSITION_ERROR.then(3);
/// The rotation matrix, row-major.
pub const OBS_ROTATION: Block = OBS_VELOCITY.then(9);
pub const OBS_BODY_RATES: Block = OBS_ROTATION.then(3);
pub const OBS_SIN_CONE_ANGLES: Block = OBS_BODY_RATES.then(4);
pub const OBS_COS_CONE_ANGLES: Block = OBS_SIN_CONE_ANGLES.then(4);
pub const OBS_CONE_RATES: Block = OBS_COS_CONE_ANGLES.then(4);
pub const OBS_ROTOR_RATES: Block = OBS_CONE_RATES.then(4);
/// v0: one flag, set when any rotor motor has failed.
pub const OBS_ROTOR_FAILED_V0: Block = OBS_ROTOR_RATES.then(1);
/// v1: one flag per arm.
pub const OBS_ROTOR_FAILED_V1: Block = OBS_ROTOR_RATES.then(4);

/// Most past actions an observation can carry (`action_history`).
pub const MAX_ACTION_HISTORY: usize = 4;
/// Length of the longest sensed part (v1's); v0's is [`OBS_LEN_V0`].
pub const OBS_SENSED_MAX: usize = OBS_ROTOR_FAILED_V1.end();
/// Length of the longest goal part (the tracking task's reference velocity and preview).
pub const OBS_GOAL_MAX: usize = 3 + 3 * MAX_PREVIEW;
/// Length of the loop block (`observe_loop`): the episode's two delays and two motor time constants.
pub const OBS_LOOP_LEN: usize = 4;
/// The loop block's upper bounds: of the delays and of the motor time constants [s].
pub const LOOP_DELAY_BOUND: f32 = 1.0;
pub const LOOP_TAU_BOUND: f32 = 10.0;
/// Length of the longest observation: v1's sensed part, the longest goal part, the loop block and the longest
/// action history after them.
pub const OBS_MAX: usize = OBS_SENSED_MAX + OBS_GOAL_MAX + OBS_LOOP_LEN + 8 * MAX_ACTION_HISTORY;
/// Length of `QuadCone-v0`'s observation.
pub const OBS_LEN_V0: usize = OBS_ROTOR_FAILED_V0.end();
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
    block: Block,
    bounds: Option<(f32, f32)>,
    unit: &'static str,
    meaning: &'static str,
) -> ObsEntry {
    ObsEntry {
        name,
        start: block.start,
        len: block.len,
        bounds,
        unit,
        meaning,
    }
}

const SHARED: [ObsEntry; 6] = [
    entry(
        "position_error",
        OBS_POSITION_ERROR,
        None,
        "m",
        "position − target (world, Z up)",
    ),
    entry(
        "velocity",
        OBS_VELOCITY,
        Some((-VEL_BOUND as f32, VEL_BOUND as f32)),
        "m/s",
        "velocity (world)",
    ),
    entry(
        "rotation",
        OBS_ROTATION,
        Some((-1.0, 1.0)),
        "-",
        "rotation matrix body→world, row-major",
    ),
    entry(
        "body_rates",
        OBS_BODY_RATES,
        Some((-RATE_BOUND as f32, RATE_BOUND as f32)),
        "rad/s",
        "body rates p, q, r",
    ),
    entry(
        "sin_cone_angles",
        OBS_SIN_CONE_ANGLES,
        Some((-1.0, 1.0)),
        "-",
        "sin θ_1..4 (cone angles)",
    ),
    entry(
        "cos_cone_angles",
        OBS_COS_CONE_ANGLES,
        Some((-1.0, 1.0)),
        "-",
        "cos θ_1..4",
    ),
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
        OBS_CONE_RATES,
        Some((-1.0, 1.0)),
        "-",
        "applied cone rates / θ̇_max",
    ),
    entry(
        "rotor_rates",
        OBS_ROTOR_RATES,
        Some((0.0, 1.0)),
        "-",
        "applied rotor rates / ϖ_max",
    ),
    entry(
        "rotor_failed",
        OBS_ROTOR_FAILED_V0,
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
        OBS_CONE_RATES,
        Some((-1.0, 1.0)),
        "-",
        "measured cone-motor rates / θ̇_max",
    ),
    entry(
        "rotor_rates",
        OBS_ROTOR_RATES,
        Some((0.0, 1.0)),
        "-",
        "measured rotor-motor rates / ϖ_max",
    ),
    entry(
        "rotor_failed",
        OBS_ROTOR_FAILED_V1,
        Some((0.0, 1.0)),
        "-",
        "rotor motor of arm 1..4 failed (1) or working (0)",
    ),
];

/// The block of an action history of `steps` past actions after a sensed part of `start` entries: the
/// policy's own last actions (clipped to [-1, 1]), newest first, eight entries each.
pub const fn action_history_entry(start: usize, steps: usize) -> ObsEntry {
    entry(
        "action_history",
        Block { start, len: 8 * steps },
        Some((-1.0, 1.0)),
        "-",
        "the last actions (clipped), newest first: 8 entries per step",
    )
}

/// The loop block (`observe_loop`) at `start`: the episode's observation and actuation delays, then its cone and
/// rotor motors' time constants, as a setup whose latency and motors were measured knows them.
pub const fn loop_entries(start: usize) -> [ObsEntry; 2] {
    let delays = Block { start, len: 2 };
    [
        entry(
            "loop_delays",
            delays,
            Some((0.0, LOOP_DELAY_BOUND)),
            "s",
            "the episode's observation and actuation delays (observe_loop)",
        ),
        entry(
            "motor_time_constants",
            delays.then(2),
            Some((0.0, LOOP_TAU_BOUND)),
            "s",
            "the episode's cone and rotor motors' time constants (observe_loop)",
        ),
    ]
}

/// The goal part's first block, the velocity of the task's reference, in `block` (3 entries).
const fn reference_velocity_entry(block: Block, meaning: &'static str) -> ObsEntry {
    entry(
        "reference_velocity",
        block,
        Some((-VEL_BOUND as f32, VEL_BOUND as f32)),
        "m/s",
        meaning,
    )
}

/// The tracking task's blocks after a sensed part of `start` entries: the reference's velocity ṙ(t) and
/// its preview r(t + τ) − r(t) at `preview` instants (exact: the reference is the controller's own).
pub const fn goal_entries(start: usize, preview: usize) -> [ObsEntry; 2] {
    let velocity = Block { start, len: 3 };
    [
        reference_velocity_entry(velocity, "the reference's velocity ṙ(t) (world)"),
        entry(
            "reference_preview",
            velocity.then(3 * preview),
            None,
            "m",
            "r(t + τ) − r(t) at each preview instant τ (reference_preview), world: 3 entries per instant",
        ),
    ]
}

/// The landing task's blocks after a sensed part of `start` entries: the descent reference's velocity and
/// the vehicle's offset from the pad (measured).
pub const fn land_entries(start: usize) -> [ObsEntry; 2] {
    let velocity = Block { start, len: 3 };
    [
        reference_velocity_entry(velocity, "the descent reference's velocity (world)"),
        entry(
            "pad_offset",
            velocity.then(3),
            None,
            "m",
            "measured x and y from the pad's centre, and the measured height of the lowest point above the \
             ground (nominal geometry)",
        ),
    ]
}

/// The sensors' error vector (the episode's bias plus the step's noise, one entry per measured component),
/// by group in the order of [`SENSOR_GROUPS`](super::sensors::SENSOR_GROUPS); the attitude's error is a small
/// rotation about the body axes.
pub const SENSED_POSITION: Block = Block { start: 0, len: 3 };
pub const SENSED_VELOCITY: Block = SENSED_POSITION.then(3);
pub const SENSED_ATTITUDE: Block = SENSED_VELOCITY.then(3);
pub const SENSED_BODY_RATES: Block = SENSED_ATTITUDE.then(3);
pub const SENSED_CONE_ANGLES: Block = SENSED_BODY_RATES.then(4);
/// The motor rates in input order: θ̇_1..4 then ϖ_1..4.
pub const SENSED_MOTOR_RATES: Block = SENSED_CONE_ANGLES.then(8);
/// The groups' blocks, in the order of [`SENSOR_GROUPS`](super::sensors::SENSOR_GROUPS).
pub const SENSED_GROUPS: [Block; 6] = [
    SENSED_POSITION,
    SENSED_VELOCITY,
    SENSED_ATTITUDE,
    SENSED_BODY_RATES,
    SENSED_CONE_ANGLES,
    SENSED_MOTOR_RATES,
];
/// Number of measured components in all.
pub const N_SENSED: usize = SENSED_MOTOR_RATES.end();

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
