//! Sensor model: Gaussian noise per group of measured quantities, and a constant bias per episode,
//! both drawn from the environment's own generator. Only the observation is sensed: reward,
//! termination and `info["distance"]` use the true state.

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use rand::Rng;
use rand_chacha::ChaCha12Rng;
use rand_distr::StandardNormal;

use crate::model::{attitude, Inputs, State, CONE_ANGLE, POS, RATES, VEL};
use crate::params::Error;

pub use super::layout::N_SENSED;
use super::layout::{
    SENSED_ATTITUDE, SENSED_BODY_RATES, SENSED_CONE_ANGLES, SENSED_GROUPS, SENSED_MOTOR_RATES, SENSED_POSITION,
    SENSED_VELOCITY,
};

/// The sensor groups, in the order of [`Sensors::noise`] and [`Sensors::bias`].
pub const SENSOR_GROUPS: [&str; 6] = [
    "position",
    "velocity",
    "attitude",
    "body_rates",
    "cone_angles",
    "motor_rates",
];

/// Units of the groups' standard deviations.
pub const SENSOR_UNITS: [&str; 6] = ["m", "m/s", "rad", "rad/s", "rad", "rad/s"];

/// Largest standard deviation of a group's noise or bias, in its unit: far beyond any sensor's, and
/// small enough that no sample overflows (an attitude error of 1e300 rad has no finite rotation).
pub const MAX_STD: f64 = 1e6;

/// Standard deviations of the noise (fresh every control step) and of the bias (drawn once per
/// episode), per group of [`SENSOR_GROUPS`] (default: all zero, exact sensing).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sensors {
    pub noise: [f64; 6],
    pub bias: [f64; 6],
}

impl Sensors {
    /// `QuadCone-v1`'s sensors: motion capture for position (2 mm) and velocity (1 cm/s), an attitude
    /// estimate of 0.005 rad (0.3°), a MEMS gyro of 0.02 rad/s with a 0.005 rad/s bias per episode,
    /// cone-motor encoders of 0.005 rad and motor-speed telemetry of 2 rad/s.
    pub fn v1() -> Self {
        Sensors {
            noise: [0.002, 0.01, 0.005, 0.02, 0.005, 2.0],
            bias: [0.0, 0.0, 0.0, 0.005, 0.0, 0.0],
        }
    }

    pub fn is_active(&self) -> bool {
        self.noise.iter().chain(&self.bias).any(|s| *s > 0.0)
    }

    pub fn validate(&self) -> Result<(), Error> {
        for (g, name) in SENSOR_GROUPS.iter().enumerate() {
            for (what, v) in [("noise", self.noise[g]), ("bias", self.bias[g])] {
                if !(v.is_finite() && (0.0..=MAX_STD).contains(&v)) {
                    return Err(Error::invalid(
                        format!("{what}_{name}"),
                        v,
                        format!("must be finite, >= 0 and <= {MAX_STD:e} {}", SENSOR_UNITS[g]),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The episode's bias, one value per measured component.
    pub fn draw_bias(&self, rng: &mut ChaCha12Rng) -> [f64; N_SENSED] {
        let mut b = [0.0; N_SENSED];
        for g in 0..6 {
            if self.bias[g] > 0.0 {
                for v in &mut b[SENSED_GROUPS[g].range()] {
                    *v = self.bias[g] * rng.sample::<f64, _>(StandardNormal);
                }
            }
        }
        b
    }

    /// What the sensors report of the true state `y` and the motor rates `motor` (the commands in
    /// v0's layout, the motors' actual rates in v1's): the episode's `bias` plus fresh noise.
    pub fn sense(&self, y: &State, motor: &Inputs, bias: &[f64; N_SENSED], rng: &mut ChaCha12Rng) -> Sensed {
        let q = attitude(y);
        if !self.is_active() {
            return Sensed {
                state: *y,
                rotation: q.to_rotation_matrix(),
                motor: *motor,
            };
        }
        let mut out = Sensed {
            state: *y,
            rotation: Rotation3::identity(),
            motor: *motor,
        };
        let mut e = *bias;
        for g in 0..6 {
            if self.noise[g] > 0.0 {
                for v in &mut e[SENSED_GROUPS[g].range()] {
                    *v += self.noise[g] * rng.sample::<f64, _>(StandardNormal);
                }
            }
        }
        for k in 0..3 {
            out.state[POS + k] += e[SENSED_POSITION.start + k];
            out.state[VEL + k] += e[SENSED_VELOCITY.start + k];
            out.state[RATES + k] += e[SENSED_BODY_RATES.start + k];
        }
        let a = SENSED_ATTITUDE.start;
        let tilt = Vector3::new(e[a], e[a + 1], e[a + 2]);
        out.rotation = if tilt != Vector3::zeros() {
            (q * UnitQuaternion::from_scaled_axis(tilt)).to_rotation_matrix()
        } else {
            q.to_rotation_matrix()
        };
        for k in 0..SENSED_CONE_ANGLES.len {
            out.state[CONE_ANGLE + k] += e[SENSED_CONE_ANGLES.start + k];
        }
        for k in 0..SENSED_MOTOR_RATES.len {
            out.motor[k] += e[SENSED_MOTOR_RATES.start + k];
        }
        out
    }
}

/// The sensed quantities the observation is built from.
#[derive(Debug, Clone, Copy)]
pub struct Sensed {
    /// The state as measured (position, velocity, body rates and cone angles with their errors).
    pub state: State,
    /// The measured attitude, body→world.
    pub rotation: Rotation3<f64>,
    /// The measured motor rates [rad/s].
    pub motor: Inputs,
}
