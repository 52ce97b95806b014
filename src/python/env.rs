//! The environment core for Python: N environments of `QuadCone-v0`/`v1` stepped in one call, the GIL
//! released; the single env, the native vector env and the SB3 VecEnv all drive this class.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyIndexError, PyTypeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyString};

use super::convert::{check_finite, check_shape, checked_state, keyword_values, params_dict, rows, value_to_py};
use crate::env::config::KEYWORDS;
use crate::env::task::land::TOUCHDOWN_FIGURES;
use crate::env::{self, Autoreset, EnvConfig, EnvCore, Outcome, Slot, Task, Touchdown, ACT_LEN, N_TERMS, OBS_MAX};
use crate::model;
use crate::model::STATE_LEN;
use crate::params::Error;

type SingleStep<'py> = (Bound<'py, PyArray1<f32>>, f64, bool, bool, Bound<'py, PyDict>);

type StepArrays<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

/// N environments stepped in one call (the core of the single and vector envs).
#[pyclass(module = "quadcone_gym._core")]
pub struct EnvCoreHandle {
    core: EnvCore,
    /// The names of `info["reward_terms"]`, made once as Python strings.
    term_keys: [Py<PyString>; N_TERMS],
}

fn parse_autoreset(name: &str) -> PyResult<Autoreset> {
    Ok(Autoreset::parse(name)?)
}

#[pymethods]
impl EnvCoreHandle {
    /// Builds the core from the environment's keyword arguments (`preset`, `mode`, the scenario and the
    /// physics parameters; see `EnvConfig::set`), every one checked here, once.
    #[new]
    #[pyo3(signature = (num_envs=1, num_threads=1, max_steps=0, **kwargs))]
    fn new(
        py: Python<'_>,
        num_envs: usize,
        num_threads: usize,
        max_steps: u32,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let items = keyword_values(kwargs)?;
        let mut cfg = EnvConfig::from_keywords(items.iter().map(|(k, v)| (k.as_str(), v)))?;
        // Checked with the episode length by `EnvCore::new` (the fault window must end inside it).
        cfg.max_steps = max_steps;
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
        self.core.config().mode.name()
    }

    /// The task: `"hover"` or `"track"`.
    #[getter]
    fn task(&self) -> &'static str {
        self.core.config().task.name()
    }

    /// The observation layout's name, `"v0"` or `"v1"`.
    #[getter]
    fn observation(&self) -> &'static str {
        self.core.config().observation.name()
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

    /// The nominal physics parameters (with the rate limits that scale the actions).
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        params_dict(py, self.core.model().params())
    }

    /// The task's settings: every keyword argument of the env (and physics field) with its value.
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let cfg = self.core.config();
        let d = PyDict::new(py);
        for k in KEYWORDS.iter().filter(|k| k.name != "preset") {
            d.set_item(k.name, value_to_py(py, &(k.get)(cfg))?)?;
        }
        Ok(d)
    }

    /// Checks the settings against an episode length that the core does not enforce itself (a
    /// registration's time limit): the error of the core built with `max_steps`, or nothing.
    fn check_episode_steps(&self, max_steps: u32) -> PyResult<()> {
        let mut cfg = self.core.config().clone();
        cfg.max_steps = max_steps;
        cfg.validated()?;
        Ok(())
    }

    /// Lower and upper observation bounds, float32 arrays of the observation's length.
    fn observation_bounds<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>) {
        let n = self.core.config().obs_len();
        let (lo, hi) = self.core.config().observation_bounds();
        (PyArray1::from_slice(py, &lo[..n]), PyArray1::from_slice(py, &hi[..n]))
    }

    /// The observation layout: (name, first index, length, meaning, unit) per block.
    fn observation_layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let items: Vec<(&str, usize, usize, &str, &str)> = self
            .core
            .config()
            .obs_entries()
            .map(|e| (e.name, e.start, e.len, e.meaning, e.unit))
            .collect();
        PyList::new(py, items)
    }

    /// Every environment's state, generator position, counters and episode draws, as bytes (a
    /// versioned serialisation, for pickling).
    fn snapshot<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.core.snapshot())
    }

    /// Restores what `snapshot()` returned (from a core of the same configuration and size).
    fn restore(&mut self, data: &[u8]) -> PyResult<()> {
        self.core.restore(data)?;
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
        let out = &self.core.slots()[0].out;
        let info = self.single_info(py, true)?;
        Ok((
            self.obs_array(py, &out.obs),
            out.reward,
            out.terminated,
            out.truncated,
            info,
        ))
    }

    /// Resets environment 0 of a single-env core; returns (obs, info), the info with the episode's
    /// draws under `"scenario"`.
    #[pyo3(signature = (perturb=true))]
    fn reset_one<'py>(
        &mut self,
        py: Python<'py>,
        perturb: bool,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        self.core.reset(0, perturb);
        let info = self.single_info(py, false)?;
        info.set_item(intern!(py, "scenario"), self.scenario(py, 0)?)?;
        Ok((self.obs_array(py, &self.core.slots()[0].out.obs), info))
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
        (
            self.obs_rows(py, s.iter().map(|x| &x.out.obs)),
            PyArray1::from_iter(py, s.iter().map(|x| x.out.reward)),
            PyArray1::from_iter(py, s.iter().map(|x| x.out.terminated)),
            PyArray1::from_iter(py, s.iter().map(|x| x.out.truncated)),
        )
    }

    /// Per-env details of the last step: a dict of arrays (diverged, rotor_failed, failed_mask,
    /// applied_rates, reward_terms, fault_time, elapsed_steps, reset, final_observation, final_terminated,
    /// ...).
    fn details<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.core.slots();
        let n = s.len();
        let dtc = self.core.config().control_dt();
        let d = PyDict::new(py);
        d.set_item("diverged", PyArray1::from_iter(py, s.iter().map(|x| x.out.diverged)))?;
        d.set_item("rotor_failed", PyArray1::from_iter(py, s.iter().map(Slot::any_failed)))?;
        let failed: Vec<bool> = s.iter().flat_map(|x| x.failed()).collect();
        d.set_item("failed_mask", PyArray1::from_vec(py, failed).reshape([n, 4])?)?;
        d.set_item("applied_rates", rows(py, s.iter().map(|x| x.out.applied), n))?;
        d.set_item("reward_terms", rows::<N_TERMS>(py, s.iter().map(|x| x.out.terms), n))?;
        d.set_item(
            "fault_time",
            PyArray1::from_iter(py, s.iter().map(|x| fault_time(x, dtc))),
        )?;
        let cfg = self.core.config();
        d.set_item("distance", PyArray1::from_iter(py, s.iter().map(|x| x.distance(cfg))))?;
        d.set_item("elapsed_steps", PyArray1::from_iter(py, s.iter().map(|x| x.steps)))?;
        let tracks = cfg.task != Task::Hover;
        if tracks {
            d.set_item("reference", rows(py, s.iter().map(|x| x.goal(cfg).position), n))?;
        }
        let lands = cfg.task == Task::Land;
        if lands {
            landing_details(py, &d, "", s.iter().map(|x| (x.touchdown, x.outcome)), n)?;
        }
        d.set_item("reset", PyArray1::from_iter(py, s.iter().map(|x| x.out.reset)))?;
        d.set_item(
            "final_observation",
            self.obs_rows(py, s.iter().map(|x| &x.out.final_obs)),
        )?;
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
        d.set_item(
            "final_distance",
            PyArray1::from_iter(py, s.iter().map(|x| x.out.final_info.distance)),
        )?;
        d.set_item(
            "final_applied_rates",
            rows(py, s.iter().map(|x| x.out.final_info.applied), n),
        )?;
        d.set_item(
            "final_reward_terms",
            rows::<N_TERMS>(py, s.iter().map(|x| x.out.final_info.terms), n),
        )?;
        if tracks {
            d.set_item(
                "final_reference",
                rows(py, s.iter().map(|x| x.out.final_info.reference), n),
            )?;
        }
        if lands {
            let finals = s.iter().map(|x| (x.out.final_info.touchdown, x.out.final_info.outcome));
            landing_details(py, &d, "final_", finals, n)?;
        }
        let failed: Vec<bool> = s.iter().flat_map(|x| x.out.final_info.failed).collect();
        d.set_item("final_failed_mask", PyArray1::from_vec(py, failed).reshape([n, 4])?)?;
        d.set_item(
            "final_fault_time",
            PyArray1::from_iter(py, s.iter().map(|x| step_time(x.out.final_info.fault_step, dtc))),
        )?;
        Ok(d)
    }

    /// Whether any rotor motor of environment `i` has failed.
    fn rotor_failed(&self, i: usize) -> PyResult<bool> {
        self.check_index(i)?;
        Ok(self.core.slots()[i].any_failed())
    }

    /// Which rotor motors of environment `i` have failed: a mask over arms 1-4.
    fn failed_mask(&self, i: usize) -> PyResult<[bool; 4]> {
        self.check_index(i)?;
        Ok(self.core.slots()[i].failed())
    }

    /// The draws of environment `i`'s episode, every entry of a fixed shape: its parameters, which rotor
    /// motors fail (`fault_mask`, arms 1-4) and when, the sensor bias, the wind, the gusts (padded to the
    /// configured count: an absent gust has duration 0), the actuation and observation delays (in
    /// physics steps, like the keywords) and, with the landing task, the start's height above the pad.
    fn scenario<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        self.check_index(i)?;
        let d = PyDict::new(py);
        for (name, shape, column) in self.draws(i) {
            match (column, shape.is_empty()) {
                (Column::Float(v), true) => d.set_item(name, v[0])?,
                (Column::Float(v), false) => d.set_item(name, PyArray1::from_vec(py, v).reshape(shape)?)?,
                (Column::Bool(v), true) => d.set_item(name, v[0])?,
                (Column::Bool(v), false) => d.set_item(name, PyArray1::from_vec(py, v).reshape(shape)?)?,
                (Column::Int(v), _) => d.set_item(name, v)?,
            }
        }
        Ok(d)
    }

    /// The draws of the environments of `mask` as one dict of arrays, each of shape (N, ...) and zero
    /// in the rows outside `mask`: what gymnasium's vector envs build from the single envs' dicts.
    fn scenarios<'py>(&self, py: Python<'py>, mask: PyReadonlyArray1<'_, bool>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.core.len();
        check_shape("mask", mask.shape(), &[n])?;
        let mask = mask
            .as_slice()
            .map_err(|_| PyValueError::new_err("mask must be C-contiguous"))?;
        // The draws of the masked rows only: the others stay zero in buffers allocated once per entry.
        let masked: Vec<usize> = (0..n).filter(|&i| mask[i]).collect();
        let mut drawn: Vec<_> = masked.iter().map(|&i| self.draws(i).into_iter()).collect();
        let d = PyDict::new(py);
        for (name, shape, template) in self.draws(0) {
            let batched: Vec<usize> = std::iter::once(n).chain(shape).collect();
            let column: Vec<Column> = drawn.iter_mut().filter_map(|r| r.next().map(|(_, _, c)| c)).collect();
            let array = match template {
                Column::Float(v) => scatter(py, &masked, column.iter().map(Column::floats), v.len(), 0.0, batched)?,
                Column::Bool(v) => scatter(py, &masked, column.iter().map(Column::bools), v.len(), false, batched)?,
                Column::Int(_) => scatter(py, &masked, column.iter().map(Column::ints), 1, 0, batched)?,
            };
            d.set_item(name, array)?;
        }
        Ok(d)
    }

    /// The true states of all environments, shape (num_envs, 25) (the layout of `Simulator.states`).
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let s = self.core.slots();
        rows::<STATE_LEN>(py, s.iter().map(|x| x.state), s.len())
    }

    /// The true state in which each episode that the last same-step autoreset ended, ended, shape
    /// (num_envs, 25); a row whose env did not end an episode on the last step holds an older episode's.
    fn final_states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let s = self.core.slots();
        rows::<STATE_LEN>(py, s.iter().map(|x| x.out.final_info.state), s.len())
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
        let slot = &self.core.slots()[i];
        let m = slot.model();
        let y = &slot.state;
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
        d.set_item("failed_mask", slot.failed())?;
        Ok(d)
    }

    /// Motor rates (length 8) that `action` maps to; `rotor_failed` is one flag for all arms or four.
    fn map_action<'py>(
        &self,
        py: Python<'py>,
        action: PyReadonlyArray1<'_, f64>,
        rotor_failed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        check_shape("action", action.shape(), &[ACT_LEN])?;
        let a = action
            .as_slice()
            .map_err(|_| PyValueError::new_err("action must be C-contiguous"))?;
        check_finite("action", a)?;
        let failed: [bool; 4] = match rotor_failed.extract::<bool>() {
            Ok(b) => [b; 4],
            Err(_) => rotor_failed
                .extract()
                .map_err(|_| PyTypeError::new_err("rotor_failed must be a bool or a sequence of 4 bools"))?,
        };
        let mut arr = [0.0; ACT_LEN];
        arr.copy_from_slice(a);
        Ok(PyArray1::from_slice(py, &self.core.map_action(&arr, failed)))
    }
}

/// The drawn fault instant [s], or −1 when the episode has none (healthy, or faults from the start).
fn fault_time(s: &Slot, dtc: f64) -> f64 {
    step_time(s.fault_step, dtc)
}

/// The time of a control step [s], -1 for none (no fault scheduled).
fn step_time(step: Option<u32>, dtc: f64) -> f64 {
    step.map_or(-1.0, |k| k as f64 * dtc)
}

/// One entry of an episode's draws: floats and bools of a fixed shape, or an int.
#[derive(Clone)]
enum Column {
    Float(Vec<f64>),
    Bool(Vec<bool>),
    Int(i64),
}

impl Column {
    fn floats(&self) -> &[f64] {
        if let Column::Float(v) = self {
            v
        } else {
            &[]
        }
    }
    fn bools(&self) -> &[bool] {
        if let Column::Bool(v) = self {
            v
        } else {
            &[]
        }
    }
    fn ints(&self) -> &[i64] {
        if let Column::Int(v) = self {
            std::slice::from_ref(v)
        } else {
            &[]
        }
    }
}

/// An entry's name, its shape (empty for a scalar) and its values.
type Draw = (&'static str, Vec<usize>, Column);

/// The tracking task's reference among an episode's draws, the same entries whatever its family (zeros
/// where the family has no such parameter), so that a batch of episodes stacks: `reference_family` (0
/// constant, 1 figure-eight, 2 smooth) and `reference_centre` c (3); a figure-eight's
/// `reference_half_width` A, `reference_rate` ω and plane `reference_axes` (e₁, e₂: 2 × 3), r(t) = c +
/// A·sin(ωt)·e₁ + (A/2)·sin(2ωt)·e₂; a smooth path's `reference_amplitude` a, `reference_omega` ω and
/// `reference_phase` φ (harmonic × axis), r_k(t) = c_k + Σ_j a_jk·(sin(ω_jk·t + φ_jk) − sin φ_jk).
fn reference_draws(r: &env::Reference) -> Vec<Draw> {
    use crate::env::task::track::HARMONICS;
    let flat = |m: &[[f64; 3]; HARMONICS]| m.iter().flatten().copied().collect::<Vec<f64>>();
    let zeros = vec![0.0; HARMONICS * 3];
    let (family, centre, eight, smooth) = match r {
        env::Reference::FigureEight {
            centre,
            half_width,
            omega,
            e1,
            e2,
        } => (1, *centre, Some((*half_width, *omega, [*e1, *e2])), None),
        env::Reference::Smooth {
            centre,
            amplitude,
            omega,
            phase,
            ..
        } => (2, *centre, None, Some((flat(amplitude), flat(omega), flat(phase)))),
        env::Reference::Fixed { centre } => (0, *centre, None, None),
        env::Reference::Descent(_) => (0, [0.0; 3], None, None),
    };
    let (a, w, axes) = eight.unwrap_or((0.0, 0.0, [[0.0; 3]; 2]));
    let (amplitude, omega, phase) = smooth.unwrap_or((zeros.clone(), zeros.clone(), zeros));
    vec![
        ("reference_family", vec![], Column::Int(family)),
        ("reference_centre", vec![3], Column::Float(centre.to_vec())),
        ("reference_half_width", vec![], Column::Float(vec![a])),
        ("reference_rate", vec![], Column::Float(vec![w])),
        (
            "reference_axes",
            vec![2, 3],
            Column::Float(axes.iter().flatten().copied().collect()),
        ),
        ("reference_amplitude", vec![HARMONICS, 3], Column::Float(amplitude)),
        ("reference_omega", vec![HARMONICS, 3], Column::Float(omega)),
        ("reference_phase", vec![HARMONICS, 3], Column::Float(phase)),
    ]
}

/// One entry over the batch, shaped `shape` (the batch first): row `rows[j]` holds `values`' j-th item (`width`
/// values), every other row `zero`.
fn scatter<'a, 'py, T: numpy::Element + Copy + 'a>(
    py: Python<'py>,
    rows: &[usize],
    values: impl Iterator<Item = &'a [T]>,
    width: usize,
    zero: T,
    shape: Vec<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let n = shape.first().copied().unwrap_or(0);
    let mut flat = vec![zero; n * width];
    for (&i, v) in rows.iter().zip(values) {
        for (slot, &x) in flat[i * width..(i + 1) * width].iter_mut().zip(v) {
            *slot = x;
        }
    }
    Ok(PyArray1::from_vec(py, flat).reshape(shape)?.into_any())
}

impl EnvCoreHandle {
    /// Environment `i`'s draws (see `scenario`), in their order.
    fn draws(&self, i: usize) -> Vec<Draw> {
        let s = &self.core.slots()[i];
        let cfg = self.core.config();
        let p = &s.params;
        let g = cfg.disturbances.gusts;
        let gusts = &s.weather.gusts[..g];
        let scalar = |v: f64| (vec![], Column::Float(vec![v]));
        let vector = |v: Vec<f64>, shape: Vec<usize>| (shape, Column::Float(v));
        let faulty = s.faults.pending.iter().any(|f| *f);
        let mut entries: Vec<(&'static str, (Vec<usize>, Column))> = vec![
            ("mass", scalar(p.mass)),
            ("body_inertia", vector(p.body_inertia.to_vec(), vec![3])),
            ("k_f", scalar(p.k_f)),
            ("k_m", scalar(p.k_m)),
            ("arm_length", scalar(p.arm_length)),
            ("cone_motor_tau", scalar(p.cone_motor_tau)),
            ("rotor_motor_tau", scalar(p.rotor_motor_tau)),
            ("fault_mask", (vec![4], Column::Bool(s.faults.pending.to_vec()))),
            (
                "fault_at_start",
                (vec![], Column::Bool(vec![faulty && s.fault_step.is_none()])),
            ),
            ("fault_time", scalar(fault_time(s, cfg.control_dt()))),
            ("sensor_bias", vector(s.bias.to_vec(), vec![s.bias.len()])),
            ("wind", vector(s.weather.wind.as_slice().to_vec(), vec![3])),
            ("gust_onset", vector(gusts.iter().map(|x| x.onset).collect(), vec![g])),
            (
                "gust_duration",
                vector(gusts.iter().map(|x| x.duration).collect(), vec![g]),
            ),
            (
                "gust_force",
                vector(
                    gusts.iter().flat_map(|x| x.force.as_slice().to_vec()).collect(),
                    vec![g, 3],
                ),
            ),
            (
                "gust_moment",
                vector(
                    gusts.iter().flat_map(|x| x.moment.as_slice().to_vec()).collect(),
                    vec![g, 3],
                ),
            ),
            ("action_delay", (vec![], Column::Int(s.delays.action as i64))),
            ("observation_delay", (vec![], Column::Int(s.delays.observation as i64))),
        ];
        if cfg.task == Task::Land {
            // The landing task: the start's height, drawn last (0 before the first reset, as the tracking
            // task's reference entries are, so that the draws have the same entries throughout).
            let top = match s.reference {
                env::Reference::Descent(d) => d.top,
                _ => 0.0,
            };
            entries.push(("start_height", scalar(top)));
        }
        let mut out: Vec<Draw> = entries.into_iter().map(|(name, (shape, c))| (name, shape, c)).collect();
        if cfg.task == Task::Track {
            out.extend(reference_draws(&s.reference));
        }
        out
    }

    fn check_index(&self, i: usize) -> PyResult<()> {
        if i >= self.core.len() {
            return Err(PyIndexError::new_err(format!(
                "env index {i} out of range 0..{}",
                self.core.len()
            )));
        }
        Ok(())
    }

    fn obs_array<'py>(&self, py: Python<'py>, obs: &[f32; OBS_MAX]) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &obs[..self.core.config().obs_len()])
    }

    fn obs_rows<'py, 'a>(
        &self,
        py: Python<'py>,
        obs: impl Iterator<Item = &'a [f32; OBS_MAX]>,
    ) -> Bound<'py, PyArray2<f32>> {
        let n = self.core.len();
        let k = self.core.config().obs_len();
        let mut flat = Vec::with_capacity(n * k);
        for o in obs {
            flat.extend_from_slice(&o[..k]);
        }
        PyArray1::from_vec(py, flat).reshape([n, k]).expect("shape")
    }

    /// The info dict of environment 0: applied_rates, rotor_failed, failed_mask, fault_time,
    /// diverged, distance, time, the reference r(t) with the tracking task and, after a step, reward_terms.
    fn single_info<'py>(&self, py: Python<'py>, with_terms: bool) -> PyResult<Bound<'py, PyDict>> {
        let cfg = self.core.config();
        let slot = &self.core.slots()[0];
        let out = &slot.out;
        let distance = slot.distance(cfg);
        let d = PyDict::new(py);
        d.set_item(intern!(py, "applied_rates"), PyArray1::from_slice(py, &out.applied))?;
        d.set_item(intern!(py, "rotor_failed"), slot.any_failed())?;
        d.set_item(intern!(py, "failed_mask"), PyArray1::from_slice(py, &slot.failed()))?;
        d.set_item(intern!(py, "fault_time"), fault_time(slot, cfg.control_dt()))?;
        d.set_item(intern!(py, "diverged"), out.diverged)?;
        d.set_item(intern!(py, "distance"), distance)?;
        if cfg.task != Task::Hover {
            d.set_item(
                intern!(py, "reference"),
                PyArray1::from_slice(py, &slot.goal(cfg).position),
            )?;
        }
        if let Some(td) = slot.touchdown {
            let t = PyDict::new(py);
            for (name, v) in TOUCHDOWN_FIGURES.iter().zip(td.figures()) {
                if *name == "physics_step" {
                    t.set_item(*name, td.physics_step)?;
                } else {
                    t.set_item(*name, v)?;
                }
            }
            d.set_item(intern!(py, "touchdown"), t)?;
        }
        if slot.outcome != Outcome::Flying {
            d.set_item(intern!(py, "landing"), slot.outcome.name())?;
        }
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

/// The landing task's details (`prefix` "" or "final_"): `touchdown` (the figures of
/// `TOUCHDOWN_FIGURES`, zero where none), `touched_down` and `outcome` (the codes of `OUTCOMES`).
fn landing_details<'py>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    prefix: &str,
    items: impl Iterator<Item = (Option<Touchdown>, Outcome)> + Clone,
    n: usize,
) -> PyResult<()> {
    let figures = items.clone().map(|(t, _)| t.map_or([0.0; 7], |t| t.figures()));
    d.set_item(format!("{prefix}touchdown"), rows(py, figures, n))?;
    d.set_item(
        format!("{prefix}touched_down"),
        PyArray1::from_iter(py, items.clone().map(|(t, _)| t.is_some())),
    )?;
    d.set_item(
        format!("{prefix}outcome"),
        PyArray1::from_iter(py, items.map(|(_, o)| o.code())),
    )?;
    Ok(())
}
