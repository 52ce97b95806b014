//! Simulator of the quad-cone-rotor (Z. Shen, Y. Ma, T. Tsuchiya, "Quad-cone-rotor: A Novel Tilt
//! Quadrotor with Severe-fault-tolerant Ability"): the 8-input Newton-Euler model, RK4, batched over
//! many vehicles, the paper's closed forms, and the core of the `QuadCone-v0` environment.
//!
//! The physics has no Python dependency; the pyo3 layer lives in `python/` behind the `python` feature.

pub mod analysis;
pub mod batch;
pub mod env;
pub mod model;
pub mod params;

/// The pyo3 layer (public for `tests/python_layer.rs`, which runs the Python tests against this build).
#[cfg(feature = "python")]
pub mod python;

pub use batch::{Batch, Workers};
pub use model::{External, Inputs, Model, State, N_INPUTS, STATE_LEN};
pub use params::{Error, Params};
