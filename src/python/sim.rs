//! The low-level simulator: N vehicles sharing one set of parameters, stepped together.

use nalgebra::Vector3;
use numpy::{PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{check_finite, check_shape, checked_state, params_dict, params_from, rows};
use crate::model::{self, Inputs, State, N_INPUTS, STATE_LEN};
use crate::params::Params;
use crate::{Batch, Model};

/// N vehicles sharing one set of parameters, stepped together (the low-level simulator).
#[pyclass(module = "quadcone_gym._core")]
pub struct Simulator {
    batch: Batch,
}

#[pymethods]
impl Simulator {
    #[new]
    #[pyo3(signature = (num_vehicles=1, num_threads=1, **kwargs))]
    fn new(num_vehicles: usize, num_threads: usize, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let p = params_from(kwargs, Params::default())?;
        Ok(Simulator {
            batch: Batch::new(p, num_vehicles, num_threads)?,
        })
    }

    #[getter]
    fn num_vehicles(&self) -> usize {
        self.batch.len()
    }

    #[getter]
    fn num_threads(&self) -> usize {
        self.batch.threads()
    }

    #[getter]
    fn time(&self) -> f64 {
        self.batch.time()
    }

    #[setter]
    fn set_time(&mut self, t: f64) -> PyResult<()> {
        if !t.is_finite() {
            return Err(PyValueError::new_err(format!("time must be finite, got {t}")));
        }
        self.batch.set_time(t);
        Ok(())
    }

    /// The parameters as a dict.
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        params_dict(py, self.batch.model().params())
    }

    /// The states, shape (N, 25): position, velocity, quaternion (w, x, y, z), body rates, cone angles,
    /// applied cone rates, applied rotor rates.
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, self.batch.states().iter().copied(), self.batch.len())
    }

    /// Replaces the states (shape (N, 25), finite, non-zero quaternion; the quaternion is normalised).
    fn set_states(&mut self, states: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        let n = self.batch.len();
        check_shape("states", states.shape(), &[n, STATE_LEN])?;
        let s = states
            .as_slice()
            .map_err(|_| PyValueError::new_err("states must be C-contiguous"))?;
        let rows = s
            .chunks_exact(STATE_LEN)
            .enumerate()
            .map(|(i, row)| checked_state(&format!("states[{i}]"), row))
            .collect::<PyResult<Vec<State>>>()?;
        self.batch.states_mut().copy_from_slice(&rows);
        Ok(())
    }

    /// Advances every vehicle `n` physics steps holding the commanded motor rates (shape (N, 8):
    /// θ̇_1..4 then ϖ_1..4, rad/s; saturated to the motor ranges). The GIL is released.
    #[pyo3(signature = (inputs, n=1))]
    fn step(&mut self, py: Python<'_>, inputs: PyReadonlyArray2<'_, f64>, n: usize) -> PyResult<()> {
        check_shape("inputs", inputs.shape(), &[self.batch.len(), N_INPUTS])?;
        let u = inputs
            .as_slice()
            .map_err(|_| PyValueError::new_err("inputs must be C-contiguous"))?;
        check_finite("inputs", u)?;
        if n > 100_000_000 {
            return Err(PyValueError::new_err(format!("n must be in 0..=100000000, got {n}")));
        }
        let batch = &mut self.batch;
        py.detach(|| batch.step(u, n))?;
        Ok(())
    }

    /// The last commanded motor rates after saturation, shape (N, 8).
    fn inputs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, self.batch.inputs().iter().copied(), self.batch.len())
    }

    /// World-frame linear acceleration at the current states and last inputs, shape (N, 3).
    fn acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vector_rows(py, |m, y, u| m.linear_acceleration(y, u))
    }

    /// Body angular acceleration at the current states and last inputs, shape (N, 3).
    fn angular_acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vector_rows(py, |m, y, u| m.angular_acceleration(y, u))
    }

    /// Roll, pitch, yaw of eq. 17-18, shape (N, 3).
    fn euler<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(
            py,
            self.batch.states().iter().map(model::euler_angles),
            self.batch.len(),
        )
    }

    /// Total angular momentum (body + cones + rotors) in the world frame, shape (N, 3).
    fn angular_momentum<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.vector_rows(py, |m, y, _| m.angular_momentum_world(y))
    }
}

impl Simulator {
    /// One 3-vector per vehicle from its state and last inputs, as an (N, 3) array.
    fn vector_rows<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&Model, &State, &Inputs) -> Vector3<f64>,
    ) -> Bound<'py, PyArray2<f64>> {
        let m = self.batch.model();
        let it = self.batch.states().iter().zip(self.batch.inputs()).map(|(y, u)| {
            let v = f(m, y, u);
            [v.x, v.y, v.z]
        });
        rows(py, it, self.batch.len())
    }
}
