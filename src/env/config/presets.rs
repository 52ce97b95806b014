//! The presets: `QuadCone-v0`'s configuration (`Default`) and `QuadCone-v1`'s ([`EnvConfig::v1`]).
//! Their keyword values (the docs' default columns) are read back with `EnvConfig::get`.

use crate::params::{Error, Params};

use crate::env::delay::Latency;
use crate::env::disturbances::Disturbances;
use crate::env::faults::{FailedRotors, Faults};
use crate::env::layout::ObservationLayout;
use crate::env::randomize::Randomization;
use crate::env::sensors::Sensors;
use crate::env::task::{Land, RewardWeights, Task, Track};

use super::{Actuators, EnvConfig, Mode};

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            mode: Mode::Healthy,
            params: Params::default(),
            cone_rate_max: None,
            rotor_rate_max: None,
            substeps: 10,
            target: [0.0, 0.0, 1.0],
            fault_window: (1.0, 5.0),
            fault_at_start_probability: 0.0,
            max_steps: 0,
            terminate_distance: 2.0,
            allow_reverse_cone: false,
            observation: ObservationLayout::V0,
            action_history: 0,
            observe_loop: false,
            faults: Faults::default(),
            actuators: Actuators::default(),
            latency: Latency::default(),
            sensors: Sensors::default(),
            randomization: Randomization::default(),
            disturbances: Disturbances::default(),
            task: Task::Hover,
            track: Track::default(),
            land: Land::default(),
            reward: RewardWeights::default(),
        }
    }
}

impl EnvConfig {
    /// The realistic preset of `QuadCone-v1` (see the Python env's docstring for the figures' sources):
    /// a random fault pattern at the start or mid-flight, motor lag drawn in [10, 50] ms,
    /// motion-capture and IMU sensor noise, ±15 % on mass, inertia, k_f and k_m, gusts up to 0.5·m·g.
    pub fn v1() -> Self {
        EnvConfig {
            mode: Mode::FaultInjection,
            fault_at_start_probability: 0.5,
            observation: ObservationLayout::V1,
            faults: Faults {
                failed_rotors: FailedRotors::Random,
                ..Faults::default()
            },
            actuators: Actuators {
                motor_tau_range: Some((0.01, 0.05)),
            },
            sensors: Sensors::v1(),
            randomization: Randomization {
                mass: 0.15,
                inertia: 0.15,
                k_f: 0.15,
                k_m: 0.15,
                arm_length: 0.0,
            },
            disturbances: Disturbances {
                gust_max: 0.5,
                ..Disturbances::default()
            },
            ..EnvConfig::default()
        }
    }

    /// A preset by name: `"v0"` (the default) or `"v1"`.
    pub fn preset(name: &str) -> Result<Self, Error> {
        match name {
            "v0" => Ok(EnvConfig::default()),
            "v1" => Ok(EnvConfig::v1()),
            _ => Err(Error::invalid("preset", format!("{name:?}"), "must be 'v0' or 'v1'")),
        }
    }
}
