//! What the vehicle is asked to do: hold the fixed target (`hover`, the task of `QuadCone-v0` and
//! `QuadCone-v1`), follow a reference r(t) drawn per episode (`track`, `QuadConeTrack-v1`) or come down
//! on a pad (`land`, `QuadConeLand-v1`, whose goal is a descent reference over the pad). The task
//! sets the goal that the observation's position error, the reward, the termination and `info["distance"]`
//! are measured to; faults, actuators, sensors, randomisation and disturbances apply to every task as they
//! are.

pub mod land;
pub mod track;

use crate::params::Error;

pub use land::{Land, Outcome, Touchdown};
pub use track::{Reference, ReferenceFamily, Track, MAX_PREVIEW};

/// The task of a batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Task {
    /// Hold the fixed target (default).
    #[default]
    Hover,
    /// Follow a reference drawn per episode (`track`'s settings are in [`Track`]).
    Track,
    /// Come down and touch down on the pad (`land`'s settings are in [`Land`]).
    Land,
}

impl Task {
    pub fn parse(name: &str) -> Result<Self, Error> {
        match name {
            "hover" => Ok(Task::Hover),
            "track" => Ok(Task::Track),
            "land" => Ok(Task::Land),
            _ => Err(Error::invalid(
                "task",
                format!("{name:?}"),
                "must be 'hover', 'track' or 'land'",
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Task::Hover => "hover",
            Task::Track => "track",
            Task::Land => "land",
        }
    }
}

/// Where the vehicle is asked to be at one instant: the reference position [m] and velocity [m/s] (world).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    pub position: [f64; 3],
    pub velocity: [f64; 3],
}

impl Goal {
    /// A fixed point: the hover task's goal.
    pub const fn fixed(position: [f64; 3]) -> Goal {
        Goal {
            position,
            velocity: [0.0; 3],
        }
    }
}

/// The reward's weights: r = 1 − w_p·‖p − r(t)‖ − w_v·‖v − ṙ(t)‖ − w_ω·‖ω_B‖ − w_tilt·(1 − cos tilt), the
/// tilt measured from the attitude reference (body level, yaw free). The defaults are the hover reward's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardWeights {
    pub position: f64,
    pub velocity: f64,
    pub body_rate: f64,
    pub tilt: f64,
}

impl Default for RewardWeights {
    fn default() -> Self {
        RewardWeights {
            position: 1.0,
            velocity: 0.1,
            body_rate: 0.02,
            tilt: 0.5,
        }
    }
}

impl RewardWeights {
    pub fn validate(&self) -> Result<(), Error> {
        for (name, w) in [
            ("reward_position", self.position),
            ("reward_velocity", self.velocity),
            ("reward_body_rate", self.body_rate),
            ("reward_tilt", self.tilt),
        ] {
            if !(w.is_finite() && w >= 0.0) {
                return Err(Error::invalid(name, w, "must be finite and >= 0"));
            }
        }
        Ok(())
    }
}
