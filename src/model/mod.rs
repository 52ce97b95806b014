//! The quad-cone-rotor's Newton-Euler model (Sections II-III, eq. 3-27), read as
//! `docs/MODEL_NOTES.md` says, and its RK4 integration.
//!
//! - `state`: the state vector's layout, the motor inputs, the attitude of a state;
//! - `geometry`: the frames (eq. 3-6), the arms and the constant inertias, precomputed in [`Model`];
//! - `dynamics`: thrust and drag, angular momentum and the Newton-Euler derivative (eq. 8-27);
//! - `integrate`: saturation of the commands, RK4 and stepping under held commands.

mod dynamics;
mod geometry;
mod integrate;
mod state;

pub use dynamics::{ArmState, External};
pub use geometry::{arm_sign, arm_tip_at, rot_x, rot_z, Model};
pub use state::{
    attitude, euler_angles, is_finite, normalize_quaternion, rest_state, Inputs, State, CONE_ANGLE, CONE_RATE,
    N_INPUTS, POS, QUAT, RATES, ROTOR_RATE, STATE_LEN, VEL,
};
