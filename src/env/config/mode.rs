//! When the faults strike ([`Mode`]) and how the batched step resets finished environments
//! ([`Autoreset`]).

use crate::params::Error;

/// Rotor-motor schedule of the task: when the faults of [`super::Faults`] strike.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// No fault for the whole episode.
    Healthy,
    /// The faults are present from the first step; arms whose rotor motor failed start at the
    /// fault-hover cone rate.
    RotorLoss,
    /// Healthy hover at the start; the faults strike at an instant drawn inside the fault window (or,
    /// with probability `fault_at_start_probability`, from the first step).
    FaultInjection,
}

impl Mode {
    pub const NAMES: [&'static str; 3] = ["healthy", "rotor_loss", "fault_injection"];

    pub fn parse(name: &str) -> Result<Self, Error> {
        match name {
            "healthy" => Ok(Mode::Healthy),
            "rotor_loss" => Ok(Mode::RotorLoss),
            "fault_injection" => Ok(Mode::FaultInjection),
            _ => Err(Error::invalid(
                "mode",
                format!("{name:?}"),
                "must be one of 'healthy', 'rotor_loss', 'fault_injection'",
            )),
        }
    }

    pub fn name(self) -> &'static str {
        Mode::NAMES[self as usize]
    }
}

/// How the batched step resets finished environments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Autoreset {
    /// Never: the caller resets.
    Disabled,
    /// Gymnasium's default: the step after a terminal one resets that environment and ignores its action.
    NextStep,
    /// Stable-baselines3's: a terminal step resets at once; the terminal observation is kept apart.
    SameStep,
}

impl Autoreset {
    pub fn parse(name: &str) -> Result<Self, Error> {
        match name {
            "disabled" => Ok(Autoreset::Disabled),
            "next_step" => Ok(Autoreset::NextStep),
            "same_step" => Ok(Autoreset::SameStep),
            _ => Err(Error::invalid(
                "autoreset",
                format!("{name:?}"),
                "must be 'disabled', 'next_step' or 'same_step'",
            )),
        }
    }
}
