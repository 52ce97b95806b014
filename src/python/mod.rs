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
use pyo3::types::{PyDict, PyList};

use convert::value_to_py;

use crate::analysis::HOVER_CONE_ANGLES;
use crate::env::config::{EnvConfig, EPISODE_STEPS, KEYWORDS};
use crate::env::faults::PATTERN_NAMES;
use crate::env::sensors::{SENSOR_GROUPS, SENSOR_UNITS};
use crate::env::task::land::{OUTCOMES, TOUCHDOWN_FIGURES};
use crate::env::{Mode, ACT_LEN, OBS_LEN_V0, REWARD_TERMS};
use crate::model::{CONE_ANGLE, CONE_RATE, POS, QUAT, RATES, ROTOR_RATE, STATE_LEN, VEL};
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
    m.add_function(wrap_pyfunction!(closed_forms::ground_effect_ratio, m)?)?;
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
    m.add("TOUCHDOWN_FIGURES", TOUCHDOWN_FIGURES.to_vec())?;
    m.add("OUTCOMES", OUTCOMES.iter().map(|o| o.name()).collect::<Vec<_>>())?;
    m.add("PARAMETER_NAMES", SCALAR_FIELDS.to_vec())?;
    m.add("KEYWORDS", keyword_table(m.py())?)?;
    m.add("STATE_FIELDS", state_fields(m.py())?)?;
    m.add("FAULT_PATTERNS", PATTERN_NAMES.to_vec())?;
    m.add("SENSOR_GROUPS", SENSOR_GROUPS.to_vec())?;
    m.add("SENSOR_UNITS", SENSOR_UNITS.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

/// The keyword declarations (`env::config::KEYWORDS`) as dicts: name, type (a Python annotation), unit,
/// meaning, physics (the simulator takes it too), and the values of the v0 and v1 presets.
fn keyword_table(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let v0 = EnvConfig::default().validated()?;
    let v1 = EnvConfig::v1().validated()?;
    let list = PyList::empty(py);
    for k in KEYWORDS {
        let d = PyDict::new(py);
        d.set_item("name", k.name)?;
        d.set_item("type", k.ty)?;
        d.set_item("unit", k.unit)?;
        d.set_item("meaning", k.meaning)?;
        d.set_item("physics", k.physics)?;
        d.set_item("v0", value_to_py(py, &(k.get)(&v0))?)?;
        d.set_item("v1", value_to_py(py, &(k.get)(&v1))?)?;
        list.append(d)?;
    }
    Ok(list)
}

/// The fields of the packed state vector (`model`'s offsets): name -> (offset, length), in order.
fn state_fields(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let starts = [
        ("position", POS),
        ("velocity", VEL),
        ("quaternion", QUAT),
        ("body_rates", RATES),
        ("cone_angles", CONE_ANGLE),
        ("cone_rates", CONE_RATE),
        ("rotor_rates", ROTOR_RATE),
    ];
    let d = PyDict::new(py);
    for (k, (name, start)) in starts.iter().enumerate() {
        let end = starts.get(k + 1).map_or(STATE_LEN, |next| next.1);
        d.set_item(*name, (*start, end - start))?;
    }
    Ok(d)
}
