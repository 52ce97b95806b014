//! pyo3 bindings: the compiled module `quadcone_gym._core`.
//!
//! Thin glue only, split by concept: conversion and errors (`convert`), the simulator (`sim`), the
//! environment core (`env`) and the paper's closed forms (`closed_forms`). Arguments are converted and
//! checked, errors mapped to `ValueError`/`TypeError` naming the argument, the GIL released around every
//! batched step. The physics and the task live in the parent crate.

mod closed_forms;
mod convert;
mod env;
mod sim;

use pyo3::prelude::*;

use crate::analysis::HOVER_CONE_ANGLES;
use crate::env::config::{EPISODE_STEPS, KEYWORD_DOCS};
use crate::env::faults::PATTERN_NAMES;
use crate::env::sensors::{SENSOR_GROUPS, SENSOR_UNITS};
use crate::env::{Mode, ACT_LEN, OBS_LEN_V0, REWARD_TERMS};
use crate::model::STATE_LEN;
use crate::params::SCALAR_FIELDS;

#[pymodule]
pub fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<sim::Simulator>()?;
    m.add_class::<env::EnvCoreHandle>()?;
    m.add_function(wrap_pyfunction!(closed_forms::hover_rotor_rates, m)?)?;
    m.add_function(wrap_pyfunction!(closed_forms::hover_inputs, m)?)?;
    m.add_function(wrap_pyfunction!(closed_forms::fault_hover_cone_rate, m)?)?;
    m.add_function(wrap_pyfunction!(closed_forms::fault_hover_oscillation_amplitude, m)?)?;
    m.add_function(wrap_pyfunction!(closed_forms::cone_range, m)?)?;
    m.add_function(wrap_pyfunction!(closed_forms::centripetal_force, m)?)?;
    m.add_function(wrap_pyfunction!(closed_forms::trade_off_cost, m)?)?;
    m.add_function(wrap_pyfunction!(closed_forms::trade_off_minimizer, m)?)?;
    m.add_function(wrap_pyfunction!(closed_forms::is_admissible, m)?)?;
    m.add_function(wrap_pyfunction!(closed_forms::clip_admissible, m)?)?;
    m.add_function(wrap_pyfunction!(closed_forms::default_params, m)?)?;
    m.add("STATE_LEN", STATE_LEN)?;
    m.add("OBS_LEN", OBS_LEN_V0)?;
    m.add("ACT_LEN", ACT_LEN)?;
    m.add("MODES", Mode::NAMES.to_vec())?;
    m.add("EPISODE_STEPS", EPISODE_STEPS)?;
    m.add("HOVER_CONE_ANGLES", HOVER_CONE_ANGLES.to_vec())?;
    m.add("REWARD_TERMS", REWARD_TERMS.to_vec())?;
    m.add("PARAMETER_NAMES", SCALAR_FIELDS.to_vec())?;
    m.add("ENV_KEYWORDS", KEYWORD_DOCS.to_vec())?;
    m.add("FAULT_PATTERNS", PATTERN_NAMES.to_vec())?;
    m.add("SENSOR_GROUPS", SENSOR_GROUPS.to_vec())?;
    m.add("SENSOR_UNITS", SENSOR_UNITS.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
