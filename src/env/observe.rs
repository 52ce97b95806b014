//! The observation (its layout table, bounds and construction from the sensed state), the distance to
//! the target, the reward terms and the divergence test.

use nalgebra::Vector3;

use crate::model::{attitude, is_finite, Inputs, State, CONE_ANGLE, CONE_RATE, POS, RATES, ROTOR_RATE, VEL};
use crate::params::Params;

use super::config::{EnvConfig, DIVERGENCE_BOUND};
use super::delay::{DelayLine, Delays};
use super::layout::{
    action_history_entry, goal_entries, land_entries, loop_entries, ObsEntry, ObservationLayout, LOOP_DELAY_BOUND,
    LOOP_TAU_BOUND, OBS_BODY_RATES, OBS_CONE_RATES, OBS_COS_CONE_ANGLES, OBS_LOOP_LEN, OBS_MAX, OBS_POSITION_ERROR,
    OBS_ROTATION, OBS_ROTOR_FAILED_V0, OBS_ROTOR_FAILED_V1, OBS_ROTOR_RATES, OBS_SIN_CONE_ANGLES, OBS_VELOCITY,
};
use super::sensors::Sensed;
use super::task::land::{contact_points, lowest_at};
use super::task::{Goal, Reference, Task};

/// Number of reward terms (see [`REWARD_TERMS`]).
pub const N_TERMS: usize = 5;
/// Names of the reward terms, in order; the reward is their sum.
pub const REWARD_TERMS: [&str; N_TERMS] = ["alive", "position", "velocity", "body_rate", "tilt"];

/// The reward's alive bonus (its weights are the configuration's `reward`, [`super::task::RewardWeights`]).
pub const ALIVE_BONUS: f64 = 1.0;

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

impl EnvConfig {
    /// Length of the observation: the sensed part, the goal part (the tracking task's), then the action
    /// history.
    pub fn obs_len(&self) -> usize {
        self.history_start() + 8 * self.action_history
    }

    /// Length of the goal part: the reference's velocity and preview with the tracking task, else none.
    pub fn goal_len(&self) -> usize {
        match self.task {
            Task::Hover => 0,
            Task::Track => 3 + 3 * self.track.n_preview,
            Task::Land => 6,
        }
    }

    /// Where the loop block starts (`observe_loop`), after the sensed and the goal parts.
    pub fn loop_start(&self) -> usize {
        self.observation.len() + self.goal_len()
    }

    /// Where the action history starts, after the sensed and the goal parts and the loop block.
    pub fn history_start(&self) -> usize {
        self.loop_start() + if self.observe_loop { OBS_LOOP_LEN } else { 0 }
    }

    /// The observation's blocks: the layout's, the goal's (the tracking task's), the loop's (with
    /// `observe_loop`), then the action history's (when it has one).
    pub fn obs_entries(&self) -> impl Iterator<Item = ObsEntry> + '_ {
        let goal = match self.task {
            Task::Hover => None,
            Task::Track => Some(goal_entries(self.observation.len(), self.track.n_preview)),
            Task::Land => Some(land_entries(self.observation.len())),
        };
        let looped = self.observe_loop.then(|| loop_entries(self.loop_start()));
        let history =
            (self.action_history > 0).then(|| action_history_entry(self.history_start(), self.action_history));
        self.observation
            .entries()
            .iter()
            .copied()
            .chain(goal.into_iter().flatten())
            .chain(looped.into_iter().flatten())
            .chain(history)
    }

    /// Lower and upper observation bounds (the first `obs_len()` entries are used).
    pub fn observation_bounds(&self) -> ([f32; OBS_MAX], [f32; OBS_MAX]) {
        let mut lo = [0f32; OBS_MAX];
        let mut hi = [0f32; OBS_MAX];
        let pb = self.position_bound() as f32;
        for e in self.obs_entries() {
            let (l, h) = e.bounds.unwrap_or((-pb, pb));
            for k in e.start..e.start + e.len {
                lo[k] = l;
                hi[k] = h;
            }
        }
        (lo, hi)
    }
}

/// Writes the loop block (`observe_loop`) of an episode of `delays` (physics steps) and parameters `params` (its
/// motors' time constants [s]) into `obs`, undelayed: the setup knows them (clipped into the block's bounds).
#[inline]
pub fn write_loop(cfg: &EnvConfig, delays: &Delays, params: &Params, obs: &mut [f32; OBS_MAX]) {
    let base = cfg.loop_start();
    let values = [
        cfg.params.dt * delays.observation as f64,
        cfg.params.dt * delays.action as f64,
        params.cone_motor_tau,
        params.rotor_motor_tau,
    ];
    for (k, v) in values.into_iter().enumerate() {
        let hi = if k < 2 { LOOP_DELAY_BOUND } else { LOOP_TAU_BOUND };
        obs[base + k] = (v as f32).clamp(0.0, hi);
    }
}

/// Writes the action history (the last `action_history` actions of `actions`, newest first) after the sensed
/// part of `obs`.
#[inline]
pub fn write_action_history(cfg: &EnvConfig, actions: &DelayLine<[f32; 8]>, obs: &mut [f32; OBS_MAX]) {
    let base = cfg.history_start();
    for j in 0..cfg.action_history {
        obs[base + 8 * j..base + 8 * (j + 1)].copy_from_slice(actions.back(j));
    }
}

/// The observation of a state sensed at time `t` of the episode whose reference is `reference` (its action
/// history zero); every entry is clipped into its documented bounds.
pub fn observe(cfg: &EnvConfig, sensed: &Sensed, failed: [bool; 4], reference: &Reference, t: f64) -> [f32; OBS_MAX] {
    let p = &cfg.params;
    let y = &sensed.state;
    let goal = reference.at(t);
    let mut o = [0f64; OBS_MAX];
    for k in 0..3 {
        o[OBS_POSITION_ERROR.start + k] = y[POS + k] - goal.position[k];
        o[OBS_VELOCITY.start + k] = y[VEL + k];
        o[OBS_BODY_RATES.start + k] = y[RATES + k];
    }
    let r = sensed.rotation;
    for i in 0..3 {
        for j in 0..3 {
            o[OBS_ROTATION.start + 3 * i + j] = r[(i, j)];
        }
    }
    let v1 = cfg.observation == ObservationLayout::V1;
    for k in 0..4 {
        let (s, c) = y[CONE_ANGLE + k].sin_cos();
        o[OBS_SIN_CONE_ANGLES.start + k] = s;
        o[OBS_COS_CONE_ANGLES.start + k] = c;
        o[OBS_CONE_RATES.start + k] = sensed.motor[k] / p.cone_rate_max;
        o[OBS_ROTOR_RATES.start + k] = sensed.motor[4 + k] / p.rotor_rate_max;
    }
    if v1 {
        for k in 0..4 {
            o[OBS_ROTOR_FAILED_V1.start + k] = if failed[k] { 1.0 } else { 0.0 };
        }
    } else {
        o[OBS_ROTOR_FAILED_V0.start] = if failed.iter().any(|f| *f) { 1.0 } else { 0.0 };
    }
    if cfg.task == Task::Track {
        let start = cfg.observation.len();
        o[start..start + 3].copy_from_slice(&goal.velocity);
        for (j, tau) in cfg.track.preview().iter().enumerate() {
            let ahead = reference.at(t + tau).position;
            for k in 0..3 {
                o[start + 3 + 3 * j + k] = ahead[k] - goal.position[k];
            }
        }
    }
    if cfg.task == Task::Land {
        let start = cfg.observation.len();
        o[start..start + 3].copy_from_slice(&goal.velocity);
        let pad = cfg.target;
        o[start + 3] = y[POS] - pad[0];
        o[start + 4] = y[POS + 1] - pad[1];
        o[start + 5] = lowest_measured(cfg, sensed);
    }
    let (lo, hi) = cfg.observation_bounds();
    let mut out = [0f32; OBS_MAX];
    for k in 0..cfg.obs_len() {
        out[k] = (o[k] as f32).clamp(lo[k], hi[k]);
    }
    out
}

/// The measured height of the lowest point above the ground [m], from the measured position and attitude
/// and the nominal geometry.
fn lowest_measured(cfg: &EnvConfig, sensed: &Sensed) -> f64 {
    let points = contact_points(cfg.params.arm_length, cfg.land.landing_gear);
    lowest_at(sensed.state[POS + 2], &sensed.rotation, &points).0
}

/// Distance from a state's position to the goal [m] (reward, termination and `info["distance"]`).
pub fn distance(goal: &Goal, y: &State) -> f64 {
    Vector3::new(
        y[POS] - goal.position[0],
        y[POS + 1] - goal.position[1],
        y[POS + 2] - goal.position[2],
    )
    .norm()
}

/// Reward terms of a state: alive bonus and the weighted penalties (their sum is the reward), the position
/// and velocity measured to the goal, the tilt from the attitude reference (body level, yaw free).
pub fn reward_terms(cfg: &EnvConfig, y: &State, goal: &Goal) -> [f64; N_TERMS] {
    let w = &cfg.reward;
    let v = Vector3::new(
        y[VEL] - goal.velocity[0],
        y[VEL + 1] - goal.velocity[1],
        y[VEL + 2] - goal.velocity[2],
    );
    let rates = Vector3::new(y[RATES], y[RATES + 1], y[RATES + 2]);
    let cos_tilt = attitude(y).to_rotation_matrix()[(2, 2)];
    [
        ALIVE_BONUS,
        -w.position * distance(goal, y),
        -w.velocity * v.norm(),
        -w.body_rate * rates.norm(),
        -w.tilt * (1.0 - cos_tilt),
    ]
}

/// Whether a state has diverged: non-finite, or beyond [`DIVERGENCE_BOUND`] in any entry.
pub fn diverged(y: &State) -> bool {
    !is_finite(y) || y.iter().any(|v| v.abs() > DIVERGENCE_BOUND)
}
