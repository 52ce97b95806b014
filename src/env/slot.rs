//! One environment of a batch (its state, generator, counters, episode draws and last outputs), and its
//! versioned serialisation for snapshots (pickling, deep copies).

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use serde::{Deserialize, Serialize};

use crate::model::{is_finite, rest_state, Inputs, Model, State, STATE_LEN};
use crate::params::{Error, Params, SCALAR_FIELDS};

use super::config::EnvConfig;
use super::delay::{DelayLine, Delays, Latency, MAX_DELAY_CONTROL_STEPS};
use super::disturbances::{Gust, Weather, MAX_GUSTS};
use super::faults::ArmFaults;
use super::layout::OBS_MAX;
use super::observe::{distance, N_TERMS};
use super::sensors::N_SENSED;
use super::task::{Goal, Outcome, Reference, Touchdown};

/// Results of the last step (or reset) of one environment.
#[derive(Debug, Clone, Copy)]
pub struct StepOut {
    /// The observation; its first `obs_len()` entries are used.
    pub obs: [f32; OBS_MAX],
    pub reward: f64,
    pub terms: [f64; N_TERMS],
    pub terminated: bool,
    pub truncated: bool,
    pub diverged: bool,
    /// Motor rates applied at the end of the step, after mapping, eq. 37, faults and delay [rad/s].
    pub applied: Inputs,
    /// With same-step autoreset: whether this step reset the environment, and the terminal observation.
    pub reset: bool,
    pub final_obs: [f32; OBS_MAX],
    pub final_info: FinalInfo,
}

/// What a finished episode's last step reported, kept across a same-step autoreset.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq)]
pub struct FinalInfo {
    pub terminated: bool,
    pub truncated: bool,
    pub diverged: bool,
    pub steps: u32,
    /// The distance to the target at the episode's end, from the true state [m] (a snapshot of format 2
    /// without it reads 0; kept as its bits, like every float of a snapshot, so that it round-trips exactly).
    #[serde(default, with = "f64_bits")]
    pub distance: f64,
    /// The motor rates applied in the episode's last step [rad/s] and its reward terms (both as bits).
    #[serde(default, with = "f64_array_bits")]
    pub applied: [f64; 8],
    #[serde(default, with = "f64_array_bits")]
    pub terms: [f64; N_TERMS],
    /// Which rotor motors had failed by the episode's end, and the control step at which its fault struck.
    #[serde(default)]
    pub failed: [bool; 4],
    #[serde(default)]
    pub fault_step: Option<u32>,
    /// The true state at the episode's end (as bits), for a critic that sees what the policy does not.
    #[serde(default, with = "f64_array_bits")]
    pub state: State,
    /// The reference position r(t) at the episode's end (the target, for hover) [m], as bits.
    #[serde(default, with = "f64_array_bits")]
    pub reference: [f64; 3],
    /// The landing task: the episode's touchdown, if it touched down, and how it ended.
    #[serde(default)]
    pub touchdown: Option<Touchdown>,
    #[serde(default)]
    pub outcome: Outcome,
}

/// Serde of an `f64` as its bits: exact, and any value (JSON has no NaN or infinity).
mod f64_bits {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u64(v.to_bits())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        u64::deserialize(d).map(f64::from_bits)
    }
}

/// Serde of an `[f64; N]` as the bits of its entries.
mod f64_array_bits {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer, const N: usize>(v: &[f64; N], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter().map(|x| x.to_bits()))
    }

    pub fn deserialize<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
        let v = Vec::<u64>::deserialize(d)?;
        let n = v.len();
        let a: [u64; N] = v
            .try_into()
            .map_err(|_| D::Error::invalid_length(n, &format!("{N} floats").as_str()))?;
        Ok(a.map(f64::from_bits))
    }
}

/// One environment of a batch.
#[derive(Debug, Clone)]
pub struct Slot {
    pub state: State,
    pub(super) rng: ChaCha12Rng,
    pub steps: u32,
    /// Control step at which the faults strike (`FaultInjection`), if any.
    pub fault_step: Option<u32>,
    /// Which rotor motors fail, and whether the fault has struck.
    pub faults: ArmFaults,
    /// Whether the episode has ended and awaits a reset.
    pub done: bool,
    pub out: StepOut,
    /// This episode's parameters (the nominal ones unless randomised) and their model.
    pub params: Params,
    pub(super) model: Model,
    /// This episode's sensor bias, wind and gusts, its delays, the commands in the actuation delay line
    /// and the observations in the observation delay line.
    pub bias: [f64; N_SENSED],
    pub weather: Weather,
    pub delays: Delays,
    pub(super) delay: DelayLine<Inputs>,
    pub(super) observations: DelayLine<[f32; OBS_MAX]>,
    /// The last actions (clipped to [-1, 1]), for the observation's action history.
    pub(super) actions: DelayLine<[f32; 8]>,
    /// This episode's reference r(t) (the target, for hover; the descent reference, for landing).
    pub reference: Reference,
    /// The landing task: the touchdown, once it happened, and how the episode ended (`Flying` until then).
    pub touchdown: Option<Touchdown>,
    pub outcome: Outcome,
}

impl Slot {
    pub(super) fn new(seed: u64, nominal: &Model) -> Self {
        Slot {
            state: rest_state(),
            rng: ChaCha12Rng::seed_from_u64(seed),
            steps: 0,
            fault_step: None,
            faults: ArmFaults::default(),
            done: true,
            out: StepOut {
                obs: [0.0; OBS_MAX],
                reward: 0.0,
                terms: [0.0; N_TERMS],
                terminated: false,
                truncated: false,
                diverged: false,
                applied: [0.0; 8],
                reset: false,
                final_obs: [0.0; OBS_MAX],
                final_info: FinalInfo::default(),
            },
            params: *nominal.params(),
            model: nominal.clone(),
            bias: [0.0; N_SENSED],
            weather: Weather::default(),
            delays: Delays::default(),
            delay: DelayLine::filled([0.0; 8]),
            observations: DelayLine::filled([0.0; OBS_MAX]),
            actions: DelayLine::filled([0.0; 8]),
            reference: Reference::default(),
            touchdown: None,
            outcome: Outcome::Flying,
        }
    }

    /// Which rotor motors have failed now.
    pub fn failed(&self) -> [bool; 4] {
        self.faults.failed()
    }

    /// Whether any rotor motor has failed.
    pub fn any_failed(&self) -> bool {
        self.faults.any_failed()
    }

    /// The model of this episode's vehicle.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The episode's goal now, after `steps` control steps.
    pub fn goal(&self, cfg: &EnvConfig) -> Goal {
        self.reference.at(cfg.time_at(self.steps as usize * cfg.substeps))
    }

    /// The distance from the vehicle to its goal now [m].
    pub fn distance(&self, cfg: &EnvConfig) -> f64 {
        distance(&self.goal(cfg), &self.state)
    }
}

/// Snapshot format name and version: bump the version whenever [`SlotRecord`] changes. Version 1 (before
/// the observation delay and the drawn delays) is still read: its slots get the configuration's fixed
/// delays and an observation line filled with their last observation. Versions 1 and 2 (before the tasks)
/// are read with the target as their reference and their shorter observations zero-padded. Versions 1 to 3
/// (before the landing task) are read as not touched down.
pub const SNAPSHOT_FORMAT: &str = "quadcone-gym env snapshot";
pub const SNAPSHOT_VERSION: u32 = 4;
pub const SNAPSHOT_VERSIONS_READ: std::ops::RangeInclusive<u32> = 1..=SNAPSHOT_VERSION;

/// A whole batch's snapshot, as serialised (JSON; every float as its bit pattern, so it round-trips
/// exactly).
#[derive(Debug, Serialize, Deserialize)]
pub struct Snapshot {
    pub format: String,
    pub version: u32,
    pub slots: Vec<SlotRecord>,
}

/// One slot, as serialised.
#[derive(Debug, Serialize, Deserialize)]
pub struct SlotRecord {
    rng: ChaCha12Rng,
    state: Vec<u64>,
    steps: u32,
    fault_step: Option<u32>,
    pending: [bool; 4],
    active: bool,
    done: bool,
    reward: u64,
    terms: Vec<u64>,
    obs: Vec<u32>,
    applied: Vec<u64>,
    terminated: bool,
    truncated: bool,
    diverged: bool,
    reset: bool,
    final_obs: Vec<u32>,
    final_info: FinalInfo,
    /// The scalar parameters in the order of [`SCALAR_FIELDS`], then the body inertia.
    params: Vec<u64>,
    bias: Vec<u64>,
    /// Wind, then per gust: onset, duration, force, moment.
    weather: Vec<u64>,
    delay: Vec<u64>,
    delay_head: usize,
    /// Since version 2: the episode's (actuation, observation) delays and the observation line.
    #[serde(default)]
    delays: Option<(usize, usize)>,
    #[serde(default)]
    observations: Vec<u32>,
    #[serde(default)]
    observations_head: usize,
    #[serde(default)]
    actions: Vec<u32>,
    #[serde(default)]
    actions_head: usize,
    /// Since version 3: the episode's reference (`Reference::to_values`, as bits); empty: the target.
    #[serde(default)]
    reference: Vec<u64>,
    /// Since version 4: the landing task's touchdown and outcome.
    #[serde(default)]
    touchdown: Option<Touchdown>,
    #[serde(default)]
    outcome: Outcome,
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn bits32(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn floats<const N: usize>(field: &str, v: &[u64]) -> Result<[f64; N], Error> {
    if v.len() != N {
        return Err(Error::invalid(
            "snapshot",
            format!("{} values for {field}", v.len()),
            format!("need {N}"),
        ));
    }
    Ok(std::array::from_fn(|k| f64::from_bits(v[k])))
}

fn floats32<const N: usize>(field: &str, v: &[u32]) -> Result<[f32; N], Error> {
    if v.len() != N {
        return Err(Error::invalid(
            "snapshot",
            format!("{} values for {field}", v.len()),
            format!("need {N}"),
        ));
    }
    Ok(std::array::from_fn(|k| f32::from_bits(v[k])))
}

/// A version 1 snapshot's observations are shorter (they predate the action history): zero-padded.
fn floats32_padded<const N: usize>(field: &str, v: &[u32]) -> Result<[f32; N], Error> {
    if v.len() > N {
        return floats32::<N>(field, v);
    }
    Ok(std::array::from_fn(|k| v.get(k).map_or(0.0, |b| f32::from_bits(*b))))
}

fn params_bits(p: &Params) -> Vec<u64> {
    let mut q = *p;
    let mut out: Vec<u64> = SCALAR_FIELDS
        .iter()
        .map(|n| q.scalar_mut(n).expect("listed field").to_bits())
        .collect();
    out.extend(p.body_inertia.iter().map(|v| v.to_bits()));
    out
}

fn params_from_bits(v: &[u64]) -> Result<Params, Error> {
    let n = SCALAR_FIELDS.len();
    if v.len() != n + 3 {
        return Err(Error::invalid(
            "snapshot",
            format!("{} parameter values", v.len()),
            format!("need {}", n + 3),
        ));
    }
    let mut p = Params::default();
    for (k, name) in SCALAR_FIELDS.iter().enumerate() {
        *p.scalar_mut(name).expect("listed field") = f64::from_bits(v[k]);
    }
    p.body_inertia = std::array::from_fn(|k| f64::from_bits(v[n + k]));
    Ok(p)
}

impl Slot {
    pub fn record(&self) -> SlotRecord {
        let mut weather = bits(self.weather.wind.as_slice());
        for g in &self.weather.gusts {
            weather.extend(bits(&[g.onset, g.duration]));
            weather.extend(bits(g.force.as_slice()));
            weather.extend(bits(g.moment.as_slice()));
        }
        let (history, head) = self.delay.as_slice();
        let (observations, observations_head) = self.observations.as_slice();
        let (actions, actions_head) = self.actions.as_slice();
        SlotRecord {
            rng: self.rng.clone(),
            state: bits(&self.state),
            steps: self.steps,
            fault_step: self.fault_step,
            pending: self.faults.pending,
            active: self.faults.active,
            done: self.done,
            reward: self.out.reward.to_bits(),
            terms: bits(&self.out.terms),
            obs: bits32(&self.out.obs),
            applied: bits(&self.out.applied),
            terminated: self.out.terminated,
            truncated: self.out.truncated,
            diverged: self.out.diverged,
            reset: self.out.reset,
            final_obs: bits32(&self.out.final_obs),
            final_info: self.out.final_info,
            params: params_bits(&self.params),
            bias: bits(&self.bias),
            weather,
            delay: history.iter().flat_map(|u| bits(u)).collect(),
            delay_head: head,
            delays: Some((self.delays.action, self.delays.observation)),
            observations: observations.iter().flat_map(|o| bits32(o)).collect(),
            observations_head,
            actions: actions.iter().flat_map(|a| bits32(a)).collect(),
            actions_head,
            reference: bits(&self.reference.to_values()),
            touchdown: self.touchdown,
            outcome: self.outcome,
        }
    }

    /// Restores a slot from its record; the episode's model is rebuilt from its parameters, and a version 1
    /// record gets `cfg`'s fixed delays.
    pub fn restore(&mut self, r: &SlotRecord, cfg: &EnvConfig) -> Result<(), Error> {
        let state: State = floats::<STATE_LEN>("state", &r.state)?;
        if !is_finite(&state) {
            return Err(Error::invalid(
                "snapshot",
                "a non-finite state",
                "must hold a finite state",
            ));
        }
        let params = params_from_bits(&r.params)?;
        let model = Model::new(params)?;
        let w = floats::<{ 3 + MAX_GUSTS * 8 }>("weather", &r.weather)?;
        let mut weather = Weather {
            wind: Vector3::new(w[0], w[1], w[2]),
            gusts: [Gust::default(); MAX_GUSTS],
        };
        for (k, g) in weather.gusts.iter_mut().enumerate() {
            let o = 3 + 8 * k;
            *g = Gust {
                onset: w[o],
                duration: w[o + 1],
                force: Vector3::new(w[o + 2], w[o + 3], w[o + 4]),
                moment: Vector3::new(w[o + 5], w[o + 6], w[o + 7]),
            };
        }
        let d = floats::<{ 8 * (MAX_DELAY_CONTROL_STEPS + 1) }>("delay", &r.delay)?;
        let history: [Inputs; MAX_DELAY_CONTROL_STEPS + 1] =
            std::array::from_fn(|k| std::array::from_fn(|j| d[8 * k + j]));
        let out = StepOut {
            obs: floats32_padded::<OBS_MAX>("obs", &r.obs)?,
            reward: f64::from_bits(r.reward),
            terms: floats::<N_TERMS>("terms", &r.terms)?,
            terminated: r.terminated,
            truncated: r.truncated,
            diverged: r.diverged,
            applied: floats::<8>("applied", &r.applied)?,
            reset: r.reset,
            final_obs: floats32_padded::<OBS_MAX>("final_obs", &r.final_obs)?,
            final_info: r.final_info,
        };
        let (delays, observations) = match r.delays {
            Some((action, observation)) => {
                // An earlier version's lines are shorter (its OBS_MAX was): zero-padded.
                let lines_n = MAX_DELAY_CONTROL_STEPS + 1;
                let width = r.observations.len() / lines_n;
                if width * lines_n != r.observations.len() || width > OBS_MAX {
                    return Err(Error::invalid(
                        "snapshot",
                        format!("{} values for observations", r.observations.len()),
                        format!("need {lines_n} lines of at most {OBS_MAX}"),
                    ));
                }
                let lines: [[f32; OBS_MAX]; MAX_DELAY_CONTROL_STEPS + 1] = std::array::from_fn(|k| {
                    std::array::from_fn(|j| {
                        if j < width {
                            f32::from_bits(r.observations[width * k + j])
                        } else {
                            0.0
                        }
                    })
                });
                let delays = Delays { action, observation };
                Latency::check_drawn(delays, cfg.substeps)?;
                (delays, DelayLine::from_parts(lines, r.observations_head))
            }
            None => (cfg.latency.fixed(), DelayLine::filled(out.obs)),
        };
        let actions = if r.actions.is_empty() {
            DelayLine::filled([0.0; 8])
        } else {
            let a = floats32::<{ 8 * (MAX_DELAY_CONTROL_STEPS + 1) }>("actions", &r.actions)?;
            DelayLine::from_parts(
                std::array::from_fn(|k| std::array::from_fn(|j| a[8 * k + j])),
                r.actions_head,
            )
        };
        let reference = if r.reference.is_empty() {
            Reference::Fixed { centre: cfg.target }
        } else {
            let v: Vec<f64> = r.reference.iter().map(|b| f64::from_bits(*b)).collect();
            Reference::from_values(&v)?
        };
        *self = Slot {
            reference,
            touchdown: r.touchdown,
            outcome: r.outcome,
            state,
            rng: r.rng.clone(),
            steps: r.steps,
            fault_step: r.fault_step,
            faults: ArmFaults {
                pending: r.pending,
                active: r.active,
            },
            done: r.done,
            out,
            params,
            model,
            bias: floats::<N_SENSED>("bias", &r.bias)?,
            weather,
            delays,
            delay: DelayLine::from_parts(history, r.delay_head),
            observations,
            actions,
        };
        Ok(())
    }
}
