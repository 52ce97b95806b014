//! The core of the `QuadCone-v0` environment: action mapping with the admissible-region clipping of
//! eq. 37, fault injection, start distribution, observation, reward and termination, for N
//! environments stepped in one call. The Python `QuadConeEnv` is the N = 1 case of this code, the
//! vector envs the N > 1 case.
//!
//! Every random draw (the start, the fault instant) comes from a per-environment ChaCha12 generator
//! (the engine of rand's `StdRng`) seeded from the seed given to reset; its stream position is part of
//! an environment's snapshot, so a restored copy continues exactly.

use std::f64::consts::PI;

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;

use crate::analysis::{clip_admissible, fault_hover_cone_rate, hover_rotor_rates, HOVER_CONE_ANGLES};
use crate::batch::Workers;
use crate::model::{
    attitude, is_finite, rest_state, Inputs, Model, State, CONE_ANGLE, CONE_RATE, POS, QUAT, RATES, ROTOR_RATE,
    STATE_LEN, VEL,
};
use crate::params::{Error, Params};

/// Length of the observation vector.
pub const OBS_LEN: usize = 35;
/// Length of the action vector.
pub const ACT_LEN: usize = 8;
/// Number of reward terms (see [`REWARD_TERMS`]).
pub const N_TERMS: usize = 5;
/// Names of the reward terms, in order; the reward is their sum.
pub const REWARD_TERMS: [&str; N_TERMS] = ["alive", "position", "velocity", "body_rate", "tilt"];

/// Observation bounds (besides the position bound, which scales with the termination distance).
pub const VEL_BOUND: f64 = 20.0;
pub const RATE_BOUND: f64 = 50.0;
/// States whose magnitude exceeds this are treated as diverged, like non-finite ones.
pub const DIVERGENCE_BOUND: f64 = 1e6;

/// Reward weights: r = alive − w_p·‖e_p‖ − w_v·‖v‖ − w_ω·‖ω_B‖ − w_tilt·(1 − cos tilt).
pub const ALIVE_BONUS: f64 = 1.0;
pub const W_POSITION: f64 = 1.0;
pub const W_VELOCITY: f64 = 0.1;
pub const W_BODY_RATE: f64 = 0.02;
pub const W_TILT: f64 = 0.5;

/// Rotor-motor state of the task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// All motors healthy for the whole episode.
    Healthy,
    /// All four rotor motors dead from the first step; the vehicle starts at the fault-hover cone rate.
    RotorLoss,
    /// Healthy hover at the start; all four rotor motors die at an instant drawn inside the fault window.
    FaultInjection,
}

impl Mode {
    pub const NAMES: [&'static str; 3] = ["healthy", "rotor_loss", "fault_injection"];

    pub fn parse(name: &str) -> Result<Self, Error> {
        match name {
            "healthy" => Ok(Mode::Healthy),
            "rotor_loss" => Ok(Mode::RotorLoss),
            "fault_injection" => Ok(Mode::FaultInjection),
            _ => Err(Error::invalid(
                "mode",
                format!("{name:?}"),
                "must be one of 'healthy', 'rotor_loss', 'fault_injection'",
            )),
        }
    }
}

/// How the batched step resets finished environments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Autoreset {
    /// Never: the caller resets.
    Disabled,
    /// Gymnasium's default: the step after a terminal one resets that environment and ignores its action.
    NextStep,
    /// Stable-baselines3's: a terminal step resets at once; the terminal observation is kept apart.
    SameStep,
}

/// Configuration shared by every environment of a batch.
#[derive(Debug, Clone)]
pub struct EnvConfig {
    pub mode: Mode,
    /// Physics parameters; the motor rate limits are the action ranges (see [`EnvConfig::new`]).
    pub params: Params,
    /// Physics steps per control step (default 10: 1 ms physics, 100 Hz control).
    pub substeps: usize,
    /// Target position, world frame [m].
    pub target: [f64; 3],
    /// Window [s] inside which the fault instant of `FaultInjection` is drawn (default 1..5 s).
    pub fault_window: (f64, f64),
    /// Episode length in control steps; 0 = no limit in the core (the caller truncates).
    pub max_steps: u32,
    /// Distance from the target beyond which the episode terminates [m] (default 2).
    pub terminate_distance: f64,
    /// After the rotor failure, whether the cone motors may spin backwards (eq. 37) or only forwards
    /// (Fig. 15, the default).
    pub allow_reverse_cone: bool,
}

impl EnvConfig {
    /// Builds a configuration; `params.cone_rate_max` and `params.rotor_rate_max`, when zero, default
    /// to twice the fault-hover cone rate θ̇_c(φ) and twice the larger hover rotor rate of eq. 29.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        mode: Mode,
        mut params: Params,
        substeps: usize,
        target: [f64; 3],
        fault_window: (f64, f64),
        max_steps: u32,
        terminate_distance: f64,
        allow_reverse_cone: bool,
    ) -> Result<Self, Error> {
        // The vehicle first, so that a bad mass or k_f is named itself, not as the NaN limits it
        // would derive.
        Params {
            cone_rate_max: if params.cone_rate_max == 0.0 {
                1.0
            } else {
                params.cone_rate_max
            },
            rotor_rate_max: if params.rotor_rate_max == 0.0 {
                1.0
            } else {
                params.rotor_rate_max
            },
            ..params
        }
        .validate()?;
        if params.cone_rate_max == 0.0 {
            params.cone_rate_max = 2.0 * fault_hover_cone_rate(&params);
        }
        if params.rotor_rate_max == 0.0 {
            params.rotor_rate_max = 2.0 * hover_rotor_rates(&params).1;
        }
        params.validate()?;
        let theta_c = fault_hover_cone_rate(&params);
        let hover = hover_rotor_rates(&params).1;
        if params.cone_rate_max < 1.5 * theta_c {
            return Err(Error::invalid(
                "cone_rate_max",
                params.cone_rate_max,
                format!("must be >= 1.5 x the fault-hover cone rate {theta_c:.1} rad/s"),
            ));
        }
        if params.rotor_rate_max < 1.5 * hover {
            return Err(Error::invalid(
                "rotor_rate_max",
                params.rotor_rate_max,
                format!("must be >= 1.5 x the hover rotor rate {hover:.1} rad/s"),
            ));
        }
        if substeps == 0 || substeps > 10_000 {
            return Err(Error::invalid("substeps", substeps, "must be in 1..=10000"));
        }
        if target.iter().any(|v| !v.is_finite()) {
            return Err(Error::invalid("target", format!("{target:?}"), "must be finite"));
        }
        let (t0, t1) = fault_window;
        let control_dt = params.dt * substeps as f64;
        if !(t0.is_finite() && t1.is_finite())
            || t0 < 0.0
            || t1 < t0
            || (t1 / control_dt).floor() < (t0 / control_dt).ceil()
        {
            return Err(Error::invalid(
                "fault_window",
                format!("({t0}, {t1})"),
                "must be finite, 0 <= start <= end, and contain a control-step instant",
            ));
        }
        if !terminate_distance.is_finite() || terminate_distance <= 0.0 {
            return Err(Error::invalid(
                "terminate_distance",
                terminate_distance,
                "must be finite and > 0",
            ));
        }
        Ok(EnvConfig {
            mode,
            params,
            substeps,
            target,
            fault_window,
            max_steps,
            terminate_distance,
            allow_reverse_cone,
        })
    }

    /// Control period [s].
    pub fn control_dt(&self) -> f64 {
        self.params.dt * self.substeps as f64
    }

    /// Observation bound on each position-error component [m].
    pub fn position_bound(&self) -> f64 {
        2.0 * self.terminate_distance
    }

    /// Lower and upper observation bounds.
    pub fn observation_bounds(&self) -> ([f32; OBS_LEN], [f32; OBS_LEN]) {
        let mut lo = [0f32; OBS_LEN];
        let mut hi = [0f32; OBS_LEN];
        let pb = self.position_bound() as f32;
        for k in 0..3 {
            lo[k] = -pb;
            hi[k] = pb;
            lo[3 + k] = -VEL_BOUND as f32;
            hi[3 + k] = VEL_BOUND as f32;
            lo[15 + k] = -RATE_BOUND as f32;
            hi[15 + k] = RATE_BOUND as f32;
        }
        for k in 6..15 {
            lo[k] = -1.0;
            hi[k] = 1.0;
        }
        for k in 18..30 {
            lo[k] = -1.0;
            hi[k] = 1.0;
        }
        for k in 30..35 {
            lo[k] = 0.0;
            hi[k] = 1.0;
        }
        (lo, hi)
    }
}

/// Results of the last step (or reset) of one environment.
#[derive(Debug, Clone, Copy)]
pub struct StepOut {
    pub obs: [f32; OBS_LEN],
    pub reward: f64,
    pub terms: [f64; N_TERMS],
    pub terminated: bool,
    pub truncated: bool,
    pub diverged: bool,
    /// Motor rates applied during the step, after mapping and eq. 37 [rad/s].
    pub applied: Inputs,
    /// With same-step autoreset: whether this step reset the environment, and the terminal observation.
    pub reset: bool,
    pub final_obs: [f32; OBS_LEN],
    pub final_info: FinalInfo,
}

/// What a finished episode's last step reported, kept across a same-step autoreset.
#[derive(Debug, Clone, Copy, Default)]
pub struct FinalInfo {
    pub terminated: bool,
    pub truncated: bool,
    pub diverged: bool,
    pub steps: u32,
}

/// One environment of a batch.
#[derive(Debug, Clone)]
pub struct Slot {
    pub state: State,
    rng: ChaCha12Rng,
    pub steps: u32,
    /// Control step at which the rotors fail (`FaultInjection`), if any.
    pub fault_step: Option<u32>,
    pub failed: bool,
    /// Whether the episode has ended and awaits a reset.
    pub done: bool,
    pub out: StepOut,
}

impl Slot {
    fn new(seed: u64) -> Self {
        Slot {
            state: rest_state(),
            rng: ChaCha12Rng::seed_from_u64(seed),
            steps: 0,
            fault_step: None,
            failed: false,
            done: true,
            out: StepOut {
                obs: [0.0; OBS_LEN],
                reward: 0.0,
                terms: [0.0; N_TERMS],
                terminated: false,
                truncated: false,
                diverged: false,
                applied: [0.0; 8],
                reset: false,
                final_obs: [0.0; OBS_LEN],
                final_info: FinalInfo::default(),
            },
        }
    }
}

/// Number of u64 words in one slot's snapshot.
pub const SNAPSHOT_WORDS: usize = 4 + 2 + STATE_LEN + 5 + OBS_LEN + 8 + 4;

impl Slot {
    /// The slot as words: generator seed and stream position, state, counters, last outputs.
    pub fn snapshot(&self, out: &mut Vec<u64>) {
        let seed = self.rng.get_seed();
        for c in seed.chunks_exact(8) {
            out.push(u64::from_le_bytes(c.try_into().expect("8 bytes")));
        }
        let pos = self.rng.get_word_pos();
        out.push(pos as u64);
        out.push((pos >> 64) as u64);
        out.extend(self.state.iter().map(|v| v.to_bits()));
        out.push(self.steps as u64);
        out.push(self.fault_step.map_or(u64::MAX, |k| k as u64));
        out.push(self.failed as u64);
        out.push(self.done as u64);
        out.push(self.out.reward.to_bits());
        out.extend(self.out.obs.iter().map(|v| v.to_bits() as u64));
        out.extend(self.out.applied.iter().map(|v| v.to_bits()));
        out.push(self.out.terminated as u64);
        out.push(self.out.truncated as u64);
        out.push(self.out.diverged as u64);
        out.push(self.out.reset as u64);
    }

    /// Restores a slot from [`Slot::snapshot`] words.
    pub fn restore(&mut self, w: &[u64]) -> Result<(), Error> {
        if w.len() != SNAPSHOT_WORDS {
            return Err(Error::invalid(
                "snapshot",
                format!("{} words", w.len()),
                format!("need {SNAPSHOT_WORDS}"),
            ));
        }
        let mut seed = [0u8; 32];
        for (k, c) in seed.chunks_exact_mut(8).enumerate() {
            c.copy_from_slice(&w[k].to_le_bytes());
        }
        let mut rng = ChaCha12Rng::from_seed(seed);
        rng.set_word_pos(w[4] as u128 | ((w[5] as u128) << 64));
        let mut i = 6;
        let mut state = [0.0; STATE_LEN];
        for v in state.iter_mut() {
            *v = f64::from_bits(w[i]);
            i += 1;
        }
        if !is_finite(&state) {
            return Err(Error::invalid(
                "snapshot",
                "a non-finite state",
                "must hold a finite state",
            ));
        }
        self.rng = rng;
        self.state = state;
        self.steps = w[i] as u32;
        self.fault_step = if w[i + 1] == u64::MAX {
            None
        } else {
            Some(w[i + 1] as u32)
        };
        self.failed = w[i + 2] != 0;
        self.done = w[i + 3] != 0;
        self.out.reward = f64::from_bits(w[i + 4]);
        i += 5;
        for v in self.out.obs.iter_mut() {
            *v = f32::from_bits(w[i] as u32);
            i += 1;
        }
        for v in self.out.applied.iter_mut() {
            *v = f64::from_bits(w[i]);
            i += 1;
        }
        self.out.terminated = w[i] != 0;
        self.out.truncated = w[i + 1] != 0;
        self.out.diverged = w[i + 2] != 0;
        self.out.reset = w[i + 3] != 0;
        Ok(())
    }
}

/// Nominal motor rates of the start: healthy hover (eq. 28-29) or fault hover (eq. 30-33).
fn nominal_rates(model: &Model, failed: bool) -> Inputs {
    let p = model.params();
    if failed {
        let c = fault_hover_cone_rate(p);
        [c, c, c, c, 0.0, 0.0, 0.0, 0.0]
    } else {
        let (w13, w24) = hover_rotor_rates(p);
        [0.0, 0.0, 0.0, 0.0, w13, w24, w13, w24]
    }
}

/// The environments of a batch, their model and their worker threads.
pub struct EnvCore {
    cfg: EnvConfig,
    model: Model,
    slots: Vec<Slot>,
    workers: Workers,
}

impl EnvCore {
    pub fn new(cfg: EnvConfig, n: usize, threads: usize) -> Result<Self, Error> {
        if n == 0 {
            return Err(Error::invalid("num_envs", n, "must be >= 1"));
        }
        let model = Model::new(cfg.params)?;
        Ok(EnvCore {
            cfg,
            model,
            slots: (0..n as u64).map(Slot::new).collect(),
            workers: Workers::new(threads)?,
        })
    }

    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    pub fn slots(&self) -> &[Slot] {
        &self.slots
    }

    pub fn slots_mut(&mut self) -> &mut [Slot] {
        &mut self.slots
    }

    pub fn len(&self) -> usize {
        self.slots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Every slot as words (see [`Slot::snapshot`]).
    pub fn snapshot(&self) -> Vec<u64> {
        let mut out = Vec::with_capacity(self.slots.len() * SNAPSHOT_WORDS);
        for s in &self.slots {
            s.snapshot(&mut out);
        }
        out
    }

    /// Restores every slot from [`EnvCore::snapshot`] words; nothing changes on error.
    pub fn restore(&mut self, words: &[u64]) -> Result<(), Error> {
        if words.len() != self.slots.len() * SNAPSHOT_WORDS {
            return Err(Error::invalid(
                "snapshot",
                format!("{} words", words.len()),
                format!(
                    "need {} for {} envs",
                    self.slots.len() * SNAPSHOT_WORDS,
                    self.slots.len()
                ),
            ));
        }
        let mut slots = self.slots.clone();
        for (slot, w) in slots.iter_mut().zip(words.chunks_exact(SNAPSHOT_WORDS)) {
            slot.restore(w)?;
        }
        self.slots = slots;
        Ok(())
    }

    /// Re-seeds environment `i`'s generator.
    pub fn seed(&mut self, i: usize, seed: u64) {
        self.slots[i].rng = ChaCha12Rng::seed_from_u64(seed);
    }

    /// Resets environment `i`, drawing its start (or the nominal start when `perturb` is false).
    pub fn reset(&mut self, i: usize, perturb: bool) {
        reset_slot(&self.cfg, &self.model, &mut self.slots[i], perturb);
    }

    /// Maps one action in [−1, 1]⁸ to motor rates inside eq. 37 (see `quadcone_gym.QuadConeEnv`).
    pub fn map_action(&self, action: &[f64; ACT_LEN], failed: bool) -> Inputs {
        map_action(&self.cfg, action, failed)
    }

    /// Checks an N × 8 action array: the right length and every entry finite.
    pub fn check_actions(&self, actions: &[f32]) -> Result<(), Error> {
        let expected = self.slots.len() * ACT_LEN;
        if actions.len() != expected {
            return Err(Error::invalid(
                "action",
                format!("{} values", actions.len()),
                format!("need {expected} (num_envs x 8)"),
            ));
        }
        if let Some(i) = actions.iter().position(|a| !a.is_finite()) {
            return Err(Error::invalid(
                "action",
                format!("{} at index {i}", actions[i]),
                "must be finite (out-of-range finite values are clipped to [-1, 1])",
            ));
        }
        Ok(())
    }

    /// Steps every environment with its row of `actions` (N × 8, each entry clipped to [−1, 1]).
    /// Nothing changes if the actions are rejected.
    pub fn step(&mut self, actions: &[f32], autoreset: Autoreset) -> Result<(), Error> {
        self.check_actions(actions)?;
        let cfg = &self.cfg;
        let model = &self.model;
        let rows: &[[f32; ACT_LEN]] = as_rows(actions);
        self.workers.for_each(&mut self.slots, rows, |slot, a| {
            step_slot(cfg, model, slot, a, autoreset)
        });
        Ok(())
    }
}

fn as_rows(actions: &[f32]) -> &[[f32; ACT_LEN]] {
    let (rows, rest) = actions.as_chunks::<ACT_LEN>();
    debug_assert!(rest.is_empty());
    rows
}

/// The action mapping: healthy rotors θ̇ = a·ϖ_max/10, ϖ = (a + 1)/2·ϖ_max; failed rotors
/// θ̇ = (a + 1)/2·θ̇_max (or a·θ̇_max with reverse cone rates allowed), ϖ = 0; then eq. 37.
fn map_action(cfg: &EnvConfig, a: &[f64; ACT_LEN], failed: bool) -> Inputs {
    let p = &cfg.params;
    let mut u = [0.0; 8];
    for k in 0..4 {
        let ac = a[k].clamp(-1.0, 1.0);
        let ar = a[4 + k].clamp(-1.0, 1.0);
        let (c, w) = if failed {
            let c = if cfg.allow_reverse_cone {
                ac * p.cone_rate_max
            } else {
                0.5 * (ac + 1.0) * p.cone_rate_max
            };
            (c, 0.0)
        } else {
            (
                ac * p.rotor_rate_max / crate::analysis::ADMISSIBLE_RATIO,
                0.5 * (ar + 1.0) * p.rotor_rate_max,
            )
        };
        let (c, w) = clip_admissible(c, w, failed, cfg.allow_reverse_cone);
        u[k] = c;
        u[4 + k] = w;
    }
    u
}

fn reset_slot(cfg: &EnvConfig, model: &Model, slot: &mut Slot, perturb: bool) {
    let failed = cfg.mode == Mode::RotorLoss;
    let mut y = rest_state();
    let rng = &mut slot.rng;
    let mut u = |lo: f64, hi: f64| {
        if perturb {
            rng.random_range(lo..hi)
        } else {
            0.5 * (lo + hi)
        }
    };
    for k in 0..3 {
        y[POS + k] = cfg.target[k] + u(-0.1, 0.1);
    }
    for k in 0..3 {
        y[VEL + k] = u(-0.1, 0.1);
    }
    let deg = PI / 180.0;
    let q = UnitQuaternion::from_euler_angles(
        u(-5.0 * deg, 5.0 * deg),
        u(-5.0 * deg, 5.0 * deg),
        u(-10.0 * deg, 10.0 * deg),
    );
    y[QUAT] = q.w;
    y[QUAT + 1] = q.i;
    y[QUAT + 2] = q.j;
    y[QUAT + 3] = q.k;
    for k in 0..3 {
        y[RATES + k] = u(-0.1, 0.1);
    }
    let phase = if failed && perturb { u(0.0, 2.0 * PI) } else { 0.0 };
    for k in 0..4 {
        let nominal = if failed { phase } else { HOVER_CONE_ANGLES[k] };
        y[CONE_ANGLE + k] = nominal + u(-0.05, 0.05);
    }
    let rates = nominal_rates(model, failed);
    y[CONE_RATE..CONE_RATE + 4].copy_from_slice(&rates[..4]);
    y[ROTOR_RATE..ROTOR_RATE + 4].copy_from_slice(&rates[4..]);
    slot.fault_step = match cfg.mode {
        Mode::FaultInjection => {
            let dtc = cfg.control_dt();
            let lo = (cfg.fault_window.0 / dtc - 1e-9).ceil() as u32;
            let hi = (cfg.fault_window.1 / dtc + 1e-9).floor() as u32;
            Some(slot.rng.random_range(lo..=hi))
        }
        _ => None,
    };
    slot.state = y;
    slot.steps = 0;
    slot.failed = failed;
    slot.done = false;
    let out = &mut slot.out;
    out.applied = rates;
    out.reward = 0.0;
    out.terms = [0.0; N_TERMS];
    out.terminated = false;
    out.truncated = false;
    out.diverged = false;
    out.reset = true;
    out.obs = observe(cfg, &slot.state, &rates, failed);
}

/// The observation of a (finite) state; every entry is clipped into its documented bounds.
pub fn observe(cfg: &EnvConfig, y: &State, applied: &Inputs, failed: bool) -> [f32; OBS_LEN] {
    let p = &cfg.params;
    let mut o = [0f64; OBS_LEN];
    for k in 0..3 {
        o[k] = y[POS + k] - cfg.target[k];
        o[3 + k] = y[VEL + k];
        o[15 + k] = y[RATES + k];
    }
    let r = attitude(y).to_rotation_matrix();
    for i in 0..3 {
        for j in 0..3 {
            o[6 + 3 * i + j] = r[(i, j)];
        }
    }
    for k in 0..4 {
        let (s, c) = y[CONE_ANGLE + k].sin_cos();
        o[18 + k] = s;
        o[22 + k] = c;
        o[26 + k] = applied[k] / p.cone_rate_max;
        o[30 + k] = applied[4 + k] / p.rotor_rate_max;
    }
    o[34] = if failed { 1.0 } else { 0.0 };
    let (lo, hi) = cfg.observation_bounds();
    let mut out = [0f32; OBS_LEN];
    for k in 0..OBS_LEN {
        out[k] = (o[k] as f32).clamp(lo[k], hi[k]);
    }
    out
}

/// Distance from a state's position to the target [m] (reward, termination and `info["distance"]`).
pub fn distance(cfg: &EnvConfig, y: &State) -> f64 {
    Vector3::new(
        y[POS] - cfg.target[0],
        y[POS + 1] - cfg.target[1],
        y[POS + 2] - cfg.target[2],
    )
    .norm()
}

/// Reward terms of a state: alive bonus and the weighted penalties (their sum is the reward).
pub fn reward_terms(cfg: &EnvConfig, y: &State) -> [f64; N_TERMS] {
    let v = Vector3::new(y[VEL], y[VEL + 1], y[VEL + 2]);
    let w = Vector3::new(y[RATES], y[RATES + 1], y[RATES + 2]);
    let cos_tilt = attitude(y).to_rotation_matrix()[(2, 2)];
    [
        ALIVE_BONUS,
        -W_POSITION * distance(cfg, y),
        -W_VELOCITY * v.norm(),
        -W_BODY_RATE * w.norm(),
        -W_TILT * (1.0 - cos_tilt),
    ]
}

fn diverged(y: &State) -> bool {
    !is_finite(y) || y.iter().any(|v| v.abs() > DIVERGENCE_BOUND)
}

fn step_slot(cfg: &EnvConfig, model: &Model, slot: &mut Slot, action: &[f32; ACT_LEN], autoreset: Autoreset) {
    if slot.done && autoreset == Autoreset::NextStep {
        reset_slot(cfg, model, slot, true);
        return;
    }
    slot.out.reset = false;
    if slot.fault_step == Some(slot.steps) && !slot.failed {
        // Prop. 6: the failed rotor motors are stuck (ϖ = 0 at once); the cone motors become speed motors.
        slot.failed = true;
        for k in 0..4 {
            slot.state[ROTOR_RATE + k] = 0.0;
        }
    }
    let mut a = [0.0f64; ACT_LEN];
    for k in 0..ACT_LEN {
        a[k] = action[k] as f64;
    }
    let u = map_action(cfg, &a, slot.failed);
    let before = slot.state;
    model.step(&mut slot.state, &u, cfg.substeps);
    slot.steps += 1;
    let out = &mut slot.out;
    out.applied = u;
    if diverged(&slot.state) {
        // A non-finite state never reaches an observation: keep the last finite one and terminate.
        slot.state = before;
        out.diverged = true;
        out.terminated = true;
        out.truncated = false;
        out.reward = 0.0;
        out.terms = [0.0; N_TERMS];
    } else {
        out.diverged = false;
        out.terms = reward_terms(cfg, &slot.state);
        out.reward = out.terms.iter().sum();
        out.terminated = distance(cfg, &slot.state) > cfg.terminate_distance;
        out.truncated = !out.terminated && cfg.max_steps > 0 && slot.steps >= cfg.max_steps;
        out.obs = observe(cfg, &slot.state, &u, slot.failed);
    }
    slot.done = out.terminated || out.truncated;
    if slot.done && autoreset == Autoreset::SameStep {
        let final_obs = out.obs;
        let final_info = FinalInfo {
            terminated: out.terminated,
            truncated: out.truncated,
            diverged: out.diverged,
            steps: slot.steps,
        };
        let (reward, terms, terminated, truncated, div, applied) = (
            out.reward,
            out.terms,
            out.terminated,
            out.truncated,
            out.diverged,
            out.applied,
        );
        reset_slot(cfg, model, slot, true);
        let out = &mut slot.out;
        out.final_obs = final_obs;
        out.final_info = final_info;
        out.reward = reward;
        out.terms = terms;
        out.terminated = terminated;
        out.truncated = truncated;
        out.diverged = div;
        out.applied = applied;
        out.reset = true;
    }
}
