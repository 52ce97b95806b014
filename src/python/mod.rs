//! pyo3 bindings: the compiled module `quadcone_gym._core`.
//!
//! Thin glue only: argument conversion and checks, errors mapped to `ValueError`/`TypeError` naming
//! the argument, the GIL released around every batched step. The physics lives in the parent crate.

use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyIndexError, PyTypeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::analysis;
use crate::env::{self, Autoreset, EnvConfig, EnvCore, Mode, ACT_LEN, N_TERMS, OBS_LEN};
use crate::model::{self, normalize_quaternion, Inputs, State, N_INPUTS, QUAT, STATE_LEN};
use crate::params::{self, Error, Params};
use crate::{Batch, Model};

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        PyValueError::new_err(e.to_string())
    }
}

/// Builds parameters from keyword overrides of the defaults; unknown names are a `ValueError`.
fn params_from(kwargs: Option<&Bound<'_, PyDict>>, base: Params) -> PyResult<Params> {
    let mut p = base;
    if let Some(kw) = kwargs {
        for (key, value) in kw.iter() {
            let name: String = key.extract()?;
            if value.is_none() {
                continue;
            }
            if name == "body_inertia" {
                let v: Vec<f64> = value.extract().map_err(|_| {
                    PyTypeError::new_err(format!("body_inertia must be a sequence of 3 floats, got {value}"))
                })?;
                if v.len() != 3 {
                    return Err(PyValueError::new_err(format!(
                        "body_inertia must have 3 entries, got {}",
                        v.len()
                    )));
                }
                p.body_inertia = [v[0], v[1], v[2]];
                continue;
            }
            let Some(slot) = p.scalar_mut(&name) else {
                return Err(PyValueError::new_err(format!(
                    "unknown parameter {name:?}; allowed: {}, body_inertia",
                    params::SCALAR_FIELDS.join(", ")
                )));
            };
            if value.is_instance_of::<pyo3::types::PyBool>() {
                return Err(PyTypeError::new_err(format!(
                    "{name} must be a real number, got {value}"
                )));
            }
            *slot = value.extract::<f64>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "{name} must be a real number, got {}",
                    value.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
        }
    }
    p.validate()?;
    Ok(p)
}

fn params_dict<'py>(py: Python<'py>, p: &Params) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let mut q = *p;
    for name in params::SCALAR_FIELDS {
        d.set_item(name, *q.scalar_mut(name).expect("listed field"))?;
    }
    d.set_item("body_inertia", p.body_inertia.to_vec())?;
    Ok(d)
}

fn check_shape(name: &str, shape: &[usize], expected: &[usize]) -> PyResult<()> {
    if shape != expected {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape {expected:?}, got {shape:?}"
        )));
    }
    Ok(())
}

fn check_finite(name: &str, values: &[f64]) -> PyResult<()> {
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name} must be finite, got {} at flat index {i}",
            values[i]
        )));
    }
    Ok(())
}

/// A state row (length 25) checked to be finite with a non-zero quaternion, which is normalised.
fn checked_state(name: &str, row: &[f64]) -> PyResult<State> {
    check_finite(name, row)?;
    let qn: f64 = row[QUAT..QUAT + 4].iter().map(|v| v * v).sum();
    if qn < 1e-24 {
        return Err(PyValueError::new_err(format!(
            "{name}: the quaternion must be non-zero"
        )));
    }
    let mut y: State = [0.0; STATE_LEN];
    y.copy_from_slice(row);
    normalize_quaternion(&mut y);
    Ok(y)
}

fn rows<'py, const K: usize>(
    py: Python<'py>,
    data: impl Iterator<Item = [f64; K]>,
    n: usize,
) -> Bound<'py, PyArray2<f64>> {
    let mut flat = Vec::with_capacity(n * K);
    for r in data {
        flat.extend_from_slice(&r);
    }
    PyArray1::from_vec(py, flat).reshape([n, K]).expect("shape matches")
}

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

fn parse_autoreset(name: &str) -> PyResult<Autoreset> {
    match name {
        "disabled" => Ok(Autoreset::Disabled),
        "next_step" => Ok(Autoreset::NextStep),
        "same_step" => Ok(Autoreset::SameStep),
        _ => Err(PyValueError::new_err(format!(
            "autoreset = {name:?} is invalid: must be 'disabled', 'next_step' or 'same_step'"
        ))),
    }
}

type SingleStep<'py> = (Bound<'py, PyArray1<f32>>, f64, bool, bool, Bound<'py, PyDict>);

type StepArrays<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

/// N environments of `QuadCone-v0` stepped in one call (the core of the single and vector envs).
#[pyclass(module = "quadcone_gym._core")]
pub struct EnvCoreHandle {
    core: EnvCore,
    /// The names of `info["reward_terms"]`, made once as Python strings.
    term_keys: [Py<PyString>; N_TERMS],
}

#[pymethods]
impl EnvCoreHandle {
    #[new]
    #[pyo3(signature = (mode, num_envs=1, num_threads=1, substeps=10, target=(0.0, 0.0, 1.0), fault_window=(1.0, 5.0), max_steps=0, terminate_distance=2.0, allow_reverse_cone=false, **kwargs))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        mode: &str,
        num_envs: usize,
        num_threads: usize,
        substeps: usize,
        target: (f64, f64, f64),
        fault_window: (f64, f64),
        max_steps: u32,
        terminate_distance: f64,
        allow_reverse_cone: bool,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        // Rate limits not given derive from φ (zero tells EnvConfig::new to do so).
        let given = |name: &str| kwargs.is_some_and(|k| k.contains(name).unwrap_or(false));
        let mut p = params_from(kwargs, Params::default())?;
        if !given("cone_rate_max") {
            p.cone_rate_max = 0.0;
        }
        if !given("rotor_rate_max") {
            p.rotor_rate_max = 0.0;
        }
        let cfg = EnvConfig::new(
            Mode::parse(mode)?,
            p,
            substeps,
            [target.0, target.1, target.2],
            fault_window,
            max_steps,
            terminate_distance,
            allow_reverse_cone,
        )?;
        Ok(EnvCoreHandle {
            core: EnvCore::new(cfg, num_envs, num_threads)?,
            term_keys: env::REWARD_TERMS.map(|name| PyString::intern(py, name).unbind()),
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.core.len()
    }

    #[getter]
    fn control_dt(&self) -> f64 {
        self.core.config().control_dt()
    }

    #[getter]
    fn mode(&self) -> &'static str {
        match self.core.config().mode {
            Mode::Healthy => "healthy",
            Mode::RotorLoss => "rotor_loss",
            Mode::FaultInjection => "fault_injection",
        }
    }

    /// The target position [m].
    #[getter]
    fn target(&self) -> (f64, f64, f64) {
        let t = self.core.config().target;
        (t[0], t[1], t[2])
    }

    #[getter]
    fn max_steps(&self) -> u32 {
        self.core.config().max_steps
    }

    /// The physics parameters in use (with the rate limits that scale the actions).
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        params_dict(py, self.core.model().params())
    }

    /// Lower and upper observation bounds, float32 arrays of length 35.
    fn observation_bounds<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>) {
        let (lo, hi) = self.core.config().observation_bounds();
        (PyArray1::from_slice(py, &lo), PyArray1::from_slice(py, &hi))
    }

    /// Every environment's state, generator position and counters, as bytes (for pickling).
    fn snapshot<'py>(&self, py: Python<'py>) -> Bound<'py, pyo3::types::PyBytes> {
        let words = self.core.snapshot();
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        pyo3::types::PyBytes::new(py, &bytes)
    }

    /// Restores what `snapshot()` returned (from a core of the same configuration and size).
    fn restore(&mut self, data: &[u8]) -> PyResult<()> {
        if !data.len().is_multiple_of(8) {
            return Err(PyValueError::new_err(format!(
                "snapshot must be a whole number of 8-byte words, got {} bytes",
                data.len()
            )));
        }
        let words: Vec<u64> = data
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect();
        self.core.restore(&words)?;
        Ok(())
    }

    /// Re-seeds environment `i`'s random generator.
    fn seed(&mut self, i: usize, seed: u64) -> PyResult<()> {
        self.check_index(i)?;
        self.core.seed(i, seed);
        Ok(())
    }

    /// Resets environment `i` (`perturb=False`: the nominal start, without random perturbation).
    #[pyo3(signature = (i, perturb=true))]
    fn reset(&mut self, i: usize, perturb: bool) -> PyResult<()> {
        self.check_index(i)?;
        self.core.reset(i, perturb);
        Ok(())
    }

    /// Steps every environment; `actions` has shape (N, 8), finite (clipped to [-1, 1]).
    /// Returns (obs, reward, terminated, truncated); the rest is read with the other methods.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
        autoreset: &str,
    ) -> PyResult<StepArrays<'py>> {
        let mode = parse_autoreset(autoreset)?;
        check_shape("action", actions.shape(), &[self.core.len(), ACT_LEN])?;
        let a = actions
            .as_slice()
            .map_err(|_| PyValueError::new_err("action must be C-contiguous"))?;
        let core = &mut self.core;
        py.detach(|| core.step(a, mode))?;
        Ok(self.outputs(py))
    }

    /// Steps environment 0 of a single-env core: `action` is a float32 array of length 8 (finite).
    /// Returns (obs, reward, terminated, truncated, info) as `QuadConeEnv.step` does.
    ///
    /// `action` must be a contiguous float32 array of shape (8,); anything else raises TypeError
    /// (on which the Python env converts the input with its named checks and calls again).
    fn step_one<'py>(&mut self, py: Python<'py>, action: &Bound<'py, PyAny>) -> PyResult<SingleStep<'py>> {
        let not_f32 = || PyTypeError::new_err("action must be a contiguous float32 array of shape (8,)");
        let values = action
            .cast::<PyArray1<f32>>()
            .map_err(|_| not_f32())?
            .to_vec()
            .map_err(|_| not_f32())?;
        let a: [f32; ACT_LEN] = values.try_into().map_err(|v: Vec<f32>| {
            PyValueError::new_err(format!(
                "action must have shape (8,) for a single env, got {} values",
                v.len()
            ))
        })?;
        if self.core.len() != 1 {
            return Err(PyValueError::new_err(format!(
                "step_one needs a single-env core, this one has {} envs",
                self.core.len()
            )));
        }
        self.core.step(&a, Autoreset::Disabled)?;
        let slot = &self.core.slots()[0];
        let out = &slot.out;
        let info = self.single_info(py, true)?;
        Ok((
            PyArray1::from_slice(py, &out.obs),
            out.reward,
            out.terminated,
            out.truncated,
            info,
        ))
    }

    /// Resets environment 0 of a single-env core; returns (obs, info).
    #[pyo3(signature = (perturb=true))]
    fn reset_one<'py>(
        &mut self,
        py: Python<'py>,
        perturb: bool,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        self.core.reset(0, perturb);
        let info = self.single_info(py, false)?;
        Ok((PyArray1::from_slice(py, &self.core.slots()[0].out.obs), info))
    }

    /// Steps every environment `steps` times holding the same actions (shape (N, 8)), in one call with
    /// the GIL released: the Rust-only cost of `steps` batched steps, without building outputs.
    fn advance(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, f32>,
        steps: usize,
        autoreset: &str,
    ) -> PyResult<()> {
        let mode = parse_autoreset(autoreset)?;
        check_shape("action", actions.shape(), &[self.core.len(), ACT_LEN])?;
        let a = actions
            .as_slice()
            .map_err(|_| PyValueError::new_err("action must be C-contiguous"))?;
        let core = &mut self.core;
        py.detach(|| {
            for _ in 0..steps {
                core.step(a, mode)?;
            }
            Ok::<(), Error>(())
        })?;
        Ok(())
    }

    /// (obs, reward, terminated, truncated) of the last step or reset.
    fn outputs<'py>(&self, py: Python<'py>) -> StepArrays<'py> {
        let s = self.core.slots();
        let n = s.len();
        let mut obs = Vec::with_capacity(n * OBS_LEN);
        for slot in s {
            obs.extend_from_slice(&slot.out.obs);
        }
        (
            PyArray1::from_vec(py, obs).reshape([n, OBS_LEN]).expect("shape"),
            PyArray1::from_iter(py, s.iter().map(|x| x.out.reward)),
            PyArray1::from_iter(py, s.iter().map(|x| x.out.terminated)),
            PyArray1::from_iter(py, s.iter().map(|x| x.out.truncated)),
        )
    }

    /// Per-env details of the last step: a dict of arrays (diverged, rotor_failed, applied_rates,
    /// reward_terms, fault_time, elapsed_steps, reset, final_observation, final_terminated, ...).
    fn details<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.core.slots();
        let n = s.len();
        let dtc = self.core.config().control_dt();
        let d = PyDict::new(py);
        d.set_item("diverged", PyArray1::from_iter(py, s.iter().map(|x| x.out.diverged)))?;
        d.set_item("rotor_failed", PyArray1::from_iter(py, s.iter().map(|x| x.failed)))?;
        d.set_item("applied_rates", rows(py, s.iter().map(|x| x.out.applied), n))?;
        d.set_item("reward_terms", rows::<N_TERMS>(py, s.iter().map(|x| x.out.terms), n))?;
        d.set_item(
            "fault_time",
            PyArray1::from_iter(py, s.iter().map(|x| x.fault_step.map_or(-1.0, |k| k as f64 * dtc))),
        )?;
        let cfg = self.core.config();
        d.set_item(
            "distance",
            PyArray1::from_iter(py, s.iter().map(|x| env::distance(cfg, &x.state))),
        )?;
        d.set_item("elapsed_steps", PyArray1::from_iter(py, s.iter().map(|x| x.steps)))?;
        d.set_item("reset", PyArray1::from_iter(py, s.iter().map(|x| x.out.reset)))?;
        let mut fo = Vec::with_capacity(n * OBS_LEN);
        for slot in s {
            fo.extend_from_slice(&slot.out.final_obs);
        }
        d.set_item("final_observation", PyArray1::from_vec(py, fo).reshape([n, OBS_LEN])?)?;
        d.set_item(
            "final_terminated",
            PyArray1::from_iter(py, s.iter().map(|x| x.out.final_info.terminated)),
        )?;
        d.set_item(
            "final_truncated",
            PyArray1::from_iter(py, s.iter().map(|x| x.out.final_info.truncated)),
        )?;
        d.set_item(
            "final_diverged",
            PyArray1::from_iter(py, s.iter().map(|x| x.out.final_info.diverged)),
        )?;
        d.set_item(
            "final_elapsed_steps",
            PyArray1::from_iter(py, s.iter().map(|x| x.out.final_info.steps)),
        )?;
        Ok(d)
    }

    /// Whether environment `i`'s rotor motors have failed.
    fn rotor_failed(&self, i: usize) -> PyResult<bool> {
        self.check_index(i)?;
        Ok(self.core.slots()[i].failed)
    }

    /// State of environment `i` (length 25, see `Simulator.states`).
    fn state<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.check_index(i)?;
        Ok(PyArray1::from_slice(py, &self.core.slots()[i].state))
    }

    /// Replaces the state of environment `i` (length 25; the quaternion is normalised). Finite values
    /// only; enormous ones are allowed and make the next step diverge.
    fn set_state(&mut self, i: usize, state: PyReadonlyArray1<'_, f64>) -> PyResult<()> {
        self.check_index(i)?;
        check_shape("state", state.shape(), &[STATE_LEN])?;
        let s = state
            .as_slice()
            .map_err(|_| PyValueError::new_err("state must be C-contiguous"))?;
        self.core.slots_mut()[i].state = checked_state("state", s)?;
        Ok(())
    }

    /// World-frame geometry of environment `i` for drawing: a dict with `position` (3), `rotation`
    /// (3, 3, body to world), `arm_tips`, `cone_axes`, `rotor_axes` (4, 3) and `thrusts` (4, N).
    fn geometry<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        self.check_index(i)?;
        let m = self.core.model();
        let y = &self.core.slots()[i].state;
        let q = model::attitude(y);
        let r = q.to_rotation_matrix();
        let d = PyDict::new(py);
        d.set_item("position", PyArray1::from_slice(py, &y[..3]))?;
        let rot: Vec<[f64; 3]> = (0..3).map(|a| [r[(a, 0)], r[(a, 1)], r[(a, 2)]]).collect();
        d.set_item("rotation", rows(py, rot.into_iter(), 3))?;
        let world = |v: nalgebra::Vector3<f64>| {
            let w = q * v;
            [w.x, w.y, w.z]
        };
        d.set_item("arm_tips", rows(py, (0..4).map(|k| world(m.arm_tip(k))), 4))?;
        d.set_item("cone_axes", rows(py, (0..4).map(|k| world(m.cone_axis(k))), 4))?;
        d.set_item(
            "rotor_axes",
            rows(py, (0..4).map(|k| world(m.arm_state(y, k).rotor_axis)), 4),
        )?;
        d.set_item(
            "thrusts",
            PyArray1::from_iter(py, (0..4).map(|k| m.arm_state(y, k).thrust)),
        )?;
        Ok(d)
    }

    /// Motor rates (length 8) that `action` maps to with healthy or failed rotors.
    fn map_action<'py>(
        &self,
        py: Python<'py>,
        action: PyReadonlyArray1<'_, f64>,
        rotor_failed: bool,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        check_shape("action", action.shape(), &[ACT_LEN])?;
        let a = action
            .as_slice()
            .map_err(|_| PyValueError::new_err("action must be C-contiguous"))?;
        check_finite("action", a)?;
        let mut arr = [0.0; ACT_LEN];
        arr.copy_from_slice(a);
        Ok(PyArray1::from_slice(py, &self.core.map_action(&arr, rotor_failed)))
    }
}

impl EnvCoreHandle {
    fn check_index(&self, i: usize) -> PyResult<()> {
        if i >= self.core.len() {
            return Err(PyIndexError::new_err(format!(
                "env index {i} out of range 0..{}",
                self.core.len()
            )));
        }
        Ok(())
    }

    /// The info dict of environment 0: applied_rates, rotor_failed, fault_time, diverged, distance, time
    /// and, after a step, reward_terms.
    fn single_info<'py>(&self, py: Python<'py>, with_terms: bool) -> PyResult<Bound<'py, PyDict>> {
        let cfg = self.core.config();
        let slot = &self.core.slots()[0];
        let out = &slot.out;
        let distance = env::distance(cfg, &slot.state);
        let d = PyDict::new(py);
        d.set_item(intern!(py, "applied_rates"), PyArray1::from_slice(py, &out.applied))?;
        d.set_item(intern!(py, "rotor_failed"), slot.failed)?;
        d.set_item(
            intern!(py, "fault_time"),
            slot.fault_step.map_or(-1.0, |k| k as f64 * cfg.control_dt()),
        )?;
        d.set_item(intern!(py, "diverged"), out.diverged)?;
        d.set_item(intern!(py, "distance"), distance)?;
        d.set_item(intern!(py, "time"), slot.steps as f64 * cfg.control_dt())?;
        if with_terms {
            let terms = PyDict::new(py);
            for (name, v) in self.term_keys.iter().zip(out.terms) {
                terms.set_item(name.bind(py), v)?;
            }
            d.set_item(intern!(py, "reward_terms"), terms)?;
        }
        Ok(d)
    }
}

fn analysis_params(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Params> {
    params_from(kwargs, Params::default())
}

/// (ϖ_1 = ϖ_3, ϖ_2 = ϖ_4) of the symmetric hover at θ = (0, π, 0, π), eq. 28-29 [rad/s].
#[pyfunction]
#[pyo3(signature = (**kwargs))]
fn hover_rotor_rates(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<(f64, f64)> {
    Ok(analysis::hover_rotor_rates(&analysis_params(kwargs)?))
}

/// The eight motor rates of the symmetric hover (θ̇ = 0, ϖ from eq. 28-29) [rad/s].
#[pyfunction]
#[pyo3(signature = (**kwargs))]
fn hover_inputs<'py>(py: Python<'py>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Bound<'py, PyArray1<f64>>> {
    Ok(PyArray1::from_slice(
        py,
        &analysis::hover_inputs(&analysis_params(kwargs)?),
    ))
}

/// Fault-hover cone rate θ̇_c(φ) solving eq. 32-33 [rad/s].
#[pyfunction]
#[pyo3(signature = (**kwargs))]
fn fault_hover_cone_rate(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<f64> {
    Ok(analysis::fault_hover_cone_rate(&analysis_params(kwargs)?))
}

/// Amplitude g·tan²φ of the fault-hover vertical acceleration [m/s²].
#[pyfunction]
#[pyo3(signature = (**kwargs))]
fn fault_hover_oscillation_amplitude(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<f64> {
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
fn cone_range(phi: f64, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<f64> {
    check_phi(phi)?;
    Ok(analysis::cone_range(&analysis_params(kwargs)?, phi))
}

/// F_C(φ) = m² g d / (4 k_f) · sin φ / cos³ φ (eq. 34) [N].
#[pyfunction]
#[pyo3(signature = (phi, **kwargs))]
fn centripetal_force(phi: f64, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<f64> {
    check_phi(phi)?;
    Ok(analysis::centripetal_force(&analysis_params(kwargs)?, phi))
}

/// C(φ; μ) = −R(φ) + μ F_C(φ) (eq. 36).
#[pyfunction]
#[pyo3(signature = (phi, mu, **kwargs))]
fn trade_off_cost(phi: f64, mu: f64, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<f64> {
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
fn trade_off_minimizer(mu: f64, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<f64> {
    Ok(analysis::trade_off_minimizer(&analysis_params(kwargs)?, mu)?)
}

/// Whether (θ̇, ϖ) of one arm lies in the admissible region of eq. 37.
#[pyfunction]
#[pyo3(signature = (cone_rate, rotor_rate, rotor_failed=false, allow_reverse=false))]
fn is_admissible(cone_rate: f64, rotor_rate: f64, rotor_failed: bool, allow_reverse: bool) -> bool {
    analysis::is_admissible(cone_rate, rotor_rate, rotor_failed, allow_reverse)
}

/// (θ̇, ϖ) of one arm mapped into the admissible region of eq. 37.
#[pyfunction]
#[pyo3(signature = (cone_rate, rotor_rate, rotor_failed=false, allow_reverse=false))]
fn clip_admissible(cone_rate: f64, rotor_rate: f64, rotor_failed: bool, allow_reverse: bool) -> PyResult<(f64, f64)> {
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
fn default_params(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    params_dict(py, &Params::default())
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Simulator>()?;
    m.add_class::<EnvCoreHandle>()?;
    m.add_function(wrap_pyfunction!(hover_rotor_rates, m)?)?;
    m.add_function(wrap_pyfunction!(hover_inputs, m)?)?;
    m.add_function(wrap_pyfunction!(fault_hover_cone_rate, m)?)?;
    m.add_function(wrap_pyfunction!(fault_hover_oscillation_amplitude, m)?)?;
    m.add_function(wrap_pyfunction!(cone_range, m)?)?;
    m.add_function(wrap_pyfunction!(centripetal_force, m)?)?;
    m.add_function(wrap_pyfunction!(trade_off_cost, m)?)?;
    m.add_function(wrap_pyfunction!(trade_off_minimizer, m)?)?;
    m.add_function(wrap_pyfunction!(is_admissible, m)?)?;
    m.add_function(wrap_pyfunction!(clip_admissible, m)?)?;
    m.add_function(wrap_pyfunction!(default_params, m)?)?;
    m.add("STATE_LEN", STATE_LEN)?;
    m.add("OBS_LEN", OBS_LEN)?;
    m.add("ACT_LEN", ACT_LEN)?;
    m.add("REWARD_TERMS", env::REWARD_TERMS.to_vec())?;
    m.add("PARAMETER_NAMES", params::SCALAR_FIELDS.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
