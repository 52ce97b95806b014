//! The paper's closed forms (eq. 28-37) and the default parameters.

use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{params_dict, params_from};
use crate::analysis;
use crate::params::Params;

fn analysis_params(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Params> {
    params_from(kwargs, Params::default())
}

/// (ϖ_1 = ϖ_3, ϖ_2 = ϖ_4) of the symmetric hover at θ = (0, π, 0, π), eq. 28-29 [rad/s].
#[pyfunction]
#[pyo3(signature = (**kwargs))]
pub fn hover_rotor_rates(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<(f64, f64)> {
    Ok(analysis::hover_rotor_rates(&analysis_params(kwargs)?))
}

/// The eight motor rates of the symmetric hover (θ̇ = 0, ϖ from eq. 28-29) [rad/s].
#[pyfunction]
#[pyo3(signature = (**kwargs))]
pub fn hover_inputs<'py>(py: Python<'py>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Bound<'py, PyArray1<f64>>> {
    Ok(PyArray1::from_slice(
        py,
        &analysis::hover_inputs(&analysis_params(kwargs)?),
    ))
}

/// Fault-hover cone rate θ̇_c(φ) solving eq. 32-33 [rad/s].
#[pyfunction]
#[pyo3(signature = (**kwargs))]
pub fn fault_hover_cone_rate(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<f64> {
    Ok(analysis::fault_hover_cone_rate(&analysis_params(kwargs)?))
}

/// Amplitude g·tan²φ of the fault-hover vertical acceleration [m/s²].
#[pyfunction]
#[pyo3(signature = (**kwargs))]
pub fn fault_hover_oscillation_amplitude(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<f64> {
    Ok(analysis::fault_hover_oscillation_amplitude(&analysis_params(kwargs)?))
}

fn check_phi(phi: f64) -> PyResult<()> {
    if !(0.0..=std::f64::consts::FRAC_PI_4).contains(&phi) {
        return Err(PyValueError::new_err(format!(
            "phi = {phi} is invalid: must lie in [0, pi/4]"
        )));
    }
    Ok(())
}

/// R(φ) = 2π d sin φ (eq. 35) [m].
#[pyfunction]
#[pyo3(signature = (phi, **kwargs))]
pub fn cone_range(phi: f64, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<f64> {
    check_phi(phi)?;
    Ok(analysis::cone_range(&analysis_params(kwargs)?, phi))
}

/// F_C(φ) = m² g d / (4 k_f) · sin φ / cos³ φ (eq. 34) [N].
#[pyfunction]
#[pyo3(signature = (phi, **kwargs))]
pub fn centripetal_force(phi: f64, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<f64> {
    check_phi(phi)?;
    Ok(analysis::centripetal_force(&analysis_params(kwargs)?, phi))
}

/// C(φ; μ) = −R(φ) + μ F_C(φ) (eq. 36).
#[pyfunction]
#[pyo3(signature = (phi, mu, **kwargs))]
pub fn trade_off_cost(phi: f64, mu: f64, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<f64> {
    check_phi(phi)?;
    if !mu.is_finite() || mu < 0.0 {
        return Err(PyValueError::new_err(format!(
            "mu = {mu} is invalid: must be finite and >= 0"
        )));
    }
    Ok(analysis::trade_off_cost(&analysis_params(kwargs)?, phi, mu))
}

/// The φ ∈ [0, π/4] minimising C(φ; μ) (eq. 36).
#[pyfunction]
#[pyo3(signature = (mu, **kwargs))]
pub fn trade_off_minimizer(mu: f64, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<f64> {
    Ok(analysis::trade_off_minimizer(&analysis_params(kwargs)?, mu)?)
}

/// Whether (θ̇, ϖ) of one arm lies in the admissible region of eq. 37.
#[pyfunction]
#[pyo3(signature = (cone_rate, rotor_rate, rotor_failed=false, allow_reverse=false))]
pub fn is_admissible(cone_rate: f64, rotor_rate: f64, rotor_failed: bool, allow_reverse: bool) -> bool {
    analysis::is_admissible(cone_rate, rotor_rate, rotor_failed, allow_reverse)
}

/// (θ̇, ϖ) of one arm mapped into the admissible region of eq. 37.
#[pyfunction]
#[pyo3(signature = (cone_rate, rotor_rate, rotor_failed=false, allow_reverse=false))]
pub fn clip_admissible(
    cone_rate: f64,
    rotor_rate: f64,
    rotor_failed: bool,
    allow_reverse: bool,
) -> PyResult<(f64, f64)> {
    if !cone_rate.is_finite() || !rotor_rate.is_finite() {
        return Err(PyValueError::new_err(format!(
            "cone_rate and rotor_rate must be finite, got ({cone_rate}, {rotor_rate})"
        )));
    }
    Ok(analysis::clip_admissible(
        cone_rate,
        rotor_rate,
        rotor_failed,
        allow_reverse,
    ))
}

/// The default parameters (Fig. 9, φ = π/10, 1 ms step, ideal motors) as a dict.
#[pyfunction]
pub fn default_params(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    params_dict(py, &Params::default())
}

/// Cheeseman and Bennett's in-ground-effect thrust ratio T/T∞ = 1/(1 − (R/4z)²) of a rotor of radius
/// `radius` [m] whose disc is `z` [m] above the ground, with z held at R/2 or more: the ratio the landing
/// task's `ground_effect_radius` applies to each rotor.
#[pyfunction]
pub fn ground_effect_ratio(radius: f64, z: f64) -> PyResult<f64> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(PyValueError::new_err(format!(
            "radius = {radius} is invalid: must be finite and > 0"
        )));
    }
    if !z.is_finite() {
        return Err(PyValueError::new_err(format!("z = {z} is invalid: must be finite")));
    }
    Ok(crate::env::task::land::ground_effect_ratio(radius, z))
}
